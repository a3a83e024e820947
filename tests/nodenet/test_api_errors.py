"""Every public call with a bad argument raises NodenetError naming it and changes nothing."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.nodenet import Nodenet, NodenetError

from .helpers import fingerprint, register_natives

H = dict[str, Any]  # handles into the test net


def make_net() -> tuple[Nodenet, H]:
    """A deterministic net with every node type, nested node spaces, links and some history."""
    net = Nodenet(seed=5)
    register_natives(net)
    body = net.create_nodespace("root", name="body", own_io=True)
    inner = net.create_nodespace(body, name="inner")
    h: H = {"body": body, "inner": inner}
    h["reg"] = net.create_node("register", name="r")
    h["con"] = net.create_node("concept", inner)
    h["sen"] = net.create_node("sensor", body, params={"datasource": "x"})
    h["act"] = net.create_node("actuator", params={"datatarget": "y"})
    h["actv"] = net.create_node("activator", params={"gate_type": "por"})
    h["assoc"] = net.create_node("associator")
    h["scaler"] = net.create_node("scaler", inner)
    h["l1"] = net.create_link(h["reg"], "gen", h["con"], "gen", 0.5, st=(1.0, 2.0, 3.0, 4.0))
    h["l2"] = net.create_link(h["con"], "por", h["act"], "gen", -0.5)
    net.create_link(h["sen"], "gen", h["scaler"], "aux", 0.25)
    net.create_link(h["scaler"], "out", h["reg"], "gen", 1.0)
    net.create_link(h["reg"], "gen", h["actv"], "gen", 1.0)
    net.create_link(h["reg"], "gen", h["assoc"], "gen", 1.0)
    net.set_activator(inner, "sub", 0.5)
    net.set_datasources({"x": 0.75}, body)
    net.set_gate_params(h["con"], "sub", theta=0.125, amp=2.0)
    net.set_gate_output(h["reg"], "gen", 1.0)
    net.step(3)
    net.delete_node(net.create_node("register"))  # a tombstone
    return net, h


def probe(net: Nodenet) -> None:
    """Edits whose results (fresh uids, link ids) reveal leaked counters or hidden state."""
    s = net.create_nodespace("root")
    n = net.create_node("concept", s)
    net.create_link(n, "gen", net.nodes()[0], "gen", 0.5)
    net.step(2)


def assert_refused(call: Callable[[Nodenet, H], Any], token: str) -> None:
    """``call`` raises NodenetError mentioning ``token`` and leaves the net as it was."""
    net, h = make_net()
    before = fingerprint(net)
    with pytest.raises(NodenetError) as info:
        call(net, h)
    assert token in str(info.value), (token, str(info.value))
    assert fingerprint(net) == before
    twin, _ = make_net()
    probe(net)
    probe(twin)
    assert fingerprint(net) == fingerprint(twin)


NAN, INF = math.nan, math.inf

# (name, call, token that the message must contain)
CASES: list[tuple[str, Callable[[Nodenet, H], Any], str]] = [
    # unknown node id
    ("node", lambda n, h: n.node("nope"), "'nope'"),
    ("node_state", lambda n, h: n.node_state("nope"), "'nope'"),
    ("node_type", lambda n, h: n.node_type("nope"), "'nope'"),
    ("gate of node", lambda n, h: n.gate("nope"), "'nope'"),
    ("slot of node", lambda n, h: n.slot("nope"), "'nope'"),
    ("gates", lambda n, h: n.gates("nope"), "'nope'"),
    ("slots", lambda n, h: n.slots("nope"), "'nope'"),
    ("activation", lambda n, h: n.activation("nope"), "'nope'"),
    ("gate_params", lambda n, h: n.gate_params("nope"), "'nope'"),
    ("set_gate_params", lambda n, h: n.set_gate_params("nope", "gen", amp=2.0), "'nope'"),
    ("gate_defaults", lambda n, h: n.gate_defaults("nope", "gen"), "'nope'"),
    ("delete_node", lambda n, h: n.delete_node("nope"), "'nope'"),
    ("delete_nodes", lambda n, h: n.delete_nodes([h["reg"], "nope"]), "'nope'"),
    ("rename_node", lambda n, h: n.rename_node("nope", "x"), "'nope'"),
    ("move_node", lambda n, h: n.move_node("nope", (1.0, 2.0)), "'nope'"),
    ("move_nodes", lambda n, h: n.move_nodes([h["reg"], "nope"], [[0, 0], [1, 1]]), "'nope'"),
    ("move_node_to", lambda n, h: n.move_node_to("nope", "root"), "'nope'"),
    ("set_params", lambda n, h: n.set_params("nope", {}), "'nope'"),
    ("set_state", lambda n, h: n.set_state("nope", {"a": 1}), "'nope'"),
    ("link source", lambda n, h: n.create_link("nope", "gen", h["reg"], "gen"), "'nope'"),
    ("link target", lambda n, h: n.create_link(h["reg"], "gen", "nope", "gen"), "'nope'"),
    (
        "create_links",
        lambda n, h: n.create_links(
            [h["reg"], h["reg"]], ["gen"] * 2, [h["act"], "nope"], ["gen"] * 2
        ),
        "'nope'",
    ),
    ("reciprocal", lambda n, h: n.link_with_reciprocal(h["con"], "nope", "sub"), "'nope'"),
    ("find_link", lambda n, h: n.find_link("nope", "gen", h["reg"], "gen"), "'nope'"),
    ("links of node", lambda n, h: n.links("nope"), "'nope'"),
    ("incoming_links", lambda n, h: n.incoming_links("nope"), "'nope'"),
    ("outgoing_links", lambda n, h: n.outgoing_links("nope"), "'nope'"),
    ("set_gate_output", lambda n, h: n.set_gate_output("nope", "gen", 1.0), "'nope'"),
    # unknown node space
    ("create_nodespace", lambda n, h: n.create_nodespace("nowhere"), "'nowhere'"),
    ("create_node ns", lambda n, h: n.create_node("register", "nowhere"), "'nowhere'"),
    ("create_nodes ns", lambda n, h: n.create_nodes("register", "nowhere", 3), "'nowhere'"),
    ("delete_nodespace", lambda n, h: n.delete_nodespace("nowhere"), "'nowhere'"),
    ("delete root", lambda n, h: n.delete_nodespace("root"), "root"),
    ("nodespaces", lambda n, h: n.nodespaces("nowhere"), "'nowhere'"),
    ("nodespace", lambda n, h: n.nodespace("nowhere"), "'nowhere'"),
    ("nodespace_path", lambda n, h: n.nodespace_path("nowhere"), "'nowhere'"),
    ("rename_nodespace", lambda n, h: n.rename_nodespace("nowhere", "x"), "'nowhere'"),
    ("move_nodespace", lambda n, h: n.move_nodespace("nowhere", (0, 0)), "'nowhere'"),
    ("nodespace_owns_io", lambda n, h: n.nodespace_owns_io("nowhere"), "'nowhere'"),
    ("move_node_to ns", lambda n, h: n.move_node_to(h["reg"], "nowhere"), "'nowhere'"),
    ("nodes ns", lambda n, h: n.nodes("nowhere"), "'nowhere'"),
    ("find_nodes ns", lambda n, h: n.find_nodes("r", "nowhere"), "'nowhere'"),
    ("set_activator ns", lambda n, h: n.set_activator("nowhere", "gen", 0.0), "'nowhere'"),
    ("activator ns", lambda n, h: n.activator("nowhere", "gen"), "'nowhere'"),
    ("activators ns", lambda n, h: n.activators("nowhere"), "'nowhere'"),
    ("clear_activator ns", lambda n, h: n.clear_activator("nowhere", "gen"), "'nowhere'"),
    ("set_datasources ns", lambda n, h: n.set_datasources({"x": 1.0}, "nowhere"), "'nowhere'"),
    ("set_datasources no io", lambda n, h: n.set_datasources({"x": 1.0}, h["inner"]), "s2"),
    ("datasource ns", lambda n, h: n.datasource("x", "nowhere"), "'nowhere'"),
    ("datatargets ns", lambda n, h: n.datatargets("nowhere"), "'nowhere'"),
    # unknown node type
    ("create_node type", lambda n, h: n.create_node("blob"), "'blob'"),
    ("create_nodes type", lambda n, h: n.create_nodes("blob", count=2), "'blob'"),
    ("nodes type", lambda n, h: n.nodes(type="blob"), "'blob'"),
    # unknown gate / gate type
    ("gate", lambda n, h: n.gate(h["reg"], "zap"), "'zap'"),
    ("gate of activator", lambda n, h: n.gate(h["actv"], "gen"), "'gen'"),
    ("gate_params gate", lambda n, h: n.gate_params(h["con"], "zap"), "'zap'"),
    ("set_gate_params gate", lambda n, h: n.set_gate_params(h["con"], "zap", amp=1), "'zap'"),
    ("gate_defaults gate", lambda n, h: n.gate_defaults(h["con"], "zap"), "'zap'"),
    ("link gate", lambda n, h: n.create_link(h["reg"], "por", h["con"], "gen"), "'por'"),
    ("find_link gate", lambda n, h: n.find_link(h["reg"], "zap", h["con"], "gen"), "'zap'"),
    ("outgoing_links gate", lambda n, h: n.outgoing_links(h["con"], "zap"), "'zap'"),
    ("set_gate_output gate", lambda n, h: n.set_gate_output(h["reg"], "zap", 1.0), "'zap'"),
    ("set_activator type", lambda n, h: n.set_activator("root", "zap", 0.0), "'zap'"),
    ("activator type", lambda n, h: n.activator("root", "zap"), "'zap'"),
    ("clear_activator type", lambda n, h: n.clear_activator("root", "zap"), "'zap'"),
    ("reciprocal type", lambda n, h: n.link_with_reciprocal(h["con"], h["reg"], "zap"), "'zap'"),
    (
        "activator gate_type",
        lambda n, h: n.create_node("activator", params={"gate_type": "zap"}),
        "'zap'",
    ),
    ("set_params gate_type", lambda n, h: n.set_params(h["actv"], {"gate_type": "zap"}), "'zap'"),
    # unknown slot
    ("slot", lambda n, h: n.slot(h["reg"], "zip"), "'zip'"),
    ("slot of sensor", lambda n, h: n.slot(h["sen"], "gen"), "'gen'"),
    ("link slot", lambda n, h: n.create_link(h["reg"], "gen", h["con"], "zip"), "'zip'"),
    ("link to sensor", lambda n, h: n.create_link(h["reg"], "gen", h["sen"], "gen"), "'gen'"),
    ("find_link slot", lambda n, h: n.find_link(h["reg"], "gen", h["con"], "zip"), "'zip'"),
    ("incoming_links slot", lambda n, h: n.incoming_links(h["con"], "zip"), "'zip'"),
    # unknown link id
    ("link_info", lambda n, h: n.link_info(999), "999"),
    ("link_info negative", lambda n, h: n.link_info(-1), "-1"),
    ("delete_link", lambda n, h: n.delete_link(999), "999"),
    ("delete_links", lambda n, h: n.delete_links([h["l1"], 999]), "999"),
    ("set_link_weight", lambda n, h: n.set_link_weight(999, 0.5), "999"),
    ("set_link_weights", lambda n, h: n.set_link_weights([h["l1"], 999], [0.5, 0.5]), "999"),
    ("get_link_weights", lambda n, h: n.get_link_weights([999]), "999"),
    ("set_link_st", lambda n, h: n.set_link_st(999, (0, 0, 0, 0)), "999"),
    # unknown parameters
    ("create_node param", lambda n, h: n.create_node("register", params={"bogus": 1}), "'bogus'"),
    ("set_params param", lambda n, h: n.set_params(h["sen"], {"bogus": "x"}), "'bogus'"),
    ("gate param", lambda n, h: n.set_gate_params(h["reg"], "gen", bogus=1.0), "'bogus'"),
    ("fact", lambda n, h: n.set_gate_params(h["reg"], "gen", fact="softmax"), "'softmax'"),
    ("fact not a name", lambda n, h: n.set_gate_params(h["reg"], "gen", fact=["relu"]), "['relu']"),
    (
        "reciprocal kwarg",
        lambda n, h: n.link_with_reciprocal(h["con"], h["reg"], "sub", bogus=1),
        "bogus",
    ),
    (
        "min above max",
        lambda n, h: n.set_gate_params(h["reg"], "gen", minimum=0.5, maximum=0.25),
        "0.5",
    ),
    # NaN and infinity
    ("link weight nan", lambda n, h: n.create_link(h["reg"], "gen", h["act"], "gen", NAN), "nan"),
    ("link weight str", lambda n, h: n.create_link(h["reg"], "gen", h["act"], "gen", "x"), "'x'"),
    (
        "link st inf",
        lambda n, h: n.create_link(h["reg"], "gen", h["act"], "gen", 1.0, (0, 0, 0, INF)),
        "inf",
    ),
    ("set_link_weight inf", lambda n, h: n.set_link_weight(h["l1"], INF), "inf"),
    (
        "set_link_weights nan",
        lambda n, h: n.set_link_weights([h["l1"], h["l2"]], [0.5, NAN]),
        "nan",
    ),
    ("set_link_st nan", lambda n, h: n.set_link_st(h["l1"], (NAN, 0, 0, 0)), "nan"),
    ("theta nan", lambda n, h: n.set_gate_params(h["reg"], "gen", theta=NAN), "nan"),
    ("amp inf", lambda n, h: n.set_gate_params(h["con"], "sub", amp=INF), "inf"),
    ("minimum -inf", lambda n, h: n.set_gate_params(h["con"], "sub", minimum=-INF), "-inf"),
    ("maximum inf", lambda n, h: n.set_gate_params(h["con"], "sub", maximum=INF), "inf"),
    ("activator nan", lambda n, h: n.set_activator("root", "gen", NAN), "nan"),
    ("datasource inf", lambda n, h: n.set_datasources({"x": INF}, h["body"]), "inf"),
    ("datasource empty name", lambda n, h: n.set_datasources({"": 1.0}), "''"),
    ("gate output nan", lambda n, h: n.set_gate_output(h["reg"], "gen", NAN), "nan"),
    ("node position", lambda n, h: n.create_node("register", position=(NAN, 0)), "nan"),
    ("nodespace position", lambda n, h: n.create_nodespace("root", position=(0, INF)), "inf"),
    ("move_node nan", lambda n, h: n.move_node(h["reg"], (0, NAN)), "nan"),
    ("move_nodes inf", lambda n, h: n.move_nodes([h["reg"]], [[INF, 0]]), "inf"),
    ("move_nodespace nan", lambda n, h: n.move_nodespace(h["body"], (NAN, 0)), "nan"),
    (
        "create_nodes positions",
        lambda n, h: n.create_nodes("register", count=1, positions=[[NAN, 0]]),
        "nan",
    ),
    ("param nan", lambda n, h: n.create_node("associator", params={"rate": NAN}), "nan"),
    ("set_params inf", lambda n, h: n.set_params(h["assoc"], {"max_weight": INF}), "inf"),
    ("scaler k nan", lambda n, h: n.set_params(h["scaler"], {"k": NAN}), "nan"),
    # other bad values
    ("step negative", lambda n, h: n.step(-1), "-1"),
    ("step fraction", lambda n, h: n.step(1.5), "1.5"),
    (
        "duplicate link",
        lambda n, h: n.create_link(h["reg"], "gen", h["con"], "gen"),
        "already exists",
    ),
    ("uid in use", lambda n, h: n.create_node("register", uid=h["reg"]), "already in use"),
    ("nodespace uid in use", lambda n, h: n.create_nodespace("root", uid="s1"), "'s1'"),
    ("nodespace name", lambda n, h: n.create_nodespace("root", name=5), "5"),
    ("restore partial", lambda n, h: n.restore({"step": 99}), "g_in"),
    ("restore wrong", lambda n, h: n.restore({**n.snapshot(), "act_value": [1.0]}), "shape"),
]


@pytest.mark.parametrize(("name", "call", "token"), CASES, ids=[c[0] for c in CASES])
def test_bad_call_is_refused_and_changes_nothing(name: str, call: Callable, token: str) -> None:
    assert_refused(call, token)


def test_make_net_is_deterministic() -> None:
    """assert_refused's twin comparison is meaningful only if equal builds are equal."""
    a, _ = make_net()
    b, _ = make_net()
    assert fingerprint(a) == fingerprint(b)
    a.set_link_weight(a.links()[0], 0.125)
    assert fingerprint(a) != fingerprint(b)


