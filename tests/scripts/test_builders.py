"""Builders for partonomies, sequences, alternatives, conjunctions, taxonomies, labels and
instances (§3.1-§3.2): links are always created with their reciprocal."""

from __future__ import annotations

import pytest

from core.nodenet import Nodenet, NodenetError
from core.nodenet import builders as b


def pairs(net):
    out = set()
    for lid in net.links():
        li = net.link_info(lid)
        out.add((net.node(li.source).name, li.gate, net.node(li.target).name, li.slot, li.weight))
    return out


def nodes(net, kind, *names):
    return [net.create_node(kind, name=n) for n in names]


def test_partonomy_and_sequence_reciprocal_pairs_with_recon_slots():
    net = Nodenet()
    p, x, y = nodes(net, "recon", "p", "x", "y")
    head = b.sequence(net, p, [x, y], sts=[(1.0, 0.0, 0.0, 0.0)])
    assert head == x
    assert pairs(net) == {
        ("p", "sub", "x", "sub", 1.0),
        ("x", "sur", "p", "sur", 1.0),
        ("p", "sub", "y", "sub", 1.0),
        ("y", "sur", "p", "sur", 1.0),
        ("x", "por", "y", "por", 1.0),
        ("y", "ret", "x", "ret", 1.0),
    }
    assert net.link_info(net.find_link(x, "por", y, "por")).st == (1.0, 0.0, 0.0, 0.0)


def test_concept_links_land_in_gen_and_taxonomy_label_pairs():
    net = Nodenet()
    cat, e1, e2, sym = nodes(net, "concept", "cat", "e1", "e2", "sym")
    b.taxonomy(net, cat, [e1, e2])
    b.label(net, e1, sym)
    assert pairs(net) == {
        ("cat", "exp", "e1", "gen", 1.0),
        ("e1", "cat", "cat", "gen", 1.0),
        ("cat", "exp", "e2", "gen", 1.0),
        ("e2", "cat", "cat", "gen", 1.0),
        ("e1", "sym", "sym", "gen", 1.0),
        ("sym", "ref", "e1", "gen", 1.0),
    }


def test_conjunction_encodings():
    net = Nodenet()
    p, x, y, z = nodes(net, "recon", "p", "x", "y", "z")
    assert b.conjunction_weights(net, p, [x, y], weights=[0.6, 0.6], threshold=1.0) == 1.0
    assert net.node(p).params["threshold"] == 1.0
    with pytest.raises(NodenetError, match="do not encode a conjunction"):
        b.conjunction_weights(net, p, [z], weights=[1.0, 1.0][:1], threshold=1.0)
    net2 = Nodenet()
    q, u, v = nodes(net2, "concept", "q", "u", "v")
    b.conjunction_weights(net2, q, [u, v])
    assert net2.gate_params(q, "sur")["theta"] == 1.5
    net3 = Nodenet()
    r, a1, a2, a3 = nodes(net3, "recon", "r", "a1", "a2", "a3")
    b.conjunction_clique(net3, r, [a1, a2, a3])
    por = {
        (net3.node(li.source).name, net3.node(li.target).name)
        for li in map(net3.link_info, net3.links())
        if li.gate == "por"
    }
    assert por == {(i, j) for i in ("a1", "a2", "a3") for j in ("a1", "a2", "a3") if i != j}
    net4 = Nodenet()
    s, c1, c2, d = nodes(net4, "recon", "s", "c1", "c2", "d")
    b.conjunction_converging(net4, s, [[c1], [c2]], d)
    assert net4.find_link(c1, "por", d, "por") is not None
    assert net4.find_link(c2, "por", d, "por") is not None
    assert net4.find_link(s, "sub", d, "sub") is not None


def test_instantiate_copies_structure_but_shares_sensors():
    net = Nodenet()
    whole, part = nodes(net, "concept", "whole", "part")
    sens = net.create_node("sensor", name="s", params={"datasource": "f"})
    b.partonomy(net, whole, [part])
    net.create_link(sens, "gen", part, "gen")
    made = b.instantiate(net, whole)
    assert set(made) == {whole, part}
    iw, ip = made[whole], made[part]
    assert net.find_link(iw, "sub", ip, "gen") is not None
    assert net.find_link(iw, "cat", whole, "gen") is not None  # bound before use
    assert net.find_link(whole, "exp", iw, "gen") is not None
    assert net.find_link(sens, "gen", ip, "gen") is not None  # the same sensor
    assert len(net.nodes(type="sensor")) == 1
    with pytest.raises(NodenetError, match="never instantiated"):
        b.instantiate(net, sens)


def test_bad_structures_rejected():
    net = Nodenet()
    x, y = nodes(net, "recon", "x", "y")
    s = net.create_node("sensor")
    with pytest.raises(NodenetError, match="part of itself"):
        b.partonomy(net, x, [x])
    with pytest.raises(NodenetError, match="lowest level"):
        b.partonomy(net, s, [x])
    with pytest.raises(NodenetError, match="same node twice"):
        b.sequence(net, None, [x, x])
    with pytest.raises(NodenetError, match="no reciprocal"):
        b.link_pair(net, x, y, "gen")
    with pytest.raises(NodenetError, match="no cat gate"):
        b.categorise(net, x, y)
