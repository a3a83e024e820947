"""Bulk builds (issue 17, item 4): nodes and links created from arrays, and the loaders' bulk
path, give the net the one-by-one calls give, and refuse bad entries with the one-by-one
errors, changing nothing."""

from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.nodenet import Nodenet, NodenetError
from core.nodenet.persist import dumps, loads_net, net_to_model

from .helpers import fingerprint, register_natives

KINDS = ("register", "concept", "sensor", "actuator", "scaler")


def base_net(seed: int) -> tuple[Nodenet, list[str]]:
    """A net with nodes of several types (native ones too) and a few links already."""
    rng = random.Random(seed)
    net = Nodenet(seed=1)
    register_natives(net)
    uids = []
    for _ in range(12):
        uids.append(net.create_node(rng.choice(KINDS)))
    uids.append(net.create_node("scaler"))  # weights may change: snapshots carry them
    uids.append(net.create_node("register"))
    net.create_link(uids[0], net.node_type(uids[0]).gates[0], uids[-1], "gen", 0.5)
    return net, uids


def link_specs(net: Nodenet, uids: list[str], rng: random.Random, n: int) -> list[tuple]:
    """Up to ``n`` random links between existing gates and slots, none repeated."""
    taken = {(li.source, li.gate, li.target, li.slot) for li in map(net.link_info, net.links())}
    free = [
        (uids.index(s), g, uids.index(t), sl)
        for s in uids
        for g in net.node_type(s).gates
        for t in uids
        for sl in net.node_type(t).slots
        if (s, g, t, sl) not in taken
    ]
    chosen = rng.sample(free, min(n, len(free)))
    return [(*c, rng.choice([0.5, -1.0, 2.0])) for c in chosen]


def one_by_one(net: Nodenet, uids: list[str], specs: list[tuple]) -> None:
    for s, g, t, sl, w in specs:
        net.create_link(uids[s], g, uids[t], sl, w, st=(float(s), 0.0, 0.0, float(t)))


def from_arrays(net: Nodenet, uids: list[str], specs: list[tuple]) -> np.ndarray:
    cols = list(zip(*specs, strict=True)) if specs else [[], [], [], [], []]
    src, gates, dst, slots, w = cols
    sts = [(float(s), 0.0, 0.0, float(t)) for s, t in zip(src, dst, strict=True)]
    return net.create_links_from_arrays(
        uids, np.array(src, int), np.array(dst, int), list(gates), list(slots), list(w), sts or None
    )


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(0, 300))
def test_links_from_arrays_make_the_net_that_links_one_by_one_make(seed: int, n: int) -> None:
    a, ua = base_net(seed)
    b, ub = base_net(seed)
    specs = link_specs(a, ua, random.Random(seed), n)
    one_by_one(a, ua, specs)
    ids = from_arrays(b, ub, specs)
    assert ids.tolist() == b.links()[1:]
    fa, fb = fingerprint(a), fingerprint(b)
    fa.pop("version"), fb.pop("version")
    assert fa == fb
    a.step(4), b.step(4)  # the same net steps the same (the order of sums may differ)
    assert np.allclose(a.snapshot().g_out, b.snapshot().g_out, atol=1e-12)


def _error(call) -> str:  # noqa: ANN001
    with pytest.raises(NodenetError) as info:
        call()
    return str(info.value)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(1, 60),
    flaw=st.sampled_from(["node", "gate", "slot", "repeat", "exists", "index"]),
    at=st.floats(0.0, 0.999),
)
def test_a_bad_entry_gets_the_one_by_one_error_and_changes_nothing(
    seed: int, n: int, flaw: str, at: float
) -> None:
    net, uids = base_net(seed)
    rng = random.Random(seed)
    specs = [list(x) for x in link_specs(net, uids, rng, n)]
    k = int(at * n)
    names = list(uids)
    if flaw == "node":
        names.append("nobody")
        specs[k][0] = len(names) - 1
    elif flaw == "gate":
        specs[k][1] = "zap"
    elif flaw == "slot":
        specs[k][3] = "zap"
    elif flaw == "repeat":
        specs.append(list(specs[k]))
    elif flaw == "exists":
        li = net.link_info(net.links()[0])
        specs[k][:4] = [uids.index(li.source), li.gate, uids.index(li.target), li.slot]
    before = fingerprint(net)
    src = [names[s] for s, *_ in specs]
    dst = [names[t] for _, _, t, *_ in specs]
    gates, slots = [x[1] for x in specs], [x[3] for x in specs]

    def bulk_uids() -> None:
        net.create_links(src, gates, dst, slots)

    def bulk_arrays() -> None:
        idx = np.array([s for s, *_ in specs])
        if flaw == "index":
            idx[k] = len(names)
        net.create_links_from_arrays(names, idx, np.array([x[2] for x in specs]), gates, slots)

    if flaw == "index":
        assert f"sources[{k}] = {len(names)} is not an index of nodes" in _error(bulk_arrays)
    else:
        # the one-by-one path, on a copy: its first error is the error of the bulk paths
        copy, _ = base_net(seed)
        first = None
        for s, g, t, sl in zip(src, gates, dst, slots, strict=True):
            try:
                copy.create_link(s, g, t, sl)
            except NodenetError as exc:
                first = str(exc)
                break
        assert first is not None
        assert _error(bulk_uids) == first
        if flaw != "node":  # an unknown uid among ``nodes`` is refused before any link
            assert _error(bulk_arrays) == first
        else:
            assert _error(bulk_arrays) == "unknown node 'nobody'"
    assert fingerprint(net) == before


