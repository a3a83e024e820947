"""Hand-computed values for the step semantics of docs/semantics.md."""

from __future__ import annotations

import math
from typing import Any

import pytest

from core.nodenet import Nodenet, NodenetError, NodeType


def feed(value: float, fact: str = "threshold", **gate: Any) -> float:
    """The output of a register whose gen slot receives ``value`` in one step."""
    net = Nodenet()
    src, dst = net.create_node("register"), net.create_node("register")
    net.set_gate_params(dst, "gen", fact=fact, **gate)
    net.create_link(src, "gen", dst, "gen", 1.0)
    net.set_gate_output(src, "gen", value)
    net.step()
    assert net.slot(dst) == value
    return net.gate(dst)


# ---------------------------------------------------------------- output function and f_act
def test_register_self_loop_keeps_its_activation() -> None:
    net = Nodenet()
    r = net.create_node("register")
    net.create_link(r, "gen", r, "gen", 1.0)
    net.set_gate_output(r, "gen", 1.0)
    for _ in range(5):
        net.step()
        assert net.gate(r) == 1.0


def test_self_loop_with_half_weight_halves_each_step() -> None:
    net = Nodenet()
    r = net.create_node("register")
    net.create_link(r, "gen", r, "gen", 0.5)
    net.set_gate_output(r, "gen", 1.0)
    for want in (0.5, 0.25, 0.125):
        net.step()
        assert net.gate(r) == want


def test_threshold_blocks_below_theta_and_passes_at_theta() -> None:
    assert feed(1.0, theta=1.5) == 0.0
    assert feed(1.0, theta=1.0) == 1.0  # in >= θ passes the input itself
    assert feed(-0.5) == 0.0  # default θ = 0: inhibition is not passed on
    assert feed(0.75, theta=0.5) == 0.75  # threshold-identity, not θ subtracted


def test_clip_first_then_amp() -> None:
    assert feed(1.0, maximum=0.5, amp=10.0) == 5.0
    assert feed(-1.0, theta=-2.0, minimum=-0.25, amp=2.0) == -0.5
    assert feed(3.0, maximum=1.0, amp=0.5) == 0.5  # not min(amp·3, 1) = 1


def test_default_clip_is_minus_one_to_one() -> None:
    assert feed(7.0) == 1.0
    assert feed(-7.0, theta=-10.0) == -1.0


def test_sigmoid_at_known_points() -> None:
    assert feed(0.0, "sigmoid") == 0.5
    assert feed(1.0, "sigmoid", theta=1.0) == 0.5
    assert feed(math.log(3.0), "sigmoid") == pytest.approx(0.75, abs=1e-12)
    assert feed(-math.log(3.0), "sigmoid") == pytest.approx(0.25, abs=1e-12)
    assert feed(-800.0, "sigmoid") == 0.0  # no overflow
    assert feed(800.0, "sigmoid") == 1.0


def test_tanh() -> None:
    assert feed(math.log(3.0) / 2, "tanh") == pytest.approx(0.5, abs=1e-12)  # (3-1)/(3+1)
    assert feed(0.25, "tanh", theta=0.25) == 0.0
    assert feed(-math.log(3.0) / 2, "tanh", minimum=-1.0) == pytest.approx(-0.5, abs=1e-12)


def test_relu() -> None:
    assert feed(0.75, "relu", theta=0.25) == 0.5
    assert feed(0.125, "relu", theta=0.25) == 0.0
    assert feed(-0.5, "relu", theta=-1.0) == 0.5


def test_absolute() -> None:
    assert feed(-0.75, "absolute", theta=0.5) == 0.75
    assert feed(-0.25, "absolute", theta=0.5) == 0.0
    assert feed(-0.5, "absolute", theta=0.5) == 0.5


def test_step() -> None:
    assert feed(0.375, "step", theta=0.25) == 1.0
    assert feed(0.125, "step", theta=0.25) == 0.0
    assert feed(0.25, "step", theta=0.25) == 1.0
    assert feed(0.25, "step", theta=0.25, amp=3.0) == 3.0


def test_identity_ignores_theta() -> None:
    assert feed(-0.75, "identity", theta=5.0) == -0.75
    assert feed(0.5, "identity", theta=-5.0, amp=-2.0) == -1.0


