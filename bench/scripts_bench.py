"""Scripts benchmark (issue 4): a 10,000-node request/confirm tree, chains of 5 per parent.

Reports the net's step time while the script runs, next to a bare scipy CSR matrix-vector
product over the same links measured in the same run. micropsi2's comparable pipe nodes took
2.2 ms (theano engine) and 426 ms (pure-Python engine) per step on this machine.
"""

from __future__ import annotations

import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

from core.nodenet import Nodenet
from core.nodenet.recon import recon_states

RESULTS = Path(__file__).resolve().parent / "results"
N_NODES = 10_000
CHAIN = 5
TARGET_MS = 1.0


def build_tree(
    n_nodes: int = N_NODES, chain: int = CHAIN, seed: int = 0, chained: bool = True
) -> tuple[Nodenet, str]:
    """A breadth-first tree of recon nodes: every parent has ``chain`` por-linked children
    (unlinked alternatives if not ``chained``); each leaf has one condition sensor (present
    when chained; undecided with a long wait otherwise, so that every node stays busy)."""
    net = Nodenet(seed=seed)
    uids = net.create_nodes("recon", net.root, n_nodes)
    sens = net.create_node("sensor", params={"datasource": "feature"})
    src, gate, dst, slot = [], [], [], []

    def link(a: str, g: str, b: str, s: str) -> None:
        src.append(a)
        gate.append(g)
        dst.append(b)
        slot.append(s)

    nxt = 1
    has_kids = np.zeros(n_nodes, bool)
    for p in range(n_nodes):
        if nxt >= n_nodes:
            break
        kids = list(range(nxt, min(nxt + chain, n_nodes)))
        nxt += len(kids)
        has_kids[p] = True
        for k in kids:
            link(uids[p], "sub", uids[k], "sub")
            link(uids[k], "sur", uids[p], "sur")
        for a, b in zip(kids, kids[1:], strict=False) if chained else ():
            link(uids[a], "por", uids[b], "por")
            link(uids[b], "ret", uids[a], "ret")
    for i in np.nonzero(~has_kids)[0].tolist():
        link(sens, "gen", uids[i], "gen")
    source = net.create_node("register", name="source")
    link(source, "gen", source, "gen")
    link(source, "gen", uids[0], "sub")
    net.create_links(src, gate, dst, slot)
    if not chained:
        for u in uids:
            net.set_params(u, {"wait": 10**6})
    net.set_datasources({"feature": 1.0 if chained else 0.0})
    net.set_gate_output(source, "gen", 1.0)
    return net, source


def _time_steps(net: Nodenet, steps: int) -> list[float]:
    out = []
    for _ in range(steps):
        t0 = time.perf_counter()
        net.step()
        out.append(time.perf_counter() - t0)
    return out


def _bare_matvec(net: Nodenet, reps: int) -> list[float]:
    m = net.weight_matrix()
    x = net.snapshot().g_out
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        m @ x
        out.append(time.perf_counter() - t0)
    return out


def _best_block(times: list[float], block: int = 50) -> float:
    blocks = [times[i : i + block] for i in range(0, len(times) - block + 1, block)] or [times]
    return min(statistics.median(b) for b in blocks)


def main(steps: int = 300, warmup: int = 20) -> dict[str, Any]:
    """Run the benchmark, print a table, write bench/results/scripts.json."""
    t0 = time.perf_counter()
    net, _ = build_tree()
    build_s = time.perf_counter() - t0
    _time_steps(net, warmup)
    times = _time_steps(net, steps)
    states = recon_states(net)
    busy = sum(1 for s in states.values() if s != "inactive")
    bare = _bare_matvec(net, steps)
    # worst case: alternatives instead of chains, nothing decided, so every node is busy
    dense, _ = build_tree(chained=False)
    _time_steps(dense, warmup)
    dense_times = _time_steps(dense, steps // 2)
    dense_busy = sum(1 for s in recon_states(dense).values() if s != "inactive")

    # the machine is shared: the best median over blocks of 50 steps is the figure least
    # disturbed by other processes; the overall median and p90 are reported next to it
    step_ms = _best_block(times) * 1e3
    bare_ms = _best_block(bare) * 1e3
    dense_ms = _best_block(dense_times) * 1e3
    res = {
        "nodes": net.node_count,
        "recon_nodes": N_NODES,
        "links": net.link_count,
        "chain": CHAIN,
        "build_s": round(build_s, 3),
        "steps": steps,
        "step_ms": round(step_ms, 4),
        "step_ms_median": round(statistics.median(times) * 1e3, 4),
        "step_ms_mean": round(statistics.fmean(times) * 1e3, 4),
        "step_ms_p90": round(sorted(times)[int(0.9 * len(times))] * 1e3, 4),
        "bare_matvec_ms": round(bare_ms, 4),
        "load_average_1min": round(os.getloadavg()[0], 2),
        "ratio_to_matvec": round(step_ms / bare_ms, 1),
        "target_ms": TARGET_MS,
        "meets_target": step_ms <= TARGET_MS,
        "busy_nodes_at_end": busy,
        "dense_step_ms": round(dense_ms, 4),
        "dense_busy_nodes": dense_busy,
        "micropsi2_ms": {"theano": 2.2, "dict": 426.0},
    }
    print(f"{'measure':<36}{'value':>12}")
    print("-" * 48)
    print(f"{'recon nodes / links':<36}{N_NODES:>6} / {net.link_count:<5}")
    print(f"{'step, best 50-step median (ms)':<36}{step_ms:>12.3f}")
    print(f"{'step, median (ms)':<36}{res['step_ms_median']:>12.3f}")
    print(f"{'step, mean (ms)':<36}{res['step_ms_mean']:>12.3f}")
    print(f"{'step, p90 (ms)':<36}{res['step_ms_p90']:>12.3f}")
    print(f"{'bare scipy CSR matvec (ms)':<36}{bare_ms:>12.3f}")
    print(f"{'step / matvec':<36}{res['ratio_to_matvec']:>12.1f}")
    print(f"{'target (ms)':<36}{TARGET_MS:>12.3f}  {'met' if res['meets_target'] else 'MISSED'}")
    print(f"{'micropsi2 theano / dict (ms)':<36}{'2.2 / 426':>12}")
    print(f"{'nodes not inactive after the run':<36}{busy:>12}")
    print(f"{'dense: all nodes busy (ms)':<36}{dense_ms:>12.3f}  ({dense_busy} busy)")
    print(f"{'load average (1 min)':<36}{res['load_average_1min']:>12.2f}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "scripts.json").write_text(json.dumps(res, indent=2) + "\n")
    return res


if __name__ == "__main__":
    main()
