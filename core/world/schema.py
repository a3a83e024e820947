"""The versioned world file format (pydantic models; see docs/world.md)."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .config import WorldConfig

FORMAT = "micropsi-world"
VERSION = 1

Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]
Unit = Annotated[float, Field(ge=0.0, le=1.0)]
Colour = tuple[Unit, Unit, Unit]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class TerrainTypeModel(_Model):
    name: Name
    locomotion: Unit
    hazard: Annotated[float, Field(ge=0.0)] = 0.0
    passable: bool = True
    drinkable: bool = False
    colour: Colour = (0.5, 0.5, 0.5)


class TerrainModel(_Model):
    """rows: one string per map row, northernmost first; character i of a row is the code of
    column i, written with the digits then letters (type 0 = '0', type 10 = 'a')."""

    cell_size: Annotated[float, Field(gt=0.0)] = 1.0
    types: Annotated[list[TerrainTypeModel], Field(min_length=1, max_length=36)]
    rows: Annotated[list[str], Field(min_length=1)]


class EffectModel(_Model):
    food: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0
    water: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0
    integrity: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0


class PartModel(_Model):
    kind: Name
    dx: float
    dy: float


class KindModel(_Model):
    name: Name
    gestalt: Name
    radius: Annotated[float, Field(gt=0.0)]
    colour: Colour = (0.5, 0.5, 0.5)
    weight: Annotated[float, Field(ge=0.0)] = 1.0
    solid: bool = False
    capacity: Annotated[float, Field(ge=0.0)] = 0.0
    regrow: Annotated[float, Field(ge=0.0)] = 0.0
    eat: EffectModel | None = None
    drink: EffectModel | None = None
    contact_damage: Annotated[float, Field(ge=0.0)] = 0.0
    parts: list[PartModel] = []
    light: Annotated[float, Field(ge=0.0)] = 0.0


class ObjectModel(_Model):
    """x, y are relative to the parent's position (absolute for roots); parents come first."""

    id: Annotated[int, Field(ge=1)]
    kind: Name
    parent: Annotated[int, Field(ge=1)] | None = None
    x: float
    y: float
    amount: Annotated[float, Field(ge=0.0)] = 0.0


class PendingModel(_Model):
    name: str
    remaining: Annotated[int, Field(ge=1)]
    started: Annotated[int, Field(ge=0)]
    target: int = -1
    dest: tuple[float, float] | None = None


class ResultModel(_Model):
    action: str
    outcome: Literal[-1, 1]
    tick: Annotated[int, Field(ge=0)]
    reason: str = ""
    seq: Annotated[int, Field(ge=0)] = 0


class ProbeModel(_Model):
    object: Annotated[int, Field(ge=1)]
    amount: Annotated[float, Field(ge=0.0)]
    parts: Annotated[int, Field(ge=0)]


class MindModel(_Model):
    """What drives an agent's body (docs/world.md, "Agents and their nets in the file").

    ``net`` is a net file's path, relative to the world file (as a person writes it), or the
    net file's content itself (as the program saves it: loading resolves every path and keeps
    the content, so a world travels as one text). The world only carries minds; core.agents
    builds and runs them.
    """

    kind: Literal["net", "motivated"]
    net: str | dict[str, Any]
    source: str | None = None  # the path the net was first read from (for people)
    name: str = ""  # a label for tools (the world view's net choice)
    seed: int = 0  # a motivated agent's own generator (the net's is in the net file)
    net_steps: Annotated[int, Field(ge=1, le=1000)] = 1
    threshold: Annotated[float, Field(gt=0.0)] = 0.5
    near_slots: Annotated[int, Field(ge=0, le=32)] = 3
    state: dict[str, Any] | None = None  # how far the run got: feedback seen, motive, plan, ...

    @model_validator(mode="after")
    def _motivated_step_once(self) -> MindModel:
        if self.kind == "motivated" and self.net_steps != 1:
            raise ValueError("a motivated agent steps its net once per tick (net_steps 1)")
        return self


class AgentModel(_Model):
    id: Annotated[int, Field(ge=1)]
    name: str
    locomotion: Literal["grid", "wheels"]
    x: float
    y: float
    heading: float = 0.0
    food: Unit = 1.0
    water: Unit = 1.0
    integrity: Unit = 1.0
    alive: bool = True
    wheels: tuple[Annotated[float, Field(ge=-1, le=1)], Annotated[float, Field(ge=-1, le=1)]] = (
        0.0,
        0.0,
    )
    drive: tuple[float, float] = (0.0, 0.0)
    velocity: tuple[float, float] = (0.0, 0.0)
    damage: Annotated[float, Field(ge=0.0)] = 0.0
    moved: Annotated[float, Field(ge=0.0)] = 0.0
    focus: Annotated[int, Field(ge=1)] | None = None
    probe: ProbeModel | None = None
    pending: PendingModel | None = None
    results: list[ResultModel] = []
    age: Annotated[int, Field(ge=0)] = 0
    signal: Annotated[float, Field(ge=-1, le=1)] = 0.0
    mind: MindModel | None = None


class WorldFileModel(_Model):
    format: Literal["micropsi-world"] = FORMAT
    format_version: Literal[1] = VERSION
    name: str = "world"
    seed: int = 0
    tick: Annotated[int, Field(ge=0)] = 0
    rng_state: dict[str, Any] | None = None
    result_seq: Annotated[int, Field(ge=0)] = 0
    next_object_id: Annotated[int, Field(ge=1)] = 1
    next_agent_id: Annotated[int, Field(ge=1)] = 1
    config: WorldConfig = WorldConfig()
    terrain: TerrainModel
    kinds: list[KindModel] = []
    objects: list[ObjectModel] = []
    agents: list[AgentModel] = []
