"""The formal script model of §3.3: each transition rule, each gap filled, and validation."""

from __future__ import annotations

import pytest

from core.nodenet import NodenetError
from core.nodenet.scripts import FormalExecutor, Script

from .gen import run_formal, run_module, run_recon
from .helpers import abbreviate

CHAIN = Script(
    top="T", contains={"T": ["a", "b"]}, succ=[("a", "b")], conditions={"a": ["fa"], "b": ["fb"]}
)


def run(script, values, steps, **kw):
    ex = FormalExecutor(script, values, **kw)
    ex.start()
    for _ in range(steps):
        ex.step()
    return ex, {o: abbreviate([h[o] for h in ex.history]) for o in script.options}


def test_chain_trace_rules_r1_r2_r3_r5():
    _, got = run(CHAIN, {"fa": 1, "fb": 1}, 8)
    # R1 parts of active T intended; R2 b waits for a; R3 chain end finishes T;
    # R5 a and b inactive once T leaves active
    assert got == {"T": "iAAAAAAC", "a": "--iACCC-", "b": "--iiiAC-"}


def test_head_of_chain_does_not_finish_parent():
    # literally, a (accomplished, no predecessors) would finish T at step 6
    ex, got = run(CHAIN, {"fa": 1, "fb": 0}, 7, wait=5)
    assert got["T"][5:7] == "AA"
    assert got["b"][5:7] == "AA"


def test_r4_failed_condition_fails_option_and_sequence():
    _, got = run(CHAIN, {"fa": 1, "fb": -1}, 8)
    assert got == {"T": "iAAAAAAF", "a": "--iACCC-", "b": "--iiiAF-"}


def test_r4_timeout_gap_fills_undecided_condition():
    _, got = run(CHAIN, {"fa": 1, "fb": 0}, 9, wait=3)
    assert got["b"] == "--iiiAAAF"  # active 3 steps undecided, then failed


ALT = Script(
    top="T", contains={"T": ["x", "y", "z"]}, conditions={"x": ["fx"], "y": ["fy"], "z": ["fz"]}
)


@pytest.mark.parametrize(
    ("vals", "expect"),
    [((-1, -1, 1), "accomplished"), ((-1, -1, -1), "failed"), ((1, -1, -1), "accomplished")],
)
def test_r3_r4_alternatives(vals, expect):
    ex = FormalExecutor(ALT, dict(zip(["fx", "fy", "fz"], vals, strict=True)))
    assert ex.run() == expect


def test_r4_all_free_parts_failed_needed():
    ex, got = run(ALT, {"fx": -1, "fy": 0, "fz": -1}, 5, wait=3)
    assert got["T"] == "iAAAA"  # y undecided: T keeps going
    ex.step()
    ex.step()  # step 7: y active 3 steps undecided -> failed
    assert (ex.states["y"], ex.outcome) == ("failed", "active")
    ex.step()
    assert ex.outcome == "failed"  # now all free parts failed


CONJ = Script(
    top="T", contains={"T": ["x", "y"]}, conj=[("x", "y")], conditions={"x": ["fx"], "y": ["fy"]}
)


def test_r3_conjunction_needs_all_partners_and_r4_any_failure():
    _, got = run(CONJ, {"fx": 1, "fy": 1}, 6)
    assert got["T"] == "iAAAAC"
    _, got = run(CONJ, {"fx": 1, "fy": -1}, 6)
    assert got["T"] == "iAAAAF"


def test_option_without_parts_or_conditions_is_accomplished():
    s = Script(top="T", contains={"T": ["x"]})
    assert FormalExecutor(s, {}).run() == "accomplished"


def test_r5_shared_part_stays_while_another_parent_is_active():
    s = Script(
        top="T",
        contains={"T": ["p", "q"]},
        macros={"p": "m", "q": "m"},
        conditions={"p": ["fp"], "m": ["fm"]},
    )
    ex, got = run(s, {"fp": -1, "fm": 0}, 6, wait=50)
    assert got["p"] == "--iAFF"  # p fails at step 5 (and stays failed while T is active)
    assert got["m"] == "----iA"  # ... but m is part of the active q: it stays and runs


def test_blocked_parts_never_intended():
    ex, got = run(ALT, {"fx": 1, "fy": -1, "fz": -1}, 6, blocked=["x"])
    assert got["x"] == "------"
    assert ex.outcome == "failed"


def test_stop_resets_everything():
    ex, _ = run(CHAIN, {"fa": 1, "fb": 1}, 4)
    ex.stop()
    ex.step()
    assert set(ex.states.values()) == {"inactive"}


def test_mixed_free_and_chain_parts_documented_divergence():
    # §3.3 literally: T fails once all its *free* parts failed, even with a chain running;
    # request/confirm nodes and the module treat the chain as one more alternative.
    s = Script(
        top="T",
        contains={"T": ["x", "a", "b"]},
        succ=[("a", "b")],
        conditions={"x": ["fx"], "a": ["fa"], "b": ["fb"]},
    )
    v = {"fx": -1, "fa": 1, "fb": 1}
    assert run_formal(s, v) == "failure"
    assert run_recon(s, v) == "success"
    assert run_module(s, v) == "success"


