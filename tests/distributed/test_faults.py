"""A dead agent actor does not stop the world; it is reported and restarts from a snapshot."""

from __future__ import annotations

from core.distributed.demo import demo_world, seeker_net
from core.distributed.sim import AgentSpec, AsyncSimulation, DistributedLockstep, world_text
from tests.waiting import wait_until


def two_seekers(seed: int = 0) -> tuple[str, list[AgentSpec]]:
    world, ids = demo_world(seed, wheeled=2, grid=0)
    return world_text(world), [AgentSpec.from_net(a, seeker_net("mushroom", seed)) for a in ids]


def test_lockstep_world_goes_on_without_a_killed_agent_and_it_restarts(ray_session) -> None:
    text, specs = two_seekers()
    victim, other = specs[0].agent_id, specs[1].agent_id
    # max_restarts=0: nothing restarts by itself; restart_agent brings the mind back by hand
    with DistributedLockstep(text, specs, snapshot_every=5, max_restarts=0) as sim:
        sim.tick(12)
        sim.kill_agent(victim)
        reports = sim.tick(6)
        assert [r["tick"] for r in reports] == list(range(13, 19))  # the world kept ticking
        assert sim.down() == [victim]
        [failure] = sim.failures
        assert failure.agent_id == victim and failure.tick == 12
        assert "Actor" in failure.error  # RayActorError: the actor died
        # The other agent went on thinking; the orphaned body idles (wheels stopped).
        assert sim.net_snapshot(other)["step"] == 18
        x, y = reports[-1]["bodies"][victim][:2]
        assert reports[-2]["bodies"][victim][:2] == (x, y)
        # Restart from the last snapshot (taken after the net's 10th step).
        assert sim.restart_agent(victim) == 10
        assert failure.restarted_at == 18
        sim.tick(3)
        assert sim.down() == []
        assert sim.net_snapshot(victim)["step"] == 13
        assert sim.net_snapshot(other)["step"] == 21


def test_async_world_clock_survives_a_killed_agent(ray_session) -> None:
    """Each phase waits for what it needs (a snapshot of a stepped net, the failure noticed,
    the clock ticking on), however long the machine takes; the limits only end a hung run."""
    text, specs = two_seekers(seed=1)
    victim = specs[0].agent_id
    with AsyncSimulation(
        text, specs, rate=100.0, agent_rate=None, snapshot_every=5, max_restarts=0
    ) as sim:
        sim.start(ticks=100_000)  # stopped below

        def stepped_snapshot() -> bool:
            sim.poll()  # takes a snapshot every 5 world ticks
            snap = sim._agents[victim].snapshot
            return snap is not None and snap["step"] > 0

        wait_until(stepped_snapshot, what="a snapshot of the victim's net after it stepped")
        sim.kill_agent(victim)
        found = wait_until(sim.poll, what="the killed agent reported")
        assert [f.agent_id for f in found] == [victim]
        tick_at_failure = sim.world_tick()
        wait_until(lambda: sim.world_tick() >= tick_at_failure + 10, what="10 more world ticks")
        assert sim.world_tick() >= tick_at_failure + 10  # the world's clock kept going
        snapshot = sim._agents[victim].snapshot
        assert snapshot is not None and snapshot["step"] > 0
        assert sim.restart_agent(victim) == snapshot["step"]
        before = sim.world_tick()
        wait_until(lambda: sim.world_tick() >= before + 10, what="10 ticks after the restart")
        assert sim.ray.get(sim.agent_actor(victim).step_count.remote()) > 0
        assert sim.down() == []
        assert sim.stop() > before
