"""Experiment sweeps: agents × parameter sets × seeds, headless, as Ray tasks (``python -m core
sweep SPEC``). One CSV row per run: survival figures, chosen monitors and retry bookkeeping.

Ray is an optional extra and is imported only when a sweep runs on it; ``--serial`` runs the
same tasks in this process without Ray.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

from core.console import CliError, positive_arg, progress_bar
from core.world.config import WorldConfig

from .spec import (
    AgentEntry,
    SweepSpec,
    SweepSpecError,
    _default_agent_net,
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