def test_gate_defaults() -> None:
    net = Nodenet()
    sensor, actuator = net.create_node("sensor"), net.create_node("actuator")
    concept = net.create_node("concept")
    common = {"minimum": -1.0, "maximum": 1.0, "amp": 1.0, "fact": "threshold"}
    assert net.gate_params(sensor) == {"theta": -1.0, **common}
    assert net.gate_params(actuator) == {"theta": -1.0, **common}
    for g in ("gen", "por", "ret", "sub", "sur", "cat", "exp", "sym", "ref"):
        assert net.gate_params(concept, g) == {"theta": 0.0, **common}


def test_minimum_above_maximum_is_refused() -> None:
    net = Nodenet()
    r = net.create_node("register")
    with pytest.raises(NodenetError, match="minimum"):
        net.set_gate_params(r, "gen", minimum=0.5, maximum=0.25)
    assert net.gate_params(r)["maximum"] == 1.0


# ---------------------------------------------------------------- propagation
@pytest.mark.parametrize("n", [1, 2, 5])
def test_chain_of_registers_delivers_after_n_steps(n: int) -> None:
    net = Nodenet()
    chain = [net.create_node("register") for _ in range(n + 1)]
    for a, b in zip(chain, chain[1:], strict=False):
        net.create_link(a, "gen", b, "gen", 1.0)
    net.set_gate_output(chain[0], "gen", 1.0)
    for k in range(1, n + 2):
        net.step()
        # exactly one node is active: the pulse moves one link per step, then leaves the chain
        assert [net.gate(u) for u in chain] == [1.0 if i == k else 0.0 for i in range(n + 1)]


def test_slot_sums_weighted_outputs() -> None:
    net = Nodenet()
    a, b, c = (net.create_node("register") for _ in range(3))
    net.create_link(a, "gen", c, "gen", 0.5)
    net.create_link(b, "gen", c, "gen", -0.25)
    net.set_gate_output(a, "gen", 1.0)
    net.set_gate_output(b, "gen", 0.5)
    net.step()
    assert net.slot(c) == 0.375
    assert net.gate(c) == 0.375


def test_concept_feeds_all_nine_gates_from_gen() -> None:
    net = Nodenet()
    src, c = net.create_node("register"), net.create_node("concept")
    net.create_link(src, "gen", c, "gen", 0.5)
    net.set_gate_output(src, "gen", 1.0)
    net.set_gate_params(c, "sub", amp=2.0)
    net.step()
    gates = net.gates(c)
    assert gates.pop("sub") == 1.0
    assert set(gates.values()) == {0.5}


# ---------------------------------------------------------------- activators
def concept_pair(net: Nodenet, ns: str = "root") -> str:
    """A concept in ``ns`` whose slot gets 1.0 every step (from a self-looped register)."""
    src = net.create_node("register", ns)
    net.create_link(src, "gen", src, "gen", 1.0)
    net.set_gate_output(src, "gen", 1.0)
    c = net.create_node("concept", ns)
    net.create_link(src, "gen", c, "gen", 1.0)
    return c


def test_absent_activator_is_one() -> None:
    net = Nodenet()
    c = concept_pair(net)
    net.step()
    assert net.activator("root", "por") == 1.0
    assert net.gate(c, "por") == 1.0


def test_activator_zero_silences_one_gate_type_in_one_nodespace() -> None:
    net = Nodenet()
    child = net.create_nodespace("root")
    c = concept_pair(net)
    c_child = concept_pair(net, child)
    net.set_activator("root", "por", 0.0)
    net.step()
    assert net.gate(c, "por") == 0.0
    assert net.gate(c, "sub") == 1.0
    assert net.gate(c, "gen") == 1.0
    assert net.gate(c_child, "por") == 1.0  # not inherited by child node spaces
    assert net.activators("root") == {"por": 0.0}
    assert net.activators(child) == {}
    net.clear_activator("root", "por")
    net.step()
    assert net.gate(c, "por") == 1.0


