"""Ray actor classes for the hosts in ``hosts.py`` (built on first use: Ray is optional)."""

from __future__ import annotations

from functools import cache
from typing import Any

from .cluster import import_ray
from .hosts import AgentHost, GrowthHost, RemoteGrowth, WorldHost


class _WorldActor(WorldHost):
    """A world host whose plant growth runs in its own actor."""

    def __init__(self, world_text: str, growth: Any | None = None, pipelined: bool = False):
        super().__init__(world_text, RemoteGrowth(growth, pipelined) if growth else None)


@cache
def actor_classes() -> tuple[Any, Any, Any]:
    """(WorldActor, AgentActor, GrowthActor) as Ray actor classes.

    The world and agent actors are threaded: in asynchronous mode the world's clock runs
    beside the agents' sense/act calls (all World methods take its lock), and an agent's
    loop runs beside snapshot and stop calls.
    """
    ray = import_ray()
    # Agents on their own clocks each keep one call waiting for the next tick (sense_after).
    world = ray.remote(max_concurrency=32, max_restarts=0)(_WorldActor)
    agent = ray.remote(max_concurrency=3, max_restarts=0)(AgentHost)
    growth = ray.remote(max_restarts=0)(GrowthHost)
    return world, agent, growth
