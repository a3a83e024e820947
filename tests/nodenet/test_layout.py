"""The layered layout: rows from sub/sur, order from por/ret, few crossings, no overlaps.

Expected placements are worked out by hand from the rules in core/nodenet/layout.py's
docstring; properties (no two items share a place, spacing kept) are checked with hypothesis.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from core.nodenet import Nodenet
from core.nodenet.layout import crossings, layered_positions, layout_nodespace
from core.nodenet.persist import load_net

SAVED = Path(__file__).resolve().parents[2] / "saved_nets"


def test_a_script_hangs_its_steps_below_it_in_por_order() -> None:
    # root -sub-> a, b, c; a -por-> b -por-> c (given in scrambled order)
    edges = [
        ("root", "c", "sub"),
        ("root", "a", "sub"),
        ("root", "b", "sub"),
        ("b", "c", "por"),
        ("a", "b", "por"),
    ]
    p = layered_positions(["c", "b", "root", "a"], edges, spacing=10.0)
    assert p["a"][1] == p["b"][1] == p["c"][1] == p["root"][1] - 10.0  # one row down
    assert p["a"][0] < p["b"][0] < p["c"][0]  # por: left to right
    assert p["b"][0] - p["a"][0] >= 10.0 - 1e-9
    assert abs(p["root"][0] - p["b"][0]) < 1e-9  # centred over its parts


def test_sur_and_ret_are_read_backwards() -> None:
    # b -sur-> a means a is above b; y -ret-> x (the pair of x -por-> y): x left of y
    p = layered_positions(["a", "b", "c"], [("b", "a", "sur"), ("c", "b", "sur")], 1.0)
    assert p["a"][1] > p["b"][1] > p["c"][1]
    q = layered_positions(
        ["top", "x", "y"],
        [("top", "x", "sub"), ("top", "y", "sub"), ("y", "x", "ret")],
        1.0,
    )
    assert q["x"][1] == q["y"][1] and q["x"][0] < q["y"][0]


def test_a_feed_forward_group_reads_left_to_right() -> None:
    # no sub/sur: gen links make columns; each column is a stack
    edges = [(f"i{k}", f"h{j}", "gen") for k in range(3) for j in range(2)]
    edges += [(f"h{j}", "out", "gen") for j in range(2)]
    p = layered_positions([f"i{k}" for k in range(3)] + ["h0", "h1", "out"], edges, 2.0)
    xs = {v: x for v, (x, _) in p.items()}
    assert {xs["i0"], xs["i1"], xs["i2"]} == {0.0}
    assert xs["h0"] == xs["h1"] == 2.0 and xs["out"] == 4.0
    ys = sorted(p[f"i{k}"][1] for k in range(3))
    assert np.allclose(np.diff(ys), 2.0)


def test_the_order_in_a_row_removes_crossings() -> None:
    # two parents, each with two parts, listed so that the naive order crosses
    edges = [("p", "b", "sub"), ("p", "d", "sub"), ("q", "a", "sub"), ("q", "c", "sub")]
    items = ["p", "q", "a", "b", "c", "d"]
    naive = {
        v: (float(i % 2 if v in "pq" else "abcd".index(v)), 0.0 if v in "pq" else -1.0)
        for i, v in enumerate(items)
    }
    arcs = [(s, t) for s, t, _ in edges]
    assert crossings(naive, arcs) > 0
    assert crossings(layered_positions(items, edges), arcs) == 0


def test_side_links_keep_their_ends_in_one_row_and_cycles_do_not_hang() -> None:
    p = layered_positions(["c", "e"], [("c", "e", "cat"), ("e", "c", "exp")], 1.0)
    assert p["c"][1] == p["e"][1] and abs(p["c"][0] - p["e"][0]) == 1.0
    cyc = [("a", "b", "sub"), ("b", "c", "sub"), ("c", "a", "sub"), ("a", "b", "por")]
    q = layered_positions(["a", "b", "c"], cyc, 1.0)
    assert len({q[v] for v in "abc"}) == 3


names = st.sampled_from([f"n{k}" for k in range(12)])
kinds = st.sampled_from(["sub", "sur", "por", "ret", "gen", "cat", "exp", "sym", "ref"])


@settings(max_examples=150, deadline=None)
@given(
    st.lists(names, min_size=1, max_size=12, unique=True),
    st.lists(st.tuples(names, names, kinds), max_size=30),
)
def test_no_two_items_are_closer_than_the_spacing(items: list[str], edges: list) -> None:
    p = layered_positions(items, edges, spacing=3.0)
    assert set(p) == set(items)
    pts = np.array([p[v] for v in items])
    assert np.isfinite(pts).all()
    if len(pts) > 1:
        d = np.sqrt(((pts[:, None] - pts[None]) ** 2).sum(-1)) + np.eye(len(pts)) * 1e9
        assert d.min() >= 3.0 - 1e-6
    assert layered_positions(items, edges, spacing=3.0) == p  # deterministic


def test_layout_nodespace_keeps_the_centre_and_counts_links_into_child_spaces() -> None:
    net = Nodenet(name="t")
    top = net.create_node("concept", name="top", position=(0, 0))
    a = net.create_node("concept", name="a", position=(0, 0))
    child = net.create_nodespace(name="inner", position=(0, 0))
    inner = net.create_node("concept", nodespace=child, name="deep", position=(0, 0))
    net.create_link(top, "sub", a, "gen")
    net.create_link(top, "sub", inner, "gen")  # to the child space's box
    net.move_nodes([top], [(100.0, 40.0)])
    p = layout_nodespace(net, "root", spacing=10.0)
    pos = dict(zip(p.nodes, p.node_positions, strict=True))
    box = dict(zip(p.spaces, p.space_positions, strict=True))[child]
    assert pos[a][1] == box[1] == pos[top][1] - 10.0  # both hang below top
    assert abs(pos[a][0] - box[0]) == 10.0
    every = np.array([*p.node_positions, *p.space_positions])
    assert np.allclose((every.min(0) + every.max(0)) / 2, (50.0, 20.0))  # old centre


def test_the_shipped_nets_are_laid_out() -> None:
    """Laying out a shipped net again moves nothing (they were laid out with this code)."""
    for path in sorted(SAVED.glob("*.json")):
        net = load_net(path)
        raw = json.loads(path.read_text(encoding="utf-8"))
        saved = {n["uid"]: tuple(n["position"]) for n in raw["nodes"]}
        for ns in net.nodespaces():
            pl = layout_nodespace(net, ns)
            for u, q in zip(pl.nodes, pl.node_positions, strict=True):
                assert np.allclose(q, saved[u], atol=1e-6), (path.name, u)