def test_activator_value_scales_output() -> None:
    net = Nodenet()
    c = concept_pair(net)
    net.set_activator("root", "sub", 0.5)
    net.set_gate_params(c, "sub", amp=3.0)
    net.step()
    assert net.gate(c, "sub") == 1.5


def test_activator_node_acts_in_the_same_step_and_overrides_set_value() -> None:
    net = Nodenet()
    c = concept_pair(net)
    r = net.create_node("register")
    act = net.create_node("activator", params={"gate_type": "sub"})
    net.create_link(r, "gen", act, "gen", 1.0)
    net.set_gate_output(r, "gen", 0.5)
    net.set_activator("root", "sub", 0.0)
    net.step()
    assert net.activator("root", "sub") == 0.5
    assert net.gate(c, "sub") == 0.5  # the activator's input of this step, not the last
    net.step()  # r has no input now: the activator node's slot is 0
    assert net.activator("root", "sub") == 0.0
    assert net.gate(c, "sub") == 0.0
    net.delete_node(act)  # back to the set value
    net.set_activator("root", "sub", 0.25)
    net.step()
    assert net.activator("root", "sub") == 0.25
    assert net.gate(c, "sub") == 0.25


def test_last_created_activator_node_wins() -> None:
    net = Nodenet()
    c = concept_pair(net)
    r = net.create_node("register")
    net.set_gate_output(r, "gen", 1.0)
    first = net.create_node("activator", params={"gate_type": "cat"})
    second = net.create_node("activator", params={"gate_type": "cat"})
    net.create_link(r, "gen", first, "gen", 0.25)
    net.create_link(r, "gen", second, "gen", 0.75)
    net.step()
    assert net.gate(c, "cat") == 0.75


def test_deleting_the_activator_node_restores_the_default() -> None:
    net = Nodenet()
    c = concept_pair(net)
    r = net.create_node("register")
    net.create_link(r, "gen", r, "gen", 1.0)
    net.set_gate_output(r, "gen", 1.0)
    act = net.create_node("activator", params={"gate_type": "por"})
    net.create_link(r, "gen", act, "gen", 0.5)
    net.step()
    assert net.activator("root", "por") == 0.5
    net.delete_node(act)
    net.step()
    assert net.gate(c, "por") == 1.0
    assert net.activator("root", "por") == 1.0  # the value used in that step


# ---------------------------------------------------------------- sensors and actuators
def test_sensor_reads_its_datasource_and_it_persists() -> None:
    net = Nodenet()
    s = net.create_node("sensor", params={"datasource": "light"})
    none = net.create_node("sensor")
    net.set_datasources({"light": 0.75})
    net.step()
    assert net.gate(s) == 0.75
    net.step()
    assert net.gate(s) == 0.75
    net.set_datasources({"light": -0.5})  # θ = -1 passes negative values
    net.step()
    assert net.gate(s) == -0.5
    net.set_datasources({"light": -1.5})  # below θ = -1: blocked
    net.step()
    assert net.gate(s) == 0.0
    assert net.gate(none) == 0.0
    with pytest.raises(NodenetError, match="''"):
        net.set_datasources({"": 1.0})
    net.step()
    assert net.gate(none) == 0.0


def test_actuators_sum_into_their_datatarget() -> None:
    net = Nodenet()
    r = net.create_node("register")
    net.set_gate_output(r, "gen", 1.0)
    a1 = net.create_node("actuator", params={"datatarget": "move"})
    a2 = net.create_node("actuator", params={"datatarget": "move"})
    a3 = net.create_node("actuator", params={"datatarget": "turn"})
    net.create_link(r, "gen", a1, "gen", 0.25)
    net.create_link(r, "gen", a2, "gen", 0.5)
    net.create_link(r, "gen", a3, "gen", -0.125)
    net.step()
    assert net.datatargets() == {"move": 0.75, "turn": -0.125}
    net.step()  # r is silent now
    assert net.datatargets() == {"move": 0.0, "turn": 0.0}
    net.set_gate_output(r, "gen", 1.0)
    net.step()
    assert net.datatargets()["move"] == 0.75
    for a in (a1, a2, a3):  # no actuator left: the sums are empty
        net.delete_node(a)
    net.step()
    assert all(v == 0.0 for v in net.datatargets().values())


