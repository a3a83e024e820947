"""Survival and perception benchmark (issues 6 and 19), over 10 seeds of the default island.

Per seed, with the random agent in the same run: ticks survived by the random agent (a
uniformly random discrete action when idle), by the motivated agent
(saved_nets/agent_default.json) in its first life and in a second life in a fresh copy of the
same island and start cell with its memory kept, and by the agent with one sensor modality
removed (no colour detectors) in its first life. After each motivated life the schemas it
learned are tested: every object of the island (each nut of each bush too) is attended and
recognised by the agent's net without learning, and each object concept is labelled with the
kind it was most often; the confusion table counts true kind -> recognised kind.

``python -m bench.agents_bench [--max-steps N] [--jobs J] [--seeds K]`` prints the tables and
writes bench/results/agents.json. Deterministic per seed (also across --jobs).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from core.agents import DEFAULT_NET, Agent, RandomAgent, build_agent_net, island, senses
from core.nodenet.persist import load_net
from core.world import World

SEEDS = tuple(range(10))
MAX_STEPS = 15000  # a life that reaches this is counted as MAX_STEPS (censored); see docs
JOBS = min(2, os.cpu_count() or 1)  # a shared 2-core machine: at most two workers
RESULTS = Path(__file__).parent / "results" / "agents.json"
ABLATED = "colour"  # the modality the ablated agent lacks
LIVES = ("life1", "life2", "ablated")


def presentations(world: World) -> list[tuple[str, senses.Seen]]:
    """(kind name, what the agent sees when it attends the object) for every object of the
    world, parts included, at a fixed offset (position plays no part in recognising it)."""
    ob = world.objects
    feats = ob.kind_features()  # gestalt, extent, red, green, blue, weight per kind
    out = []
    for row in range(len(ob)):
        k = int(ob.kind[row])
        gid, ext, r, g, b, w = (float(v) for v in feats[k])
        s = senses.Seen(
            key=(int(gid), float(row), 0.0),
            gestalt=int(gid),
            dx=1.0,
            dy=0.0,
            dist=1.0,
            bearing=0.0,
            extent=ext,
            colour=(r, g, b),
            weight=w,
            where="here",
        )
        out.append((ob.kinds[k].name, s))
    return out


def recognition(agent: Agent, world: World) -> dict[str, Any]:
    """Recognise every object of ``world`` with the agent's net (no learning): the schemas it
    knows, each object concept's majority kind, the confusion (true kind -> recognised kind,
    "none" if no schema confirmed) and the accuracy (the share of objects recognised as their
    own kind)."""
    rec = agent.recogniser
    got: list[tuple[str, str | None]] = []
    for kind, s in presentations(world):
        r, _ = rec.perceive([s], None, {}, learn=False)
        got.append((kind, r[0].name))
    votes: dict[str, Counter[str]] = {}
    for kind, name in got:
        if name is not None:
            votes.setdefault(name, Counter())[kind] += 1
    label = {name: c.most_common(1)[0][0] for name, c in votes.items()}
    confusion: dict[str, Counter[str]] = {}
    for kind, name in got:
        confusion.setdefault(kind, Counter())[label.get(name, "none") if name else "none"] += 1
    right = sum(c[k] for k, c in confusion.items())
    return {
        "schemas": len(rec.of_concept),
        "table": [list(row) for row in rec.table()],
        "labels": label,
        "confusion": {k: dict(c) for k, c in confusion.items()},
        "accuracy": right / len(got),
        "kinds_known": sorted({label[n] for n in label}),
    }


def one_seed(seed: int, max_steps: int = MAX_STEPS) -> dict[str, Any]:
    w, aid = island(seed)
    rnd = RandomAgent(w, aid, seed=seed).run(max_steps)
    out: dict[str, Any] = {"seed": seed, "random": rnd}
    w, aid = island(seed)
    agent = Agent(load_net(DEFAULT_NET), w, aid, seed=seed)
    t0 = time.process_time()
    out["life1"] = agent.run(max_steps)
    out["ms_per_tick"] = round((time.process_time() - t0) / max(1, agent.ticks) * 1000, 3)
    out["life1_detail"] = agent.result()
    out["life1_recognition"] = recognition(agent, island(seed)[0])
    w2, aid2 = island(seed)  # the same island and start cell: only the memory differs
    w2.remove_agent(aid2)
    agent.second_life(w2, seed=seed)
    out["life2"] = agent.run(max_steps)
    out["life2_detail"] = agent.result()
    out["life2_recognition"] = recognition(agent, island(seed)[0])
    mods = tuple(m for m in senses.MODALITIES if m != ABLATED)
    w, aid = island(seed)
    blind = Agent(build_agent_net(modalities=mods), w, aid, seed=seed)
    out["ablated"] = blind.run(max_steps)
    out["ablated_detail"] = blind.result()
    out["ablated_recognition"] = recognition(blind, island(seed)[0])
    return out


def _one(args: tuple[int, int]) -> dict[str, Any]:
    return one_seed(*args)


def confusion_table(rows: list[dict[str, Any]], key: str) -> dict[str, dict[str, int]]:
    """The confusion (true kind -> recognised kind) summed over seeds."""
    total: dict[str, Counter[str]] = {}
    for r in rows:
        for kind, c in r[key]["confusion"].items():
            total.setdefault(kind, Counter()).update(c)
    return {k: dict(sorted(c.items())) for k, c in sorted(total.items())}


def main(
    seeds: tuple[int, ...] = SEEDS, max_steps: int = MAX_STEPS, jobs: int = JOBS
) -> dict[str, Any]:
    t0 = time.perf_counter()
    work = [(s, max_steps) for s in seeds]
    if jobs > 1:
        # seeds are independent and deterministic: the result does not depend on jobs
        with ProcessPoolExecutor(jobs) as ex:
            rows = list(ex.map(_one, work))
    else:
        rows = [_one(w) for w in work]
    summary: dict[str, Any] = {}
    for key in ("random", *LIVES):
        vals = [int(r[key]) for r in rows]
        summary[key] = {
            "mean": statistics.mean(vals),
            "median": statistics.median(vals),
            "capped": sum(v >= max_steps for v in vals),
        }
    rmean = summary["random"]["mean"]
    percept = {}
    for key in LIVES:
        percept[key] = {
            "schemas": statistics.mean(r[f"{key}_recognition"]["schemas"] for r in rows),
            "accuracy": statistics.mean(r[f"{key}_recognition"]["accuracy"] for r in rows),
            "confusion": confusion_table(rows, f"{key}_recognition"),
            "recognitions": {
                k: sum(r[f"{key}_detail"]["perception"][k] for r in rows)
                for k in ("expected", "searched", "new", "merged", "hypotheses", "steps")
            },
        }
    out = {
        "seeds": list(seeds),
        "max_steps": max_steps,
        "ablated_modality": ABLATED,
        "summary": summary,
        "ratio_life1_vs_random": summary["life1"]["mean"] / rmean,
        "ratio_life2_vs_random": summary["life2"]["mean"] / rmean,
        "ratio_ablated_vs_random": summary["ablated"]["mean"] / rmean,
        "second_life_longer": summary["life2"]["mean"] > summary["life1"]["mean"],
        "perception": percept,
        "ms_per_tick_life1": statistics.mean(r["ms_per_tick"] for r in rows),
        "per_seed": rows,
        "seconds": round(time.perf_counter() - t0, 1),
    }
    report(out)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(out, indent=1))
    return out


def report(out: dict[str, Any]) -> None:
    rows, summary, cap = out["per_seed"], out["summary"], out["max_steps"]
    cols = ("random", *LIVES)
    print(f"{'seed':>6} " + " ".join(f"{c:>8}" for c in cols))
    for r in rows:
        print(f"{r['seed']:>6} " + " ".join(f"{r[c]:>8}" for c in cols))
    for stat in ("mean", "median"):
        print(f"{stat:>6} " + " ".join(f"{summary[k][stat]:>8.0f}" for k in cols))
    print(
        "capped "
        + " ".join(f"{summary[k]['capped']:>8}" for k in cols)
        + f"  (lives reaching the cap of {cap} ticks count as {cap})"
    )
    print(
        f"life 1 / random = {out['ratio_life1_vs_random']:.2f}, "
        f"life 2 / random = {out['ratio_life2_vs_random']:.2f}, "
        f"no {out['ablated_modality']} / random = {out['ratio_ablated_vs_random']:.2f} "
        f"({out['seconds']} s, life 1 {out['ms_per_tick_life1']:.2f} ms CPU a tick)"
    )
    for key in LIVES:
        p = out["perception"][key]
        n = p["recognitions"]
        print(
            f"{key}: {p['schemas']:.1f} schemas, recognition accuracy {p['accuracy']:.3f}; "
            f"recognised {n['expected']} expected, {n['searched']} searched, {n['new']} new, "
            f"{n['merged']} merged ({n['hypotheses']} hypotheses, {n['steps']} net steps)"
        )
    for key in ("life1", "ablated"):
        conf = out["perception"][key]["confusion"]
        labels = sorted({c for row in conf.values() for c in row})
        print(f"confusion ({key}): true kind -> recognised as")
        print(f"{'':>13} " + " ".join(f"{c[:10]:>10}" for c in labels))
        for kind, row in conf.items():
            print(f"{kind[:13]:>13} " + " ".join(f"{row.get(c, 0):>10}" for c in labels))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--max-steps", type=int, default=MAX_STEPS)
    ap.add_argument("--jobs", type=int, default=JOBS)
    ap.add_argument("--seeds", type=int, default=len(SEEDS))
    a = ap.parse_args()
    main(tuple(range(a.seeds)), a.max_steps, a.jobs)
