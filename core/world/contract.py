"""The agent contract's small types: what a world offers an agent (``WorldSpec``) and what
runners expect of an agent (``Controller``). See docs/world.md, "The agent contract"."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from .config import WorldConfig


@dataclass(frozen=True)
class WorldSpec:
    """What an agent of this world can sense and do, and the constants it may rely on.

    ``datasources``: every DataSource name ``observe`` returns (plus actuator feedback, one per
    DataTarget); ``datatargets``: every name an adapter turns into actions; ``gestalts``: the
    object gestalts (a sensed gestalt id is the index here plus one). Plain data, so it travels
    to other processes with the agent.
    """

    gestalts: tuple[str, ...]
    datasources: tuple[str, ...]
    datatargets: tuple[str, ...]
    config: WorldConfig
    near_slots: int = 3


@runtime_checkable
class Controller(Protocol):
    """Anything that drives one body in lock-step (``Lockstep``) or on its own clock
    (``run_agent``): a ``WorldAdapter`` with its net, a motivated ``core.agents.Agent``, ...

    Per round ``sense()`` reads the world, ``think(elapsed)`` decides (``elapsed``: world ticks
    since the last round, 1 in lock-step) and ``act()`` writes the decision; ``ticks`` counts
    the world ticks the controller has lived through.
    """

    agent_id: int
    ticks: int

    def sense(self) -> Any:
        """Read the world for this round."""

    def think(self, elapsed: int = 1) -> Any:
        """Decide; ``elapsed`` is the world ticks since the last round (1 in lock-step)."""

    def act(self) -> None:
        """Write the decision into the world (actions, wheel speeds, signal)."""
