"""The agent contract: reset(seed), act / set_wheels, step, observe, results, spec; the old
names still work; adapters and runners use nothing else."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

from core.nodenet import Nodenet
from core.world import (
    ACTIONS,
    DATATARGETS,
    Lockstep,
    World,
    WorldAdapter,
    WorldError,
    datasource_names,
    dumps,
)
from tests.waiting import limit

from .helpers import make_world

CONTRACT = (
    "reset",
    "act",
    "set_wheels",
    "set_signal",
    "step",
    "observe",
    "results",
    "spec",
    "wait_tick",
)


def busy(world: World, ticks: int = 12) -> None:
    """Some actions and wheel commands over a few ticks."""
    for k in range(ticks):
        world.act(1, ACTIONS[k % len(ACTIONS)])
        world.set_wheels(2, 0.5, 0.2 + 0.05 * k)
        world.step()


def two_agents() -> World:
    world = make_world(seed=4)
    world.add_object("champignon", 5.5, 6.0)
    world.add_object("hazel_bush", 2.0, 8.0)
    world.add_agent(5.5, 5.5)
    world.add_agent(2.0, 2.0, locomotion="wheels")
    return world


def test_reset_returns_to_the_start_of_the_run_and_reruns_it_bit_for_bit() -> None:
    world = two_agents()
    start = dumps(world)
    busy(world)
    first = dumps(world)
    assert first != start and world.tick == 12
    world.reset()
    assert dumps(world) == start  # the whole state, rng included, as before the first step
    busy(world)
    assert dumps(world) == first


def test_reset_with_a_seed_seeds_the_generator_and_keeps_edits_made_before_the_first_step():
    world = make_world(seed=4)
    world.reset(11)  # before any step: only the seeding
    assert world.seed == 11
    a = world.add_agent()
    pos = world.body(a).x, world.body(a).y
    # The same draw as from a fresh generator seeded with 11 (the tests used to assign rng).
    rng = np.random.default_rng(11)
    cells = np.argwhere(world.terrain.passable[world.terrain.codes])
    row, col = cells[rng.integers(len(cells))]
    assert pos == world.terrain.cell_centre(int(row), int(col))
    world.step(5)
    world.reset(12)  # back to the state before the first step: the agent placed above stays
    assert world.tick == 0 and world.body(a).x == pos[0] and world.seed == 12
    assert world.rng.bit_generator.state == np.random.default_rng(12).bit_generator.state
    with pytest.raises(WorldError, match="seed must be a whole number from 0 to"):
        world.reset(1.5)  # type: ignore[arg-type]


def test_reset_keeps_adapters_working_on_the_same_world_object() -> None:
    world = two_agents()
    net = Nodenet(seed=0)
    s = net.create_node("sensor", net.root, params={"datasource": "demand.food"})
    eat = net.create_node("actuator", net.root, params={"datatarget": "eat"})
    net.create_link(s, "gen", eat, "gen", weight=4.0)
    world.set_levels(1, food=0.5)
    adapter = WorldAdapter(world, 1, net)
    Lockstep(world, [adapter]).tick(8)
    ate = world.body(1).food
    assert ate > 0.5
    world.reset()
    assert world.body(1).food == 0.5
    net.reset()
    Lockstep(world, [adapter]).tick(8)
    assert world.body(1).food == ate


def test_act_is_request_and_observe_is_sense_and_the_old_names_warn() -> None:
    a, b = two_agents(), two_agents()
    assert a.act(1, "focus") is None
    with pytest.warns(DeprecationWarning, match="World.request is deprecated"):
        assert b.request(1, "focus") is None
    a.step(2)
    b.step(2)
    assert a.results(1) == b.results(1) and a.results(1)["focus"].ok
    with pytest.warns(DeprecationWarning, match="World.sense is deprecated"):
        assert b.sense(1) == a.observe(1)
    bad = a.act(1, "fly")
    assert bad is not None and bad.outcome == -1 and "unknown action 'fly'" in bad.reason


def test_spec_lists_what_observe_returns_and_every_datatarget() -> None:
    world = two_agents()
    spec = world.spec(near_slots=2)
    assert spec.datatargets == DATATARGETS and spec.near_slots == 2
    assert spec.gestalts == world.gestalts and spec.config is world.config
    assert list(spec.datasources) == datasource_names(world.gestalts, 2)
    seen = set(world.observe(1, near_slots=2))
    # observe gives every DataSource except the actuator feedback (built from results)
    assert seen == set(spec.datasources) - set(DATATARGETS)


class ContractOnly:
    """A world seen through the agent contract alone: anything else is an error."""

    def __init__(self, world: World) -> None:
        self._w = world

    def __getattr__(self, name: str) -> Any:
        if name not in CONTRACT:
            raise AssertionError(f"an agent used World.{name}, which is not in the contract")
        return getattr(self._w, name)


def test_adapters_runners_and_motivated_agents_use_only_the_contract() -> None:
    from core.agents import Agent, build_agent_net

    world = two_agents()
    third = world.add_agent(8.5, 2.5)
    view = ContractOnly(world)
    net = Nodenet(seed=0)
    alive = net.create_node("sensor", net.root, params={"datasource": "body.alive"})
    for dt in ("wheel_left", "wheel_right"):
        a = net.create_node("actuator", net.root, params={"datatarget": dt})
        net.create_link(alive, "gen", a, "gen", weight=0.6)
    wheels = WorldAdapter(view, 2, net)  # type: ignore[arg-type]
    mind = Agent(build_agent_net(), view, third, seed=3)  # type: ignore[arg-type]
    Lockstep(view, [wheels, mind]).tick(30)  # type: ignore[arg-type]
    assert world.tick == 30 and wheels.ticks == 30 and mind.ticks == 30
    assert world.body(2).x > 2.0 + 1.0  # the wheels drove it east


def test_wait_tick_wakes_up_on_the_next_step() -> None:
    world = two_agents()
    got: list[int] = []
    t = threading.Thread(target=lambda: got.append(world.wait_tick(0, timeout=limit())))
    t.start()
    world.step()
    t.join(limit())
    assert got == [1]
    assert world.wait_tick(5, timeout=0.01) == 1  # a timeout returns the tick as it is
