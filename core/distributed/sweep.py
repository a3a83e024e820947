"""Experiment sweeps: agents × parameter sets × seeds, headless, as Ray tasks (``python -m core
sweep SPEC``). One CSV row per run: survival figures, chosen monitors and retry bookkeeping.

Ray is an optional extra and is imported only when a sweep runs on it; ``--serial`` runs the
same tasks in this process without Ray.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

from core.console import CliError, positive_arg, progress_bar
from core.errors import ProjectError
from core.world.config import WorldConfig

from .spec import (
    AgentEntry,
    SweepSpec,
    SweepSpecError,
    check_spec,
    expand,
    load_spec,
)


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
        net = load_net(agent["net_text"]) if agent["net_text"] else _build_default_net()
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


def _build_default_net() -> Any:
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
    """A failed attempt's reason, ``Type: message``: the same for an error raised in this
    process and for one that crossed from a Ray worker (its cause is unwrapped)."""
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException) and type(exc).__name__.startswith("RayTaskError"):
        exc = cause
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
    have them); ``runtime_env``: added to what ships the project's code to a cluster.

    The spec is checked first (:func:`check_spec`): a bad one raises before anything runs."""
    check_spec(spec, base, native_modules=native_modules)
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
            errors[i].append(_short(exc))
            if attempts[i] <= spec.retries:
                retried += 1
                submit(i)
                continue
            result = None
        finish(i, result)
    return [r for r in rows if r is not None]


class RunError(ProjectError):
    """A run's exception on a worker, as one line (``Type: message``): it always travels
    back to the driver whole, whatever the original exception holds."""

    def __str__(self) -> str:  # already one short line (_short): not cut a second time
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
    from core.distributed.cluster import ClusterUnreachable, RayMissing, check_address
    from core.distributed.options import cluster_options
    from core.nodenet.persist import atomic_write_text

    try:
        spec = load_spec(args.spec, check=False)
        check_spec(spec, Path(args.spec).resolve().parent, args.spec, args.native_modules)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    cluster = cluster_options(args)
    if args.workers is not None and cluster.address:
        raise CliError("--workers sizes a local Ray; a cluster at --address has its own size")
    if cluster.address and not args.serial:
        try:  # before anything runs: Ray itself would retry a dead address for minutes
            check_address(cluster.address)
        except ClusterUnreachable as exc:
            raise CliError(str(exc)) from None
    base = Path(args.spec).resolve().parent
    output = Path(args.output) if args.output else base / spec.output
    if not output.resolve().parent.is_dir():
        option = f"--output {args.output}" if args.output else f"{args.spec}: at $.output"
        raise CliError(f"{option}: no such folder {str(output.parent)!r} for the table")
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
    s.add_argument(
        "--workers", type=positive_arg, help="local worker processes (default: CPU count)"
    )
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
