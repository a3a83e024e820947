"""Survival benchmark (issue 6): steps survived in the default island over 10 seeds by a random
agent, by the motivated agent (saved_nets/agent_default.json) in its first life, and by the same
agent in a second life that keeps its memory. Deterministic per seed (also across --jobs).

``python -m bench.agents_bench [--max-steps N] [--jobs J] [--seeds K]`` prints the table and
writes bench/results/agents.json. Seeds run in up to two worker processes.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from core.agents import DEFAULT_NET, Agent, RandomAgent, island
from core.nodenet.persist import load_net

SEEDS = tuple(range(10))
MAX_STEPS = 15000  # a life that reaches this is counted as MAX_STEPS (censored); see docs
JOBS = min(2, os.cpu_count() or 1)  # a shared 2-core machine: at most two workers
RESULTS = Path(__file__).parent / "results" / "agents.json"


def one_seed(seed: int, max_steps: int = MAX_STEPS) -> dict[str, object]:
    w, aid = island(seed)
    rnd = RandomAgent(w, aid, seed=seed).run(max_steps)
    w, aid = island(seed)
    agent = Agent(load_net(DEFAULT_NET), w, aid, seed=seed)
    life1 = agent.run(max_steps)
    r1 = agent.result()
    w2, aid2 = island(seed)  # the same island and start cell: only the memory differs
    w2.remove_agent(aid2)
    agent.second_life(w2, seed=seed)
    life2 = agent.run(max_steps)
    return {
        "seed": seed,
        "random": rnd,
        "life1": life1,
        "life2": life2,
        "life1_detail": r1,
        "life2_detail": agent.result(),
    }


def _one(args: tuple[int, int]) -> dict[str, object]:
    return one_seed(*args)


def main(
    seeds: tuple[int, ...] = SEEDS, max_steps: int = MAX_STEPS, jobs: int = JOBS
) -> dict[str, object]:
    t0 = time.perf_counter()
    work = [(s, max_steps) for s in seeds]
    if jobs > 1:
        # seeds are independent and deterministic: the result does not depend on jobs
        with ProcessPoolExecutor(jobs) as ex:
            rows = list(ex.map(_one, work))
    else:
        rows = [_one(w) for w in work]
    summary = {}
    for key in ("random", "life1", "life2"):
        vals = [int(r[key]) for r in rows]  # type: ignore[call-overload]
        summary[key] = {
            "mean": statistics.mean(vals),
            "median": statistics.median(vals),
            "capped": sum(v >= max_steps for v in vals),
        }
    out = {
        "seeds": list(seeds),
        "max_steps": max_steps,
        "summary": summary,
        "ratio_life1_vs_random": summary["life1"]["mean"] / summary["random"]["mean"],
        "ratio_life2_vs_random": summary["life2"]["mean"] / summary["random"]["mean"],
        "per_seed": rows,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    print(f"{'seed':>4} {'random':>8} {'life 1':>8} {'life 2':>8}")
    for r in rows:
        print(f"{r['seed']:>4} {r['random']:>8} {r['life1']:>8} {r['life2']:>8}")
    for stat in ("mean", "median"):
        print(
            f"{stat:>6} "
            + " ".join(f"{summary[k][stat]:>8.0f}" for k in ("random", "life1", "life2"))
        )
    print(
        "capped "
        + " ".join(f"{summary[k]['capped']:>8}" for k in ("random", "life1", "life2"))
        + f"  (lives reaching the cap of {max_steps} ticks count as {max_steps})"
    )
    print(
        f"life 1 / random = {out['ratio_life1_vs_random']:.2f}, "
        f"life 2 / random = {out['ratio_life2_vs_random']:.2f} ({out['seconds']} s)"
    )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--max-steps", type=int, default=MAX_STEPS)
    ap.add_argument("--jobs", type=int, default=JOBS)
    ap.add_argument("--seeds", type=int, default=len(SEEDS))
    a = ap.parse_args()
    main(tuple(range(a.seeds)), a.max_steps, a.jobs)
