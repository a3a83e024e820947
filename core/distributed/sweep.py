"""Experiment sweeps: agents × parameter sets × seeds, headless, as Ray tasks (``python -m core
sweep SPEC``). One CSV row per run: survival figures, chosen monitors and retry bookkeeping.

Ray is an optional extra and is imported only when a sweep runs on it; ``--serial`` runs the
same tasks in this process without Ray.
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal, TextIO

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

from core.console import CliError, positive_arg, progress_bar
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


def check_spec(spec: SweepSpec, base: Path, path: str = "<spec>") -> None:
    """Open what the runs will open: the world file, every agent's net, the monitors (each
    must fit at least one agent's net) and every combination of world parameters with the
    world's own settings. Raises :class:`SweepSpecError` at the first problem."""
    from core.nodenet.errors import NetFileError
    from core.nodenet.monitors import parse_monitor
    from core.nodenet.persist import load_net_file
    from core.world import WorldError, default_world, load_world

    def refuse(where: str, problem: str) -> None:
        raise SweepSpecError(path, where, problem)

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
            nets.append(load_net_file(base / agent.net)[0])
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


def expand(spec: SweepSpec, base: Path) -> list[dict[str, Any]]:
    """The runs of a sweep as plain dicts (what a task receives), in table order."""
    keys = list(spec.parameters)
    combos = list(itertools.product(*(spec.parameters[k] for k in keys)))
    world = str((base / spec.world).resolve()) if spec.world else None
    runs = []
    for agent in spec.agents:
        entry = agent.model_dump()
        if agent.net:
            entry["net"] = str((base / agent.net).resolve())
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
                    }
                )
    return runs


# ------------------------------------------------------------------------ one run
class _Series:
    def __init__(self) -> None:
        self.values: list[float] = []

    def columns(self, name: str) -> dict[str, float]:
        v = self.values
        return {
            f"{name} final": v[-1] if v else math.nan,
            f"{name} mean": sum(v) / len(v) if v else math.nan,
        }


def run_one(run: dict[str, Any]) -> dict[str, Any]:
    """Run one agent in its own world and return its table row (survival figures first)."""
    import numpy as np

    from core.nodenet.monitors import Monitors, parse_monitor
    from core.nodenet.persist import load_net
    from core.world import Lockstep, WorldAdapter, default_world, load_world

    agent, params, seed, steps = run["agent"], run["params"], run["seed"], run["steps"]
    world = load_world(run["world"]) if run["world"] else default_world()
    # A run is one agent, the sweep's, in the world file's terrain and objects: the file's own
    # agents (saved_worlds/island.json has two) are taken out.
    for aid in [int(i) for i in world.agents.ids]:
        world.remove_agent(aid)
    overrides = {k[6:]: v for k, v in params.items() if k.startswith("world.")}
    if overrides:
        world.config = WorldConfig(**{**world.config.model_dump(), **overrides})
    kind = agent["kind"]
    net = None
    if kind in ("random", "motivated"):
        # Only these need core.agents; a 'net' sweep does not depend on it.
        from core.agents import Agent, RandomAgent, place_agent
    if kind == "random":
        aid = place_agent(world, seed)
        body = RandomAgent(world, aid, seed=seed)
        tick = body.tick
    elif kind == "motivated":
        net = load_net(agent["net"]) if agent["net"] else _default_agent_net()
        aid = place_agent(world, seed)
        body = Agent(net, world, aid, seed=seed)
        tick = body.tick
    else:
        net = load_net(agent["net"])
        net.rng = np.random.default_rng(seed)
        world.reset(seed)  # seeds the generator that places the agent
        aid = world.add_agent(locomotion=agent["locomotion"])
        adapter = WorldAdapter(world, aid, net, threshold=params.get("adapter.threshold", 0.5))
        loop = Lockstep(world, [adapter], net_steps=int(params.get("adapter.net_steps", 1)))

        def tick() -> bool:
            if not world.body(aid).alive:
                return False
            loop.tick()
            return True

    world_mon = {m: _Series() for m in run["monitors"] if ":" not in m}
    net_mon = Monitors(allow_python=False)
    notes: list[str] = []
    missing: list[str] = []
    for m in run["monitors"]:
        if ":" not in m:
            continue
        if net is None:
            missing.append(m)
            continue
        try:
            net_mon.add(net, parse_monitor(net, m).model_copy(update={"name": m}))
        except Exception as exc:  # a monitor that fits one agent's net but not this one's
            missing.append(m)
            notes.append(str(exc))
    survived = 0
    for _ in range(steps):
        if not tick():
            break
        if world.body(aid).alive:
            survived += 1
        if world_mon:
            values = world.observe(aid)
            for name, series in world_mon.items():
                series.values.append(float(values.get(name, math.nan)))
        if net is not None:
            net_mon.record(net)
    b = world.body(aid)
    row: dict[str, Any] = {
        "steps_survived": survived,
        "alive": int(b.alive),
        "food": b.food,
        "water": b.water,
        "integrity": b.integrity,
    }
    for name, series in world_mon.items():
        row.update(series.columns(name))
    for m in net_mon:
        s = _Series()
        s.values = list(m.values)
        row.update(s.columns(m.name))
    for m in missing:
        row.update(_Series().columns(m))
    if notes:
        row["notes"] = "; ".join(notes)
    if kind == "motivated":
        for key, value in body.result().items():
            if isinstance(value, dict):
                row.update({f"{key}.{k}": v for k, v in value.items() if _scalar(v)})
            elif _scalar(value) and key not in ("steps", "alive"):
                row[key] = value
    return row


