"""Distributed simulation: a world actor, a plant-growth actor and the agents' minds in actors.

``DistributedLockstep`` (lockstep.py) reproduces ``core.world.Lockstep`` exactly (same seed,
same world file, same nets -> the same trajectories bit for bit) and resumes from its last
checkpoint after any actor's death. ``AsyncSimulation`` (async_sim.py) lets the world tick on
its own clock while each agent senses, thinks and acts on its own, as in the paper (§2.2).
What a run is made of (agents by content, checkpoints, failures) is in specs.py.
"""

from __future__ import annotations

from .async_sim import AsyncSimulation
from .lockstep import DistributedLockstep
from .specs import (
    ActorFailure,
    AgentFailure,
    AgentSpec,
    Checkpoint,
    RunFailed,
    agent_specs,
    world_text,
)

__all__ = [
    "ActorFailure",
    "AgentFailure",
    "AgentSpec",
    "AsyncSimulation",
    "Checkpoint",
    "DistributedLockstep",
    "RunFailed",
    "agent_specs",
    "world_text",
]
