"""Command-line interface for running and inspecting saved nets headless (for CI)."""

from __future__ import annotations

import argparse
import collections
import csv
import json
import math
import re
import sys
from pathlib import Path
from typing import TextIO

import numpy as np

from .console import CliError, OneLineParser, count_arg, progress_bar, seed_arg
from .distributed.sweep import add_sweep_parser
from .errors import ProjectError, one_line
from .files import atomic_write_text
from .inputs import parse_assignments, read_schedule, unread
from .nodenet import NodenetError
from .nodenet.monitors import Monitors, parse_monitor
from .nodenet.native import NativeModules
from .nodenet.net import Nodenet
from .nodenet.persist import MonitorModel, load_net_file, parse_net_text, schema_text


def _monitor(net: Nodenet, spec: str) -> MonitorModel:
    try:
        return parse_monitor(net, spec)
    except NodenetError as exc:  # "monitor 'SPEC': ..." -> "--monitor 'SPEC': ..."
        raise CliError(f"--{exc}") from None


def _json_value(v: float) -> float | None:
    return None if math.isnan(v) else v  # NaN is not JSON: a monitor whose target is gone


def cmd_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``run NET --steps N``: step a saved net, print the monitors' last values, write a trace."""
    fmt = "csv"
    if args.trace:
        suffix = Path(args.trace).suffix
        if suffix not in (".csv", ".jsonl"):
            raise CliError(f"--trace {args.trace}: the file name must end in .csv or .jsonl")
        fmt = suffix[1:]
    natives = NativeModules(args.native_modules)
    report = natives.load()
    for path, tb in report.errors.items():
        err.write(f"warning: native module {path} failed to load: {tb.strip().splitlines()[-1]}\n")
    net, saved_monitors = load_net_file(args.net, prepare=natives.install)
    if args.seed is not None:
        net.seed = args.seed
        net.rng = np.random.default_rng(args.seed)
    monitors = Monitors(allow_python=True)
    for m in saved_monitors:
        monitors.add(net, m)
    for spec in args.monitor:
        monitors.add(net, _monitor(net, spec))
    # Every input is checked before the first value is written or the trace is opened.
    inputs = [parse_assignments(net, args.set)]
    if args.set_file:
        inputs.append(read_schedule(net, args.set_file))
    for warning in unread(net, inputs):
        err.write(f"warning: {warning}\n")
    trace_fh = None
    writer = None
    items = list(monitors)
    if args.trace:
        try:
            trace_fh = Path(args.trace).open("w", encoding="utf-8", newline="")  # noqa: SIM115
        except OSError as exc:
            raise CliError(f"--trace {args.trace}: cannot write ({exc.strerror or exc})") from None
        if fmt == "csv":
            writer = csv.writer(trace_fh, lineterminator="\n")
            writer.writerow(["step", *(m.name for m in items)])
    show = err.isatty() and not args.quiet
    try:
        with progress_bar(args.steps, "steps", err, show) as bar:
            for _ in range(args.steps):
                for schedule in inputs:
                    schedule.apply(net)
                net.step()
                monitors.record(net)
                if trace_fh is not None:
                    values = [m.values[-1] for m in items]
                    if writer is not None:
                        writer.writerow([net.step_count, *(repr(v) for v in values)])
                    else:
                        row = {
                            "step": net.step_count,
                            **{m.name: _json_value(v) for m, v in zip(items, values, strict=True)},
                        }
                        trace_fh.write(json.dumps(row) + "\n")
                bar.update()
    finally:
        if trace_fh is not None:
            trace_fh.close()
    out.write(f"ran {args.steps} steps of {net.name!r}: now at step {net.step_count}\n")
    for m in items:
        last = m.values[-1] if m.values else float("nan")
        out.write(f"{m.name}: {last:.6g}\n")
    if net.native_errors:
        err.write(f"{len(net.native_errors)} native-module errors; last: {net.native_errors[-1]}\n")
    return 0


_WORLD_FILE = re.compile(r'"format"\s*:\s*"micropsi-world"')


