"""Ray actor classes for the hosts in ``hosts.py`` and ``minds.py`` (built on first use: Ray
is optional)."""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from typing import Any

from .cluster import import_ray
from .hosts import GrowthHost, RemoteGrowth, WorldHost
from .minds import AgentGroup, AgentHost


class _WorldActor(WorldHost):
    """A world host whose plant growth runs in its own actor."""

    def __init__(self, world_text: str, growth: Any | None = None, pipelined: bool = False):
        super().__init__(world_text, RemoteGrowth(growth, pipelined) if growth else None)


class _GroupActor(AgentGroup):
    """A group of minds that also says where it runs."""

    def node(self) -> str:
        import ray

        return ray.get_runtime_context().get_node_id()


@cache
def actor_classes() -> tuple[Any, Any, Any]:
    """(WorldActor, AgentActor, GrowthActor) as Ray actor classes.

    The world and agent actors are threaded: in asynchronous mode the world's clock runs
    beside the agents' sense/act calls (all World methods take its lock), and an agent's
    loop runs beside snapshot and stop calls. Ray never restarts them by itself: the
    coordinator does (sim.py), from its checkpoints, and counts the restarts.
    """
    ray = import_ray()
    # Agents on their own clocks each keep one call waiting for the next tick (sense_after).
    world = ray.remote(max_concurrency=32, max_restarts=0)(_WorldActor)
    agent = ray.remote(max_concurrency=3, max_restarts=0)(AgentHost)
    growth = ray.remote(max_restarts=0)(GrowthHost)
    return world, agent, growth


@cache
def lockstep_world_class() -> Any:
    """The world actor of a lock-step run: not threaded, so the ticks submitted ahead run
    one after the other, in order, without waiting for the coordinator in between."""
    return import_ray().remote(max_restarts=0)(_WorldActor)


@cache
def group_class() -> Any:
    """The Ray actor class of an ``AgentGroup`` (one call per tick for all its minds)."""
    return import_ray().remote(max_restarts=0)(_GroupActor)


def placed(cls: Any, resources: Mapping[str, float] | None, spread: bool = False) -> Any:
    """``cls`` asking for the run's custom ``resources`` (which pin it to their nodes).

    The actors hold no CPU: a run's actors take turns (the world steps while the minds
    wait, and the other way round), and an actor that waits for a free CPU would hold up
    the run for ever. ``spread`` places a run's many actors on as many nodes as it can."""
    options: dict[str, Any] = {"num_cpus": 0}
    if resources:
        options["resources"] = dict(resources)
    if spread:
        options["scheduling_strategy"] = "SPREAD"
    return cls.options(**options)
