"""Engine benchmark (issue 2): step time against a bare scipy CSR product of the same matrix."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from core.nodenet import Nodenet

RESULTS = Path(__file__).resolve().parent / "results"
LINKS_PER_NODE = 10


def build_net(n_links: int, seed: int = 0) -> tuple[Nodenet, float]:
    """Mixed register/concept net with ~10 links per node and activators on; returns build time."""
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    net = Nodenet(seed=seed)
    n_nodes = max(2, n_links // LINKS_PER_NODE)
    n_concept = n_nodes // 2
    regs = net.create_nodes("register", net.root, n_nodes - n_concept)
    cons = net.create_nodes("concept", net.root, n_concept)
    for g in ("por", "ret", "sub", "sur", "cat", "exp", "sym", "ref"):
        act = net.create_node("activator", net.root, params={"gate_type": g})
        del act
    nodes = regs + cons
    gates_of = {u: "gen" for u in regs}
    cgates = ("gen", "por", "ret", "sub", "sur", "cat", "exp", "sym", "ref")
    src_idx = rng.integers(0, len(nodes), n_links)
    dst_idx = rng.integers(0, len(nodes), n_links)
    gate_choice = rng.integers(0, len(cgates), n_links)
    seen = set()
    srcs, gates, dsts, slots = [], [], [], []
    for s, d, g in zip(src_idx.tolist(), dst_idx.tolist(), gate_choice.tolist(), strict=True):
        su = nodes[s]
        gate = gates_of.get(su) or cgates[g]
        key = (s, gate, d)
        if key in seen:
            continue
        seen.add(key)
        srcs.append(su)
        gates.append(gate)
        dsts.append(nodes[d])
        slots.append("gen")
    weights = rng.uniform(-0.2, 0.3, len(srcs))
    net.create_links(srcs, gates, dsts, slots, weights)
    for u in rng.choice(len(nodes), max(1, len(nodes) // 10), replace=False).tolist():
        net.set_gate_output(nodes[u], "gen", 1.0)
    return net, time.perf_counter() - t0


def _time(fn, min_time: float = 0.1, min_reps: int = 10) -> float:
    """Mean time of one call over a block of calls lasting at least ``min_time``."""
    fn()
    reps, total = 0, 0.0
    while total < min_time or reps < min_reps:
        t0 = time.perf_counter()
        fn()
        total += time.perf_counter() - t0
        reps += 1
    return total / reps


def _best_interleaved(a, b, rounds: int = 7) -> tuple[float, float]:
    """Best block time of ``a`` and of ``b``, measured alternately so that load on this shared
    machine hits both alike (the minimum is the least disturbed estimate)."""
    ta, tb = [], []
    for _ in range(rounds):
        ta.append(_time(a))
        tb.append(_time(b))
    return min(ta), min(tb)


def bench_size(n_links: int) -> dict[str, float]:
    net, build_s = build_net(n_links)
    net.step()
    live = net.links()
    info = [net.link_info(lid) for lid in live[:1]]
    del info
    # the same matrix as a bare CSR product (slots x gates)
    m = net.weight_matrix()
    x = np.random.default_rng(1).uniform(size=m.shape[1])
    batch = 10 if n_links <= 10_000 else 1

    def steps() -> None:
        net.step(batch)

    per_batch, bare = _best_interleaved(steps, lambda: m @ x)
    per_step = per_batch / batch
    return {
        "links": net.link_count,
        "nodes": net.node_count,
        "step_ms": per_step * 1e3,
        "step_us": per_step * 1e6,
        "links_per_s": net.link_count / per_step,
        "bare_csr_us": bare * 1e6,
        "ratio_to_bare": per_step / bare,
        "build_s": build_s,
    }


def bench_propagation(n_links: int) -> dict[str, float]:
    """Why the stepper calls scipy's private CSR kernel (docs/engine.md, "Propagation"): the
    kernel alone, the public ``csr_matrix @ x`` on the same arrays, and a whole step with each
    (the stepper's public fallback), measured alternately."""
    import scipy.sparse as sp

    from core.nodenet import stepper

    private = stepper.CSR_MATVEC
    if private is None:  # pragma: no cover - a scipy without the private kernel
        raise RuntimeError("this scipy has no private CSR kernel to compare")
    fast, _ = build_net(n_links)
    stepper.CSR_MATVEC = None  # a net built now steps with the public product
    try:
        slow, _ = build_net(n_links)
    finally:
        stepper.CSR_MATVEC = private
    fast.step()
    slow.step()
    m = fast.weight_matrix()
    rows, cols = m.shape
    indptr, indices = m.indptr.astype(np.int32), m.indices.astype(np.int32)
    x = np.random.default_rng(1).uniform(size=cols)
    y = np.zeros(rows)
    pub = sp.csr_matrix((m.data, indices, indptr), shape=(rows, cols))

    def kernel() -> None:
        y.fill(0.0)
        private(rows, cols, indptr, indices, m.data, x, y)

    t_private, t_public = _best_interleaved(kernel, lambda: pub @ x)
    batch = 10 if n_links <= 10_000 else 1
    s_private, s_public = _best_interleaved(lambda: fast.step(batch), lambda: slow.step(batch))
    return {
        "links": fast.link_count,
        "kernel_us": t_private * 1e6,
        "public_us": t_public * 1e6,
        "overhead_us": (t_public - t_private) * 1e6,
        "step_private_us": s_private / batch * 1e6,
        "step_public_us": s_public / batch * 1e6,
    }


def main() -> dict:
    rows = [bench_size(n) for n in (1_000, 10_000, 100_000, 1_000_000)]
    prop = [bench_propagation(n) for n in (1_000, 10_000, 100_000)]
    out = {
        "engine": rows,
        "propagation": prop,
        "micropsi2_theano_us": {"1k": 56, "10k": 64, "100k": 211},
        "load_average": os.getloadavg()[0],
    }
    print("\nEngine step time (mixed register/concept nets, ~10 links/node, activators on)")
    print(
        f"{'links':>9} {'nodes':>7} {'step µs':>10} {'links/s':>11} {'bare CSR µs':>12} "
        f"{'ratio':>6} {'build s':>8}"
    )
    for r in rows:
        print(
            f"{r['links']:>9} {r['nodes']:>7} {r['step_us']:>10.1f} {r['links_per_s']:>11.3g} "
            f"{r['bare_csr_us']:>12.1f} {r['ratio_to_bare']:>6.2f} {r['build_s']:>8.3f}"
        )
    print(
        "micropsi2 theano engine on this machine: 56 µs (1k), 64 µs (10k), 211 µs (100k); "
        "44 s to build 100k links"
    )
    print("\nPropagation: scipy's private CSR kernel against the public csr_matrix @ x")
    print(
        f"{'links':>9} {'kernel µs':>10} {'public µs':>10} {'overhead µs':>12} "
        f"{'step µs':>8} {'step, public µs':>16}"
    )
    for r in prop:
        print(
            f"{r['links']:>9} {r['kernel_us']:>10.2f} {r['public_us']:>10.2f} "
            f"{r['overhead_us']:>12.2f} {r['step_private_us']:>8.1f} {r['step_public_us']:>16.1f}"
        )
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "engine.json").write_text(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
