"""Grid moves and the differential drive: terrain speed, blocking, feedback."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.world import FAILURE, SUCCESS, WorldError

from .helpers import CODE, flat, make_world, run_until_result


@pytest.mark.parametrize(
    ("ground", "ticks"),
    # ceil(4 / locomotion): grass 1.0, sand 0.8, swamp 0.5, shallow water 0.3.
    [("grass", 4), ("sand", 5), ("swamp", 8), ("shallow_water", 14)],
)
def test_grid_move_takes_longer_on_slow_ground(ground: str, ticks: int) -> None:
    world = make_world(flat(ground=ground))
    aid = world.add_agent(2.5, 2.5)
    world.act(aid, "move_east")
    assert run_until_result(world, aid, "move_east") == ticks
    res = world.results(aid)["move_east"]
    assert res.outcome == SUCCESS
    body = world.body(aid)
    assert (body.x, body.y) == (3.5, 2.5)
    assert body.heading == 0.0


def test_grid_move_pace_is_set_by_the_slower_cell() -> None:
    codes = flat()
    codes[2, 3] = CODE["swamp"]  # row 2 = y in [2, 3); column 3 = x in [3, 4)
    world = make_world(codes)
    aid = world.add_agent(2.5, 2.5)
    world.act(aid, "move_east")  # grass -> swamp: 4 / 0.5
    assert run_until_result(world, aid, "move_east") == 8
    world.act(aid, "move_east")  # swamp -> grass: still 4 / 0.5
    assert run_until_result(world, aid, "move_east") == 8
    assert world.body(aid).x == 4.5


def test_all_four_directions_move_one_cell() -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    expected = {
        "move_north": (5.5, 6.5),
        "move_west": (4.5, 6.5),
        "move_south": (4.5, 5.5),
        "move_east": (5.5, 5.5),
    }
    for action, pos in expected.items():
        world.act(aid, action)
        run_until_result(world, aid, action)
        assert world.results(aid)[action].ok
        body = world.body(aid)
        assert (body.x, body.y) == pos


def test_position_during_a_grid_move_follows_the_path() -> None:
    world = make_world()
    aid = world.add_agent(2.5, 2.5)
    world.act(aid, "move_north")
    world.step(2)
    body = world.body(aid)
    assert body.x == 2.5 and body.y == pytest.approx(3.0)
    assert body.pending == "move_north"


@pytest.mark.parametrize("ground", ["deep_water", "cliff"])
def test_grid_move_into_impassable_terrain_fails_at_once(ground: str) -> None:
    codes = flat()
    codes[2, 3] = CODE[ground]
    world = make_world(codes)
    aid = world.add_agent(2.5, 2.5)
    world.act(aid, "move_east")
    world.step()
    res = world.results(aid)["move_east"]
    assert res.outcome == FAILURE and res.tick == 1
    assert ground in res.reason
    assert (world.body(aid).x, world.body(aid).y) == (2.5, 2.5)


def test_grid_move_off_the_map_fails() -> None:
    world = make_world()
    aid = world.add_agent(0.5, 0.5)
    world.act(aid, "move_west")
    world.step()
    assert world.results(aid)["move_west"].reason == "the edge of the world"


def test_grid_move_blocked_by_solid_object_but_not_by_a_mushroom() -> None:
    world = make_world()
    rock = world.add_object("palm_tree", 3.5, 2.5)
    world.add_object("champignon", 2.5, 3.5)
    aid = world.add_agent(2.5, 2.5)
    world.act(aid, "move_east")
    world.step()
    res = world.results(aid)["move_east"]
    assert res.outcome == FAILURE and res.reason == f"blocked by palm_tree {rock}"
    world.act(aid, "move_north")
    assert run_until_result(world, aid, "move_north") == 4
    assert world.results(aid)["move_north"].ok


def test_grid_move_blocked_by_agent_and_by_a_cell_being_entered() -> None:
    world = make_world()
    a = world.add_agent(2.5, 2.5)
    b = world.add_agent(4.5, 2.5)
    c = world.add_agent(3.5, 3.5)
    world.act(b, "move_west")  # b reserves (3.5, 2.5)
    world.act(a, "move_east")  # a wants the same cell; b is served first (lower id wins)?
    world.step()
    # Requests are started in agent-id order, so a (id 1) gets the cell and b is refused.
    assert world.body(a).pending == "move_east"
    assert world.results(b)["move_west"].reason == f"blocked by agent {a}"
    world.act(c, "move_south")
    world.step()
    assert world.results(c)["move_south"].reason == f"blocked by agent {a}"


def test_wheels_drive_straight_at_max_speed() -> None:
    world = make_world()
    aid = world.add_agent(2.0, 5.0, locomotion="wheels")
    world.set_wheels(aid, 1.0, 1.0)
    world.step(10)
    body = world.body(aid)
    assert body.x == pytest.approx(2.0 + 10 * 0.25, abs=1e-12)
    assert body.y == pytest.approx(5.0, abs=1e-12)
    assert world.results(aid)["wheel_left"].ok and world.results(aid)["wheel_right"].ok


def test_wheels_turn_like_a_differential_drive() -> None:
    world = make_world()
    aid = world.add_agent(5.0, 5.0, locomotion="wheels")
    world.set_wheels(aid, -0.5, 0.5)  # spin on the spot, counter-clockwise
    world.step(4)
    body = world.body(aid)
    # omega = (r - l) * max_speed / wheel_base = 1.0 * 0.25 / 0.7 per tick
    assert body.heading == pytest.approx(4 * 0.25 / 0.7, abs=1e-12)
    assert (body.x, body.y) == pytest.approx((5.0, 5.0), abs=1e-12)
    world.set_wheels(aid, 0.5, 1.0)  # forward and left: Euler steps from the current heading
    x, y, a = body.x, body.y, body.heading
    speed, omega = 0.75 * 0.25, 0.5 * 0.25 / 0.7
    for _ in range(3):
        x, y, a = x + speed * math.cos(a), y + speed * math.sin(a), a + omega
    world.step(3)
    body = world.body(aid)
    assert (body.x, body.y, body.heading) == pytest.approx((x, y, a), abs=1e-9)


def test_wheels_are_slowed_by_terrain() -> None:
    world = make_world(flat(ground="swamp"))
    aid = world.add_agent(2.0, 5.0, locomotion="wheels")
    world.set_wheels(aid, 1.0, 1.0)
    world.step(4)
    assert world.body(aid).x == pytest.approx(2.0 + 4 * 0.25 * 0.5, abs=1e-12)


def test_wheels_are_blocked_by_impassable_terrain_and_report_failure() -> None:
    codes = flat()
    codes[:, 6] = CODE["deep_water"]  # x in [6, 7) is a channel of deep water
    world = make_world(codes)
    aid = world.add_agent(4.0, 5.0, locomotion="wheels")
    world.set_wheels(aid, 1.0, 1.0)
    world.step(30)
    body = world.body(aid)
    # Contacts may overlap by the collision slop (0.005).
    assert body.x == pytest.approx(6.0 - 0.35, abs=0.006)
    assert body.y == 5.0
    res = world.results(aid)["wheel_left"]
    assert res.outcome == FAILURE and "blocked" in res.reason


def test_wheels_are_blocked_by_a_solid_object() -> None:
    world = make_world()
    world.add_object("boulder", 7.0, 5.0)
    aid = world.add_agent(2.0, 5.0, locomotion="wheels")
    world.set_wheels(aid, 1.0, 1.0)
    world.step(40)
    assert world.body(aid).x == pytest.approx(7.0 - 1.0 - 0.35, abs=0.01)
    assert world.results(aid)["wheel_right"].outcome == FAILURE


def test_two_wheeled_agents_collide_instead_of_passing_through() -> None:
    world = make_world()
    a = world.add_agent(2.0, 5.0, locomotion="wheels")
    b = world.add_agent(8.0, 5.0, locomotion="wheels", heading=math.pi)
    world.set_wheels(a, 1.0, 1.0)
    world.set_wheels(b, 1.0, 1.0)
    world.step(40)
    gap = world.body(b).x - world.body(a).x
    assert gap == pytest.approx(0.7, abs=0.02)


def test_locomotion_modes_refuse_the_other_kind_of_request() -> None:
    world = make_world()
    g = world.add_agent(2.5, 2.5)
    w = world.add_agent(5.0, 5.0, locomotion="wheels")
    world.set_wheels(g, 1.0, 1.0)
    assert world.results(g)["wheel_left"].outcome == FAILURE
    world.act(w, "move_north")
    world.step()
    assert "wheels" in world.results(w)["move_north"].reason
    assert (world.body(g).x, world.body(g).y) == (2.5, 2.5)


def test_bad_wheel_speeds_are_refused_and_change_nothing() -> None:
    world = make_world()
    aid = world.add_agent(5.0, 5.0, locomotion="wheels")
    world.set_wheels(aid, 0.5, 0.5)
    with pytest.raises(WorldError, match="finite"):
        world.set_wheels(aid, math.nan, 0.0)
    world.step()
    assert world.body(aid).x == pytest.approx(5.0 + 0.5 * 0.25)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=30))
def test_wheeled_agents_never_enter_impassable_cells(commands: list[tuple[float, float]]) -> None:
    codes = flat(8, 8)
    codes[3:5, 3:5] = CODE["cliff"]
    world = make_world(codes)
    aid = world.add_agent(1.5, 1.5, locomotion="wheels")
    for left, right in commands:
        world.set_wheels(aid, left, right)
        for _ in range(3):
            world.step()
            body = world.body(aid)
            # Contacts are found after a tick's move, so a body may overlap a wall by at most
            # one tick of motion (0.25) before the solver pushes it out; its centre never
            # gets in.
            dx = max(3.0 - body.x, 0.0, body.x - 5.0)
            dy = max(3.0 - body.y, 0.0, body.y - 5.0)
            assert math.hypot(dx, dy) >= 0.35 - 0.25 - 0.006
            assert 0.1 - 0.006 <= body.x <= 7.9 + 0.006
            assert 0.1 - 0.006 <= body.y <= 7.9 + 0.006
            assert world.terrain.passable[world.terrain.code_at(body.x, body.y)]


def test_removing_an_agent_keeps_the_others_poses_right() -> None:
    world = make_world()
    a = world.add_agent(2.0, 2.0, locomotion="wheels")
    b = world.add_agent(2.0, 5.0, locomotion="wheels")
    c = world.add_agent(2.5, 8.5)
    world.set_wheels(b, 1.0, 1.0)
    world.step(2)
    world.remove_agent(a)
    world.step(2)
    assert world.body(b).x == pytest.approx(2.0 + 4 * 0.25)
    assert (world.body(c).x, world.body(c).y) == (2.5, 8.5)
    with pytest.raises(WorldError, match="unknown agent"):
        world.body(a)


def test_a_solid_object_cannot_be_dropped_on_an_agent() -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    with pytest.raises(WorldError, match=f"would overlap agent {aid}"):
        world.add_object("boulder", 6.0, 5.5)
    assert len(world.objects) == 0
    world.add_object("champignon", 5.5, 5.5)  # not solid: fine