def _default_agent_net() -> Any:
    """The shipped default agent net; built afresh where the checkout's saved_nets/ is absent
    (an installed package): ``build_agent_net()`` is what wrote that file."""
    from core.agents.build import DEFAULT_NET, build_agent_net
    from core.nodenet.persist import load_net

    return load_net(DEFAULT_NET) if DEFAULT_NET.exists() else build_agent_net()


def _scalar(v: Any) -> bool:
    return isinstance(v, bool | int | float | str)


# ------------------------------------------------------------------------ the sweep
def _base_row(run: dict[str, Any]) -> dict[str, Any]:
    return {
        "run": run["run"],
        "agent": run["agent"]["name"],
        "kind": run["agent"]["kind"],
        "seed": run["seed"],
        **run["params"],
        "steps": run["steps"],
    }


def _short(exc: BaseException) -> str:
    """A failed attempt's reason, ``Type: message``: the same for an error raised in this
    process and for one that crossed from a Ray worker (its cause is unwrapped)."""
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException) and type(exc).__name__.startswith("RayTaskError"):
        exc = cause
    lines = [ln for ln in str(exc).strip().splitlines() if ln.strip()]
    return f"{type(exc).__name__}: {lines[-1] if lines else ''}"[:300]


def run_sweep(
    spec: SweepSpec,
    base: Path = Path("."),
    *,
    address: str | None = None,
    workers: int | None = None,
    serial: bool = False,
    progress: Callable[[int, int, int, int], None] | None = None,
    task: Callable[[dict[str, Any]], dict[str, Any]] = run_one,
) -> list[dict[str, Any]]:
    """Run every run of ``spec`` (Ray tasks, or in this process with ``serial``) and return
    the rows in run order. A failed attempt (an exception, or the worker process dying) is
    retried up to ``spec.retries`` times; ``attempts`` and ``retried_after`` say so.

    The spec is checked first (:func:`check_spec`): a bad one raises before anything runs."""
    check_spec(spec, base)
    runs = expand(spec, base)
    attempts = [0] * len(runs)
    errors: list[list[str]] = [[] for _ in runs]
    rows: list[dict[str, Any] | None] = [None] * len(runs)
    done = retried = failed = 0

    def finish(i: int, result: dict[str, Any] | None) -> None:
        nonlocal done, failed
        row = _base_row(runs[i])
        if result is not None:
            row.update(result)
        row["attempts"] = attempts[i]
        row["status"] = "ok" if result is not None else "failed"
        row["retried_after"] = " | ".join(errors[i][: attempts[i] - (result is not None)])
        rows[i] = row
        done += 1
        failed += result is None
        if progress:
            progress(done, len(runs), retried, failed)

    if serial:
        for i, run in enumerate(runs):
            while True:
                attempts[i] += 1
                try:
                    result = task(run)
                except Exception as exc:
                    errors[i].append(_short(exc))
                    if attempts[i] <= spec.retries:
                        retried += 1
                        continue
                    result = None
                break
            finish(i, result)
        return [r for r in rows if r is not None]

    from core.distributed.cluster import ensure_ray

    ray = ensure_ray(address, num_cpus=workers)
    # Ray's own retries would hide the retry; ours is counted and shown in the table.
    remote = ray.remote(num_cpus=1, max_retries=0)(task)
    pending: dict[Any, int] = {}

    def submit(i: int) -> None:
        attempts[i] += 1
        pending[remote.remote(runs[i])] = i

    for i in range(len(runs)):
        submit(i)
    if progress:
        progress(0, len(runs), 0, 0)
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        ref = ready[0]
        i = pending.pop(ref)
        try:
            result = ray.get(ref)
        except Exception as exc:  # RayTaskError, WorkerCrashedError, ...
            errors[i].append(_short(exc))
            if attempts[i] <= spec.retries:
                retried += 1
                submit(i)
                continue
            result = None
        finish(i, result)
    return [r for r in rows if r is not None]


