"""Regenerate the shipped default world: `python -m core.world.make_island`."""

from __future__ import annotations

from .island import DATA, ISLAND_FILE, generate_island
from .persistence import save_world

if __name__ == "__main__":
    DATA.mkdir(exist_ok=True)
    save_world(generate_island(), ISLAND_FILE)
    print(f"wrote {ISLAND_FILE}")
