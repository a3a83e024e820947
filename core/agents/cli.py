"""``python -m core world run WORLD.json --ticks N [--seed S] [--trace FILE] [--save FILE]``:
run a world with the agents and nets its file names, in lock-step, headless.

Registered from core/cli.py (``add_world_parser``). Bad input gives one ``error:`` line and exit
status 2 there, and nothing is written.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path
from typing import Any, TextIO

from core.console import CliError, count_arg, progress_bar, seed_arg
from core.nodenet.native import NativeModules
from core.world import WorldError

from .simulation import Simulation

FIELDS = ("tick", "agent", "name", "x", "y", "heading", "alive", "food", "water", "integrity")


def trace_rows(sim: Simulation) -> list[dict[str, Any]]:
    """One row per agent for the world's current tick (the columns of ``FIELDS``)."""
    w = sim.world
    with w.lock:
        ag = w.agents
        return [
            {
                "tick": w.tick,
                "agent": int(ag.ids[r]),
                "name": ag.names[r],
                "x": float(ag.pos[r, 0]),
                "y": float(ag.pos[r, 1]),
                "heading": float(ag.heading[r]),
                "alive": bool(ag.alive[r]),
                "food": float(ag.levels[r, 0]),
                "water": float(ag.levels[r, 1]),
                "integrity": float(ag.levels[r, 2]),
            }
            for r in range(len(ag))
        ]


class _Trace:
    """Writes trace rows as CSV (floats as repr: exact) or JSON lines."""

    def __init__(self, fh: TextIO, fmt: str) -> None:
        self.fh = fh
        self.csv = csv.writer(fh, lineterminator="\n") if fmt == "csv" else None
        if self.csv is not None:
            self.csv.writerow(FIELDS)

    def write(self, rows: list[dict[str, Any]]) -> None:
        for row in rows:
            if self.csv is not None:
                self.csv.writerow(
                    [
                        repr(v) if isinstance(v, float) else int(v) if isinstance(v, bool) else v
                        for v in row.values()
                    ]
                )
            else:
                self.fh.write(json.dumps(row) + "\n")


def cmd_world_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``world run WORLD --ticks N``: run the world's agents, write a trace, print their state."""
    fmt = None
    if args.trace:
        suffix = Path(args.trace).suffix
        if suffix not in (".csv", ".jsonl"):
            raise CliError(f"--trace {args.trace}: the file name must end in .csv or .jsonl")
        fmt = suffix[1:]
    if args.save and not Path(args.save).resolve().parent.is_dir():
        raise CliError(f"--save {args.save}: no such folder {str(Path(args.save).parent)!r}")
    natives = NativeModules(args.native_modules)
    report = natives.load()
    for path, tb in report.errors.items():
        err.write(f"warning: native module {path} failed to load: {tb.strip().splitlines()[-1]}\n")
    try:
        sim = Simulation.load(args.world, prepare=natives.install)
        if args.seed is not None:
            sim.reset(args.seed)
    except WorldError as exc:
        raise CliError(str(exc)) from None
    fh = None
    if args.trace:
        try:
            fh = open(args.trace, "w", encoding="utf-8", newline="")  # noqa: SIM115
        except OSError as exc:
            raise CliError(f"--trace {args.trace}: cannot write ({exc.strerror or exc})") from None
    trace = _Trace(fh, fmt or "csv") if fh is not None else None
    if getattr(args, "ray", False) or getattr(args, "address", None):
        from core.distributed.run import run_on_ray  # the same run on Ray (docs/distributed.md)

        try:
            return run_on_ray(sim, args, out, err, trace)
        finally:
            if fh is not None:
                fh.close()
    show = err.isatty() and not args.quiet
    bar = progress_bar(args.ticks, "ticks", err, show)
    try:
        if trace is not None:
            trace.write(trace_rows(sim))
        for _ in range(args.ticks):
            sim.tick()
            if trace is not None:
                trace.write(trace_rows(sim))
            bar.update(1)
    finally:
        bar.close()
        if fh is not None:
            fh.close()
    if args.save:
        try:
            sim.save(args.save)
        except OSError as exc:
            raise CliError(f"--save {args.save}: cannot write ({exc.strerror or exc})") from None
    w = sim.world
    out.write(f"ran {args.ticks} ticks of {w.name!r}: now at tick {w.tick}\n")
    for row in trace_rows(sim):
        m = sim.members.get(row["agent"])
        kind = "no net" if m is None else m.mind.kind
        state = "alive" if row["alive"] else "dead"
        out.write(
            f"agent {row['agent']} {row['name']} ({kind}): {state} at "
            f"({row['x']:.2f}, {row['y']:.2f}), food {row['food']:.3f} water {row['water']:.3f} "
            f"integrity {row['integrity']:.3f}\n"
        )
    return 0


def add_world_parser(sub: Any) -> None:
    """Add ``world run`` to the subcommands of ``python -m core``."""
    w = sub.add_parser("world", help="run worlds with their agents headless")
    wsub = w.add_subparsers(dest="world_command", required=True, parser_class=type(w))
    r = wsub.add_parser("run", help="run a world file's agents in lock-step")
    r.add_argument("world", help="a world file (e.g. saved_worlds/island.json)")
    r.add_argument("--ticks", type=count_arg, required=True, help="world ticks to run (>= 0)")
    r.add_argument(
        "--seed", type=seed_arg, help="seed the world and every agent's generators (0..2**63-1)"
    )
    r.add_argument("--trace", metavar="FILE", help="per tick and agent: .csv or .jsonl")
    r.add_argument("--save", metavar="FILE", help="save the world (agents included) at the end")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--native-modules", default="native_modules", help="native-module folder")
    from core.distributed.run import add_ray_options  # imports no Ray

    add_ray_options(r)
    r.set_defaults(func=cmd_world_run)
