"""The script-execution module (§3.3, fig. 9): focus link, pre-activation, blocking, actions,
backtracking with its stack, conjunction order and seeded tie-breaking."""

from __future__ import annotations

import pytest

from core.nodenet import Nodenet, NodenetError
from core.nodenet import script_module as sm
from core.nodenet.scripts import Script, build_net, request, script_state, script_states

from .helpers import abbreviate


def setup(script, values, seed=0, wait=5, **kw):
    net = Nodenet(seed=seed)
    sn = build_net(script, net, kind="concept", wait=wait, **kw)
    net.set_datasources(values)
    m = sm.attach(net, sn.uid(script.top), sn.source, wait=wait)
    request(net, sn.source)
    return net, sn, m


def run_trace(net, sn, names, steps):
    out = {n: [] for n in names}
    for _ in range(steps):
        net.step()
        for n in names:
            out[n].append(script_state(net, sn.uid(n)))
    return {n: abbreviate(v) for n, v in out.items()}


def first_active(net, sn, names, steps=60):
    order = []
    for _ in range(steps):
        net.step()
        for n in names:
            if script_state(net, sn.uid(n)) == "active" and n not in order:
                order.append(n)
    return order


CHAIN = Script(
    top="T", contains={"T": ["a", "b"]}, succ=[("a", "b")], conditions={"a": ["fa"], "b": ["fb"]}
)


def test_chain_trace_one_option_active_at_a_time():
    net, sn, m = setup(CHAIN, {"fa": 1, "fb": 1})
    got = run_trace(net, sn, ["T", "a", "b"], 10)
    # T focused (2 steps until the pre-activation shows), a focused (2 steps, then its
    # condition holds), back to T, b focused (2 steps, done), back to T
    assert got == {"T": "AAAAAAAAAA", "a": "--AACCCCCC", "b": "--iiiiAACC"}
    assert (sm.result(net, m), net.gate(m, "gen")) == (0.0, 0.0)
    net.step()  # T: the unit is done, Σω = 1 > θ = 0
    assert abbreviate([script_state(net, sn.uid(n)) for n in ("T", "a", "b")]) == "C--"
    assert (sm.result(net, m), net.gate(m, "gen")) == (1.0, 1.0)


def test_focus_link_marks_the_active_option_and_gives_it_activation():
    net, sn, m = setup(CHAIN, {"fa": 1, "fb": 0}, wait=20)
    net.step(7)
    links = net.outgoing_links(m, "focus")
    assert [li.target for li in links] == [sn.uid("b")]
    assert script_state(net, sn.uid("b")) == "active"
    assert net.gate(m, "focus") == 1.0  # b gets activation through the link
    assert links[0].slot == "gen"


def test_failure_of_a_sequence_element_fails_the_sequence():
    net, sn, m = setup(CHAIN, {"fa": 1, "fb": -1})
    got = run_trace(net, sn, ["T", "b"], 10)
    assert got["T"][-1] == "F"
    assert sm.result(net, m) == -1.0
    assert net.outgoing_links(m, "focus") == []


ALT = Script(top="T", contains={"T": ["x", "y"]}, actions={"x": ["grip"]}, conditions={"y": ["fy"]})


def weight_sub(net, sn, parent, child, w):
    net.set_link_weight(net.find_link(sn.uid(parent), "sub", sn.uid(child), "gen"), w)


def test_failing_action_backtracks_to_next_alternative():
    net, sn, m = setup(ALT, {"grip": -1, "fy": 1})
    weight_sub(net, sn, "T", "x", 1.0)
    weight_sub(net, sn, "T", "y", 0.5)  # x has the higher pre-activation: tried first
    net.step(3)
    stack = net.node_state(m)["stack"]
    assert [sn.uids[k] for k in ("T", "x")] == [f["o"] for f in stack]  # the stack in the module
    assert net.datatargets()["grip"] == 0.0
    net.step(2)  # focus link -> x.gen slot -> x's gen gate -> actuator slot
    assert net.datatargets()["grip"] == 1.0  # x's activation reaches its actuator
    got = run_trace(net, sn, ["T", "x", "y"], 8)
    assert "F" in got["x"] and "A" in got["y"]
    assert got["T"][-1] == "C"


def test_action_without_answer_fails_after_wait_steps():
    s = Script(top="T", contains={"T": ["x"]}, actions={"x": ["grip"]})
    net, sn, m = setup(s, {"grip": 0}, wait=4)
    got = run_trace(net, sn, ["x", "T"], 10)
    # x focused at step 3, pre-activation read at 5, waiting steps 5-8, failed at 8;
    # T resumes at 9, has nothing left and fails; its parts go inactive
    assert got == {"x": "--AAAAAF--", "T": "AAAAAAAAFF"}


def test_alternatives_ordered_by_preactivation():
    s = Script(
        top="T", contains={"T": ["x", "y", "z"]}, conditions={"x": ["f"], "y": ["f"], "z": ["f"]}
    )
    net, sn, m = setup(s, {"f": -1})
    weight_sub(net, sn, "T", "x", 0.2)
    weight_sub(net, sn, "T", "y", 0.9)
    weight_sub(net, sn, "T", "z", 0.5)
    assert first_active(net, sn, ["x", "y", "z"]) == ["y", "z", "x"]
    assert sm.result(net, m) == -1.0


