"""The distributed lock-step run reproduces the in-process one exactly."""

from __future__ import annotations

import numpy as np
import pytest

from core.distributed.demo import demo_world, forager_net, seeker_net
from core.distributed.sim import AgentSpec, DistributedLockstep, world_text
from core.nodenet.persist import loads_net
from core.world import Lockstep, WorldAdapter
from core.world.persistence import parse_world_text, world_from_model
from tests.waiting import limit

TICKS = 120


def setup(seed: int) -> tuple[str, list[AgentSpec]]:
    world, ids = demo_world(seed, wheeled=1, grid=1)
    nets = [seeker_net("mushroom", seed), forager_net(seed)]
    return world_text(world), [AgentSpec.from_net(a, n) for a, n in zip(ids, nets, strict=True)]


def in_process(text: str, specs: list[AgentSpec], ticks: int):
    """The reference: core.world.Lockstep on the same world file and the same net files."""
    world = world_from_model(parse_world_text(text))
    nets = [loads_net(s.net_text)[0] for s in specs]
    adapters = [WorldAdapter(world, s.agent_id, n) for s, n in zip(specs, nets, strict=True)]
    run = Lockstep(world, adapters)
    trace = []
    for _ in range(ticks):
        run.tick()
        trace.append((world.state_arrays(), {a: world.results(a) for a in world.agents.row_of}))
    return trace, nets


def same_state(a: dict, b: dict) -> bool:
    return all(
        a[k] == b[k] if k in ("tick", "rng") else np.array_equal(a[k], b[k], equal_nan=True)
        for k in a
    )


def test_distributed_lockstep_gives_the_in_process_trajectories_exactly(ray_session) -> None:
    text, specs = setup(seed=0)
    expected, nets = in_process(text, specs, TICKS)
    with DistributedLockstep(text, specs, snapshot_every=25) as sim:
        got = sim.tick(TICKS, full=True)
        assert len(got) == TICKS
        for tick, ((state, results), report) in enumerate(zip(expected, got, strict=True), 1):
            assert report["tick"] == tick
            assert same_state(state, report["state"]), f"states differ at tick {tick}"
            assert results == report["results"], f"action results differ at tick {tick}"
        # Something happened: the bodies moved and resources were used and regrew.
        first, last = expected[0][0], expected[-1][0]
        assert not np.array_equal(first["agent_pos"], last["agent_pos"])
        amounts = [state["object_amount"] for state, _ in expected]
        changed = sum(
            not np.array_equal(a, b) for a, b in zip(amounts[:-1], amounts[1:], strict=True)
        )
        assert changed > 10  # agents ate and plants regrew
        assert ray_session.get(sim.growth.call_count.remote()) == TICKS
        # The nets in the actors went through exactly the same states.
        for s, net in zip(specs, nets, strict=True):
            snap = sim.net_snapshot(s.agent_id)
            ref = net.snapshot()
            assert snap["step"] == ref["step"] == TICKS
            assert np.array_equal(snap["g_out"], ref["g_out"])
            assert np.array_equal(snap["s_in"], ref["s_in"])
        assert sim.failures == []


def test_six_agents_of_mixed_kinds_on_ray_match_the_in_process_run(ray_session) -> None:
    """Motivated agents and plain nets, minds by content from the world's text: the Ray run
    is the in-process Simulation bit for bit, and every agent lived exactly the world's
    ticks (one world step per round; bodies aged once per round)."""
    from core.agents.simulation import Simulation
    from core.distributed.sim import agent_specs
    from tests.agents.population import KINDS, WATER_DECAY, mixed

    rounds = 40
    text = mixed(seed=2).dumps()
    local = Simulation.loads(text)
    specs = agent_specs(text)
    assert [s.kind for s in specs] == list(KINDS)
    with DistributedLockstep(text, specs, snapshot_every=15) as sim:
        for tick in range(1, rounds + 1):
            local.tick()
            (report,) = sim.tick(1, full=True)
            assert report["tick"] == tick == local.world.tick
            assert same_state(local.world.state_arrays(), report["state"]), f"tick {tick}"
            results = {a: local.world.results(a) for a in local.world.agents.row_of}
            assert results == report["results"], f"action results differ at tick {tick}"
        counts = sim.tick_counts()
        assert counts == {aid: rounds for aid, _ in local}
        bodies = sim.report(full=False)["bodies"]
        for aid, m in local:
            assert m.controller.ticks == rounds
            assert bodies[aid][4] == pytest.approx(1.0 - rounds * WATER_DECAY, abs=1e-12)
            assert sim.net_snapshot(aid)["step"] == m.net.step_count
        assert sim.failures == []


def test_six_agents_of_mixed_kinds_on_ray_with_their_own_clocks(ray_session) -> None:
    from core.distributed.sim import AsyncSimulation, agent_specs
    from tests.agents.population import WATER_DECAY, mixed

    ticks = 30
    text = mixed(seed=1).dumps()
    with AsyncSimulation(text, agent_specs(text), rate=60.0, agent_rate=None) as sim:
        sim.start(ticks=ticks)
        assert sim.wait(timeout=limit(120)) == ticks
        counts = sim.tick_counts()
        assert counts == dict.fromkeys(counts, ticks) and len(counts) == 6
        bodies = sim.report(full=False)["bodies"]
        for row in bodies.values():
            assert row[4] == pytest.approx(1.0 - ticks * WATER_DECAY, abs=1e-12)
        assert sim.failures == []
