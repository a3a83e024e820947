"""The worlds shipped in saved_worlds/ (with living agents) and the simple agent nets they name.

``python -m core.agents.worlds`` rewrites saved_worlds/island.json, saved_worlds/braitenberg.json
and saved_nets/grazer.json; a test checks that the shipped files are exactly what this makes.
The world files name their agents' nets by paths relative to themselves (docs/world.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.nodenet.persist import save_net
from core.world import DEFAULT_TERRAIN_TYPES, Terrain, World, WorldConfig, dumps
from core.world.island import DEFAULT_KINDS, LIGHT_KINDS, generate_island
from core.world.schema import MindModel

from .reflexes import grazer_net

ROOT = Path(__file__).resolve().parents[2]
SAVED_WORLDS = ROOT / "saved_worlds"
SAVED_NETS = ROOT / "saved_nets"
ISLAND = SAVED_WORLDS / "island.json"
BRAITENBERG = SAVED_WORLDS / "braitenberg.json"
GRAZER_NET = SAVED_NETS / "grazer.json"


def _free_cell_near(world: World, x: float, y: float) -> tuple[float, float]:
    """The free cell centre nearest to (x, y) where an agent can stand (ties: row, column)."""
    t = world.terrain
    rows, cols = np.mgrid[0 : t.rows, 0 : t.cols]
    cx, cy = (cols + 0.5) * t.cell_size, (rows + 0.5) * t.cell_size
    order = np.lexsort((cols.ravel(), rows.ravel(), np.hypot(cx - x, cy - y).ravel()))
    for k in order:
        p = (float(cx.ravel()[k]), float(cy.ravel()[k]))
        if not world._placement_problem(np.array(p)):  # noqa: SLF001 - the world's own check
            return p
    raise ValueError(f"no free cell near ({x}, {y})")


def island_world() -> World:
    """The default island (with the lamp kind, so lights can be placed) and two agents: a
    motivated explorer (saved_nets/agent_default.json) and a wheeled grazer
    (saved_nets/grazer.json), near the middle of the island."""
    world = generate_island(kinds=(*DEFAULT_KINDS, *LIGHT_KINDS))
    explorer = world.add_agent(*_free_cell_near(world, 30.5, 33.5), name="explorer")
    x, y = _free_cell_near(world, 34.5, 30.5)
    grazer = world.add_agent(x, y, locomotion="wheels", heading=2.0, name="grazer")
    world.minds[explorer] = MindModel(
        kind="motivated", net="../saved_nets/agent_default.json", name="motivated:default", seed=1
    )
    world.minds[grazer] = MindModel(
        kind="net", net="../saved_nets/grazer.json", name="file:grazer.json"
    )
    return world


def braitenberg_world(size: int = 24) -> World:
    """A lit arena: grass walled by cliffs, two lamps and a wheeled Braitenberg vehicle 2b
    (saved_nets/braitenberg.json: each light sensor drives the opposite wheel), which turns
    towards a light and circles it. Bodies do not hunger here."""
    codes = np.zeros((size, size), np.int16)
    codes[0, :] = codes[-1, :] = codes[:, 0] = codes[:, -1] = 6  # cliff
    config = WorldConfig(food_decay=0.0, water_decay=0.0, move_food_cost=0.0, move_water_cost=0.0)
    world = World(Terrain(codes, DEFAULT_TERRAIN_TYPES), LIGHT_KINDS, config, name="braitenberg")
    world.add_object("lamp", 16.5, 14.5)
    world.add_object("lamp", 7.5, 17.5)
    vehicle = world.add_agent(4.0, 4.0, locomotion="wheels", heading=0.0, name="vehicle")
    world.minds[vehicle] = MindModel(
        kind="net", net="../saved_nets/braitenberg.json", name="file:braitenberg.json"
    )
    return world


SHIPPED = {ISLAND: island_world, BRAITENBERG: braitenberg_world}


def write_all() -> list[Path]:
    """Rewrite the shipped worlds and saved_nets/grazer.json."""
    SAVED_WORLDS.mkdir(exist_ok=True)
    save_net(grazer_net(), GRAZER_NET)
    out = [GRAZER_NET]
    for path, build in SHIPPED.items():
        path.write_text(dumps(build()), encoding="utf-8")
        out.append(path)
    return out


if __name__ == "__main__":
    for p in write_all():
        print(p)
