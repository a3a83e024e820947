"""Distributed benchmark (``make bench``): agent-steps per second with 1, 2 and 4 Ray worker
processes, and the per-tick cost of the distributed lock-step run against the in-process one.

Writes bench/results/distributed.json; ``main()`` returns the same dict.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from core.distributed.demo import demo_world, seeker_net
from core.distributed.sweep import run_one
from core.nodenet.persist import save_net

RESULTS = Path(__file__).resolve().parent / "results" / "distributed.json"
WORKERS = (1, 2, 4)
RUNS = 8  # independent agent runs per measurement (each its own world)
STEPS = 300  # world ticks per run
TICKS = 200  # ticks of the lock-step overhead comparison


def _runs(net_path: str) -> list[dict[str, Any]]:
    from core.distributed.sweep import SweepSpec, expand

    agent = {"name": "seeker", "kind": "net", "net": net_path, "locomotion": "wheels"}
    spec = SweepSpec(agents=[agent], seeds=list(range(RUNS)), steps=STEPS)
    return expand(spec, Path(net_path).parent)


def throughput(ray: Any, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Agent-steps/s in this process, then on pools of 1, 2 and 4 worker actors."""
    t0 = time.perf_counter()
    steps = sum(run_one(r)["steps_survived"] for r in runs)
    serial = steps / (time.perf_counter() - t0)
    out: dict[str, Any] = {"in_process": serial, "workers": {}}

    @ray.remote(num_cpus=1)
    class Worker:
        def run(self, run: dict[str, Any]) -> int:
            return run_one(run)["steps_survived"]

    for w in WORKERS:
        pool = [Worker.remote() for _ in range(w)]
        ray.get([p.run.remote(runs[0] | {"steps": 1}) for p in pool])  # warm: imports, island
        t0 = time.perf_counter()
        refs = [pool[i % w].run.remote(r) for i, r in enumerate(runs)]
        steps = sum(ray.get(refs))
        out["workers"][w] = steps / (time.perf_counter() - t0)
        for p in pool:
            ray.kill(p)
    return out


def overhead(ray: Any) -> dict[str, float]:
    """Seconds per tick for one agent on the island: in process vs world/growth/agent actors."""
    from core.distributed.sim import AgentSpec, DistributedLockstep, world_text
    from core.nodenet.persist import loads_net
    from core.world import Lockstep, WorldAdapter
    from core.world.persistence import parse_world_text, world_from_model

    world, ids = demo_world(0, wheeled=1, grid=0)
    text = world_text(world)
    spec = AgentSpec.from_net(ids[0], seeker_net())
    w = world_from_model(parse_world_text(text))
    loop = Lockstep(w, [WorldAdapter(w, ids[0], loads_net(spec.net_text)[0])])
    t0 = time.perf_counter()
    loop.tick(TICKS)
    local = (time.perf_counter() - t0) / TICKS
    with DistributedLockstep(text, [spec], snapshot_every=10**9) as sim:
        sim.tick(5)  # warm the actors
        t0 = time.perf_counter()
        sim.tick(TICKS)
        dist = (time.perf_counter() - t0) / TICKS
    return {
        "in_process_ms": local * 1e3,
        "distributed_ms": dist * 1e3,
        "overhead_ms": (dist - local) * 1e3,
    }


def main() -> dict[str, Any]:
    from core.distributed.cluster import ensure_ray

    ray = ensure_ray(num_cpus=max(WORKERS))
    tmp = RESULTS.parent / ".bench_seeker.json"
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    save_net(seeker_net(), tmp)
    try:
        tp = throughput(ray, _runs(str(tmp)))
        oh = overhead(ray)
    finally:
        tmp.unlink(missing_ok=True)
        ray.shutdown()
    result = {
        "machine_cpus": os.cpu_count(),
        # The machine is shared: the load says how much the scaling numbers can be trusted.
        "load_average_1min": os.getloadavg()[0],
        "runs": RUNS,
        "steps_per_run": STEPS,
        "agent_steps_per_s": {
            "in_process": tp["in_process"],
            **{f"{w}_workers": v for w, v in tp["workers"].items()},
        },
        "per_tick": oh,
    }
    print(
        f"agent-steps/s ({RUNS} runs x {STEPS} ticks, seeker net on the island, "
        f"{os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f})"
    )
    print(f"{'processes':>12} | {'agent-steps/s':>13} | {'speed-up':>8}")
    base = tp["workers"][1]
    print(f"{'in-process':>12} | {tp['in_process']:13.0f} | {'':>8}")
    for w, v in tp["workers"].items():
        print(f"{w:>12} | {v:13.0f} | {v / base:7.2f}x")
    print(
        f"per tick, 1 agent ({TICKS} ticks): in-process {oh['in_process_ms']:.3f} ms, "
        f"distributed {oh['distributed_ms']:.3f} ms, overhead {oh['overhead_ms']:.3f} ms"
    )
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
