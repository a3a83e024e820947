"""Request/confirm nodes (§3.3): exact state sequences, worked out by hand in docs/scripts.md."""

from __future__ import annotations

import numpy as np
import pytest

from core.nodenet import Nodenet, NodenetError
from core.nodenet.recon import STATES, kernel_of, recon_state, recon_states
from core.nodenet.scripts import Script, request

from .helpers import abbreviate, make, trace

CHAIN = Script(
    top="T", contains={"T": ["a", "b"]}, succ=[("a", "b")], conditions={"a": ["fa"], "b": ["fb"]}
)


def seq(net, sn, names, steps):
    return {k: abbreviate(v) for k, v in trace(net, sn, names, steps).items()}


def test_chain_confirms_in_order_and_resets_children():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    got = seq(net, sn, ["T", "a", "b"], 11)
    assert got == {"T": "rRWWWWWWWCC", "a": "--rRWCCCCC-", "b": "--rrrrRWCC-"}
    assert net.gate(sn.uid("T"), "sur") == 1.0


def test_successor_waits_for_predecessor_and_only_chain_end_reports():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    request(net, sn.source)
    net.step(6)  # a confirmed, b still requested
    a, b = sn.uid("a"), sn.uid("b")
    assert (recon_state(net, a), recon_state(net, b)) == ("confirmed", "requested")
    assert net.gate(a, "por") == 1.0  # confirmation goes to the successor...
    assert net.gate(a, "sur") == 0.0  # ...not to the parent
    assert net.gate(b, "ret") == 1.0  # b tells a it is unconfirmed
    net.step(3)  # b confirmed at step 9: it has no successor, so it reports
    assert net.gate(b, "sur") == 1.0


def test_failure_propagates_at_once_and_resets():
    net, sn = make(CHAIN, {"fa": 1, "fb": -1})
    got = seq(net, sn, ["T", "a", "b"], 11)
    assert got == {"T": "rRWWWWWWWFF", "a": "--rRWCCCCC-", "b": "--rrrrRWFF-"}
    assert net.gate(sn.uid("T"), "sur") == -1.0


def test_timeout_counts_wait_steps_from_entering_waiting():
    # micropsi2's countdown started at 0 and timed out at once; here b waits 3 steps
    net, sn = make(CHAIN, {"fa": 1, "fb": 0}, wait=3)
    got = seq(net, sn, ["T", "b"], 12)
    assert got == {"T": "rRWWWWWWWWWF", "b": "--rrrrRWWWFF"}


def test_request_withdrawn_everything_goes_inactive():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    request(net, sn.source)
    net.step(10)
    assert recon_state(net, sn.uid("T")) == "confirmed"
    request(net, sn.source, on=False)
    net.step(1)  # the source's 0 reaches T
    assert recon_state(net, sn.uid("T")) == "inactive"
    assert set(recon_states(net).values()) == {"inactive"}


ALT = Script(top="T", contains={"T": ["x", "y"]}, conditions={"x": ["fx"], "y": ["fy"]})


@pytest.mark.parametrize(
    ("fx", "fy", "expect"),
    [(-1, 1, "rRWWWWC"), (1, -1, "rRWWWWC"), (-1, -1, "rRWWWWF"), (1, 1, "rRWWWWC")],
)
def test_alternatives_any_suffices_all_must_fail(fx, fy, expect):
    net, sn = make(ALT, {"fx": fx, "fy": fy})
    assert seq(net, sn, ["T"], 7)["T"] == expect


@pytest.mark.parametrize(("fy", "expect"), [(1, "C"), (-1, "F")])
def test_blocked_alternative_is_skipped(fy, expect):
    net, sn = make(ALT, {"fx": 1, "fy": fy}, blocked=["x"])
    got = seq(net, sn, ["T", "x"], 7)
    assert got["x"] == "-------"  # inhibited: never requested, even though fx = 1
    assert got["T"] == "rRWWWW" + expect


CLIQUE = Script(
    top="T", contains={"T": ["x", "y"]}, conj=[("x", "y")], conditions={"x": ["fx"], "y": ["fy"]}
)


def test_clique_conjunction_needs_all_parts():
    net, sn = make(CLIQUE, {"fx": 1, "fy": 1})
    got = seq(net, sn, ["T", "x", "y"], 8)
    # partners do not gate each other; they report only once both are confirmed
    assert got == {"T": "rRWWWWWC", "x": "--rRWCCC", "y": "--rRWCCC"}
    net, sn = make(CLIQUE, {"fx": 1, "fy": -1})
    assert seq(net, sn, ["T"], 7)["T"] == "rRWWWWF"


