"""Runner: stepping, running in a thread, stop conditions, hooks, step back, monitors."""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from core.nodenet import Nodenet, NodenetError
from core.nodenet import commands as c
from core.nodenet.runtime import AtStep, MonitorCrosses, NodeInState, Predicate, Runner
from tests.waiting import limit, wait_until


def doubling_net() -> tuple[Nodenet, str]:
    """A register with a gen loop of weight 2 starting at 0.1: 0.2, 0.4, 0.8, 1 (clipped)."""
    net = Nodenet()
    r = net.create_node("register", name="r")
    net.create_link(r, "gen", r, "gen", 2.0)
    net.set_gate_output(r, "gen", 0.1)
    return net, r


def test_step_and_step_n() -> None:
    net, r = doubling_net()
    run = Runner(net)
    assert run.step() == 1 and net.gate(r) == pytest.approx(0.2)
    assert run.step(2) == 2 and net.gate(r) == pytest.approx(0.8)
    assert net.step_count == 3


def test_monitor_crossing_stops_a_run() -> None:
    net, r = doubling_net()
    run = Runner(net)
    mid = run.monitors.add_gate(net, r)
    run.add_condition(MonitorCrosses(mid, 0.5, "up"))
    assert run.step(100) == 3
    assert net.gate(r) == pytest.approx(0.8)
    assert "crossed 0.5" in run.stop_reason
    steps, values = run.monitors.series(mid)
    assert steps.tolist() == [1, 2, 3]
    assert values.tolist() == pytest.approx([0.2, 0.4, 0.8])


def test_background_run_stops_at_step_and_at_state() -> None:
    net, r = doubling_net()
    run = Runner(net)
    run.add_condition(AtStep(50))
    run.run()
    assert run.wait(limit())
    assert net.step_count == 50 and run.stop_reason == "reached step 50"
    run.clear_conditions()
    run.add_condition(
        NodeInState(r, "saturated", lambda n, u: "saturated" if n.gate(u) >= 1 else "no")
    )
    net.set_gate_output(r, "gen", 0.1)
    run.run(rate=1000.0)
    assert run.wait(limit())
    assert net.gate(r) == 1.0 and "entered state 'saturated'" in run.stop_reason


def test_pause_and_rate() -> None:
    net, _ = doubling_net()
    run = Runner(net)
    t0 = time.monotonic()
    run.run(rate=50.0)
    wait_until(lambda: net.step_count >= 5, what="five steps at 50 steps/s", interval=0.01)
    run.pause()
    elapsed = time.monotonic() - t0
    assert not run.running
    n = net.step_count
    # 50 steps/s, not as fast as possible (a busy machine may only make it slower)
    assert 5 <= n <= 1 + 50 * elapsed
    threading.Event().wait(0.1)
    assert net.step_count == n


def test_edits_from_other_threads_while_running() -> None:
    net, r = doubling_net()
    net.set_gate_output(r, "gen", 1.0)  # saturated: stays 1 whatever the step count
    run = Runner(net)
    run.run()
    made = []
    for k in range(50):
        made.append(net.create_node("register", name=f"x{k}"))
        net.create_link(r, "gen", made[-1], "gen", 0.5)
    run.pause()
    net.step()
    assert all(net.gate(u) == pytest.approx(0.5) for u in made)
    assert net.link_count == 51


def test_step_hooks_run_after_each_step() -> None:
    net, r = doubling_net()
    run = Runner(net)
    seen = []
    run.add_step_hook(lambda n: seen.append(n.step_count))
    run.step(3)
    assert seen == [1, 2, 3]


def test_step_back_restores_exact_state() -> None:
    net, r = doubling_net()
    run = Runner(net, history=5)
    mid = run.monitors.add_gate(net, r)
    run.step(2)
    state = (net.step_count, net.gate(r))
    run.step(3)
    assert run.step_back(3) == 3
    assert (net.step_count, net.gate(r)) == state
    assert run.monitors.series(mid)[0].tolist() == [1, 2]
    run.step(10)
    assert run.step_back(100) == 5  # bounded history


