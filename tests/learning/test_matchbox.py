"""MatchBox matcher: permuted copies, and agreement with networkx graph edit distance."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from core.learning.graphs import PerceptGraph
from core.learning.matchbox import edit_cost, match, normaliser, similarity_of


def rand_graph(
    rng: np.random.Generator, n: int, p: float = 0.4, labels: str = "abc"
) -> PerceptGraph:
    nodes = tuple(f"n{i}" for i in range(n))
    labs = tuple(str(rng.choice(list(labels))) for _ in range(n))
    edges = tuple(
        (nodes[i], nodes[j], float(np.round(rng.random(), 1)))
        for i in range(n)
        for j in range(n)
        if i != j and rng.random() < p
    )
    return PerceptGraph(nodes=nodes, labels=labs, edges=edges)


def nx_ged(g1: PerceptGraph, g2: PerceptGraph) -> float:
    """The independent judge: exact GED with the same edit costs."""

    def to_nx(g: PerceptGraph) -> nx.DiGraph:
        d = nx.DiGraph()
        d.add_nodes_from((n, {"label": lab}) for n, lab in zip(g.nodes, g.labels, strict=True))
        d.add_weighted_edges_from(g.edges)
        return d

    return nx.graph_edit_distance(
        to_nx(g1),
        to_nx(g2),
        node_subst_cost=lambda a, b: float(a["label"] != b["label"]),
        node_del_cost=lambda a: 1.0,
        node_ins_cost=lambda a: 1.0,
        edge_subst_cost=lambda a, b: min(abs(a["weight"] - b["weight"]), 2.0),
        edge_del_cost=lambda a: 1.0,
        edge_ins_cost=lambda a: 1.0,
    )


@settings(max_examples=20, deadline=None)
@given(st.integers(2, 7), st.integers(0, 10_000))
def test_permuted_copy_matches_with_similarity_one(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    # Distinct labels make the right mapping unique.
    g = rand_graph(rng, n, labels="abcdefgh")
    g = PerceptGraph(nodes=g.nodes, labels=tuple("abcdefgh"[:n]), edges=g.edges)
    order = [int(i) for i in rng.permutation(n)]
    copy = g.permuted(order, prefix="c_")
    m = match(g, copy)
    assert m.similarity == 1.0 and m.cost == 0.0
    assert m.mapping == {node: "c_" + node for node in g.nodes}


def test_unlabelled_permuted_copy_gets_an_isomorphism() -> None:
    rng = np.random.default_rng(5)
    g = rand_graph(rng, 6, p=0.35, labels="a")
    copy = g.permuted([3, 1, 5, 0, 2, 4], prefix="c_")
    m = match(g, copy)
    assert m.similarity == 1.0 and edit_cost(g, copy, m.mapping) == 0.0


def test_cost_never_below_exact_ged_and_usually_equal() -> None:
    rng = np.random.default_rng(1)
    found = 0
    for _ in range(12):
        g1 = rand_graph(rng, int(rng.integers(3, 6)))
        g2 = rand_graph(rng, int(rng.integers(3, 6)))
        m = match(g1, g2)
        ged = nx_ged(g1, g2)
        assert m.cost >= ged - 1e-9  # the mapping's cost is a real edit path
        assert m.similarity == 1.0 - m.cost / normaliser(g1, g2)
        found += abs(m.cost - ged) < 1e-9
    assert found >= 10


def test_ranking_of_candidates_agrees_with_edit_distance() -> None:
    rng = np.random.default_rng(7)
    agree = 0
    for _ in range(5):
        query = rand_graph(rng, 5)
        # Candidates: the query after 0, 1, 2, 4 and 6 random edits, all of the same size.
        cands = []
        for edits in (0, 1, 2, 4, 6):
            labels = list(query.labels)
            edges = {(s, d): w for s, d, w in query.edges}
            for _ in range(edits):
                if rng.random() < 0.5:
                    labels[int(rng.integers(5))] = str(rng.choice(list("xyz")))
                else:
                    s, d = (f"n{int(i)}" for i in rng.choice(5, 2, replace=False))
                    if (s, d) in edges:
                        del edges[(s, d)]
                    else:
                        edges[(s, d)] = 0.5
            cands.append(
                PerceptGraph(
                    nodes=query.nodes,
                    labels=tuple(labels),
                    edges=tuple((s, d, w) for (s, d), w in edges.items()),
                ).permuted([4, 2, 0, 3, 1])
            )
        ours = [match(query, c).similarity for c in cands]
        theirs = [1.0 - nx_ged(query, c) / normaliser(query, c) for c in cands]
        np.testing.assert_allclose(ours[0], 1.0)
        agree += list(np.argsort(ours, kind="stable")) == list(np.argsort(theirs, kind="stable"))
        # Never better than the exact optimum.
        assert all(o <= t + 1e-9 for o, t in zip(ours, theirs, strict=True))
    assert agree >= 4


def test_similarity_of_disjoint_labels_and_empty_graphs() -> None:
    g1 = PerceptGraph(nodes=("a",), labels=("x",))
    g2 = PerceptGraph(nodes=("b",), labels=("y",))
    assert match(g1, g2).similarity == 0.5  # one substitution out of Z = 2
    empty = PerceptGraph(nodes=(), labels=())
    assert match(empty, empty).similarity == 1.0
    assert similarity_of(g1, empty, {}) == 0.0
