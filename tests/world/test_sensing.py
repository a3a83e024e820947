"""Percepts by modality, computed by hand."""

from __future__ import annotations

import math

import pytest

from core.world import DATATARGETS, datasource_names

from .helpers import make_world


def test_near_slots_hold_objects_by_distance_with_all_modalities() -> None:
    world = make_world()
    world.add_object("boulder", 8.5, 5.5)  # 3 east
    world.add_object("champignon", 5.5, 7.5)  # 2 north
    world.add_object("palm_tree", 0.5, 0.5)  # 7.07 away: still within the range of 8
    aid = world.add_agent(5.5, 5.5, heading=0.0)
    s = world.observe(aid)
    g = world.gestalts
    assert s["near.0.gestalt"] == g.index("mushroom") + 1
    assert (s["near.0.dx"], s["near.0.dy"], s["near.0.dist"]) == (0.0, 2.0, 2.0)
    assert s["near.0.bearing"] == pytest.approx(0.5)  # 90 degrees to the left
    assert s["near.0.extent"] == pytest.approx(0.3)
    assert (s["near.0.red"], s["near.0.green"], s["near.0.blue"]) == (0.92, 0.88, 0.78)
    assert s["near.0.weight"] == 0.05
    assert s["near.1.gestalt"] == g.index("stone") + 1
    assert (s["near.1.dx"], s["near.1.dist"], s["near.1.bearing"]) == (3.0, 3.0, 0.0)
    assert s["near.1.weight"] == 2000.0
    assert s["near.2.gestalt"] == g.index("tree") + 1
    assert s["near.2.dist"] == pytest.approx(5 * math.sqrt(2))
    assert s["near.2.bearing"] == pytest.approx(-0.75)
    assert s["seen.stone.present"] == 1.0 and s["seen.stone.dx"] == 3.0
    assert s["seen.pool.present"] == 0.0


def test_sensing_range_limits_what_is_seen() -> None:
    world = make_world()
    world.add_object("boulder", 9.5, 9.5)
    aid = world.add_agent(0.5, 0.5)
    s = world.observe(aid)
    assert s["near.0.present"] == 0.0 and s["seen.stone.present"] == 0.0


def test_bearing_is_relative_to_heading() -> None:
    world = make_world()
    world.add_object("boulder", 5.5, 8.5)
    aid = world.add_agent(5.5, 5.5, heading=math.pi / 2, locomotion="wheels")
    s = world.observe(aid)
    assert s["near.0.bearing"] == pytest.approx(0.0, abs=1e-12)
    assert s["body.heading"] == pytest.approx(0.5)


def test_body_state_and_names() -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, food=0.25, water=0.5)
    s = world.observe(aid)
    assert (s["body.food"], s["demand.food"], s["demand.water"]) == (0.25, 0.75, 0.5)
    assert (s["body.x"], s["body.y"], s["body.terrain"], s["body.locomotion"]) == (
        5.5,
        5.5,
        0.0,
        1.0,
    )
    names = datasource_names(world.gestalts, 3)
    assert set(s) <= set(names)
    assert set(names) - set(s) == set(DATATARGETS)  # the rest are actuator feedback
    assert len(names) == len(set(names))


def test_a_nut_that_was_eaten_is_not_seen() -> None:
    world = make_world()
    world.add_object("hazelnut", 5.5, 6.0, amount=0.0)
    aid = world.add_agent(5.5, 5.5)
    assert world.observe(aid)["seen.nut.present"] == 1.0  # a root is always perceivable
    bush = world.add_object("hazel_bush", 2.0, 8.0, with_parts=False)
    world.add_object("hazelnut", 0.3, 0.0, parent=bush, amount=0.0)
    world.remove_object(world.objects.ids[0])
    assert world.observe(aid)["seen.nut.present"] == 0.0


def test_body_age_counts_the_ticks_a_body_lived_and_stops_at_death() -> None:
    from core.world import WorldConfig

    world = make_world(config=WorldConfig(food_decay=0.0, water_decay=0.3))
    a = world.add_agent(2.5, 2.5)
    world.step(2)
    b = world.add_agent(7.5, 7.5)  # born two ticks later
    assert world.observe(a)["body.age"] == 2.0 and world.observe(b)["body.age"] == 0.0
    world.step(3)  # a dies of thirst on its 4th tick (1 - 4 * 0.3 < 0), b on its 4th as well
    assert world.body(a).age == 4 and not world.body(a).alive
    assert world.body(b).age == 3 and world.body(b).alive
    assert world.observe(a)["body.age"] == 4.0  # a dead body senses its last age


def test_agents_near_counts_other_living_agents_in_sensing_range() -> None:
    from core.world import WorldConfig

    world = make_world(config=WorldConfig(water_decay=0.0, food_decay=0.0, sensing_range=3.0))
    me = world.add_agent(5.0, 5.0, locomotion="wheels")
    world.add_agent(8.0, 5.0, locomotion="wheels")  # exactly 3.0 away: in range
    world.add_agent(5.0, 8.01, locomotion="wheels")  # 3.01 away: out of range
    world.add_agent(3.0, 3.0, locomotion="wheels")  # 2.83 away
    assert world.observe(me)["agents.near"] == 2.0
    world.remove_agent(4)
    assert world.observe(me)["agents.near"] == 1.0
    assert world.observe(2)["agents.near"] == 1.0  # it sees me
