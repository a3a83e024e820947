"""Physics that cannot tunnel (issue 16): no physics step moves a body more than
STEP_FRACTION of its radius (a tick takes as many steps as that needs), and speeds the physics
could not simulate in MAX_SUBSTEPS steps are refused. Tested against one-cell walls, bodies and
objects at the largest accepted speed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from core.world import DEFAULT_KINDS, DEFAULT_TERRAIN_TYPES, Terrain, World, WorldConfig, WorldError
from core.world.config import MAX_SUBSTEPS, STEP_FRACTION, physics_problem, substeps

from .helpers import CODE

STILL = {"food_decay": 0.0, "water_decay": 0.0, "move_food_cost": 0.0, "move_water_cost": 0.0}
WALL = 12  # the column of the one-cell wall


def largest_speed(radius: float) -> float:
    return MAX_SUBSTEPS * STEP_FRACTION * radius


def walled(radius: float, speed: float, size: int = 24, substeps_: int | None = None) -> World:
    codes = np.full((size, size), CODE["grass"], np.int16)
    codes[:, WALL] = CODE["cliff"]
    cfg = WorldConfig(agent_radius=radius, max_wheel_speed=speed, **STILL)
    world = World(Terrain(codes, DEFAULT_TERRAIN_TYPES), DEFAULT_KINDS, cfg)
    if substeps_ is not None:
        world.substeps = substeps_  # what the world did before: one physics step a tick
    return world


def drive_at_wall(world: World, heading: float, ticks: int | None = None) -> list[float]:
    aid = world.add_agent(WALL - 3.5, 12.3, locomotion="wheels", heading=heading)
    world.set_wheels(aid, 1.0, 1.0)
    if ticks is None:  # long enough to reach the wall (sliding along the map's edge if need be)
        speed = world.config.max_wheel_speed
        ticks = min(2000, math.ceil(4.0 / (speed * math.cos(heading))) + 20)
    xs = []
    for _ in range(ticks):
        world.step()
        xs.append(world.body(aid).x)
    return xs


@settings(max_examples=40, deadline=None)
@given(
    radius=st.sampled_from([0.05, 0.1, 0.35, 0.6, 1.0]),
    share=st.sampled_from([0.5, 1.0, 0.3, 0.05]),
    heading=st.floats(-1.4, 1.4),
)
def test_no_speed_the_config_accepts_crosses_a_one_cell_wall(radius, share, heading) -> None:
    speed = largest_speed(radius) * share
    xs = drive_at_wall(walled(radius, speed), heading)
    # the centre never reaches the wall's line; pressed against it, the body touches it
    assert max(xs) < WALL
    assert xs[-1] == pytest.approx(WALL - radius, abs=0.01)


def test_the_issue_s_speed_tunnelled_with_one_step_a_tick_and_no_longer_does() -> None:
    assert max(drive_at_wall(walled(0.35, 0.5, substeps_=1), 0.0)) > WALL  # into the cliff
    world = walled(0.35, 0.5)
    assert world.substeps == 2
    xs = drive_at_wall(world, 0.0)
    assert max(xs) < WALL and xs[-1] == pytest.approx(WALL - 0.35, abs=0.01)


def test_head_on_bodies_and_objects_do_not_pass_through_each_other() -> None:
    r = 0.35
    world = walled(r, largest_speed(r), size=40)
    a = world.add_agent(3.5, 30.5, locomotion="wheels", heading=0.0)
    b = world.add_agent(9.5, 30.5, locomotion="wheels", heading=np.pi)
    bush = world.add_object("hazel_bush", 6.5, 20.5)
    c = world.add_agent(2.5, 20.5, locomotion="wheels", heading=0.0)
    for aid in (a, b, c):
        world.set_wheels(aid, 1.0, 1.0)
    for _ in range(30):
        world.step()
        assert world.body(a).x < world.body(b).x  # they meet, they do not swap places
        assert world.body(c).x < 6.5  # the bush's centre
    assert bush in world.objects.row_of


def test_default_settings_take_one_physics_step_a_tick() -> None:
    assert substeps(WorldConfig(), 1.0) == 1


def test_speeds_the_physics_cannot_simulate_are_refused() -> None:
    top = largest_speed(0.35)
    WorldConfig(agent_radius=0.35, max_wheel_speed=top)
    for bad in (top * 1.01, 1e308, 0.5e7):
        with pytest.raises(ValidationError, match="max_wheel_speed"):
            WorldConfig(agent_radius=0.35, max_wheel_speed=bad)
    # a grid move of one big cell per tick is checked against the terrain's cell size
    cfg = WorldConfig(grid_move_ticks=1)
    assert physics_problem(cfg, 1.0) is None
    assert "faster than the physics can simulate" in physics_problem(cfg, 30.0)
    codes = np.zeros((4, 4), np.int16)
    with pytest.raises(WorldError, match="faster than the physics can simulate"):
        World(Terrain(codes, DEFAULT_TERRAIN_TYPES, cell_size=30.0), DEFAULT_KINDS, cfg)
    world = World(Terrain(codes, DEFAULT_TERRAIN_TYPES, cell_size=30.0), DEFAULT_KINDS)
    with pytest.raises(WorldError, match="faster than the physics"):
        world.config = cfg
    assert world.config == WorldConfig()