def test_bulk_arrays_check_their_shapes() -> None:
    net, uids = base_net(0)
    regs = [u for u in uids if net.node_type(u).name == "register"][:2] or uids[:2]
    with pytest.raises(NodenetError, match="sources must be a 1-d array of node indices"):
        net.create_links_from_arrays(regs, np.array([0.5]), np.array([1]))
    with pytest.raises(NodenetError, match="same length"):
        net.create_links_from_arrays(regs, np.array([0, 1]), np.array([1]))
    with pytest.raises(NodenetError, match="3 gate names given for 1 links"):
        net.create_links_from_arrays(regs, np.array([0]), np.array([1]), ["gen"] * 3)
    with pytest.raises(NodenetError, match="link weights must be finite and between"):
        net.create_links_from_arrays(regs, np.array([0]), np.array([1]), weights=[np.nan])


def test_nodes_from_lists_are_the_nodes_created_one_by_one() -> None:
    a, b = Nodenet(), Nodenet()
    for net in (a, b):
        register_natives(net)
        net.create_node("scaler")  # weights may change: snapshots carry them
    ns = [net.create_nodespace("root", name="x") for net in (a, b)]
    names = ["p", None, "q"]
    pos = [(1.0, 2.0), (0.0, 0.5), (-3.0, 4.0)]
    params = [{"datasource": "a"}, {}, {"datasource": "b"}]
    uids = ["u1", None, "u3"]
    for nm, p, pa, u in zip(names, pos, params, uids, strict=True):
        a.create_node("sensor", ns[0], nm, p, pa, uid=u)
    assert b.create_nodes_from("sensor", ns[1], names, pos, params, uids) == a.nodes()[1:]
    fa, fb = fingerprint(a), fingerprint(b)
    fa.pop("version"), fb.pop("version")
    assert fa == fb
    before = fingerprint(b)
    for bad, index in (
        ({"uids": ["u1", None, "v"]}, 0),
        ({"uids": ["w", None, "w"]}, 2),
        ({"params": [{}, {"datasource": 3}, {}]}, 1),
        ({"positions": [(0, 0), (0, float("inf")), (0, 0)]}, 1),
        ({"names": ["a", 5, "c"]}, 1),
    ):
        kw = {"names": ["a", "b", "c"], "positions": pos, "params": [{}] * 3, "uids": [None] * 3}
        kw.update(bad)
        # the error create_node gives for that entry alone
        one = dict(zip(kw, (v[index] for v in kw.values()), strict=True))
        other = Nodenet()
        other.create_node("sensor", uid="n1")
        other.create_node("sensor", uid="u1")
        if index == 2:
            other.create_node("sensor", uid="w")
        with pytest.raises(NodenetError) as alone:
            other.create_node(
                "sensor", None, one["names"], one["positions"], one["params"], uid=one["uids"]
            )
        want = str(alone.value)
        with pytest.raises(NodenetError) as info:
            b.create_nodes_from("sensor", ns[1], **kw)
        assert (str(info.value), info.value.index) == (want, index)
        assert fingerprint(b) == before


def test_a_big_net_loads_through_the_bulk_path_to_the_same_net() -> None:
    net = Nodenet(seed=3)
    regs = net.create_nodes("register", count=400)
    cons = net.create_nodes("concept", count=400)
    nodes = regs + cons
    rng = np.random.default_rng(0)
    src, dst = rng.integers(0, 800, 6000), rng.integers(0, 800, 6000)
    key = np.unique(src * 800 + dst, return_index=True)[1]
    src, dst = src[np.sort(key)], dst[np.sort(key)]
    gates = ["gen" if s < 400 else "por" for s in src.tolist()]
    net.create_links_from_arrays(nodes, src, dst, gates, "gen", rng.uniform(-1, 1, src.size))
    net.set_gate_output(regs[0], "gen", 1.0)
    net.step(3)
    text = dumps(net_to_model(net, include_state=True))
    back, _ = loads_net(text, "big.json")
    assert dumps(net_to_model(back, include_state=True)) == text
    net.step(5), back.step(5)
    assert np.allclose(net.snapshot().g_out, back.snapshot().g_out, atol=1e-12)


def test_link_columns_are_link_info_in_bulk() -> None:
    net, uids = base_net(7)
    from_arrays(net, uids, link_specs(net, uids, random.Random(7), 50))
    net.delete_link(net.links()[3])
    cols = net.link_columns()
    infos = [net.link_info(lid) for lid in net.links()]
    assert cols["id"] == [li.id for li in infos]
    for key in ("source", "gate", "target", "slot", "weight", "st"):
        assert cols[key] == [getattr(li, key) for li in infos], key
