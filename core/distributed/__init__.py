"""Distributed agents and world on Ray (an optional extra: ``pip install .[distributed]``).

Importing this package does not import Ray; starting a run does (``cluster.ensure_ray``).
"""

from .cluster import INSTALL_HINT, RayMissing, ensure_ray, import_ray
from .hosts import AgentHost, Binding, GrowthHost, Mailbox, RemoteGrowth, WorldHost
from .sim import AgentFailure, AgentSpec, AsyncSimulation, DistributedLockstep, world_text

__all__ = [
    "INSTALL_HINT",
    "AgentFailure",
    "AgentHost",
    "AgentSpec",
    "AsyncSimulation",
    "Binding",
    "DistributedLockstep",
    "GrowthHost",
    "Mailbox",
    "RayMissing",
    "RemoteGrowth",
    "WorldHost",
    "ensure_ray",
    "import_ray",
    "world_text",
]
