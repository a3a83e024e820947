"""An agent alone on the default island: ``island``, ``run_agent``, and the random baseline."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from core.nodenet import Nodenet
from core.nodenet.persist import load_net
from core.world import ACTIONS as WORLD_ACTIONS
from core.world import World, default_world

from .agent import Agent, place_agent


class RandomAgent:
    """The baseline: the same body, a uniformly random discrete action whenever idle. A
    controller like ``Agent`` (``sense``/``think``/``act``); ``tick()`` is a round alone."""

    def __init__(self, world: World, agent_id: int | None = None, seed: int = 0) -> None:
        self.world = world
        self.agent_id = world.add_agent() if agent_id is None else agent_id
        self.rng = np.random.default_rng(seed)
        self.ticks = 0
        self.alive = True
        self._body: dict[str, float] = {}
        self._choice: str | None = None

    def sense(self) -> dict[str, float]:
        """Read the body's DataSources (the contract's ``sense``)."""
        self._body = self.world.observe(self.agent_id, near_slots=0)
        return self._body

    def think(self, elapsed: int = 1) -> str | None:
        """Pick a random discrete action when the body is idle; returns it (None when busy or
        dead)."""
        self._choice = None
        if not self.alive or self._body.get("body.alive", 0.0) < 0.5:
            self.alive = False
            return None
        if self._body.get("body.busy", 0.0) < 0.5:
            self._choice = WORLD_ACTIONS[int(self.rng.integers(len(WORLD_ACTIONS)))]
        self.ticks += elapsed
        return self._choice

    def act(self) -> None:
        """Request the chosen action, if any."""
        if self._choice is not None:
            self.world.act(self.agent_id, self._choice)

    def tick(self) -> bool:
        """One round alone in the world (sense, think, act, world step); False once dead."""
        if not self.alive:
            return False
        self.sense()
        self.think()
        if not self.alive:
            return False
        self.act()
        self.world.step()
        return True

    def run(self, ticks: int) -> int:
        """Tick until the body dies or ``ticks`` have passed; returns the ticks survived."""
        for _ in range(ticks):
            if not self.tick():
                break
        return self.ticks


def island(world_seed: int) -> tuple[World, int]:
    """The default island with an agent placed by ``world_seed``."""
    w = default_world()
    return w, place_agent(w, world_seed)


def run_agent(net_path_or_net: str | Path | Nodenet, world_seed: int, steps: int) -> dict[str, Any]:
    """Load (or take) a net, put it in the default island under ``world_seed`` and run it for
    up to ``steps`` ticks; returns a plain dict (steps survived, alive, counts, memory)."""
    net = net_path_or_net if isinstance(net_path_or_net, Nodenet) else load_net(net_path_or_net)
    world, aid = island(world_seed)
    agent = Agent(net, world, aid, seed=world_seed)
    agent.run(steps)
    return {"world_seed": world_seed, **agent.result()}


__all__ = ["RandomAgent", "island", "run_agent"]
