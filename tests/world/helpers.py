"""Small worlds with hand-checkable numbers for the world tests."""

from __future__ import annotations

import numpy as np

from core.world import DEFAULT_KINDS, DEFAULT_TERRAIN_TYPES, Terrain, World, WorldConfig

# Codes of the default terrain types.
CODE = {t.name: i for i, t in enumerate(DEFAULT_TERRAIN_TYPES)}

# No decay and no movement costs, so body levels change only by what a test does.
STILL = WorldConfig(food_decay=0.0, water_decay=0.0, move_food_cost=0.0, move_water_cost=0.0)


def flat(rows: int = 10, cols: int = 10, ground: str = "grass") -> np.ndarray:
    return np.full((rows, cols), CODE[ground], np.int16)


def make_world(
    codes: np.ndarray | None = None, config: WorldConfig = STILL, seed: int = 0, kinds=DEFAULT_KINDS
) -> World:
    return World(Terrain(flat() if codes is None else codes), kinds, config, seed=seed)


def run_until_result(world: World, aid: int, action: str, limit: int = 100) -> int:
    """Step until `action` has a result newer than now; return the number of steps taken."""
    start = world.tick
    for n in range(1, limit + 1):
        world.step()
        res = world.results(aid).get(action)
        if res is not None and res.tick > start:
            return n
    raise AssertionError(f"{action} did not finish within {limit} ticks")
