"""The sweep file (``python -m core sweep SPEC``): its pydantic model, reading it through the
validation layer and checking everything a run will open before anything runs (docs/distributed.md,
"The SPEC file")."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
    field_validator,
    model_validator,
)

from core.errors import FileProblem
from core.validation import (
    DocumentError,
    FileName,
    Seed,
    Text,
    describe,
    problem_of,
    read_json,
    read_toml,
)
from core.world.config import WorldConfig, physics_problem


def _parameter_value(v: Any) -> Any:
    if isinstance(v, bool | int | str) or (isinstance(v, float) and math.isfinite(v)):
        return v
    raise ValueError(
        f"a parameter value must be a finite number, true/false or a string, got {describe(v)}"
    )


Scalar = Annotated[bool | int | float | str, BeforeValidator(_parameter_value)]
ADAPTER_PARAMETERS = ("adapter.threshold", "adapter.net_steps")
#: The most world ticks one run may ask for (a run of the island does about 10,000 a second).
MAX_STEPS = 10_000_000
MAX_RETRIES = 100
MAX_NET_STEPS = 1000  # net steps per world tick, as a world file's mind allows


class SweepSpecError(FileProblem, ValueError):
    """A sweep file that cannot be run: names the file and the JSON path of the problem."""


class AgentEntry(BaseModel):
    """One kind of agent in a sweep."""

    model_config = ConfigDict(extra="forbid", strict=True)

    name: Text = Field(min_length=1)
    kind: Literal["motivated", "net", "random"] = Field(
        "motivated",
        description="motivated: core.agents.Agent on the net; net: a saved net driven through "
        "the WorldAdapter in lock-step; random: the random-action baseline",
    )
    net: FileName | None = Field(
        None, description="saved net, relative to the spec file (motivated: default agent net)"
    )
    locomotion: Literal["grid", "wheels"] = Field("grid", description="body of a 'net' agent")

    @model_validator(mode="after")
    def _net_needed(self) -> AgentEntry:
        if self.kind == "net" and not self.net:
            raise ValueError(f"agent {self.name!r} of kind 'net' needs a 'net' file")
        return self


class SweepSpec(BaseModel):
    """A sweep file (JSON or TOML). Every combination of ``parameters`` values is run for
    every agent and every seed, ``steps`` world ticks each (less if the agent dies)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)

    name: Text = "sweep"
    agents: list[AgentEntry] = Field(min_length=1)
    world: FileName | None = Field(None, description="world file; default: the shipped island")
    parameters: dict[Text, list[Scalar]] = Field(
        default_factory=dict,
        description="grid: 'world.<WorldConfig field>', 'adapter.threshold', 'adapter.net_steps'",
    )
    seeds: list[Seed] = Field(min_length=1, description="world seeds (placement, agent rng)")
    steps: Annotated[int, Strict(), Field(gt=0, le=MAX_STEPS)]
    monitors: list[Text] = Field(
        default_factory=list,
        description="a DataSource name (body.food) or a net monitor (gate:NODE[:GATE], ...)",
    )
    retries: Annotated[int, Strict(), Field(ge=0, le=MAX_RETRIES)] = Field(
        1, description="attempts after a failed one, per run"
    )
    native_modules: FileName | None = Field(
        None, description="folder of native-module files the nets use, relative to the spec file"
    )
    output: FileName = Field("sweep.csv", description="CSV file, relative to the spec")

    @field_validator("agents")
    @classmethod
    def _unique_names(cls, agents: list[AgentEntry]) -> list[AgentEntry]:
        names = [a.name for a in agents]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"agent names must be unique: {sorted(dup)}")
        return agents

    @field_validator("parameters")
    @classmethod
    def _known_parameters(cls, grid: dict[str, list[Scalar]]) -> dict[str, list[Scalar]]:
        fields = WorldConfig.model_fields
        for key, values in grid.items():
            if not values:
                raise ValueError(f"parameter {key!r} has no values")
            if key.startswith("world."):
                if key[6:] not in fields:
                    raise ValueError(f"{key!r}: WorldConfig has no field {key[6:]!r}")
                for i, v in enumerate(values):  # validated now, not in the middle of the sweep
                    try:
                        WorldConfig.model_validate({key[6:]: v}, strict=True)
                    except ValidationError as exc:
                        raise ValueError(problem_of(exc, name=f"{key}[{i}]").problem) from None
            elif key == "adapter.threshold":
                for i, v in enumerate(values):
                    if isinstance(v, bool) or not isinstance(v, int | float) or v <= 0:
                        raise ValueError(f"{key}[{i}] must be a positive number, got {describe(v)}")
            elif key == "adapter.net_steps":
                for i, v in enumerate(values):
                    if type(v) is not int or not 1 <= v <= MAX_NET_STEPS:
                        raise ValueError(
                            f"{key}[{i}] must be a whole number from 1 to {MAX_NET_STEPS}, "
                            f"got {describe(v)}"
                        )
            elif key not in ADAPTER_PARAMETERS:
                raise ValueError(
                    f"unknown parameter {key!r} (use world.<WorldConfig field> or one of "
                    f"{', '.join(ADAPTER_PARAMETERS)})"
                )
        return grid


