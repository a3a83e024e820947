"""``python -m core world run WORLD --ticks N --ray [--address A]``: a world file's agents in
lock-step on Ray (``DistributedLockstep``), with the trace, the save and the summary of the
in-process run (the same trajectories, bit for bit), and the run's failures and restarts.

core/agents/cli.py hands over here after it has opened the world (``Simulation.load``), so
bad files and options get the same one-line errors either way.
"""

from __future__ import annotations

import argparse
from typing import Any, TextIO

from core.console import CliError, progress_bar

from .cluster import ClusterUnreachable, RayMissing
from .options import cluster_options
from .ship import NativeBundle
from .specs import RunFailed, agent_specs


def _rows(report: dict[str, Any], names: dict[int, str]) -> list[dict[str, Any]]:
    """A report's bodies as ``core.agents.cli.trace_rows`` gives them in process."""
    rows = []
    for aid, (x, y, heading, food, water, integrity, alive) in report["bodies"].items():
        rows.append(
            {
                "tick": report["tick"],
                "agent": int(aid),
                "name": names[int(aid)],
                "x": float(x),
                "y": float(y),
                "heading": float(heading),
                "alive": bool(alive),
                "food": float(food),
                "water": float(water),
                "integrity": float(integrity),
            }
        )
    return rows


def run_on_ray(sim: Any, args: argparse.Namespace, out: TextIO, err: TextIO, trace: Any) -> int:
    """Run ``sim`` (a loaded ``core.agents.Simulation``: its world and minds travel as one
    text) ``args.ticks`` ticks on Ray; ``trace`` is the in-process command's trace writer
    (or None). Writes the save and the summary; exit status 0."""
    from core.files import atomic_write_text

    from .lockstep import DistributedLockstep

    cluster = cluster_options(args)
    if args.groups is not None and args.groups < 0:
        raise CliError("--groups must be >= 0")
    if args.checkpoint_every < 1:
        raise CliError("--checkpoint-every must be >= 1")
    bundle = NativeBundle.read(args.native_modules)
    text = sim.dumps()
    specs = agent_specs(text, bundle)
    names = {int(a): n for a, n in zip(sim.world.agents.ids, sim.world.agents.names, strict=True)}
    kinds = {s.agent_id: s.kind for s in specs}
    show = err.isatty() and not args.quiet
    try:
        from .cluster import ensure_ray

        ensure_ray(cluster.address, runtime_env=cluster.runtime_env)
        run = DistributedLockstep(
            text,
            specs,
            groups=args.groups,
            resources=cluster.resources,
            snapshot_every=args.checkpoint_every,
        )
    except (RayMissing, ClusterUnreachable) as exc:
        raise CliError(str(exc)) from None
    last = None
    with run, progress_bar(args.ticks, "ticks", err, show) as bar:
        if trace is not None:
            trace.write(_rows(run.report(full=False), names))
        done = 0
        try:
            while done < args.ticks:
                step = min(run.window * 4, args.ticks - done)
                reports = run.tick(step)
                if trace is not None:
                    for r in reports:
                        trace.write(_rows(r, names))
                done += step
                bar.update(step)
                last = reports[-1] if reports else last
        except RunFailed as exc:
            raise CliError(str(exc)) from None
        if last is None:
            last = run.report(full=False)
        if args.save:
            try:
                atomic_write_text(args.save, run.take_checkpoint().text())
            except OSError as exc:
                raise CliError(
                    f"--save {args.save}: cannot write ({exc.strerror or exc})"
                ) from None
        report = run.run_report()
        failures = list(run.failures)
    where = cluster.address or "a local Ray"
    out.write(
        f"ran {args.ticks} ticks of {sim.world.name!r} on Ray ({where}): now at tick "
        f"{last['tick']}\n"
    )
    for row in _rows(last, names):
        kind = kinds.get(row["agent"], "no net")
        state = "alive" if row["alive"] else "dead"
        out.write(
            f"agent {row['agent']} {row['name']} ({kind}): {state} at "
            f"({row['x']:.2f}, {row['y']:.2f}), food {row['food']:.3f} water {row['water']:.3f} "
            f"integrity {row['integrity']:.3f}\n"
        )
    for f in failures:
        out.write(f"failure: {f.line()}\n")
    if failures:
        restarts = ", ".join(f"{k} {v}" for k, v in sorted(report["restarts"].items()))
        out.write(f"restarts: {restarts or 'none'}; down: {report['down'] or 'none'}\n")
    return 0


def add_ray_options(p: argparse.ArgumentParser) -> None:
    """``world run``'s Ray options (registered by core/agents/cli.py)."""
    from .options import add_cluster_options

    p.add_argument("--ray", action="store_true", help="run on Ray (a local one without --address)")
    add_cluster_options(p)
    p.add_argument(
        "--groups",
        type=int,
        help="actors hosting the minds (default: one per CPU; 0: all in the world's actor)",
    )
    p.add_argument(
        "--checkpoint-every",
        type=int,
        default=50,
        metavar="TICKS",
        help="ticks between the checkpoints a failed run resumes from (default 50)",
    )