def test_clique_partner_withholds_report_until_partner_confirmed():
    net, sn = make(CLIQUE, {"fx": 1, "fy": 0}, wait=5)
    request(net, sn.source)
    net.step(8)
    x, y = sn.uid("x"), sn.uid("y")
    assert (recon_state(net, x), recon_state(net, y)) == ("confirmed", "waiting")
    assert net.gate(x, "sur") == 0.0
    assert recon_state(net, sn.uid("T")) == "waiting"


THREE = Script(
    top="T",
    contains={"T": ["x", "y", "z"]},
    conj=[("x", "y"), ("x", "z"), ("y", "z")],
    conditions={"x": ["fx"], "y": ["fy"], "z": ["fz"]},
)


@pytest.mark.parametrize(("fz", "expect"), [(1, "rRWWWWC"), (-1, "rRWWWWF")])
def test_weights_conjunction_fig7a(fz, expect):
    net, sn = make(THREE, {"fx": 1, "fy": 1, "fz": fz}, conjunction="weights")
    t = sn.uid("T")
    assert net.node(t).params["threshold"] == 2.5
    assert seq(net, sn, ["T"], 7)["T"] == expect


CONVERGE = Script(
    top="T",
    contains={"T": ["a", "b", "c"]},
    succ=[("a", "c"), ("b", "c")],
    conditions={"a": ["fa"], "b": ["fb"], "c": ["fc"]},
)


def test_converging_chains_fig7b():
    net, sn = make(CONVERGE, {"fa": 1, "fb": 1, "fc": 1})
    got = seq(net, sn, ["T", "c"], 10)
    assert got == {"T": "rRWWWWWWWC", "c": "--rrrrRWCC"}
    net, sn = make(CONVERGE, {"fa": 1, "fb": -1, "fc": 1})
    got = seq(net, sn, ["T", "c"], 7)
    assert got == {"T": "rRWWWWF", "c": "--rrrrr"}


ACT = Script(top="T", contains={"T": ["o"]}, actions={"o": ["grip"]})


@pytest.mark.parametrize(("feedback", "expect"), [(1, "rRWWWWC"), (-1, "rRWWWWF")])
def test_action_gets_activation_and_waits_for_its_report(feedback, expect):
    net, sn = make(ACT, {"grip": feedback})
    request(net, sn.source)
    net.step(5)  # o requesting at 4, so its gen reached the actuator in step 5
    assert recon_state(net, sn.uid("o")) == "waiting"
    assert net.datatargets()["grip"] == 1.0
    net.step(2)
    assert abbreviate([recon_state(net, sn.uid("T"))]) == expect[-1]


def test_confirm_activation_bounded_by_request_activation():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    lid = net.find_link(sn.source, "gen", sn.uid("T"), "sub")
    net.set_link_weight(lid, 0.5)
    request(net, sn.source)
    net.step(10)
    t = sn.uid("T")
    assert recon_state(net, t) == "confirmed"
    assert net.gate(t, "sur") == 0.5  # a_c <= a_r = 0.5
    assert net.gate(sn.uid("b"), "sur") == 0.5


def test_snapshot_restore_and_reset_cover_node_states():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    request(net, sn.source)
    net.step(6)
    snap = net.snapshot()
    before = recon_states(net)
    net.step(5)
    assert recon_states(net) != before
    net.restore(snap)
    assert recon_states(net) == before
    net.step(4)
    assert recon_state(net, sn.uid("T")) == "confirmed"  # same as an uninterrupted run
    net.reset()
    assert set(recon_states(net).values()) == {"inactive"}


def test_state_reads_and_errors():
    net = Nodenet()
    r = net.create_node("register")
    with pytest.raises(NodenetError, match="not a recon node"):
        recon_state(net, r)
    u = net.create_node("recon")
    assert recon_state(net, u) == "inactive"
    assert recon_states(net) == {u: "inactive"}
    assert STATES == ("inactive", "requested", "requesting", "waiting", "confirmed", "failed")
    assert isinstance(kernel_of(net).state, np.ndarray)


def test_every_net_has_the_recon_type():
    assert Nodenet().types["recon"].kind == "kernel"
    a, b = Nodenet(), Nodenet()
    assert a.types["recon"].kernel is not b.types["recon"].kernel
