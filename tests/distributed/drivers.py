"""Driver programs the multi-node tests start in their own process (one Ray connection each):
``python -m tests.distributed.drivers sweep|lockstep ARGS``. Each joins the cluster at its
address, submits its work pinned to the nodes with the ``node2`` resource, moves the project
folder away once the work is submitted, and writes what came back as JSON."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path
from typing import Any


def where(row: dict[str, Any]) -> dict[str, Any]:
    """A sweep row with the node that ran it and the file its ``core`` package came from."""
    import ray

    import core

    return {**row, "node": ray.get_runtime_context().get_node_id(), "code": core.__file__}


def tagged(run: dict[str, Any]) -> dict[str, Any]:
    from core.distributed.sweep import run_one

    return where(run_one(run))


def sweep(spec_path: str, address: str, moved: str, out: str) -> None:
    from core.distributed.cluster import ensure_ray
    from core.distributed.sweep import load_spec, run_sweep, table_text

    spec_file = Path(spec_path)
    project = spec_file.parent
    spec = load_spec(spec_file)
    ray = ensure_ray(address)
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    done: list[bool] = []

    def progress(n: int, total: int, retried: int, failed: int) -> None:
        if not done:  # called first when every task has been submitted
            shutil.move(str(project), moved)
            done.append(True)

    rows = run_sweep(spec, project, resources={"node2": 1}, progress=progress, task=tagged)
    nodes = sorted({r.pop("node") for r in rows})
    code = sorted({r.pop("code") for r in rows})
    result = {"table": table_text(rows), "nodes": nodes, "code": code, "moved": bool(done)}
    Path(out).write_text(json.dumps(result))


def lockstep(world_path: str, address: str, moved: str, ticks: str, out: str) -> None:
    from core.agents.simulation import Simulation
    from core.distributed.cluster import ensure_ray
    from core.distributed.ship import NativeBundle
    from core.distributed.sim import DistributedLockstep, agent_specs
    from core.nodenet.native import NativeModules

    project = Path(world_path).parents[1]
    natives = NativeModules(project / "native_modules")
    natives.load()
    text = Simulation.load(world_path, prepare=natives.install).dumps()
    specs = agent_specs(text, NativeBundle.read(project / "native_modules"))
    ensure_ray(address)
    with DistributedLockstep(
        text, specs, resources={"node2": 0.5}, groups=2, snapshot_every=10
    ) as run:
        shutil.move(str(project), moved)
        reports = run.tick(int(ticks))
        result = {
            "bodies": [{str(a): list(b) for a, b in r["bodies"].items()} for r in reports],
            "placement": run.placement(),
            "save": run.take_checkpoint().text(),
        }
    Path(out).write_text(json.dumps(result))


if __name__ == "__main__":
    {"sweep": sweep, "lockstep": lockstep}[sys.argv[1]](*sys.argv[2:])