@pytest.mark.parametrize(
    ("script", "message"),
    [
        (Script(top="T", contains={"T": ["a"], "U": ["b"]}, succ=[("a", "b")]), "common option"),
        (Script(top="T", contains={"T": ["a"]}, conj=[("a", "b")]), "common option"),
        (
            Script(top="T", contains={"T": ["a", "b"]}, succ=[("a", "b"), ("b", "a")]),
            "cycle in succ",
        ),
        (Script(top="T", contains={"T": ["a"], "a": ["T"]}), "top option"),
        (Script(top="T", contains={"T": ["a"], "a": ["b"], "b": ["a"]}), "cycle in part-of"),
        (
            Script(top="T", contains={"T": ["a", "b"]}, alt=[("a", "b")], succ=[("a", "b")]),
            "contradicts",
        ),
        (
            Script(top="T", contains={"T": ["a", "b", "c"]}, conj=[("a", "b")], succ=[("b", "c")]),
            "both in a conjunction and a succession",
        ),
        (Script(top="T", contains={"T": ["a"]}, conditions={"a": ["a"]}), "both as option"),
        (Script(top="T", contains={"T": ["a", "a"]}), "twice"),
        (Script(top="T", contains={"T": ["a"], "U": ["b"]}), "not part of the top"),
    ],
)
def test_malformed_scripts_rejected(script, message):
    with pytest.raises(NodenetError, match=message):
        script.validate()


def test_bad_executor_arguments():
    with pytest.raises(NodenetError, match="wait"):
        FormalExecutor(CHAIN, {}, wait=0)
    with pytest.raises(NodenetError, match="blocked"):
        FormalExecutor(CHAIN, {}, blocked=["nope"])


@pytest.mark.parametrize(("fx", "expect"), [(1, "success"), (-1, "failure")])
def test_blocked_conjunction_member_is_removed(fx, expect):
    from core.nodenet import script_module as sm
    from core.nodenet.scripts import outcome, request, run_until_done

    from .helpers import make

    values = {"fx": fx, "fy": 1}
    assert outcome(FormalExecutor(CONJ, values, blocked=["y"]).run()) == expect
    net, sn = make(CONJ, values, blocked=["y"])
    request(net, sn.source)
    assert outcome(run_until_done(net, sn.uid("T"))[0]) == expect
    net, sn = make(CONJ, values, kind="concept", blocked=["y"])
    sm.attach(net, sn.uid("T"), sn.source)
    request(net, sn.source)
    assert outcome(run_until_done(net, sn.uid("T"))[0]) == expect


def test_build_net_rejects_bad_arguments():
    from core.nodenet import Nodenet
    from core.nodenet.scripts import build_net

    with pytest.raises(NodenetError, match="kind"):
        build_net(CHAIN, Nodenet(), kind="pipe")
    with pytest.raises(NodenetError, match="conjunction must be"):
        build_net(CHAIN, Nodenet(), conjunction="and")
    with pytest.raises(NodenetError, match="wait"):
        build_net(CHAIN, Nodenet(), wait=0)
    mixed = Script(top="T", contains={"T": ["x", "y", "z"]}, conj=[("x", "y")])
    with pytest.raises(NodenetError, match="weights encoding"):
        build_net(mixed, Nodenet(), conjunction="weights")
    bad = Script(top="T", contains={"T": ["a"], "U": ["b"]}, succ=[("a", "b")])
    with pytest.raises(NodenetError, match="common option"):
        build_net(bad, Nodenet())


@pytest.mark.parametrize("blocked", [["a"], ["a", "b"]])
def test_chain_behind_a_blocked_head_cannot_start(blocked):
    # all three mechanisms: the chain is unavailable, and with nothing left T fails
    from core.nodenet import script_module as sm
    from core.nodenet.scripts import outcome, request, run_until_done

    from .helpers import make

    values = {"fa": 1, "fb": 1}
    ex = FormalExecutor(CHAIN, values, blocked=blocked)
    assert ex.unavailable == {"a", "b"}
    assert outcome(ex.run()) == "failure"
    net, sn = make(CHAIN, values, blocked=blocked)
    request(net, sn.source)
    assert run_until_done(net, sn.uid("T"))[0] == "failed"
    # b waits behind a (never started) unless it is inhibited itself
    assert script_states_of(net, sn, "b") == ("inactive" if "b" in blocked else "requested")
    net, sn = make(CHAIN, values, kind="concept", blocked=blocked)
    sm.attach(net, sn.uid("T"), sn.source)
    request(net, sn.source)
    assert outcome(run_until_done(net, sn.uid("T"))[0]) == "failure"


def script_states_of(net, sn, name):
    from core.nodenet.scripts import script_state

    return script_state(net, sn.uid(name))