def test_actuator_feedback_defaults_to_the_datatarget_name() -> None:
    net = Nodenet()
    a = net.create_node("actuator", params={"datatarget": "move"})
    b = net.create_node("actuator", params={"datatarget": "move", "datasource": "ok"})
    net.set_datasources({"move": -1.0, "ok": 0.5})
    net.step()
    assert net.gate(a) == -1.0  # the failure signal passes θ = -1
    assert net.gate(b) == 0.5
    assert net.datasource_names() == ["move", "ok"]
    assert net.datatarget_names() == ["move"]


def test_own_io_nodespaces() -> None:
    net = Nodenet()
    body = net.create_nodespace("root", own_io=True)
    inner = net.create_nodespace(body)  # uses body's tables
    plain = net.create_nodespace("root")  # uses root's tables
    s_root = net.create_node("sensor", params={"datasource": "x"})
    s_body = net.create_node("sensor", body, params={"datasource": "x"})
    s_inner = net.create_node("sensor", inner, params={"datasource": "x"})
    s_plain = net.create_node("sensor", plain, params={"datasource": "x"})
    net.set_datasources({"x": 0.25})
    net.set_datasources({"x": 0.5}, body)
    with pytest.raises(NodenetError, match=inner):
        net.set_datasources({"x": 1.0}, inner)
    r = net.create_node("register", inner)
    net.set_gate_output(r, "gen", 1.0)
    act = net.create_node("actuator", inner, params={"datatarget": "y"})
    net.create_link(r, "gen", act, "gen", 0.375)
    net.step()
    assert [net.gate(s) for s in (s_root, s_body, s_inner, s_plain)] == [0.25, 0.5, 0.5, 0.25]
    assert net.datatargets(body) == {"y": 0.375}
    assert net.datatargets("root").get("y", 0.0) == 0.0
    assert net.nodespace_owns_io(body) and not net.nodespace_owns_io(inner)


# ---------------------------------------------------------------- associators
def associator_net(w0: float, rate: float = 0.1, max_weight: float = 1.0) -> tuple[Nodenet, int]:
    """a -> b with weight w0; a and b stay at 1; the associator gets 0.5 every step."""
    net = Nodenet()
    a, b, c, d = (net.create_node("register") for _ in range(4))
    for u in (a, c, d):
        net.create_link(u, "gen", u, "gen", 1.0)
        net.set_gate_output(u, "gen", 1.0)
    net.set_gate_output(b, "gen", 1.0)
    net.create_link(c, "gen", b, "gen", 1.0)  # b's input >= 1: its output is clipped to 1
    lid = net.create_link(a, "gen", b, "gen", w0)
    assoc = net.create_node("associator", params={"rate": rate, "max_weight": max_weight})
    net.create_link(d, "gen", assoc, "gen", 0.5)
    return net, lid


def test_associator_grows_coactive_links_exactly() -> None:
    net, lid = associator_net(0.25)
    untouched = [k for k in net.links() if k != lid]
    before = list(net.get_link_weights(untouched))
    want = 0.25
    for _ in range(3):
        net.step()
        want += 0.1 * 0.5 * 1.0 * 1.0  # rate · a · out(a) · act(b)
        assert net.link_info(lid).weight == want
    assert want == pytest.approx(0.4, abs=1e-15)
    # self-loops are at max_weight already; the link into the associator (no gen gate) has co 0
    assert list(net.get_link_weights(untouched)) == before


def test_associator_caps_at_max_weight_and_never_reduces() -> None:
    net, lid = associator_net(0.875)
    net.step(3)
    assert net.link_info(lid).weight == 1.0
    net2, lid2 = associator_net(1.5)
    net2.step(3)
    assert net2.link_info(lid2).weight == 1.5


def test_associator_grows_negative_links_towards_max() -> None:
    net, lid = associator_net(-0.5, rate=1.0)
    b = net.link_info(lid).target
    net.step()
    # b's output in this step is 1·1 + (-0.5)·1 = 0.5; the associator uses this step's outputs
    assert net.gate(b) == 0.5
    assert net.link_info(lid).weight == -0.5 + 1.0 * 0.5 * 1.0 * 0.5
    net.step()  # b: 1 - 0.25 = 0.75, so the weight grows by 0.5 · 0.75
    assert net.gate(b) == 0.75
    assert net.link_info(lid).weight == -0.25 + 0.5 * 0.75


