"""Distributed benchmark (``make bench``): what a lock-step tick costs on Ray for 1, 10 and
100 agents against the same run in process, and how a sweep speeds up on 1 and 2 workers.

Lock-step configurations, all on one local Ray, seeker nets on wheels on the island:

* ``in-process``: ``core.world.Lockstep`` (the baseline, measured in the same run);
* ``3 round trips``: the protocol ``DistributedLockstep`` used before (one actor per agent;
  per tick the coordinator asks the world for the readings, every agent for its targets and
  the world to act and step), rebuilt here from the same actors as the reference;
* ``world hosts minds``: ``DistributedLockstep(groups=0)``, one call per tick;
* ``2 groups``: ``DistributedLockstep(groups=2)``, the world's call and one group call;

each with plant growth in its own actor (the default) and no checkpoints; ``world hosts
minds`` once more with a checkpoint every 50 ticks; and the first and third again with plant
growth in the world's process (``growth_actor=False``: one call per tick in all). Each
configuration is timed in rounds alternating with an in-process run of its own (REPEATS each;
the fastest round counts), so a change of load on the shared machine hits both alike, and its
overhead is over that run. Sweeps: 8 runs of 300 ticks, in process (``--serial``) and on a local Ray of 1 and 2 CPUs (workers warmed up).

Ray starts its worker processes at nice 15 (``RAY_worker_niceness``); on a shared machine that
starves the actors against every other process while the in-process baseline runs at the
driver's niceness, so the benchmark starts its local Ray with worker niceness 0 (both sides
compete alike; recorded in the result). ``overhead_vs_3_round_trips`` divides the old protocol's overhead by each
new configuration's (issue 20: at least 2).

Writes bench/results/distributed.json; ``main()`` returns the same dict. The load average
is recorded because the machine is shared.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

from core.distributed.demo import demo_world, seeker_net
from core.nodenet.persist import save_net

RESULTS = Path(__file__).resolve().parent / "results" / "distributed.json"
AGENTS = (1, 10, 100)
TICKS = {1: 200, 10: 100, 100: 30}
OLD_MAX_AGENTS = 10  # one process per agent: 100 of them do not fit two cores
REPEATS = 3  # timed rounds per configuration; the fastest counts (the machine is shared)
SWEEP_RUNS, SWEEP_STEPS = 8, 300


def _setup(n: int) -> tuple[str, list[Any]]:
    from core.distributed.sim import AgentSpec, world_text

    world, ids = demo_world(0, wheeled=n, grid=0)
    return world_text(world), [AgentSpec.from_net(a, seeker_net("mushroom", a)) for a in ids]


def in_process(text: str, specs: list[Any]) -> tuple[Any, Any, Any]:
    """The baseline: (tick(k), final state(), close()) of a ``core.world.Lockstep``."""
    from core.nodenet.persist import loads_net
    from core.world import Lockstep, WorldAdapter
    from core.world.persistence import parse_world_text, world_from_model

    w = world_from_model(parse_world_text(text))
    loop = Lockstep(w, [WorldAdapter(w, s.agent_id, loads_net(s.net_text)[0]) for s in specs])
    return loop.tick, w.state_arrays, lambda: None


def three_round_trips(
    ray: Any, text: str, specs: list[Any], growth_actor: bool = True
) -> tuple[Any, Any, Any]:
    """The previous protocol: sense (1 call), think (a call per agent), act and step (1 call)."""
    from core.distributed.actors import actor_classes

    world_cls, agent_cls, growth_cls = actor_classes()
    growth = growth_cls.options(num_cpus=0).remote() if growth_actor else None
    world = world_cls.options(num_cpus=0).remote(text, growth, False)
    ray.get([world.bind.remote(s.binding()) for s in specs])
    agents = {s.agent_id: agent_cls.options(num_cpus=0).remote(**s.host_args(1)) for s in specs}

    def tick(k: int) -> None:
        for _ in range(k):
            readings = ray.get(world.sense_all.remote())
            refs = {aid: a.think.remote(readings[aid], False) for aid, a in agents.items()}
            targets = {aid: ray.get(ref)[0] for aid, ref in refs.items()}
            ray.get(world.act_step.remote(targets, False))

    def close() -> None:
        for h in [world, *([growth] if growth else []), *agents.values()]:
            ray.kill(h)

    return tick, lambda: ray.get(world.report.remote(True))["state"], close


def lockstep(text: str, specs: list[Any], **options: Any) -> tuple[Any, Any, Any]:
    from core.distributed.sim import DistributedLockstep

    options.setdefault("snapshot_every", 10**9)
    sim = DistributedLockstep(text, specs, **options)
    return sim.tick, lambda: sim.report(full=True)["state"], sim.close


def paired(
    base: tuple[Any, Any, Any], run: tuple[Any, Any, Any], ticks: int
) -> tuple[float, float]:
    """Seconds per tick of an in-process baseline and of one configuration, both warmed up
    and then timed in REPEATS alternating rounds of ``ticks`` ticks (so a change of the
    machine's load hits both alike); the fastest round of each counts."""
    base[0](2)
    run[0](2)
    best = [float("inf"), float("inf")]
    for _ in range(REPEATS):
        for k, (tick, _, _) in enumerate((base, run)):
            t0 = time.perf_counter()
            tick(ticks)
            best[k] = min(best[k], (time.perf_counter() - t0) / ticks)
    return best[0], best[1]


def _same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    import numpy as np

    return all(
        a[k] == b[k] if k in ("tick", "rng") else np.array_equal(a[k], b[k], equal_nan=True)
        for k in a
    )


def ticks_table(ray: Any) -> dict[str, Any]:
    """Per agent count and configuration: ms per tick, and its overhead over an in-process
    run timed alternately with it (its own baseline; ``in-process`` is the fastest of them)."""
    out: dict[str, Any] = {}
    for n in AGENTS:
        text, specs = _setup(n)
        ticks = TICKS[n]
        runs: dict[str, tuple[Any, ...]] = {}
        if n <= OLD_MAX_AGENTS:
            runs["3 round trips"] = (three_round_trips, ray, text, specs)
        runs["world hosts minds"] = (lockstep, text, specs, {"groups": 0})
        runs["2 groups"] = (lockstep, text, specs, {"groups": 2})
        runs["world hosts minds, checkpoints/50"] = (
            lockstep,
            text,
            specs,
            {"groups": 0, "snapshot_every": 50},
        )
        if n <= OLD_MAX_AGENTS:  # the same two without the growth actor's call in each tick
            runs["3 round trips, growth in the world"] = (
                three_round_trips,
                ray,
                text,
                specs,
                False,
            )
        runs["world hosts minds and growth"] = (
            lockstep,
            text,
            specs,
            {"groups": 0, "growth_actor": False},
        )
        ms: dict[str, float] = {}
        over: dict[str, float] = {}
        bases: list[float] = []
        for name, (fn, *args) in runs.items():
            options = args.pop() if isinstance(args[-1], dict) else {}
            base = in_process(text, specs)
            run = fn(*args, **options)
            try:
                b, t = paired(base, run, ticks)
                assert _same(run[1](), base[1]()), f"{name}, {n} agents: not the in-process run"
            finally:
                run[2]()
            bases.append(b)
            ms[name] = t * 1e3
            over[name] = (t - b) * 1e3
        out[str(n)] = {
            "ticks": ticks,
            "ms_per_tick": {"in-process": min(bases) * 1e3, **ms},
            "in_process_ms_per_tick_paired": dict(zip(runs, (b * 1e3 for b in bases), strict=True)),
            "agent_steps_per_s": {
                "in-process": n / min(bases),
                **{k: n / (v / 1e3) for k, v in ms.items()},
            },
            "overhead_ms": over,
        }
    return out


def sweep_table(net: Path) -> dict[str, Any]:
    """Agent-steps/s of one sweep in process and on a local Ray of 1 and 2 CPUs."""
    import ray as ray_module

    from core.distributed.cluster import ensure_ray
    from core.distributed.sweep import SweepSpec, run_sweep

    agent = {"name": "seeker", "kind": "net", "net": net.name, "locomotion": "wheels"}
    spec = SweepSpec(agents=[agent], seeds=list(range(SWEEP_RUNS)), steps=SWEEP_STEPS)
    warm = SweepSpec(agents=[agent], seeds=[0, 1], steps=1)

    def steps_per_s(**kw: Any) -> float:
        t0 = time.perf_counter()
        rows = run_sweep(spec, net.parent, **kw)
        return sum(r["steps_survived"] for r in rows) / (time.perf_counter() - t0)

    run_sweep(warm, net.parent, serial=True)  # imports, the island's file
    out = {"in-process": steps_per_s(serial=True)}
    for workers in (1, 2):
        ray_module.shutdown()
        ensure_ray(num_cpus=workers)
        run_sweep(warm, net.parent)  # start the worker processes
        out[f"{workers} worker{'s' * (workers > 1)}"] = steps_per_s()
    ray_module.shutdown()
    return out


def overhead_ratios(ticks: dict[str, Any]) -> dict[str, dict[str, float]]:
    """Per agent count that has the old protocol: its overhead over each configuration's (the
    same growth placement compared with the same)."""
    out: dict[str, dict[str, float]] = {}
    for n, row in ticks.items():
        over = row["overhead_ms"]
        if "3 round trips" not in over:
            continue
        ratios = {}
        for name, v in over.items():
            if name.startswith("3 round trips"):
                continue
            old = over[
                "3 round trips, growth in the world"
                if name == "world hosts minds and growth"
                else "3 round trips"
            ]
            ratios[name] = old / v if v > 0 else float("inf")
        out[n] = ratios
    return out


def main() -> dict[str, Any]:
    from core.distributed.cluster import ensure_ray

    load_before = os.getloadavg()[0]
    # see the module docstring: actors at the driver's niceness, not Ray's default 15
    os.environ.setdefault("RAY_worker_niceness", "0")
    ray = ensure_ray(num_cpus=2)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    net = RESULTS.parent / ".bench_seeker.json"
    save_net(seeker_net(), net)
    try:
        ticks = ticks_table(ray)
        sweep = sweep_table(net)
    finally:
        net.unlink(missing_ok=True)
        ray.shutdown()
    result = {
        "machine_cpus": os.cpu_count(),
        # The machine is shared: the load says how much the figures can be trusted.
        "load_average_1min": {"before": load_before, "after": os.getloadavg()[0]},
        "ray_worker_niceness": int(os.environ["RAY_worker_niceness"]),
        "lockstep": ticks,
        "overhead_vs_3_round_trips": overhead_ratios(ticks),
        "sweep_agent_steps_per_s": sweep,
    }
    print(
        f"lock-step on a local Ray, seeker nets on the island ({os.cpu_count()} CPUs, load "
        f"{load_before:.1f} before, {os.getloadavg()[0]:.1f} after)"
    )
    names = list(ticks[str(AGENTS[0])]["ms_per_tick"])
    print(
        f"{'agents':>6} | {'configuration':<34} | {'ms/tick':>8} | {'overhead':>8} | {'agent-steps/s':>13}"
    )
    for n, row in ticks.items():
        for name in names:
            if name not in row["ms_per_tick"]:
                continue
            over = row["overhead_ms"].get(name)
            print(
                f"{n:>6} | {name:<34} | {row['ms_per_tick'][name]:8.2f} | "
                f"{'' if over is None else f'{over:8.2f}':>8} | {row['agent_steps_per_s'][name]:13.0f}"
            )
    for n, ratios in result["overhead_vs_3_round_trips"].items():
        text = ", ".join(f"{k} {v:.1f}x" for k, v in ratios.items())
        print(f"{n} agent(s): overhead of 3 round trips / overhead of {text}")
    print(f"sweep: {SWEEP_RUNS} runs x {SWEEP_STEPS} ticks, agent-steps/s")
    base = sweep["1 worker"]
    for name, v in sweep.items():
        print(f"{name:>12} | {v:8.0f} | {v / base:5.2f}x of 1 worker")
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    return result


if __name__ == "__main__":
    main()
