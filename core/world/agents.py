"""The agent table: bodies, poses and per-agent action state (struct of arrays)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .actions import ActionResult, PendingAction

GRID = 0
WHEELED = 1
LOCOMOTION_NAMES = {"grid": GRID, "wheels": WHEELED}

FOOD, WATER, INTEGRITY = 0, 1, 2
LEVEL_NAMES = ("food", "water", "integrity")


@dataclass(frozen=True)
class Probe:
    """What the last probe found out about an object (a snapshot, like a memory)."""

    oid: int
    amount: float
    parts: int


def heading_in_pi(radians: float) -> float:
    """A heading as the ``body.heading`` DataSource gives it to a net: the angle in units of
    π, wrapped to [-1, 1) (DataSources are bounded activations; 0.5 is +y, -1 is -x)."""
    return (radians / math.pi + 1.0) % 2.0 - 1.0


@dataclass(frozen=True)
class BodyState:
    """A copy of one agent's body, for tests and tools.

    ``heading`` is in radians, counter-clockwise from +x and not wrapped: it is the physics'
    angle, continuous over turns (-14.29 after a few turns clockwise), as in world files and
    traces. A net reads the same angle through the ``body.heading`` DataSource in units of π,
    wrapped to [-1, 1): that is :attr:`heading_pi` (:func:`heading_in_pi`).
    """

    id: int
    name: str
    locomotion: str
    x: float
    y: float
    heading: float
    food: float
    water: float
    integrity: float
    alive: bool
    damage: float
    pending: str | None
    age: int = 0  # world ticks this body has lived
    signal: float = 0.0  # the social signal it emits

    @property
    def heading_pi(self) -> float:
        """The heading as the net reads it (the ``body.heading`` DataSource)."""
        return heading_in_pi(self.heading)


class Agents:
    """Row i of every array belongs to agent ids[i]; rows stay in order of creation."""

    def __init__(self) -> None:
        self.ids = np.zeros(0, np.int64)
        self.mode = np.zeros(0, np.int8)
        self.pos = np.zeros((0, 2))
        self.heading = np.zeros(0)
        self.levels = np.zeros((0, 3))
        self.alive = np.zeros(0, bool)
        self.wheels = np.zeros((0, 2))
        self.drive = np.zeros((0, 2))  # (speed, omega) in effect
        self.damage = np.zeros(0)  # integrity lost to hazards in the last tick
        self.moved = np.zeros(0)  # distance moved in the last tick
        self.age = np.zeros(0, np.int64)  # world ticks lived (bodies age once per tick)
        self.signal = np.zeros(0)  # the social signal each agent emits (docs/world.md)
        self.dest = np.zeros((0, 2))  # goal of a running grid move, NaN when none
        self.names: list[str] = []
        self.pending: list[PendingAction | None] = []
        self.focus: list[int] = []
        self.probe: list[Probe | None] = []
        self.results: list[dict[str, ActionResult]] = []
        self.row_of: dict[int, int] = {}

    def __len__(self) -> int:
        return len(self.ids)

    def append(
        self,
        aid: int,
        name: str,
        mode: int,
        pos: tuple[float, float],
        heading: float,
        levels: tuple[float, float, float],
        alive: bool = True,
    ) -> int:
        self.ids = np.append(self.ids, aid)
        self.mode = np.append(self.mode, np.int8(mode))
        self.pos = np.vstack([self.pos, np.asarray(pos, float)[None]])
        self.heading = np.append(self.heading, float(heading))
        self.levels = np.vstack([self.levels, np.asarray(levels, float)[None]])
        self.alive = np.append(self.alive, alive)
        self.wheels = np.vstack([self.wheels, np.zeros((1, 2))])
        self.drive = np.vstack([self.drive, np.zeros((1, 2))])
        self.damage = np.append(self.damage, 0.0)
        self.moved = np.append(self.moved, 0.0)
        self.age = np.append(self.age, np.int64(0))
        self.signal = np.append(self.signal, 0.0)
        self.dest = np.vstack([self.dest, np.full((1, 2), np.nan)])
        self.names.append(name)
        self.pending.append(None)
        self.focus.append(-1)
        self.probe.append(None)
        self.results.append({})
        self.row_of[aid] = len(self.ids) - 1
        return len(self.ids) - 1

    def delete(self, row: int) -> None:
        keep = np.arange(len(self)) != row
        for name in (
            "ids",
            "mode",
            "pos",
            "heading",
            "levels",
            "alive",
            "wheels",
            "drive",
            "damage",
            "moved",
            "age",
            "signal",
            "dest",
        ):
            setattr(self, name, getattr(self, name)[keep])
        for name in ("names", "pending", "focus", "probe", "results"):
            getattr(self, name).pop(row)
        self.row_of = {int(aid): i for i, aid in enumerate(self.ids)}
