"""Faults survived: after any one actor's death a lock-step run resumes from its last
checkpoint and goes on exactly as an uninterrupted run from that checkpoint; restarts are
bounded; an asynchronous run restarts its world, growth and agents by itself."""

from __future__ import annotations

import numpy as np
import pytest

from core.agents.simulation import Simulation
from core.distributed.sim import AsyncSimulation, DistributedLockstep, RunFailed, agent_specs
from tests.agents.population import mixed
from tests.distributed.test_faults import two_seekers
from tests.distributed.test_lockstep import same_state
from tests.waiting import wait_until


@pytest.fixture(scope="module")
def population() -> tuple[str, str]:
    """The six-agent world and, run 10 ticks in process, its saved text."""
    text = mixed(seed=2).dumps()
    local = Simulation.loads(text)
    local.tick(10)
    return text, local.dumps()


@pytest.mark.parametrize(("victim", "groups"), [("world", 0), ("growth", 1), ("agent", 2)])
def test_lockstep_resumes_after_an_actor_death_as_a_run_from_the_checkpoint(
    ray_session, population: tuple[str, str], victim: str, groups: int
) -> None:
    text, at_ten = population
    specs = agent_specs(text)
    with DistributedLockstep(text, specs, snapshot_every=10, groups=groups) as sim:
        sim.tick(17)
        ckpt = sim.checkpoint()
        assert ckpt.tick == 10
        # the checkpoint is the world file the in-process run saves at tick 10, to the byte
        assert ckpt.text() == at_ten
        sim.kill(victim if victim != "agent" else specs[-1].agent_id)
        got = sim.tick(13, full=True)
        assert [r["tick"] for r in got] == list(range(18, 31))
        reference = Simulation.loads(ckpt.text())  # an uninterrupted run from the checkpoint
        for tick in range(11, 31):
            reference.tick()
            if tick >= 18:
                r = got[tick - 18]
                assert same_state(reference.world.state_arrays(), r["state"]), tick
                w = reference.world
                assert r["results"] == {a: w.results(a) for a in w.agents.row_of}, tick
        assert sim.take_checkpoint().text() == reference.dumps()
        hit = {"world": ["world"], "growth": ["growth"], "agent": ["group 1"] * 3}[victim]
        assert [f.actor for f in sim.failures] == hit
        assert all(f.tick == 17 and f.resumed_from == f.restarted_at == 10 for f in sim.failures)
        assert all("Actor" in f.error for f in sim.failures)
        report = sim.run_report()
        assert report["restarts"] == {hit[0]: 1} and report["down"] == []
        assert sim.tick_counts() == {s.agent_id: 30 for s in specs}


def test_restarts_are_bounded(ray_session) -> None:
    """max_restarts=1: the second death of a group leaves its body idle while the world goes
    on; the world's second death ends the run with a one-line RunFailed."""
    text, specs = two_seekers(seed=3)
    victim, other = specs[0].agent_id, specs[1].agent_id
    with DistributedLockstep(text, specs, snapshot_every=5, max_restarts=1, groups=2) as sim:
        sim.tick(7)
        sim.kill_agent(victim)
        sim.tick(3)  # back to tick 5, on to 10
        assert sim.down() == [] and sim.failures[-1].restarted_at == 5
        sim.kill_agent(victim)
        reports = sim.tick(4)
        assert sim.down() == [victim] and sim.failures[-1].restarted_at is None
        assert [r["tick"] for r in reports] == [11, 12, 13, 14]
        idle = [r["bodies"][victim][:3] for r in reports]
        assert idle[1:] == idle[:-1]  # wheels stopped: the body stays put
        assert sim.net_snapshot(other)["step"] == 14
        assert sim.run_report()["restarts"] == {"group 0": 1}
        sim.kill("world")
        sim.tick(2)
        assert sim.run_report()["restarts"] == {"group 0": 1, "world": 1}
        sim.kill("world")
        with pytest.raises(RunFailed) as info:
            sim.tick(2)
        message = str(info.value)
        assert "\n" not in message and "the world actor failed 2 times (max_restarts=1)" in message


# Each wait of the asynchronous run has its own limit. With three busy loops on this 2-core
# machine, the run's first world tick took 23 s to be answered and each death 40-50 s to be
# noticed (the whole test 210-255 s, against 7-10 s quietly); one limit of 120 s shared by all
# waits ran out in a make test-load run.
WAIT_S = 120.0


@pytest.mark.timeout(600)
def test_async_run_restarts_its_world_growth_and_agents(ray_session) -> None:
    text, specs = two_seekers(seed=1)
    victim = specs[1].agent_id
    ticks = 100_000  # stopped below
    with AsyncSimulation(text, specs, rate=100.0, agent_rate=None, snapshot_every=5) as sim:
        sim.start(ticks=ticks)

        def until(cond, what: str) -> None:
            """Poll the run until ``cond()``; each wait has its own limit (as every wait of
            the suite), and a timeout says where the run was."""

            def polled() -> bool:
                sim.poll()
                return bool(cond())

            wait_until(
                polled,
                WAIT_S,
                what,
                detail=lambda: (
                    f"world tick {sim.world_tick()}, failures "
                    f"{[(f.actor, f.tick) for f in sim.failures]}, down {sim.down()}"
                ),
            )

        for which in ("world", "growth", victim):
            until(lambda: sim.world_tick() >= 20 + 25 * len(sim.failures), f"ticks before {which}")
            before = len(sim.failures)
            sim.kill(which)
            until(lambda b=before: len(sim.failures) > b, f"{which}'s death noticed")
        tick = sim.world_tick()
        # it goes on after the third restart
        until(lambda: sim.world_tick() >= tick + 20, f"20 ticks after tick {tick}")
        assert sim.stop() >= tick + 20
        actors = [f.actor for f in sim.failures]
        assert actors == ["world", "growth", f"agent {victim}"]
        assert all(f.restarted_at is not None for f in sim.failures)
        assert sim.down() == []
        assert sim.run_report()["restarts"] == {"world": 1, "growth": 1, f"agent {victim}": 1}
        assert set(sim.tick_counts()) == {s.agent_id for s in specs}
        amounts = sim.report(full=True)["state"]["object_amount"]
        assert np.isfinite(amounts).all()
