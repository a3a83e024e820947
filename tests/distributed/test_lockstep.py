"""The distributed lock-step run reproduces the in-process one exactly."""

from __future__ import annotations

import numpy as np

from core.distributed.demo import demo_world, forager_net, seeker_net
from core.distributed.sim import AgentSpec, DistributedLockstep, world_text
from core.nodenet.persist import loads_net
from core.world import Lockstep, WorldAdapter
from core.world.persistence import parse_world_text, world_from_model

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