def cmd_validate(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``validate FILE``: a net file, or a world file (``"format": "micropsi-world"``) with
    the nets of its agents, loads (exit 0) or the first problem is named (exit 2)."""
    natives = NativeModules(args.native_modules)
    natives.load()
    try:
        head = Path(args.file).read_text(encoding="utf-8", errors="replace")[:4096]
    except (OSError, ValueError):
        head = ""  # the net loader names the problem
    if _WORLD_FILE.search(head):
        from .agents.simulation import Simulation
        from .world import WorldError

        try:
            sim = Simulation.load(args.file, prepare=natives.install)
        except WorldError as exc:
            raise CliError(str(exc)) from None
        w = sim.world
        out.write(
            f"{args.file}: valid world ({len(w.agents)} agents, {len(sim.members)} with nets, "
            f"{len(w.objects)} objects)\n"
        )
        return 0
    net, _ = load_net_file(args.file, prepare=natives.install)
    out.write(f"{args.file}: valid ({net.node_count} nodes, {net.link_count} links)\n")
    return 0


def cmd_schema(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    out.write(schema_text())
    return 0


def cmd_info(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    natives = NativeModules(args.native_modules)
    natives.load()
    net, monitors = load_net_file(args.net, prepare=natives.install)
    counts = collections.Counter(net.node(u).type for u in net.nodes())
    kind = "" if net.dtype == "float64" else f" ({net.dtype})"
    out.write(f"net {net.name!r}: {net.node_count} nodes, {net.link_count} links{kind}\n")
    out.write("nodes by type:\n")
    for t, n in sorted(counts.items()):
        out.write(f"  {t}: {n}\n")
    out.write("node spaces:\n")

    def walk(ns: str, depth: int) -> None:
        info = net.nodespace(ns)
        acts = net.activators(ns)
        extra = f" activators {acts}" if acts else ""
        out.write(f"  {'  ' * depth}{info.name} ({ns}): {len(net.nodes(ns))} nodes{extra}\n")
        for child in net.nodespaces(ns):
            walk(child, depth + 1)

    walk(net.root, 0)
    if monitors:
        out.write(f"monitors: {len(monitors)}\n")
    return 0


def cmd_layout(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``layout FILE...``: lay out every node space of each net file in place (only positions
    change). Every file is loaded first, so a bad one stops the command before any is written."""
    from .nodenet.layout import relaid_out_text

    natives = NativeModules(args.native_modules)
    natives.load()
    laid_out = [(f, *relaid_out_text(f, natives.install)) for f in args.files]
    for f, text, count in laid_out:
        atomic_write_text(f, text)
        out.write(f"{f}: {count} positions\n")
    return 0


def build_parser(prog: str = "python -m core") -> argparse.ArgumentParser:
    """The CLI's argument parser (``prog`` is the name shown in usage lines)."""
    p = OneLineParser(prog=prog, description="Run and inspect MicroPsi node nets headless.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    r = sub.add_parser("run", help="step a saved net")
    r.add_argument("net")
    r.add_argument("--steps", type=count_arg, required=True, help="net steps to run (>= 0)")
    r.add_argument("--seed", type=seed_arg, help="reseed the net's generator (0 .. 2**63-1)")
    r.add_argument("--monitor", action="append", default=[], metavar="SPEC")
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="[SPACE/]NAME=VALUE",
        help="a DataSource value before the first step (repeatable); SPACE: a node space "
        "with its own DataSources",
    )
    r.add_argument(
        "--set-file",
        metavar="FILE",
        help="DataSource values per step, .csv (header of [SPACE/]NAME, optional step column) "
        "or .jsonl; after the last row the values stay",
    )
    r.add_argument("--trace", metavar="FILE", help="per-step monitor values, .csv or .jsonl")
    r.add_argument("--native-modules", default="native_modules")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    v = sub.add_parser("validate", help="check a net file or a world file (with its nets)")
    v.add_argument("file")
    v.add_argument("--native-modules", default="native_modules")
    sub.add_parser("schema", help="print the JSON Schema of the net format")
    i = sub.add_parser("info", help="counts by node type, node spaces")
    i.add_argument("net")
    i.add_argument("--native-modules", default="native_modules")
    lay = sub.add_parser(
        "layout", help="lay out net files in place (layered by link type; only positions change)"
    )
    lay.add_argument("files", nargs="+", metavar="FILE")
    lay.add_argument("--native-modules", default="native_modules")
    add_sweep_parser(sub)
    from .agents.cli import add_world_parser  # python -m core world run ...

    add_world_parser(sub)
    return p


COMMANDS = {
    "run": cmd_run,
    "validate": cmd_validate,
    "schema": cmd_schema,
    "info": cmd_info,
    "layout": cmd_layout,
}


def main(
    argv: list[str] | None = None,
    out: TextIO = sys.stdout,
    err: TextIO = sys.stderr,
    prog: str = "python -m core",
) -> int:
    """Entry point; returns the exit status (0 ok, 2 bad input)."""
    try:
        args = build_parser(prog).parse_args(argv)
        fn = COMMANDS.get(args.command) or getattr(args, "func", None)
        return fn(args, out, err)
    except (CliError, NodenetError, ProjectError) as exc:
        err.write(f"error: {exc}\n")
        return 2
    except OSError as exc:  # a file the command reads or writes
        where = f"{exc.filename}: " if exc.filename else ""
        err.write(f"error: {one_line(where + (exc.strerror or str(exc)))}\n")
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except KeyboardInterrupt:
        err.write("interrupted\n")
        return 130


def console_main() -> int:
    """The ``micropsi`` console script (the same CLI as ``python -m core``)."""
    return main(prog="micropsi")


__all__ = ["CliError", "console_main", "main", "parse_monitor", "parse_net_text"]