def test_associator_without_input_or_across_nodespaces_changes_nothing() -> None:
    net, lid = associator_net(0.25)
    d = net.nodes()[3]
    net.set_gate_output(d, "gen", 0.0)
    net.set_link_weight(net.find_link(d, "gen", d, "gen"), 0.0)
    net.step(3)
    assert net.link_info(lid).weight == 0.25
    net2, lid2 = associator_net(0.25)
    b = net2.link_info(lid2).target
    net2.move_node_to(b, net2.create_nodespace("root"))
    net2.step(3)
    assert net2.link_info(lid2).weight == 0.25


# ---------------------------------------------------------------- links
def test_link_st_is_stored_and_readable() -> None:
    net = Nodenet()
    a, b = net.create_node("concept"), net.create_node("register")
    lid = net.create_link(a, "por", b, "gen", -0.5, st=(1.0, 2.0, 3.5, -4.0))
    info = net.link_info(lid)
    assert (info.source, info.gate, info.target, info.slot) == (a, "por", b, "gen")
    assert info.weight == -0.5
    assert info.st == (1.0, 2.0, 3.5, -4.0)
    assert net.incoming_links(b) == [info]
    assert net.incoming_links(b, "gen") == [info]
    assert net.outgoing_links(a, "por") == [info]
    assert net.outgoing_links(a, "sub") == []
    net.set_link_st(lid, (0.0, 0.0, 0.0, 9.0))
    assert net.incoming_links(b)[0].st == (0.0, 0.0, 0.0, 9.0)
    assert net.find_link(a, "por", b, "gen") == lid
    with pytest.raises(NodenetError, match="already exists"):
        net.create_link(a, "por", b, "gen")


@pytest.mark.parametrize(
    ("kind", "back"),
    [("por", "ret"), ("ret", "por"), ("sub", "sur"), ("cat", "exp"), ("sym", "ref")],
)
def test_reciprocal_links(kind: str, back: str) -> None:
    net = Nodenet()
    a, b = net.create_node("concept"), net.create_node("concept")
    fwd, rev = net.link_with_reciprocal(a, b, kind, 0.5, reciprocal_weight=0.25)
    f, r = net.link_info(fwd), net.link_info(rev)
    assert (f.source, f.gate, f.target, f.slot, f.weight) == (a, kind, b, "gen", 0.5)
    assert (r.source, r.gate, r.target, r.slot, r.weight) == (b, back, a, "gen", 0.25)


def test_reciprocal_of_gen_is_refused() -> None:
    net = Nodenet()
    a, b = net.create_node("concept"), net.create_node("concept")
    with pytest.raises(NodenetError, match="'gen'"):
        net.link_with_reciprocal(a, b, "gen")
    assert net.links() == []


# ---------------------------------------------------------------- native modules
def native_net(function: Any, always_run: bool = False) -> tuple[Nodenet, str, str]:
    net = Nodenet()
    net.register_type(
        NodeType(
            name="mod",
            slots=("gen", "x"),
            gates=("gen", "y"),
            kind="native",
            function=function,
            always_run=always_run,
        )
    )
    src = net.create_node("register")
    mod = net.create_node("mod")
    net.create_link(src, "gen", mod, "x", 1.0)
    return net, src, mod


def test_native_runs_only_when_it_receives_activation() -> None:
    calls: list[float] = []

    def fn(node: Any, net: Any) -> None:
        calls.append(node.slot("x"))
        node.set_gate("y", 5.0)  # still clipped by the gate function (max 1)
        node.set_gate("gen", node.gate("y") + 0.25)  # previous step's output of y

    net, src, mod = native_net(fn)
    net.step()
    assert calls == [] and net.gates(mod) == {"gen": 0.0, "y": 0.0}
    net.set_gate_output(src, "gen", 0.5)
    net.step()
    assert calls == [0.5]
    assert net.gates(mod) == {"gen": 0.25, "y": 1.0}
    net.set_gate_params(mod, "y", theta=6.0)  # θ applies to what set_gate wrote
    net.set_gate_output(src, "gen", 0.5)
    net.step()
    assert net.gates(mod) == {"gen": 1.0, "y": 0.0}  # gen = previous y (1.0) + 0.25, clipped
    net.step()  # no input: not run, gates get input 0
    assert calls == [0.5, 0.5]
    assert net.gates(mod) == {"gen": 0.0, "y": 0.0}


