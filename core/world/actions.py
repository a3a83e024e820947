"""Action names, results and in-progress actions."""

from __future__ import annotations

from dataclasses import dataclass

SUCCESS = 1
FAILURE = -1

# Grid moves: unit steps in world coordinates (x east, y north).
GRID_MOVES: dict[str, tuple[int, int]] = {
    "move_north": (0, 1),
    "move_east": (1, 0),
    "move_south": (0, -1),
    "move_west": (-1, 0),
}
WHEELS = ("wheel_left", "wheel_right")
# A social signal an agent emits (in [-1, 1], positive = friendly); other agents in range hear
# it (DataSource ``signal.heard``). Like the wheels it stays until changed.
SIGNAL = "signal"
FOCUS_ACTIONS = ("focus", "focus_next", "focus_part", "focus_parent")
# Discrete actions: one at a time per agent, each takes ticks and ends in success or failure.
ACTIONS: tuple[str, ...] = (*GRID_MOVES, "eat", "drink", "probe", *FOCUS_ACTIONS)
# Every DataTarget a world adapter understands.
DATATARGETS: tuple[str, ...] = (*ACTIONS, *WHEELS, SIGNAL)

TERRAIN_TARGET = -2  # target of a drink from the ground instead of an object


@dataclass(frozen=True)
class ActionResult:
    """How a request ended: outcome +1 (success) or -1 (failure), the tick and why."""

    action: str
    outcome: int
    tick: int
    reason: str = ""
    seq: int = 0  # world-wide sequence number, so readers can tell new results from seen ones

    @property
    def ok(self) -> bool:
        """Whether the action succeeded."""
        return self.outcome == SUCCESS


@dataclass
class PendingAction:
    """A started action. target: object id, TERRAIN_TARGET or -1; dest: grid move goal."""

    name: str
    remaining: int
    started: int
    target: int = -1
    dest: tuple[float, float] | None = None
