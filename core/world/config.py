"""World parameters (a pydantic model: it is part of the world file and checked on load).

Every size is one the physics can simulate (docs/world.md, "Physics"): one physics step moves
a body at most :data:`STEP_FRACTION` of its radius, so a body can never pass through a wall,
an object or another body within a step; a tick takes as many steps as its fastest possible
motion needs (:func:`substeps`), at most :data:`MAX_SUBSTEPS`.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, model_validator

from core.validation import MAX_MAGNITUDE

#: The longest way a body may move in one physics step, as a fraction of its radius: it can
#: never cross a wall's line (nor the middle of another body) between two contact checks.
STEP_FRACTION = 0.75
#: The most physics steps one world tick may take.
MAX_SUBSTEPS = 64
#: The most ticks an action may take (and the largest tick count a config may name).
MAX_TICKS = 1_000_000

Rate = Annotated[float, Field(ge=0, le=MAX_MAGNITUDE)]
Ticks = Annotated[int, Field(ge=1, le=MAX_TICKS)]


class WorldConfig(BaseModel):
    """Rates are per world tick, distances in world units (one terrain cell = cell_size)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    agent_radius: float = Field(0.35, gt=0, le=MAX_MAGNITUDE)
    sensing_range: float = Field(8.0, gt=0, le=MAX_MAGNITUDE)
    reach: Rate = Field(0.5, description="gap between surfaces within which eat/drink work")
    touch_margin: Rate = Field(0.1, description="gap counting as touching (contact damage)")
    grid_move_ticks: Ticks = Field(4, description="ticks per grid move at locomotion 1")
    max_wheel_speed: float = Field(
        0.25,
        gt=0,
        le=MAX_MAGNITUDE,
        description="units per tick of a wheel at speed 1 (at most "
        f"{MAX_SUBSTEPS * STEP_FRACTION:g} agent radii: what the physics can simulate)",
    )
    eat_ticks: Ticks = 3
    drink_ticks: Ticks = 2
    probe_ticks: Ticks = 2
    focus_ticks: Ticks = 1
    food_decay: Rate = 0.0005
    water_decay: Rate = 0.0008
    integrity_decay: Rate = 0.0
    move_food_cost: Rate = Field(0.001, description="food per unit distance moved")
    move_water_cost: Rate = Field(0.0005, description="water per unit distance moved")
    terrain_drink_water: Rate = Field(0.2, description="water per drink from the ground")
    blocked_fraction: float = Field(
        0.5, ge=0, le=1, description="a wheel move covering less of its intended way fails"
    )

    @model_validator(mode="after")
    def _simulable(self) -> WorldConfig:
        limit = MAX_SUBSTEPS * STEP_FRACTION * self.agent_radius
        if self.max_wheel_speed > limit:
            raise ValueError(
                f"max_wheel_speed {self.max_wheel_speed:g} is more than the physics can "
                f"simulate for agent_radius {self.agent_radius:g} (at most {limit:g}: "
                f"{MAX_SUBSTEPS} steps of {STEP_FRACTION:g} radii per tick)"
            )
        return self


def fastest_motion(config: WorldConfig, cell_size: float) -> float:
    """The longest way a body can move in one tick: on wheels at full speed, or a grid move
    of one cell in ``grid_move_ticks`` ticks (terrain only slows either down)."""
    return max(config.max_wheel_speed, cell_size / config.grid_move_ticks)


def substeps(config: WorldConfig, cell_size: float) -> int:
    """Physics steps per tick, so that no step moves a body more than STEP_FRACTION of its
    radius (1 for the default settings)."""
    step = STEP_FRACTION * config.agent_radius
    return max(1, math.ceil(fastest_motion(config, cell_size) / step - 1e-9))


def physics_problem(config: WorldConfig, cell_size: float) -> str | None:
    """Why a world of these settings and this cell size could not be simulated, or None."""
    n = substeps(config, cell_size)
    if n > MAX_SUBSTEPS:
        return (
            f"a grid move of one cell ({cell_size:g}) in grid_move_ticks "
            f"{config.grid_move_ticks} ticks is faster than the physics can simulate for "
            f"agent_radius {config.agent_radius:g} ({n} steps a tick; at most {MAX_SUBSTEPS})"
        )
    return None
