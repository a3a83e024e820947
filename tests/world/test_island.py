"""The shipped default island world."""

from __future__ import annotations

import numpy as np

from core.world import DEFAULT_KINDS, default_world, dumps, generate_island
from core.world.island import ISLAND_FILE

from .helpers import CODE


def test_shipped_island_is_what_the_generator_makes() -> None:
    assert dumps(generate_island()) == ISLAND_FILE.read_text()


def test_island_has_sea_around_all_terrain_types_and_every_kind() -> None:
    world = default_world()
    codes = world.terrain.codes
    border = np.concatenate([codes[0], codes[-1], codes[:, 0], codes[:, -1]])
    assert (border == CODE["deep_water"]).all()
    assert set(np.unique(codes)) == set(range(len(world.terrain.types)))
    kinds = {world.objects.kinds[k].name for k in world.objects.kind}
    assert kinds == {k.name for k in DEFAULT_KINDS}


def test_an_agent_can_live_on_the_island() -> None:
    world = default_world()
    aid = world.add_agent()
    world.step(10)
    assert world.body(aid).alive
    assert world.agents.levels[0, 0] < 1.0
