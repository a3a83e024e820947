"""Distributed agents and world on Ray (an optional extra: ``pip install .[distributed]``).

Importing this package does not import Ray; starting a run does (``cluster.ensure_ray``).
"""

from .cluster import INSTALL_HINT, ClusterUnreachable, RayMissing, ensure_ray, import_ray
from .hosts import Binding, GrowthHost, Mailbox, RemoteGrowth, WorldHost
from .minds import AgentGroup, AgentHost, HostState
from .ship import NativeBundle
from .sim import (
    ActorFailure,
    AgentFailure,
    AgentSpec,
    AsyncSimulation,
    Checkpoint,
    DistributedLockstep,
    RunFailed,
    agent_specs,
    world_text,
)

__all__ = [
    "INSTALL_HINT",
    "ActorFailure",
    "AgentFailure",
    "AgentGroup",
    "AgentHost",
    "AgentSpec",
    "AsyncSimulation",
    "Binding",
    "Checkpoint",
    "ClusterUnreachable",
    "DistributedLockstep",
    "GrowthHost",
    "HostState",
    "Mailbox",
    "NativeBundle",
    "RayMissing",
    "RemoteGrowth",
    "RunFailed",
    "WorldHost",
    "agent_specs",
    "ensure_ray",
    "import_ray",
    "world_text",
]
