"""Command-line interface for running and inspecting saved nets headless (for CI)."""

from __future__ import annotations

import argparse
import collections
import csv
import json
import sys
from pathlib import Path
from typing import TextIO

from .nodenet import NodenetError
from .nodenet.monitors import Monitors
from .nodenet.native import NativeModules
from .nodenet.net import Nodenet
from .nodenet.persist import MonitorModel, load_net_file, parse_net_text, schema_text


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise CliError(message)


def parse_monitor(net: Nodenet, spec: str) -> MonitorModel:
    """``gate:NODE[:GATE]``, ``slot:NODE[:SLOT]``, ``link:SRC:GATE:DST:SLOT``,
    ``activator:NODESPACE:GATETYPE`` or ``datasource:NAME``; NODE is a uid or a unique name."""
    parts = spec.split(":")
    kind = parts[0]

    def node(ref: str) -> str:
        if net.has_node(ref):
            return ref
        found = net.find_nodes(ref)
        if len(found) == 1:
            return found[0]
        if not found:
            raise CliError(f"--monitor {spec!r}: no node with uid or name {ref!r}")
        raise CliError(f"--monitor {spec!r}: name {ref!r} is not unique; use a uid")

    if kind in ("gate", "slot") and len(parts) in (2, 3):
        which = parts[2] if len(parts) == 3 else "gen"
        if kind == "gate":
            return MonitorModel(kind="gate", node=node(parts[1]), gate=which)
        return MonitorModel(kind="slot", node=node(parts[1]), slot=which)
    if kind == "link" and len(parts) == 5:
        return MonitorModel(
            kind="link", node=node(parts[1]), gate=parts[2], target=node(parts[3]), slot=parts[4]
        )
    if kind == "activator" and len(parts) == 3:
        return MonitorModel(kind="activator", nodespace=parts[1], gate_type=parts[2])
    if kind == "datasource" and len(parts) == 2:
        return MonitorModel(kind="datasource", datasource=parts[1])
    raise CliError(
        f"--monitor {spec!r}: expected gate:NODE[:GATE], slot:NODE[:SLOT], "
        "link:SRC:GATE:DST:SLOT, activator:NODESPACE:TYPE or datasource:NAME"
    )


def _progress(out: TextIO, done: int, total: int) -> None:
    width = 30
    filled = width * done // max(total, 1)
    out.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} steps")
    out.flush()


def cmd_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    if args.steps < 0:
        raise CliError("--steps must be >= 0")
    natives = NativeModules(args.native_modules)
    report = natives.load()
    for path, tb in report.errors.items():
        err.write(f"warning: native module {path} failed to load: {tb.strip().splitlines()[-1]}\n")
    net, saved_monitors = load_net_file(args.net, prepare=natives.install)
    if args.seed is not None:
        net.seed = args.seed
        net.rng = __import__("numpy").random.default_rng(args.seed)
    monitors = Monitors(allow_python=True)
    for m in saved_monitors:
        monitors.add(net, m)
    for spec in args.monitor:
        monitors.add(net, parse_monitor(net, spec))
    trace_fh = None
    writer = None
    items = list(monitors)
    if args.trace:
        trace_path = Path(args.trace)
        fmt = "jsonl" if trace_path.suffix == ".jsonl" else "csv"
        trace_fh = trace_path.open("w", encoding="utf-8", newline="")
        if fmt == "csv":
            writer = csv.writer(trace_fh, lineterminator="\n")
            writer.writerow(["step", *(m.name for m in items)])
    show = err.isatty() and not args.quiet
    try:
        for k in range(args.steps):
            net.step()
            monitors.record(net)
            if trace_fh is not None:
                values = [m.values[-1] for m in items]
                if writer is not None:
                    writer.writerow([net.step_count, *(repr(v) for v in values)])
                else:
                    row = {
                        "step": net.step_count,
                        **{m.name: v for m, v in zip(items, values, strict=True)},
                    }
                    trace_fh.write(json.dumps(row) + "\n")
            if show and (k % 100 == 0 or k == args.steps - 1):
                _progress(err, k + 1, args.steps)
    finally:
        if trace_fh is not None:
            trace_fh.close()
        if show:
            err.write("\n")
    out.write(f"ran {args.steps} steps of {net.name!r}: now at step {net.step_count}\n")
    for m in items:
        last = m.values[-1] if m.values else float("nan")
        out.write(f"{m.name}: {last:.6g}\n")
    if net.native_errors:
        err.write(f"{len(net.native_errors)} native-module errors; last: {net.native_errors[-1]}\n")
    return 0


def cmd_validate(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    natives = NativeModules(args.native_modules)
    natives.load()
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
    out.write(f"net {net.name!r}: {net.node_count} nodes, {net.link_count} links\n")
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


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m core", description="Run and inspect MicroPsi node nets headless.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="step a saved net")
    r.add_argument("net")
    r.add_argument("--steps", type=int, required=True)
    r.add_argument("--seed", type=int)
    r.add_argument("--monitor", action="append", default=[], metavar="SPEC")
    r.add_argument("--trace", metavar="FILE", help="per-step monitor values, .csv or .jsonl")
    r.add_argument("--native-modules", default="native_modules")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    v = sub.add_parser("validate", help="check a net file")
    v.add_argument("file")
    v.add_argument("--native-modules", default="native_modules")
    sub.add_parser("schema", help="print the JSON Schema of the net format")
    i = sub.add_parser("info", help="counts by node type, node spaces")
    i.add_argument("net")
    i.add_argument("--native-modules", default="native_modules")
    try:
        from .sweep import add_sweep_parser  # optional: experiment sweeps
    except ImportError:
        pass
    else:
        add_sweep_parser(sub)
    return p


COMMANDS = {"run": cmd_run, "validate": cmd_validate, "schema": cmd_schema, "info": cmd_info}


def main(argv: list[str] | None = None, out: TextIO = sys.stdout, err: TextIO = sys.stderr) -> int:
    """Entry point; returns the exit status (0 ok, 2 bad input)."""
    try:
        args = build_parser().parse_args(argv)
        fn = COMMANDS.get(args.command) or getattr(args, "func", None)
        return fn(args, out, err)
    except (CliError, NodenetError, OSError) as exc:
        err.write(f"error: {exc}\n")
        return 2
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    except KeyboardInterrupt:
        err.write("interrupted\n")
        return 130


__all__ = ["main", "parse_monitor", "parse_net_text"]
