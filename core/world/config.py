"""World parameters (a pydantic model: it is part of the world file and checked on load)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class WorldConfig(BaseModel):
    """Rates are per world tick, distances in world units (one terrain cell = cell_size)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    agent_radius: float = Field(0.35, gt=0)
    sensing_range: float = Field(8.0, gt=0)
    reach: float = Field(0.5, ge=0, description="gap between surfaces within which eat/drink work")
    touch_margin: float = Field(0.1, ge=0, description="gap counting as touching (contact damage)")
    grid_move_ticks: int = Field(4, ge=1, description="ticks per grid move at locomotion 1")
    max_wheel_speed: float = Field(0.25, gt=0, description="units per tick of a wheel at speed 1")
    eat_ticks: int = Field(3, ge=1)
    drink_ticks: int = Field(2, ge=1)
    probe_ticks: int = Field(2, ge=1)
    focus_ticks: int = Field(1, ge=1)
    food_decay: float = Field(0.0005, ge=0)
    water_decay: float = Field(0.0008, ge=0)
    integrity_decay: float = Field(0.0, ge=0)
    move_food_cost: float = Field(0.001, ge=0, description="food per unit distance moved")
    move_water_cost: float = Field(0.0005, ge=0, description="water per unit distance moved")
    terrain_drink_water: float = Field(0.2, ge=0, description="water per drink from the ground")
    blocked_fraction: float = Field(
        0.5, ge=0, le=1, description="a wheel move covering less of its intended way fails"
    )
