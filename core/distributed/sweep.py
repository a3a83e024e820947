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
import json
import math
import tomllib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal, TextIO

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from core.console import CliError, progress_bar
from core.files import json_path
from core.world.config import WorldConfig

Scalar = bool | int | float | str
ADAPTER_PARAMETERS = ("adapter.threshold", "adapter.net_steps")


class AgentEntry(BaseModel):
    """One kind of agent in a sweep."""

    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1)
    kind: Literal["motivated", "net", "random"] = Field(
        "motivated",
        description="motivated: core.agents.Agent on the net; net: a saved net driven through "
        "the WorldAdapter in lock-step; random: the random-action baseline",
    )
    net: str | None = Field(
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

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    name: str = "sweep"
    agents: list[AgentEntry] = Field(min_length=1)
    world: str | None = Field(None, description="world file; default: the shipped island")
    parameters: dict[str, list[Scalar]] = Field(
        default_factory=dict,
        description="grid: 'world.<WorldConfig field>', 'adapter.threshold', 'adapter.net_steps'",
    )
    seeds: list[int] = Field(min_length=1, description="world seeds (placement, agent rng)")
    steps: int = Field(gt=0)
    monitors: list[str] = Field(
        default_factory=list,
        description="a DataSource name (body.food) or a net monitor (gate:NODE[:GATE], ...)",
    )
    retries: int = Field(1, ge=0, description="attempts after a failed one, per run")
    native_modules: str | None = Field(
        None, description="folder of native-module files the nets use, relative to the spec file"
    )
    output: str = Field("sweep.csv", description="CSV file, relative to the spec file")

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
                for v in values:  # validated now, not in the middle of the sweep
                    WorldConfig(**{key[6:]: v})
            elif key not in ADAPTER_PARAMETERS:
                raise ValueError(
                    f"unknown parameter {key!r} (use world.<WorldConfig field> or one of "
                    f"{', '.join(ADAPTER_PARAMETERS)})"
                )
        return grid


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep file; ValueError names the file and the first problem."""
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text) if p.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(
            f"{p}: not valid {'TOML' if p.suffix == '.toml' else 'JSON'}: {exc}"
        ) from None
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        e = exc.errors()[0]
        where = json_path(e["loc"])
        raise ValueError(f"{p}: {where}: {e['msg']}") from None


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

    at = "--native-modules" if native_modules else "$.native_modules"
    folder = native_modules or (base / spec.native_modules if spec.native_modules else None)
    if folder is not None and not Path(folder).is_dir():
        raise ValueError(f"{at}: no such folder {str(folder)!r}")
    try:
        bundle = NativeBundle.read(folder)
        registry = bundle.registry() if bundle is not None else None
    except (OSError, ValueError) as exc:  # unreadable, or a module that does not load
        raise ValueError(f"{at}: {exc}") from None
    natives = None if bundle is None else {"folder": Path(folder).name, "files": bundle.files}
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
    from core.nodenet.persist import loads_net
    from core.world import Lockstep, WorldAdapter, default_world
    from core.world.persistence import parse_world_text, world_from_model

    from .ship import NativeBundle, registry_of

    agent, params, seed, steps = run["agent"], run["params"], run["seed"], run["steps"]
    natives = run.get("native_modules")
    registry = registry_of(NativeBundle(tuple(map(tuple, natives["files"]))) if natives else None)

    def load_net(text: str) -> Any:
        return loads_net(text, agent["net"] or "default agent net", registry=registry)[0]

    if run["world"]:
        name = run["world"]["name"]
        world = world_from_model(parse_world_text(run["world"]["text"], name), name)
    else:
        world = default_world()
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
        net = load_net(agent["net_text"]) if agent["net_text"] else _default_agent_net()
        aid = place_agent(world, seed)
        body = Agent(net, world, aid, seed=seed)
        tick = body.tick
    else:
        net = load_net(agent["net_text"])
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
    """The default agent net built afresh: what a run gets when the driver had no
    saved_nets/agent_default.json to send (an installed package); ``build_agent_net()`` is
    what wrote that file, so it is the same net."""
    from core.agents.build import build_agent_net

    return build_agent_net()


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
    if isinstance(exc, RunError):  # already "Type: message", from a worker
        return str(exc)[:300]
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
    resources: dict[str, float] | None = None,
    runtime_env: dict[str, Any] | None = None,
    native_modules: str | Path | None = None,
) -> list[dict[str, Any]]:
    """Run every run of ``spec`` (Ray tasks, or in this process with ``serial``) and return
    the rows in run order. A failed attempt (an exception, or the worker process dying) is
    retried up to ``spec.retries`` times; ``attempts`` and ``retried_after`` say so.
    ``resources``: custom Ray resources each task asks for (pins tasks to the nodes that
    have them); ``runtime_env``: added to what ships the project's code to a cluster."""
    runs = expand(spec, base, native_modules)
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

    ray = ensure_ray(address, num_cpus=workers, runtime_env=runtime_env)
    # Ray's own retries would hide the retry; ours is counted and shown in the table.
    remote = ray.remote(num_cpus=1, max_retries=0, resources=dict(resources or {}) or None)(
        _ray_task
    )
    slim, contents = _share(runs)
    shared = ray.put(contents)  # every file once in the object store, not once per task
    pending: dict[Any, int] = {}

    def submit(i: int) -> None:
        attempts[i] += 1
        pending[remote.remote(task, slim[i], shared)] = i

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
            errors[i].append(_short(getattr(exc, "cause", None) or exc))
            if attempts[i] <= spec.retries:
                retried += 1
                submit(i)
                continue
            result = None
        finish(i, result)
    return [r for r in rows if r is not None]


class RunError(Exception):
    """A run's exception on a worker, as one line (``Type: message``): it always travels
    back to the driver whole, whatever the original exception holds."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


_SHARED = ("agent", "net_text"), ("world", "text"), ("native_modules", "files")


def _share(runs: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Runs whose file contents are replaced by keys into one dict of contents."""
    from .ship import digest_text

    contents: dict[str, Any] = {}
    slim = []
    for run in runs:
        run = dict(run)
        for part, key in _SHARED:
            if run.get(part) and run[part].get(key) is not None:
                value = run[part][key]
                digest = digest_text(json.dumps(value))
                contents[digest] = value
                run[part] = {**run[part], key: {"shared": digest}}
        slim.append(run)
    return slim, contents


def _unshare(run: dict[str, Any], contents: dict[str, Any]) -> dict[str, Any]:
    run = dict(run)
    for part, key in _SHARED:
        value = (run.get(part) or {}).get(key)
        if isinstance(value, dict) and "shared" in value:
            run[part] = {**run[part], key: contents[value["shared"]]}
    return run


def _ray_task(
    task: Callable[[dict[str, Any]], dict[str, Any]],
    run: dict[str, Any],
    contents: dict[str, Any],
) -> dict[str, Any]:
    """A sweep task on a worker: the run with its files put back, its error as one line."""
    try:
        return task(_unshare(run, contents))
    except Exception as exc:
        raise RunError(_short(exc)) from None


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


def cmd_sweep(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``python -m core sweep SPEC``: run the sweep, write its table, print a summary."""
    from core.distributed.cluster import ClusterUnreachable, RayMissing
    from core.distributed.options import cluster_options
    from core.nodenet.persist import atomic_write_text

    try:
        spec = load_spec(args.spec)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    if args.workers is not None and args.workers < 1:
        raise CliError("--workers must be >= 1")
    cluster = cluster_options(args)
    if args.workers is not None and cluster.address:
        raise CliError("--workers sizes a local Ray; a cluster at --address has its own size")
    base = Path(args.spec).resolve().parent
    output = Path(args.output) if args.output else base / spec.output
    show = (err.isatty() or args.progress) and not args.quiet
    try:
        count = len(expand(spec, base, args.native_modules))
    except ValueError as exc:
        raise CliError(f"{args.spec}: {exc}") from None
    try:
        with progress_bar(count, "runs", err, show) as bar:
            rows = run_sweep(
                spec,
                base,
                address=cluster.address,
                workers=args.workers,
                serial=args.serial,
                progress=_bar_update(bar) if show else None,
                resources=cluster.resources,
                runtime_env=cluster.runtime_env,
                native_modules=args.native_modules,
            )
    except (RayMissing, ClusterUnreachable) as exc:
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
    from core.distributed.options import add_cluster_options

    s = sub.add_parser("sweep", help="run agents x parameters x seeds; write a CSV table")
    s.add_argument("spec", help="sweep file (.json or .toml); see docs/distributed.md")
    add_cluster_options(s)
    s.add_argument("--workers", type=int, help="local worker processes (default: CPU count)")
    s.add_argument("--output", help="CSV file (default: the spec's output, next to the spec)")
    s.add_argument(
        "--native-modules", metavar="DIR", help="native-module folder (default: the spec's)"
    )
    s.add_argument("--serial", action="store_true", help="run in this process, without Ray")
    s.add_argument("--progress", action="store_true", help="progress bar even when not a tty")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_sweep)


__all__ = [
    "AgentEntry",
    "SweepSpec",
    "add_sweep_parser",
    "cmd_sweep",
    "expand",
    "load_spec",
    "run_one",
    "run_sweep",
    "table_text",
]
