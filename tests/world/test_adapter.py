"""World adapters with real node nets: sensors, actuators and success/failure feedback."""

from __future__ import annotations

import logging

import pytest

from core.nodenet import Nodenet
from core.world import DATATARGETS, Lockstep, WorldAdapter

from .helpers import make_world


def eater_net(datatarget: str = "eat", source: str = "demand.food", weight: float = 2.0):
    net = Nodenet(seed=0)
    sensor = net.create_node("sensor", net.root, name="hunger", params={"datasource": source})
    act = net.create_node("actuator", net.root, params={"datatarget": datatarget})
    net.create_link(sensor, "gen", act, "gen", weight=weight)
    return net, sensor, act


def test_eating_through_a_real_actuator_feeds_back_success_and_then_failure() -> None:
    world = make_world()
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, food=0.5)
    net, sensor, act = eater_net()
    loop = Lockstep(world, [WorldAdapter(world, aid, net)])
    feedback = []
    for _ in range(7):
        loop.tick()
        feedback.append(net.gate(act, "gen"))
    # Tick 1: the sensor reads demand 0.5; the actuator gets it one net step later
    # (tick 2: 2 * 0.5 = 1.0 >= 0.5 -> eat starts with the world step of tick 2, ends on tick 4).
    # The net sees +1 in tick 5; then the eaten mushroom is gone and the next eat fails (-1).
    assert feedback == [0.0, 0.0, 0.0, 0.0, 1.0, -1.0, 0.0]
    assert world.body(aid).food == pytest.approx(0.8)
    assert net.gate(sensor, "gen") == pytest.approx(0.2)


def test_impossible_action_gives_failure_feedback() -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    net, _, act = eater_net("drink", "demand.food")
    world.set_levels(aid, food=0.5)
    loop = Lockstep(world, [WorldAdapter(world, aid, net)])
    loop.tick(3)
    assert net.gate(act, "gen") == -1.0
    assert world.results(aid)["drink"].reason == "nothing drinkable within reach"


def test_below_threshold_nothing_is_requested() -> None:
    world = make_world()
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, food=0.8)  # demand 0.2 * 2 = 0.4 < 0.5
    net, _, act = eater_net()
    Lockstep(world, [WorldAdapter(world, aid, net)]).tick(6)
    assert world.results(aid) == {}
    assert world.body(aid).food == 0.8


def test_unknown_names_fail_or_read_zero_and_are_logged(caplog: pytest.LogCaptureFixture) -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    net = Nodenet(seed=0)
    mana = net.create_node("sensor", net.root, params={"datasource": "body.mana"})
    fly = net.create_node("actuator", net.root, params={"datatarget": "fly"})
    bias = net.create_node("sensor", net.root, params={"datasource": "body.alive"})
    net.create_link(bias, "gen", fly, "gen", weight=1.0)
    adapter = WorldAdapter(world, aid, net)
    with caplog.at_level(logging.WARNING):
        Lockstep(world, [adapter]).tick(4)
    assert net.gate(mana, "gen") == 0.0
    assert net.gate(fly, "gen") == -1.0
    assert "unknown DataSource 'body.mana'" in caplog.text
    assert "unknown action 'fly'" in caplog.text
    assert caplog.text.count("unknown DataTarget 'fly'") == 1  # logged once, not every tick


def test_wheel_actuators_set_speeds() -> None:
    world = make_world()
    aid = world.add_agent(2.0, 5.0, locomotion="wheels")
    net = Nodenet(seed=0)
    alive = net.create_node("sensor", net.root, params={"datasource": "body.alive"})
    left = net.create_node("actuator", net.root, params={"datatarget": "wheel_left"})
    right = net.create_node("actuator", net.root, params={"datatarget": "wheel_right"})
    net.create_link(alive, "gen", left, "gen", weight=0.4)
    net.create_link(alive, "gen", right, "gen", weight=0.4)
    Lockstep(world, [WorldAdapter(world, aid, net)]).tick(5)
    # Speeds reach the world from tick 2 on: 4 ticks at 0.4 * 0.25 units per tick.
    assert world.body(aid).x == pytest.approx(2.0 + 4 * 0.1)
    assert net.gate(left, "gen") == 1.0


def test_many_agents_share_one_world_that_steps_once_per_tick() -> None:
    world = make_world()
    adapters = []
    for i in range(4):
        aid = world.add_agent(1.5 + 2 * i, 1.5)
        net, _, _ = eater_net()
        adapters.append(WorldAdapter(world, aid, net))
    Lockstep(world, adapters, net_steps=3).tick(5)
    assert world.tick == 5


def test_adapter_names_are_the_documented_lists() -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    net, _, _ = eater_net()
    adapter = WorldAdapter(world, aid, net)
    assert adapter.datatarget_names() == list(DATATARGETS)
    names = adapter.datasource_names()
    assert set(adapter.sense()) == set(names)
    doc = (__import__("pathlib").Path(__file__).parents[2] / "docs" / "world.md").read_text()
    missing = [n for n in names if f"`{n.split('.')[0]}" not in doc]
    assert not missing
    for name in DATATARGETS:
        assert f"`{name}`" in doc
