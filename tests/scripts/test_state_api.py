"""Execution state readable at every step, and stop conditions for the step debugger."""

from __future__ import annotations

import pytest

from core.nodenet import NodenetError
from core.nodenet import script_module as sm
from core.nodenet.scripts import (
    Script,
    node_in_state,
    request,
    script_state,
    script_states,
    stop_when,
)

from .helpers import make

CHAIN = Script(
    top="T", contains={"T": ["a", "b"]}, succ=[("a", "b")], conditions={"a": ["fa"], "b": ["fb"]}
)


def test_states_of_recon_nodes_every_step_and_stop_condition():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    request(net, sn.source)
    stop = stop_when(sn.uid("b"), "requesting")
    steps = 0
    while not stop(net):
        net.step()
        steps += 1
        assert set(script_states(net)) == {sn.uid(n) for n in ("T", "a", "b")}
    assert steps == 7
    assert node_in_state(net, sn.uid("a"), "confirmed")
    assert script_state(net, sn.source) == "inactive"  # not part of a script


def test_states_of_module_run_options():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1}, kind="concept")
    sm.attach(net, sn.uid("T"), sn.source)
    request(net, sn.source)
    net.step(3)
    assert script_states(net) == {
        sn.uid("T"): "active",
        sn.uid("a"): "active",
        sn.uid("b"): "intended",
    }
    assert node_in_state(net, sn.uid("b"), "intended")


def test_unknown_state_rejected():
    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    with pytest.raises(NodenetError, match="unknown script state 'done'"):
        node_in_state(net, sn.uid("T"), "done")
    with pytest.raises(NodenetError, match="unknown script state"):
        stop_when(sn.uid("T"), "Confirmed")
    with pytest.raises(NodenetError, match="unknown node"):
        script_state(net, "nope")


def test_runner_stops_when_node_enters_state_and_steps_back():
    from core.nodenet.runtime import NodeInState, Predicate, Runner

    net, sn = make(CHAIN, {"fa": 1, "fb": 1})
    request(net, sn.source)
    runner = Runner(net, history=20)
    runner.add_condition(NodeInState(sn.uid("b"), "requesting", script_state))
    assert runner.step(100) == 7
    assert "requesting" in runner.stop_reason
    at7 = script_states(net)
    runner.clear_conditions()
    runner.add_condition(Predicate(stop_when(sn.uid("T"), "confirmed")))
    assert runner.step(100) == 3  # T confirms at step 10
    runner.step_back(3)
    assert script_states(net) == at7  # the request/confirm states are part of snapshots


def test_runner_step_back_with_the_module():
    from core.nodenet.runtime import Runner

    net, sn = make(CHAIN, {"fa": 1, "fb": 1}, kind="concept")
    m = sm.attach(net, sn.uid("T"), sn.source)
    request(net, sn.source)
    runner = Runner(net, history=20)
    runner.step(6)
    at6 = script_states(net)
    runner.step(3)
    runner.step_back(3)
    assert script_states(net) == at6
    runner.step(20)
    assert sm.result(net, m) == 1.0