def test_always_run_native_runs_without_input() -> None:
    calls: list[int] = []

    def fn(node: Any, net: Any) -> None:
        calls.append(net.step_count)
        node.set_gate("gen", 0.5)

    net, _, mod = native_net(fn, always_run=True)
    net.step(3)
    assert calls == [0, 1, 2]
    assert net.gate(mod) == 0.5


def test_native_exception_is_recorded_and_the_net_keeps_running() -> None:
    def fn(node: Any, net: Any) -> None:
        node.set_gate("gen", 1.0)
        raise RuntimeError("boom")

    net, src, mod = native_net(fn)
    r = net.create_node("register")
    net.create_link(r, "gen", r, "gen", 0.5)
    net.set_gate_output(r, "gen", 1.0)
    net.set_gate_output(src, "gen", 1.0)
    net.step()
    assert len(net.native_errors) == 1
    assert mod in net.native_errors[0] and "boom" in net.native_errors[0]
    assert net.gate(mod) == 0.0  # what it set before failing is dropped
    assert net.gate(r) == 0.5
    net.step()
    assert net.gate(r) == 0.25 and net.step_count == 2


# ---------------------------------------------------------------- snapshots and determinism
def noisy_net(seed: int) -> Nodenet:
    """A net with a random native module, an associator and sensors: every kind of state."""

    def noise(node: Any, net: Any) -> None:
        node.set_gate("gen", float(net.rng.uniform(-1.0, 1.0)))
        node.state["n"] = node.state.get("n", 0) + 1

    net = Nodenet(seed=seed)
    net.register_type(
        NodeType(
            name="noise",
            slots=("gen",),
            gates=("gen",),
            kind="native",
            function=noise,
            always_run=True,
        )
    )
    n = net.create_node("noise")
    cs = [net.create_node("concept") for _ in range(3)]
    s = net.create_node("sensor", params={"datasource": "x"})
    act = net.create_node("actuator", params={"datatarget": "y"})
    assoc = net.create_node("associator", params={"rate": 0.5, "max_weight": 2.0})
    net.set_datasources({"x": 0.5})
    net.create_link(n, "gen", cs[0], "gen", 1.0)
    net.create_link(s, "gen", cs[1], "gen", 0.75)
    net.create_link(cs[0], "por", cs[1], "gen", 0.5)
    net.create_link(cs[1], "sub", cs[2], "gen", -0.5)
    net.create_link(cs[2], "gen", cs[0], "gen", 0.25)
    net.create_link(cs[1], "gen", act, "gen", 1.0)
    net.create_link(n, "gen", assoc, "gen", 1.0)
    net.set_gate_params(cs[1], "gen", fact="sigmoid")
    return net


def trajectory(net: Nodenet, steps: int) -> list[Any]:
    out = []
    for _ in range(steps):
        net.step()
        out.append(
            (
                [net.gates(u) for u in net.nodes()],
                [net.slots(u) for u in net.nodes()],
                net.get_link_weights(net.links()).tolist(),
                net.datatargets(),
                [net.node_state(u) for u in net.nodes()],
            )
        )
    return out


def test_restore_gives_bit_identical_trajectories() -> None:
    net = noisy_net(7)
    net.step(5)
    snap = net.snapshot()
    first = trajectory(net, 10)
    net.restore(snap)
    assert net.step_count == 5
    again = trajectory(net, 10)
    assert again == first  # exact equality, not approximate


def test_same_seed_same_trajectory_and_other_seed_differs() -> None:
    assert trajectory(noisy_net(3), 10) == trajectory(noisy_net(3), 10)
    assert trajectory(noisy_net(3), 10) != trajectory(noisy_net(4), 10)