def load_spec(path: str | Path, check: bool = True) -> SweepSpec:
    """Read and validate a sweep file; :class:`SweepSpecError` (a ValueError) names the file,
    the JSON path and the first problem. With ``check`` (the default) everything a run will
    open is opened now too (:func:`check_spec`), so a bad spec fails before anything runs."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except OSError as exc:
        raise SweepSpecError(str(p), "$", f"cannot read file ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise SweepSpecError(str(p), "$", f"not UTF-8 text ({exc.reason})") from None
    try:
        data = read_toml(text) if p.suffix == ".toml" else read_json(text)
    except DocumentError as exc:
        raise SweepSpecError(str(p), exc.where, exc.problem) from None
    if not isinstance(data, dict):
        raise SweepSpecError(str(p), "$", f"a sweep file is an object, got {describe(data)}")
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        problem = problem_of(exc, data)
        raise SweepSpecError(str(p), problem.where, problem.problem) from None
    if check:
        check_spec(spec, p.resolve().parent, str(p))
    return spec


def check_spec(
    spec: SweepSpec,
    base: Path,
    path: str = "<spec>",
    native_modules: str | Path | None = None,
) -> None:
    """Open what the runs will open: the native modules (``native_modules``, else the spec's
    folder), the world file, every agent's net, the monitors (each must fit at least one
    agent's net) and every combination of world parameters with the world's own settings.
    Raises :class:`SweepSpecError` at the first problem."""
    from core.nodenet.errors import NetFileError
    from core.nodenet.monitors import parse_monitor
    from core.nodenet.persist import load_net_file
    from core.world import WorldError, default_world, load_world

    def refuse(where: str, problem: str) -> None:
        raise SweepSpecError(path, where, problem)

    try:
        registry = _native_registry(spec, base, native_modules)
    except ValueError as exc:
        where, _, problem = str(exc).partition(": ")
        refuse(where, problem)

    try:
        world = load_world(base / spec.world) if spec.world else default_world()
    except (WorldError, OSError) as exc:
        refuse("$.world", str(exc))
    nets: list[Any] = []
    for k, agent in enumerate(spec.agents):
        if agent.kind == "random":
            continue
        if not agent.net:
            nets.append(_default_agent_net())
            continue
        try:
            nets.append(load_net_file(base / agent.net, registry=registry)[0])
        except NetFileError as exc:
            refuse(f"$.agents[{k}].net", str(exc))
    for k, m in enumerate(spec.monitors):
        if ":" not in m:
            continue
        reasons = []
        for net in nets:
            try:
                parse_monitor(net, m)
                break
            except Exception as exc:  # noqa: BLE001 - any refusal of this monitor
                reasons.append(str(exc))
        else:
            why = f": {reasons[0]}" if reasons else " (no agent of this sweep has a net)"
            refuse(f"$.monitors[{k}]", f"the monitor {m!r} fits no agent's net{why}")
    keys = [k for k in spec.parameters if k.startswith("world.")]
    own = world.config.model_dump()
    for combo in itertools.product(*(spec.parameters[k] for k in keys)):
        settings = ", ".join(f"{k}={v!r}" for k, v in zip(keys, combo, strict=True))
        try:
            cfg = WorldConfig.model_validate(
                {**own, **{k[6:]: v for k, v in zip(keys, combo, strict=True)}}, strict=True
            )
        except ValidationError as exc:
            refuse("$.parameters", f"with {settings}: {problem_of(exc).problem}")
        problem = physics_problem(cfg, world.terrain.cell_size)
        if problem:
            refuse("$.parameters", f"with {settings}: {problem}")


def _default_agent_net() -> Any:
    """The shipped default agent net; built afresh where the checkout's saved_nets/ is absent
    (an installed package): ``build_agent_net()`` is what wrote that file."""
    from core.agents.build import DEFAULT_NET, build_agent_net
    from core.nodenet.persist import load_net

    return load_net(DEFAULT_NET) if DEFAULT_NET.exists() else build_agent_net()


def _native_folder(
    spec: SweepSpec, base: Path, native_modules: str | Path | None
) -> tuple[str, Path | None]:
    at = "--native-modules" if native_modules else "$.native_modules"
    folder = native_modules or (base / spec.native_modules if spec.native_modules else None)
    return at, None if folder is None else Path(folder)


def _native_registry(spec: SweepSpec, base: Path, native_modules: str | Path | None) -> Any:
    """The registry of the sweep's native modules (None without); ValueError ``WHERE: why``."""
    from .ship import NativeBundle

    at, folder = _native_folder(spec, base, native_modules)
    if folder is not None and not folder.is_dir():
        raise ValueError(f"{at}: no such folder {str(folder)!r}")
    try:
        bundle = NativeBundle.read(folder)
        return bundle.registry() if bundle is not None else None
    except (OSError, ValueError) as exc:  # unreadable, or a module that does not load
        raise ValueError(f"{at}: {exc}") from None


