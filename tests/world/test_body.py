"""Body demands: decay, hazards, eating, drinking, depletion, regrowth and death."""

from __future__ import annotations

import logging

import pytest

from core.world import FAILURE, SUCCESS, WorldConfig

from .helpers import CODE, flat, make_world, run_until_result


def test_levels_decay_per_tick_and_with_distance_moved() -> None:
    config = WorldConfig(food_decay=0.01, water_decay=0.02, move_food_cost=0.1, move_water_cost=0.2)
    world = make_world(config=config)
    still = world.add_agent(1.5, 1.5)
    mover = world.add_agent(5.5, 5.5)
    world.act(mover, "move_east")
    world.step(4)  # one cell = 1.0 unit in 4 ticks
    s, m = world.body(still), world.body(mover)
    assert (s.food, s.water) == pytest.approx((1 - 4 * 0.01, 1 - 4 * 0.02), abs=1e-12)
    assert m.food == pytest.approx(1 - 4 * 0.01 - 0.1 * 1.0, abs=1e-9)
    assert m.water == pytest.approx(1 - 4 * 0.02 - 0.2 * 1.0, abs=1e-9)


def test_eating_reduces_the_food_demand() -> None:
    world = make_world()
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, food=0.4)
    assert world.observe(aid)["demand.food"] == pytest.approx(0.6)
    world.act(aid, "eat")
    assert run_until_result(world, aid, "eat") == 3  # eat_ticks
    assert world.results(aid)["eat"].outcome == SUCCESS
    sensed = world.observe(aid)
    assert sensed["body.food"] == pytest.approx(0.7)  # champignon: food +0.3
    assert sensed["demand.food"] == pytest.approx(0.3)


def test_drinking_from_a_waterhole_reduces_the_water_demand_and_empties_it() -> None:
    world = make_world()
    hole = world.add_object("waterhole", 5.5, 6.5, amount=2)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, water=0.2)
    world.act(aid, "drink")
    assert run_until_result(world, aid, "drink") == 2  # drink_ticks
    assert world.observe(aid)["demand.water"] == pytest.approx(1 - 0.45)
    world.act(aid, "drink")
    run_until_result(world, aid, "drink")
    amount = world.objects.amount[world.objects.row_of[hole]]
    assert amount == pytest.approx(2 - 2 + 4 * 0.01)  # used twice, regrew 0.01 per tick
    world.act(aid, "drink")
    world.step()
    res = world.results(aid)["drink"]
    assert res.outcome == FAILURE and res.reason == "nothing drinkable within reach"
    assert world.body(aid).water == pytest.approx(0.7)


def test_drinking_from_shallow_water_ground_never_runs_dry() -> None:
    codes = flat()
    codes[5, 6] = CODE["shallow_water"]
    world = make_world(codes)
    aid = world.add_agent(5.5, 5.5)  # next to the shallow cell at x in [6, 7)
    world.set_levels(aid, water=0.1)
    for _ in range(3):
        world.act(aid, "drink")
        run_until_result(world, aid, "drink")
        assert world.results(aid)["drink"].ok
    assert world.body(aid).water == pytest.approx(0.1 + 3 * 0.2)


def test_eating_a_nut_from_a_bush_depletes_it_until_it_regrows() -> None:
    world = make_world()
    bush = world.add_object("hazel_bush", 5.5, 6.6)
    nuts = [int(i) for i in world.objects.ids[world.objects.parent == world.objects.row_of[bush]]]
    assert len(nuts) == 3
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, food=0.2)
    eaten = []
    for _ in range(3):
        world.act(aid, "eat")
        run_until_result(world, aid, "eat")
        assert world.results(aid)["eat"].ok
        eaten.append(world.body(aid).food)
    assert eaten == pytest.approx([0.35, 0.5, 0.65])
    world.act(aid, "eat")
    world.step()
    assert world.results(aid)["eat"].reason == "nothing edible within reach"
    view = world.objects_view()
    assert not view["perceivable"][[world.objects.row_of[n] for n in nuts]].any()
    # The nearest nut (0, -0.4 from the bush centre) was eaten on tick 3; hazelnuts regrow
    # 0.002 per tick from that tick on, so it is whole again after tick 3 + 499.
    first = world.objects.row_of[nuts[2]]
    world.step(3 + 499 - 1 - world.tick)
    assert world.objects.amount[first] == pytest.approx(0.998)
    assert not world.objects_view()["perceivable"][first]
    world.step(1)
    assert world.objects.amount[first] == pytest.approx(1.0)
    assert world.objects_view()["perceivable"][first]
    world.act(aid, "eat")
    run_until_result(world, aid, "eat")
    assert world.results(aid)["eat"].ok


def test_terrain_hazard_damages_every_tick() -> None:
    world = make_world(flat(ground="sulfur"))  # hazard 0.01 per tick
    aid = world.add_agent(5.5, 5.5)
    world.step(10)
    body = world.body(aid)
    assert body.integrity == pytest.approx(0.9)
    assert body.damage == pytest.approx(0.01)
    assert world.observe(aid)["body.hazard"] == pytest.approx(0.01)


def test_thorn_bush_hurts_on_contact_only() -> None:
    world = make_world()
    world.add_object("thorn_bush", 5.5, 6.5)  # radius 0.6: touching from the next cell
    near = world.add_agent(5.5, 5.5)
    far = world.add_agent(2.5, 2.5)
    world.step(5)
    assert world.body(near).integrity == pytest.approx(1 - 5 * 0.002)
    assert world.body(far).integrity == 1.0


def test_healing_herb_restores_integrity_and_toadstool_harms() -> None:
    world = make_world(flat(ground="sulfur"))
    world.add_object("healing_herb", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, integrity=0.5)
    world.act(aid, "eat")
    run_until_result(world, aid, "eat")
    assert world.body(aid).integrity == pytest.approx(0.5 + 0.3 - 3 * 0.01)
    world.add_object("fly_agaric", 6.0, 5.5)
    world.act(aid, "eat")
    run_until_result(world, aid, "eat")
    assert world.body(aid).integrity == pytest.approx(0.8 - 0.35 - 6 * 0.01)


def test_agent_dies_when_water_is_exhausted(caplog: pytest.LogCaptureFixture) -> None:
    world = make_world(config=WorldConfig(water_decay=0.1, food_decay=0.0))
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, water=0.25)
    world.act(aid, "eat")
    with caplog.at_level(logging.INFO, logger="core.world"):
        world.step(3)  # 0.25 - 3 * 0.1 <= 0 on the third tick
    body = world.body(aid)
    assert not body.alive and body.water == 0.0
    assert "water exhausted" in caplog.text
    # The eat completed on that tick before the body update, so it succeeded.
    assert world.results(aid)["eat"].ok
    world.act(aid, "move_north")
    world.step()
    assert world.results(aid)["move_north"].reason == "the agent is dead"
    assert world.observe(aid)["body.alive"] == 0.0
    assert aid not in world.physics.bodies


def test_a_pending_action_fails_when_the_agent_dies() -> None:
    world = make_world(flat(ground="sulfur"))
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.set_levels(aid, integrity=0.015)
    world.act(aid, "eat")
    world.step(2)
    assert world.results(aid)["eat"].reason == "the agent died"


def test_a_dead_agent_no_longer_blocks_others() -> None:
    world = make_world(flat(ground="sulfur"))
    victim = world.add_agent(3.5, 2.5)
    world.set_levels(victim, integrity=0.005)
    world.step()
    other = world.add_agent(2.5, 2.5)
    world.act(other, "move_east")
    world.step()
    assert world.body(other).pending == "move_east"
