"""Prototype memory (merge vs new prototype) and accommodation on the default world."""

from __future__ import annotations

from collections import Counter

import pytest

from core.learning.accommodation import (
    Percept,
    accommodate,
    features,
    percept_graph,
    percepts_from_world,
    prototypes_to_nodenet,
)
from core.learning.graphs import PerceptGraph
from core.learning.prototypes import PrototypeMemory
from core.nodenet import Nodenet

FACE = PerceptGraph(
    nodes=("face", "eyes", "nose", "mouth"),
    labels=("face", "eyes", "nose", "mouth"),
    edges=(("face", "eyes", 1.0), ("face", "nose", 0.8), ("face", "mouth", 0.6)),
)


def test_similar_percept_is_merged_adding_nodes_and_averaging_weights() -> None:
    memory = PrototypeMemory(threshold=0.7)
    assert memory.add(FACE).merged is False
    variant = PerceptGraph(
        nodes=("f", "e", "n", "m", "l"),
        labels=("face", "eyes", "nose", "mouth", "lips"),
        edges=(("f", "e", 1.0), ("f", "n", 0.4), ("f", "m", 0.6), ("m", "l", 1.0)),
    )
    result = memory.add(variant)
    # cost: insert lips and its edge (2) + |0.8 - 0.4| = 2.4 over Z = 4 + 5 + 3 + 4 = 16
    assert result.merged and result.prototype == 0
    assert result.similarity == pytest.approx(1 - 2.4 / 16)
    proto = memory.prototypes[0]
    assert proto.nodes == ("face", "eyes", "nose", "mouth", "l")
    weights = {(s, d): w for s, d, w in proto.edges}
    assert weights == pytest.approx(
        {
            ("face", "eyes"): 1.0,
            ("face", "nose"): 0.6,
            ("face", "mouth"): 0.6,
            ("mouth", "l"): 0.5,  # seen in one of two examples
        }
    )
    assert memory.counts == [2]


def test_dissimilar_percept_becomes_a_new_prototype() -> None:
    memory = PrototypeMemory(threshold=0.7)
    memory.add(FACE)
    tree = PerceptGraph(
        nodes=("t", "trunk", "crown"),
        labels=("tree", "trunk", "crown"),
        edges=(("t", "trunk", 1.0), ("t", "crown", 1.0)),
    )
    result = memory.add(tree)
    assert not result.merged and result.prototype == 1
    assert result.similarity < 0.7
    assert memory.prototypes[1] == tree and memory.counts == [1, 1]


def test_threshold_is_validated() -> None:
    with pytest.raises(ValueError, match="threshold"):
        PrototypeMemory(threshold=1.5)


def test_percept_graph_levels() -> None:
    bush = Percept(
        gestalt="bush",
        extent=0.6,
        colour=(0.2, 0.5, 0.15),
        weight=40.0,
        parts=(Percept(gestalt="nut", extent=0.1, colour=(0.55, 0.35, 0.15), weight=0.01),),
    )
    g = percept_graph(bush)
    assert g.labels == (
        "object", "gestalt:bush", "colour:green", "extent:large", "weight:heavy",
        "part:nut", "colour:brown", "extent:tiny", "weight:light",
    )  # fmt: skip
    assert ("gestalt", "part0", 1.0) in g.edges and ("part0", "part0/colour", 1.0) in g.edges
    with pytest.raises(ValueError):
        Percept(gestalt="x", extent=float("nan"))


def test_accommodation_on_the_default_world() -> None:
    from core.world.island import default_world

    world = default_world()
    percepts = percepts_from_world(world)
    kinds = Counter(
        (p.gestalt, len(p.parts), tuple(features(p))) for p in percepts
    )  # what is really there
    memory, results = accommodate(percepts)
    # One prototype per distinct kind of top-level object; identical ones merge at 1.0.
    assert len(memory.prototypes) == len(kinds) == 8
    assert sorted(memory.counts) == sorted(kinds.values())
    assert all(r.similarity == 1.0 for r in results if r.merged)
    hazel = next(g for g in memory.prototypes if g.labels.count("part:nut") == 3)
    assert hazel.size == 17 and all(w == 1.0 for _, _, w in hazel.edges)
    for proto in memory.prototypes:
        assert sum(lab.startswith("gestalt:") for lab in proto.labels) == 1
    # The partonomy goes into the node net as sub/sur-linked concept nodes.
    net = Nodenet(seed=0)
    ns = prototypes_to_nodenet(memory, net)
    n_nodes = sum(g.size for g in memory.prototypes)
    assert len(net.nodes(ns, type="concept")) == n_nodes
    assert net.link_count == 2 * sum(len(g.edges) for g in memory.prototypes)