# ---------------------------------------------------------------- random bad values
EXISTING = {"root", "s1", "s2"} | {f"n{k}" for k in range(1, 20)}
bad_ids = st.text(min_size=0, max_size=8).filter(lambda s: s not in EXISTING)
bad_floats = st.sampled_from([math.nan, math.inf, -math.inf])
bad_links = st.integers().filter(lambda k: not 0 <= k < 6)

ID_CALLS: list[Callable[[Nodenet, H, str], Any]] = [
    lambda n, h, b: n.node(b),
    lambda n, h, b: n.delete_nodes([h["reg"], b]),
    lambda n, h, b: n.create_link(h["reg"], "gen", b, "gen"),
    lambda n, h, b: n.create_link(h["reg"], b, h["con"], "gen"),
    lambda n, h, b: n.create_link(h["reg"], "gen", h["con"], b),
    lambda n, h, b: n.create_node("register", b),
    lambda n, h, b: n.create_node(b),
    lambda n, h, b: n.set_activator(b, "gen", 0.0),
    lambda n, h, b: n.set_activator("root", b, 0.0),
    lambda n, h, b: n.set_gate_params(h["con"], b, amp=1.0),
    lambda n, h, b: n.set_params(h["sen"], {b: "x"}),
    lambda n, h, b: n.move_node_to(h["reg"], b),
    lambda n, h, b: n.incoming_links(h["con"], b),
]
FLOAT_CALLS: list[Callable[[Nodenet, H, float], Any]] = [
    lambda n, h, v: n.create_links(
        [h["reg"]] * 2, ["gen"] * 2, [h["act"], h["assoc"]], ["gen"] * 2, [1.0, v]
    ),
    lambda n, h, v: n.set_link_weights([h["l2"], h["l1"]], [v, 0.5]),
    lambda n, h, v: n.set_gate_params(h["con"], "sub", theta=0.5, amp=v),
    lambda n, h, v: n.set_datasources({"x": 0.5, "z": v}, h["body"]),
    lambda n, h, v: n.set_activator(h["inner"], "sub", v),
    lambda n, h, v: n.set_gate_output(h["con"], "ref", v),
    lambda n, h, v: n.create_node("associator", params={"max_weight": v}),
    lambda n, h, v: n.set_link_st(h["l1"], (0.0, v, 0.0, 0.0)),
]


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(range(len(ID_CALLS))), bad_ids)
def test_random_unknown_names(which: int, bad: str) -> None:
    assert_refused(lambda n, h: ID_CALLS[which](n, h, bad), repr(bad))


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(range(len(FLOAT_CALLS))), bad_floats)
def test_random_non_finite_values(which: int, bad: float) -> None:
    assert_refused(lambda n, h: FLOAT_CALLS[which](n, h, bad), repr(bad))


@settings(max_examples=30, deadline=None)
@given(bad_links, st.sampled_from(["info", "delete", "weight", "st"]))
def test_random_unknown_link_ids(bad: int, call: str) -> None:
    calls = {
        "info": lambda n, h: n.link_info(bad),
        "delete": lambda n, h: n.delete_links([h["l1"], bad]),
        "weight": lambda n, h: n.set_link_weights([h["l1"], bad], [0.0, 0.0]),
        "st": lambda n, h: n.set_link_st(bad, (0, 0, 0, 0)),
    }
    assert_refused(calls[call], repr(bad))
