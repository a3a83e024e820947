"""Grid moves for a wheeled body (paper §2.2: "simple grid-based movement or a simulation of a
pair of stepper motor driven wheels").

A motivated agent thinks in places (cells) and steps between them; on wheels a step is a
motor program: drive to the centre of the neighbouring cell. The program is the agent's
low-level motor processing, the counterpart of its sensory detectors: it senses where the goal
lies and hands the net two error signals, ``motor.go`` (drive forward: the goal is ahead and
not yet reached) and ``motor.turn`` (turn towards it); links in the net's ``motor`` space turn
them into the wheels (``wheel_left = go − turn``, ``wheel_right = go + turn``,
core.agents.layout). The program reports the move's success (the body reached the goal) or
failure (it made no progress, or ran out of time) on the move's feedback DataSource, as the
world does for a grid body.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from core.world import GRID_MOVES

ARRIVED = 0.15  # within this of the goal the move is done
TURN_GAIN = 0.6  # turn signal per radian of heading error (the net adds a tick of latency)
GO_GAIN = 3.0  # drive signal per unit of distance to the goal
STUCK_TICKS = 12  # no progress of PROGRESS in this many ticks: the move failed
PROGRESS = 0.01
MAX_TICKS = 120  # a move taking longer failed (14 ticks on the grid in shallow water)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class Motor:
    """One running move of a wheeled body (None while idle)."""

    action: str | None = None
    goal: tuple[float, float] = (0.0, 0.0)
    ticks: int = 0
    best: float = math.inf
    stuck: int = 0

    def start(self, action: str, x: float, y: float) -> None:
        """Start ``action`` (a grid move name) from (x, y): the goal is the centre of the
        neighbouring cell in that direction."""
        dx, dy = GRID_MOVES[action]
        self.action = action
        self.goal = (math.floor(x) + 0.5 + dx, math.floor(y) + 0.5 + dy)
        self.ticks, self.best, self.stuck = 0, math.inf, 0

    def signals(self, values: Mapping[str, float]) -> dict[str, float]:
        """The error signals for the net (0 while idle)."""
        if self.action is None:
            return {"motor.go": 0.0, "motor.turn": 0.0}
        x, y = values["body.x"], values["body.y"]
        heading = values["body.heading"] * math.pi
        gx, gy = self.goal
        dist = math.hypot(gx - x, gy - y)
        err = _wrap(math.atan2(gy - y, gx - x) - heading) if dist > 1e-9 else 0.0
        go = min(1.0, GO_GAIN * dist) * max(0.0, math.cos(err)) ** 3
        turn = max(-1.0, min(1.0, TURN_GAIN * err))
        return {"motor.go": go, "motor.turn": turn}

    def update(self, values: Mapping[str, float]) -> int | None:
        """After a world tick: +1 when the goal is reached, -1 when the move failed, None while
        it runs (the program ends on a result)."""
        if self.action is None:
            return None
        self.ticks += 1
        dist = math.hypot(self.goal[0] - values["body.x"], self.goal[1] - values["body.y"])
        if dist <= ARRIVED:
            self.action = None
            return 1
        if dist < self.best - PROGRESS:
            self.best, self.stuck = dist, 0
        else:
            self.stuck += 1
        if self.stuck >= STUCK_TICKS or self.ticks >= MAX_TICKS:
            self.action = None
            return -1
        return None


__all__ = ["Motor"]