def test_ties_broken_by_seeded_rng():
    s = Script(
        top="T", contains={"T": ["x", "y"]}, conj=[("x", "y")], conditions={"x": ["f"], "y": ["f"]}
    )
    orders = set()
    for seed in range(8):
        runs = [first_active(*setup(s, {"f": 1}, seed=seed)[:2], ["x", "y"]) for _ in range(2)]
        assert runs[0] == runs[1]  # same seed, same order
        orders.add(tuple(runs[0]))
    assert orders == {("x", "y"), ("y", "x")}


def test_conjunction_member_with_highest_preactivation_first():
    s = Script(
        top="T",
        contains={"T": ["x", "y", "z"]},
        conj=[("x", "y"), ("x", "z"), ("y", "z")],
        conditions={"x": ["f"], "y": ["f"], "z": ["f"]},
    )
    net, sn, m = setup(s, {"f": 1})
    bias = net.create_node("register", name="bias")
    net.create_link(bias, "gen", bias, "gen")
    net.set_gate_output(bias, "gen", 1.0)
    net.create_link(bias, "gen", sn.uid("z"), "gen", 0.5)
    order = first_active(net, sn, ["x", "y", "z"])
    assert order[0] == "z"
    assert sorted(order) == ["x", "y", "z"]
    assert sm.result(net, m) == 1.0


def test_blocked_subplan_is_skipped():
    s = Script(top="T", contains={"T": ["x", "y"]}, conditions={"x": ["fx"], "y": ["fy"]})
    net, sn, m = setup(s, {"fx": 1, "fy": 1}, blocked=["x"])
    got = run_trace(net, sn, ["x", "y", "T"], 12)
    assert set(got["x"]) == {"-"}
    assert "A" in got["y"] and got["T"][-1] == "C"
    net, sn, m = setup(s, {"fx": 1, "fy": -1}, blocked=["x"])
    got = run_trace(net, sn, ["x", "T"], 12)
    assert set(got["x"]) == {"-"} and got["T"][-1] == "F"


def test_snapshot_restore_resumes_the_stack():
    net, sn, m = setup(CHAIN, {"fa": 1, "fb": 1})
    net.step(4)
    snap = net.snapshot()
    ref = run_trace(net, sn, ["T", "a", "b"], 6)
    net.restore(snap)
    again = run_trace(net, sn, ["T", "a", "b"], 6)
    assert again == ref


def test_trigger_off_resets_module():
    net, sn, m = setup(CHAIN, {"fa": 1, "fb": 1})
    net.step(4)
    request(net, sn.source, on=False)
    net.step(2)
    assert net.node_state(m)["phase"] == "idle"
    assert net.outgoing_links(m, "focus") == []
    assert set(script_states(net).values()) <= {"inactive"}


def test_module_needs_exactly_one_script():
    net = Nodenet()
    sm.install(net)
    src = net.create_node("register")
    m = net.create_node(sm.TYPE_NAME)
    net.create_link(src, "gen", m, "gen")
    net.set_gate_output(src, "gen", 1.0)
    net.step()
    assert "exactly one top option" in net.native_errors[-1]
    with pytest.raises(NodenetError, match="wait"):
        sm.attach(net, src, src, wait=0)


@pytest.mark.parametrize(("fc", "expect"), [(1, "C"), (-1, "F")])
def test_sequence_with_only_its_head_sub_linked(fc, expect):
    from core.nodenet import builders

    net = Nodenet()
    t, a, b, c = (net.create_node("concept", name=n) for n in "Tabc")
    builders.partonomy(net, t, [a])  # only the head is part of T
    builders.sequence(net, None, [a, b, c])
    for node, value in ((a, 1.0), (b, 1.0), (c, float(fc))):
        sens = net.create_node("sensor", params={"datasource": net.node(node).name})
        net.create_link(sens, "gen", node, "gen")
        net.set_datasources({net.node(node).name: value})
    src = net.create_node("register")
    net.create_link(src, "gen", src, "gen")
    m = sm.attach(net, t, src)
    request(net, src)
    seen = []
    for _ in range(40):
        net.step()
        st = sm.module_states(net)
        seen += [
            n
            for n, u in zip("abc", (a, b, c), strict=True)
            if st.get(u) == "active" and n not in seen
        ]
        if sm.result(net, m):
            break
    assert seen == ["a", "b", "c"]
    assert abbreviate([sm.module_states(net)[t]]) == expect


def test_blocked_middle_of_chain_stays_blocked_despite_reverberation():
    # concept nodes with reciprocal links keep each other active after the focus moves on;
    # only the parent's sub link and inputs from outside the script count as pre-activation
    from core.nodenet.scripts import FormalExecutor, outcome, run_until_done

    from .helpers import make

    s = Script(
        top="T",
        contains={"T": ["a", "b", "c"]},
        succ=[("a", "b"), ("b", "c")],
        conditions={"a": ["f"], "b": ["f"], "c": ["f"]},
    )
    values = {"f": 1}
    net, sn, m = setup(s, values, blocked=["b"])
    seen = set()
    for _ in range(60):
        net.step()
        seen |= {n for n in "abc" if script_state(net, sn.uid(n)) == "active"}
        if sm.result(net, m):
            break
    assert seen == {"a"}  # b blocked, so c never becomes ready
    assert sm.result(net, m) == 1.0  # the chain ends at the block (as in recon)
    rnet, rsn = make(s, values, blocked=["b"])
    request(rnet, rsn.source)
    assert run_until_done(rnet, rsn.uid("T"))[0] == "confirmed"
    assert outcome(FormalExecutor(s, values, blocked=["b"]).run()) == "success"
