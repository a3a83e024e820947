"""The default island world: ground types, object kinds and a seeded map generator.

`python -m core.world.make_island` regenerates core/world/data/island.json (the shipped default).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.ndimage import zoom

from .objects import Effect, ObjectKind, Part
from .terrain import DEFAULT_TERRAIN_TYPES, Terrain
from .world import World

DATA = Path(__file__).parent / "data"
ISLAND_FILE = DATA / "island.json"
ISLAND_SEED = 5
ISLAND_SIZE = 64

# Object kinds after micropsi2's island and MicroPsi 1's steam-vehicle world.
DEFAULT_KINDS: tuple[ObjectKind, ...] = (
    ObjectKind(
        "hazelnut",
        "nut",
        0.1,
        (0.55, 0.35, 0.15),
        0.01,
        capacity=1,
        regrow=0.002,
        eat=Effect(food=0.15),
    ),
    ObjectKind(
        "hazel_bush",
        "bush",
        0.6,
        (0.20, 0.50, 0.15),
        40.0,
        solid=True,
        parts=(
            Part("hazelnut", 0.35, 0.2),
            Part("hazelnut", -0.3, 0.25),
            Part("hazelnut", 0.0, -0.4),
        ),
    ),
    ObjectKind(
        "champignon",
        "mushroom",
        0.15,
        (0.92, 0.88, 0.78),
        0.05,
        capacity=1,
        regrow=0.001,
        eat=Effect(food=0.3),
    ),
    ObjectKind(
        "fly_agaric",
        "mushroom",
        0.15,
        (0.85, 0.10, 0.10),
        0.05,
        capacity=1,
        regrow=0.001,
        eat=Effect(food=0.1, integrity=-0.35),
    ),
    ObjectKind(
        "waterhole",
        "pool",
        0.8,
        (0.30, 0.50, 0.85),
        500.0,
        capacity=6,
        regrow=0.01,
        drink=Effect(water=0.25),
    ),
    ObjectKind(
        "healing_herb",
        "herb",
        0.2,
        (0.60, 0.30, 0.70),
        0.1,
        capacity=1,
        regrow=0.001,
        eat=Effect(integrity=0.3),
    ),
    ObjectKind(
        "thorn_bush",
        "bush",
        0.6,
        (0.35, 0.40, 0.15),
        30.0,
        solid=True,
        contact_damage=0.002,
        eat=Effect(integrity=-0.1),
    ),
    ObjectKind("boulder", "stone", 1.0, (0.50, 0.50, 0.52), 2000.0, solid=True),
    ObjectKind("palm_tree", "tree", 0.4, (0.45, 0.35, 0.20), 300.0, solid=True),
)

# A light source (Braitenberg's lamp): not solid, a vehicle can drive over it.
LAMP = ObjectKind("lamp", "lamp", 0.25, (1.0, 0.85, 0.25), 2.0, light=20.0)
LIGHT_KINDS: tuple[ObjectKind, ...] = (LAMP,)

# How many of each kind the generator scatters, and on which ground.
_PLACEMENT = {
    "hazel_bush": (14, ("grass",)),
    "champignon": (12, ("grass", "swamp")),
    "fly_agaric": (8, ("grass", "swamp")),
    "waterhole": (6, ("grass", "sand")),
    "healing_herb": (6, ("grass", "rock")),
    "thorn_bush": (10, ("grass", "sand")),
    "boulder": (8, ("rock", "grass")),
    "palm_tree": (10, ("sand",)),
}


def _noise(rng: np.random.Generator, size: int, coarse: int) -> np.ndarray:
    grid = rng.standard_normal((coarse, coarse))
    return zoom(grid, size / coarse, order=1)[:size, :size]


def island_terrain(rng: np.random.Generator, size: int = ISLAND_SIZE) -> Terrain:
    """An island: deep water around, beaches, grass and swamp, a rocky hill with cliffs and a
    sulfur vent."""
    yy, xx = np.mgrid[0:size, 0:size]
    r = np.hypot(xx - size / 2 + 0.5, yy - size / 2 + 0.5) / (size / 2)
    height = 1.0 - 1.3 * r + 0.25 * _noise(rng, size, 6) + 0.08 * _noise(rng, size, 16)
    wet = _noise(rng, size, 5)
    names = [t.name for t in DEFAULT_TERRAIN_TYPES]
    code = {n: names.index(n) for n in names}
    codes = np.full((size, size), code["deep_water"], np.int16)
    codes[height > 0.0] = code["shallow_water"]
    codes[height > 0.1] = code["sand"]
    codes[height > 0.22] = code["grass"]
    codes[(height > 0.22) & (height < 0.45) & (wet > 0.8)] = code["swamp"]
    codes[height > 0.62] = code["rock"]
    codes[height > 0.78] = code["cliff"]
    # A sulfur vent on the hillside: the first rock cell in a seeded order.
    rock = np.argwhere(codes == code["rock"])
    if len(rock):
        vr, vc = rock[rng.integers(len(rock))]
        patch = (np.abs(yy - vr) <= 1) & (np.abs(xx - vc) <= 1) & (codes == code["rock"])
        codes[patch] = code["sulfur"]
    return Terrain(codes, DEFAULT_TERRAIN_TYPES, 1.0)


def generate_island(
    seed: int = ISLAND_SEED, size: int = ISLAND_SIZE, kinds: Sequence[ObjectKind] = DEFAULT_KINDS
) -> World:
    """The default island, generated from seed with the world's own Generator. ``kinds`` must
    include the default kinds (more, e.g. ``LIGHT_KINDS``, can be placed later)."""
    rng = np.random.default_rng(seed)
    terrain = island_terrain(rng, size)
    world = World(terrain, kinds, seed=seed, name="island")
    names = [t.name for t in terrain.types]
    for kind, (count, grounds) in _PLACEMENT.items():
        allowed = np.isin(terrain.codes, [names.index(g) for g in grounds])
        cells = np.argwhere(allowed)
        placed = 0
        for _ in range(50 * count):
            if placed == count or len(cells) == 0:
                break
            row, col = cells[world.rng.integers(len(cells))]
            x, y = terrain.cell_centre(int(row), int(col))
            if _free(world, x, y, 1.5):
                world.add_object(kind, x, y)
                placed += 1
    return world


def _free(world: World, x: float, y: float, gap: float) -> bool:
    ob = world.objects
    roots = ob.parent < 0
    if not roots.any():
        return True
    d = np.hypot(ob.pos[roots, 0] - x, ob.pos[roots, 1] - y)
    return bool((d - ob.radius[roots] >= gap).all())


def default_world() -> World:
    """A fresh copy of the shipped island world (core/world/data/island.json)."""
    from .persistence import load_world

    return load_world(ISLAND_FILE)
