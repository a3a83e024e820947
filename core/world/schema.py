"""The versioned world file format (pydantic models; see docs/world.md).

Files are read through the project's validation layer (core/validation.py; persistence.py):
strict types, numbers within ``MAX_MAGNITUDE``, ids and tick counts within what numpy's
integers and the browser's numbers hold exactly, maps of at most :data:`MAX_CELLS` cells.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from core.validation import MAX_MAGNITUDE, Magnitude, RngState, Seed, Version, WholeOnly

from .config import WorldConfig

FORMAT = "micropsi-world"
VERSION = 1
#: Ids of objects and agents: whole numbers a browser's numbers hold exactly.
MAX_ID = 2**53 - 1
#: Tick counts and result sequence numbers (a world at 10,000 ticks a second needs millennia).
MAX_COUNT = 2**62
#: The largest map (rows x columns).
MAX_CELLS = 4_000_000

Name = Annotated[str, Field(pattern=r"^[a-z][a-z0-9_]*$")]
Unit = Annotated[float, Field(ge=0.0, le=1.0)]
Colour = tuple[Unit, Unit, Unit]
Id = Annotated[int, Field(ge=1, le=MAX_ID)]
Count = Annotated[int, Field(ge=0, le=MAX_COUNT)]
Size = Annotated[float, Field(ge=0.0, le=MAX_MAGNITUDE)]
Point = tuple[Magnitude, Magnitude]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class TerrainTypeModel(_Model):
    name: Name
    locomotion: Unit
    hazard: Size = 0.0
    passable: bool = True
    drinkable: bool = False
    colour: Colour = (0.5, 0.5, 0.5)


class TerrainModel(_Model):
    """rows: one string per map row, northernmost first; character i of a row is the code of
    column i, written with the digits then letters (type 0 = '0', type 10 = 'a')."""

    cell_size: Annotated[float, Field(gt=0.0, le=MAX_MAGNITUDE)] = 1.0
    types: Annotated[list[TerrainTypeModel], Field(min_length=1, max_length=36)]
    rows: Annotated[list[str], Field(min_length=1)]

    @model_validator(mode="after")
    def _size(self) -> TerrainModel:
        cols = max(len(r) for r in self.rows)
        cells = len(self.rows) * cols
        if cells > MAX_CELLS:
            raise ValueError(f"a map of {cells:,} cells is larger than {MAX_CELLS:,}")
        extent = max(len(self.rows), cols) * self.cell_size
        if extent > MAX_MAGNITUDE:
            raise ValueError(f"a map {extent:g} units across is larger than {MAX_MAGNITUDE:g}")
        return self


class EffectModel(_Model):
    food: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0
    water: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0
    integrity: Annotated[float, Field(ge=-1.0, le=1.0)] = 0.0


class PartModel(_Model):
    kind: Name
    dx: Magnitude
    dy: Magnitude


class KindModel(_Model):
    name: Name
    gestalt: Name
    radius: Annotated[float, Field(gt=0.0, le=MAX_MAGNITUDE)]
    colour: Colour = (0.5, 0.5, 0.5)
    weight: Size = 1.0
    solid: bool = False
    capacity: Size = 0.0
    regrow: Size = 0.0
    eat: EffectModel | None = None
    drink: EffectModel | None = None
    contact_damage: Size = 0.0
    parts: list[PartModel] = []
    light: Size = 0.0


class ObjectModel(_Model):
    """x, y are relative to the parent's position (absolute for roots); parents come first."""

    id: Id
    kind: Name
    parent: Id | None = None
    x: Magnitude
    y: Magnitude
    amount: Size = 0.0


class PendingModel(_Model):
    name: str
    remaining: Annotated[int, Field(ge=1, le=MAX_COUNT)]
    started: Count
    target: Annotated[int, Field(ge=-1, le=MAX_ID)] = -1
    dest: Point | None = None


class ResultModel(_Model):
    action: str
    outcome: Annotated[Literal[-1, 1], WholeOnly]
    tick: Count
    reason: str = ""
    seq: Count = 0


class ProbeModel(_Model):
    object: Id
    amount: Size
    parts: Annotated[int, Field(ge=0, le=MAX_ID)]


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
    seed: Seed = 0  # a motivated agent's own generator (the net's is in the net file)
    net_steps: Annotated[int, Field(ge=1, le=1000)] = 1
    threshold: Annotated[float, Field(gt=0.0, le=MAX_MAGNITUDE)] = 0.5
    near_slots: Annotated[int, Field(ge=0, le=32)] = 3
    state: dict[str, Any] | None = None  # how far the run got: feedback seen, motive, plan, ...

    @model_validator(mode="after")
    def _motivated_step_once(self) -> MindModel:
        if self.kind == "motivated" and self.net_steps != 1:
            raise ValueError("a motivated agent steps its net once per tick (net_steps 1)")
        return self


class AgentModel(_Model):
    id: Id
    name: str
    locomotion: Literal["grid", "wheels"]
    x: Magnitude
    y: Magnitude
    heading: Magnitude = 0.0
    food: Unit = 1.0
    water: Unit = 1.0
    integrity: Unit = 1.0
    alive: bool = True
    wheels: tuple[Annotated[float, Field(ge=-1, le=1)], Annotated[float, Field(ge=-1, le=1)]] = (
        0.0,
        0.0,
    )
    drive: Point = (0.0, 0.0)
    velocity: Point = (0.0, 0.0)
    damage: Size = 0.0
    moved: Size = 0.0
    focus: Id | None = None
    probe: ProbeModel | None = None
    pending: PendingModel | None = None
    results: list[ResultModel] = []
    age: Count = 0
    signal: Annotated[float, Field(ge=-1, le=1)] = 0.0
    mind: MindModel | None = None


class WorldFileModel(_Model):
    format: Literal["micropsi-world"] = FORMAT
    format_version: Version = VERSION
    name: str = "world"
    seed: Seed = 0
    tick: Count = 0
    rng_state: RngState | None = None
    result_seq: Count = 0
    next_object_id: Id = 1
    next_agent_id: Id = 1
    config: WorldConfig = WorldConfig()
    terrain: TerrainModel
    kinds: list[KindModel] = []
    objects: list[ObjectModel] = []
    agents: list[AgentModel] = []