def table_text(rows: Sequence[dict[str, Any]]) -> str:
    """The results as CSV: one row per run, columns in order of first appearance."""
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    # The bookkeeping columns go last, whatever the rows added.
    for key in ("attempts", "status", "retried_after"):
        columns.pop(key, None)
        columns[key] = None
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n", restval="")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    return buf.getvalue()


# ------------------------------------------------------------------------ CLI
def _bar_update(bar: Any) -> Callable[[int, int, int, int], None]:
    """A ``run_sweep`` progress callback that moves ``bar`` (a console.progress_bar)."""

    def show(done: int, total: int, retried: int, failed: int) -> None:
        extra = [f"{retried} retried"] * bool(retried) + [f"{failed} failed"] * bool(failed)
        bar.set_postfix_str(", ".join(extra), refresh=False)
        bar.update(done - bar.n)

    return show


def address_problem(address: str, timeout: float = 5.0) -> str | None:
    """Why the Ray cluster at ``address`` (``HOST:PORT`` or ``ray://HOST:PORT``; ``auto`` is
    left to Ray) cannot be reached, or None. Ray itself retries a dead address for minutes."""
    import socket

    if address == "auto":
        return None
    rest = address.removeprefix("ray://")
    host, sep, port = rest.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        return "expected HOST:PORT or ray://HOST:PORT"
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            return None
    except OSError as exc:
        return f"cannot connect ({exc.strerror or exc})"


def cmd_sweep(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``python -m core sweep SPEC``: run the sweep, write its table, print a summary."""
    from core.distributed.cluster import RayMissing
    from core.nodenet.persist import atomic_write_text

    try:
        spec = load_spec(args.spec)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.address and not args.serial:
        problem = address_problem(args.address)
        if problem:
            raise CliError(f"--address {args.address}: {problem}")
    base = Path(args.spec).resolve().parent
    output = Path(args.output) if args.output else base / spec.output
    if not output.resolve().parent.is_dir():
        option = f"--output {args.output}" if args.output else f"{args.spec}: at $.output"
        raise CliError(f"{option}: no such folder {str(output.parent)!r} for the table")
    show = (err.isatty() or args.progress) and not args.quiet
    try:
        with progress_bar(len(expand(spec, base)), "runs", err, show) as bar:
            rows = run_sweep(
                spec,
                base,
                address=args.address,
                workers=args.workers,
                serial=args.serial,
                progress=_bar_update(bar) if show else None,
            )
    except RayMissing as exc:
        raise CliError(str(exc)) from None
    atomic_write_text(output, table_text(rows))
    retried = sum(r["attempts"] > 1 for r in rows)
    failed = sum(r["status"] != "ok" for r in rows)
    out.write(f"{spec.name}: {len(rows)} runs -> {output} ({retried} retried, {failed} failed)\n")
    for agent in spec.agents:
        mine = [r for r in rows if r["agent"] == agent.name and r["status"] == "ok"]
        if mine:
            alive = sum(r["alive"] for r in mine) / len(mine)
            mean = sum(r["steps_survived"] for r in mine) / len(mine)
            out.write(
                f"  {agent.name}: survived {mean:.1f} of {spec.steps} steps on average, "
                f"{alive:.0%} alive at the end\n"
            )
    return 1 if failed else 0


def add_sweep_parser(sub: Any) -> None:
    """Add ``sweep`` to the CLI's subcommands (called by core.cli.build_parser)."""
    s = sub.add_parser("sweep", help="run agents x parameters x seeds; write a CSV table")
    s.add_argument("spec", help="sweep file (.json or .toml); see docs/distributed.md")
    s.add_argument("--address", help="Ray cluster to attach to (default: start Ray locally)")
    s.add_argument(
        "--workers", type=positive_arg, help="local worker processes (default: CPU count)"
    )
    s.add_argument("--output", help="CSV file (default: the spec's output, next to the spec)")
    s.add_argument("--serial", action="store_true", help="run in this process, without Ray")
    s.add_argument("--progress", action="store_true", help="progress bar even when not a tty")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_sweep)


__all__ = [
    "AgentEntry",
    "SweepSpec",
    "SweepSpecError",
    "check_spec",
    "add_sweep_parser",
    "cmd_sweep",
    "expand",
    "load_spec",
    "run_one",
    "run_sweep",
    "table_text",
]
