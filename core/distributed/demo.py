"""Small nets driven through the WorldAdapter, for distributed runs, tests and benchmarks."""

from __future__ import annotations

from core.agents.reflexes import forager_net, seeker_net
from core.world import World, default_world

__all__ = ["demo_world", "forager_net", "seeker_net"]


def demo_world(seed: int = 0, wheeled: int = 1, grid: int = 1) -> tuple[World, list[int]]:
    """The default island with agents placed at random cells drawn under ``seed``."""
    world = default_world()
    world.reset(seed)
    ids = [world.add_agent(locomotion="wheels") for _ in range(wheeled)]
    ids += [world.add_agent(locomotion="grid") for _ in range(grid)]
    return world, ids
