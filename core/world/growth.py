"""Plant growth: the world's separable "expensive component" (paper §2.2).

It is a pure function of its state so it can run elsewhere (another process or Ray actor)
and still reproduce a lock-step run exactly: the world sends the amounts after its agents have
eaten, and takes back the grown amounts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GrowthState:
    """Resource amounts (uses left), capacities (uses when full) and regrowth per tick."""

    amount: np.ndarray
    capacity: np.ndarray
    rate: np.ndarray


def grow(state: GrowthState) -> GrowthState:
    """One tick of growth: each resource regains `rate` uses, up to its capacity.

    Objects with capacity 0 are not resources and keep their amount.
    """
    grown = np.minimum(state.capacity, state.amount + state.rate)
    amount = np.where(state.capacity > 0, grown, state.amount)
    return GrowthState(amount, state.capacity, state.rate)


class PlantGrowth:
    """The growth component as the world calls it: step(state) -> state."""

    def step(self, state: GrowthState) -> GrowthState:
        """The next growth state (``grow``)."""
        return grow(state)
