"""The asynchronous mode: the world runs on its own clock; agents' requests complete later."""

from __future__ import annotations

import threading
import time

from core.nodenet import Nodenet
from core.world import AsyncRunner, WorldAdapter, run_agent
from tests.waiting import limit, wait_until

from .helpers import make_world


def wait_for(condition, what: str) -> bool:
    return bool(wait_until(condition, what=what, interval=0.005))


def test_world_clock_runs_on_its_own_and_completes_requests() -> None:
    world = make_world()
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, food=0.5)
    with AsyncRunner(world, rate=500.0) as runner:
        assert wait_for(lambda: world.tick >= 3, "three world ticks")
        world.act(aid, "eat")  # from this thread, while the world steps in its own
        assert wait_for(lambda: "eat" in world.results(aid), "the eat request's result")
        assert runner.running
    assert world.results(aid)["eat"].ok
    stopped_at = world.tick
    time.sleep(0.02)
    assert world.tick == stopped_at
    assert runner.error is None


def test_a_net_in_its_own_thread_drives_an_agent_in_a_running_world() -> None:
    world = make_world()
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, food=0.5)
    net = Nodenet(seed=0)
    sensor = net.create_node("sensor", net.root, params={"datasource": "demand.food"})
    act = net.create_node("actuator", net.root, params={"datatarget": "eat"})
    net.create_link(sensor, "gen", act, "gen", weight=2.0)
    adapter = WorldAdapter(world, aid, net)
    stop = threading.Event()
    agent = threading.Thread(target=run_agent, args=(adapter, stop, 300.0))
    with AsyncRunner(world, rate=200.0):
        agent.start()
        try:
            assert wait_for(lambda: world.body(aid).food > 0.75, "the agent to eat")
        finally:
            stop.set()
            agent.join(limit())
            assert not agent.is_alive()
    # The net may ask once more before it senses the full stomach; that second eat fails
    # (the mushroom is gone), so look for the success in the event log.
    assert any(a == aid and r.action == "eat" and r.ok for a, r in world.events)