def _read_text(path: Path, where: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ValueError(f"{where}: cannot read {str(path)!r} ({reason})") from None


def expand(
    spec: SweepSpec, base: Path, native_modules: str | Path | None = None
) -> list[dict[str, Any]]:
    """The runs of a sweep as plain dicts (what a task receives), in table order. Every file
    travels by content, read here once (a worker never opens a path of this machine): each
    agent's net, the world (its agents' nets included) and the native modules (the spec's
    ``native_modules`` folder, or ``native_modules`` given here). Nets are checked here too;
    ValueError names the field (a JSON path into the spec) and the problem."""
    from core.nodenet.persist import loads_net
    from core.world.persistence import load_world_model

    from .ship import NativeBundle

    _, folder = _native_folder(spec, base, native_modules)
    registry = _native_registry(spec, base, native_modules)
    bundle = NativeBundle.read(folder) if folder is not None else None
    natives = None if bundle is None else {"folder": folder.name, "files": bundle.files}
    world = None
    if spec.world:
        try:
            model = load_world_model(base / spec.world)
        except ValueError as exc:  # WorldFileError: the file and the JSON path
            raise ValueError(f"$.world: {exc}") from None
        world = {"name": spec.world, "text": model.model_dump_json()}
    keys = list(spec.parameters)
    combos = list(itertools.product(*(spec.parameters[k] for k in keys)))
    runs = []
    for i, agent in enumerate(spec.agents):
        entry = agent.model_dump()
        where = f"$.agents[{i}].net"
        if agent.net:
            entry["net_text"] = _read_text(base / agent.net, where)
        else:  # the default agent net: this machine's, so every worker runs the same one
            from core.agents.build import DEFAULT_NET

            entry["net_text"] = DEFAULT_NET.read_text("utf-8") if DEFAULT_NET.exists() else None
        if entry["net_text"] is not None:
            try:
                loads_net(entry["net_text"], agent.net or "default agent net", registry=registry)
            except ValueError as exc:  # NetFileError: the JSON path inside the net
                raise ValueError(f"{where}: {exc}") from None
        for combo in combos:
            for seed in spec.seeds:
                runs.append(
                    {
                        "run": len(runs),
                        "agent": entry,
                        "params": dict(zip(keys, combo, strict=True)),
                        "seed": seed,
                        "steps": spec.steps,
                        "monitors": list(spec.monitors),
                        "world": world,
                        "native_modules": natives,
                    }
                )
    return runs


# ------------------------------------------------------------------------ one run


__all__ = [
    "ADAPTER_PARAMETERS",
    "MAX_NET_STEPS",
    "MAX_RETRIES",
    "MAX_STEPS",
    "AgentEntry",
    "SweepSpec",
    "SweepSpecError",
    "check_spec",
    "expand",
    "load_spec",
]