def test_clear_step_history_forgets_snapshots_but_keeps_undo() -> None:
    net, r = doubling_net()
    run = Runner(net, history=5)
    run.step(3)
    run.edit(c.RenameNode(r, "renamed"))
    assert run.clear_step_history() == 3
    assert run.can_step_back == 0
    assert run.step_back(1) == 0 and net.step_count == 3  # nothing to return to
    assert run.history.can_undo  # edits' undo history is kept
    run.step(2)
    assert run.can_step_back == 2 and run.step_back(5) == 2 and net.step_count == 3
    assert run.clear_step_history() == 0


def test_stop_at_monitor_with_random_native_is_reproducible_after_step_back() -> None:
    net = Nodenet(seed=7)
    from core.nodenet.types import NodeType

    def noisy(node, n):
        node.set_gate("gen", float(n.rng.uniform()))

    net.register_type(
        NodeType("Noisy", ("gen",), ("gen",), "native", function=noisy, always_run=True)
    )
    u = net.create_node("Noisy")
    run = Runner(net)
    run.step(3)
    run.step(4)
    after = [net.gate(u)]
    run.step_back(4)
    run.step(4)
    assert [net.gate(u)] == after


def test_monitors_of_every_kind_and_exports(tmp_path: Path) -> None:
    net, r = doubling_net()
    s = net.create_node("sensor", params={"datasource": "light"})
    lid = net.create_link(s, "gen", r, "gen", 0.0)
    run = Runner(net)
    ids = [
        run.monitors.add_gate(net, r),
        run.monitors.add_slot(net, r),
        run.monitors.add_link(net, lid),
        run.monitors.add_activator(net, "root", "por"),
        run.monitors.add_datasource(net, "light"),
        run.monitors.add_custom(net, "net.node_count * 10"),
    ]
    net.set_datasources({"light": 0.3})
    run.step(2)
    last = [run.monitors.series(m)[1][-1] for m in ids]
    assert last == pytest.approx([0.4, 0.4, 0.0, 1.0, 0.3, 20.0])  # 0.1 -> 0.2 -> 0.4
    run.monitors.export_csv(tmp_path / "m.csv")
    lines = (tmp_path / "m.csv").read_text().splitlines()
    assert lines[0].split(",")[0] == "step" and len(lines) == 3
    assert float(lines[2].split(",")[1]) == pytest.approx(0.4)
    run.monitors.export_npz(tmp_path / "m.npz")
    data = np.load(tmp_path / "m.npz")
    assert data[f"m{ids[0]}_values"].tolist() == pytest.approx([0.2, 0.4])
    net.delete_link(lid)
    run.step()
    assert math.isnan(run.monitors.series(ids[2])[1][-1])


def test_custom_monitors_can_be_disabled_and_bad_monitors_refused() -> None:
    net, r = doubling_net()
    run = Runner(net, allow_python=False)
    with pytest.raises(NodenetError, match="disabled"):
        run.monitors.add_custom(net, "1")
    with pytest.raises(NodenetError, match="unknown node"):
        run.monitors.add_gate(net, "nope")
    with pytest.raises(NodenetError, match="no gate 'por'"):
        run.monitors.add_gate(net, r, "por")
    assert len(run.monitors) == 0


def test_bad_runner_arguments() -> None:
    run = Runner(doubling_net()[0])
    for bad in (-1, 1.5, True):
        with pytest.raises(NodenetError):
            run.step(bad)
    with pytest.raises(NodenetError):
        run.run(rate=0)
    with pytest.raises(NodenetError):
        run.run(rate=float("nan"))
    with pytest.raises(NodenetError):
        MonitorCrosses(1, 0.5, "sideways")
    assert Predicate(lambda n: True).check(run) == "condition holds"
