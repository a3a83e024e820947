"""Engine benchmark (issues 2 and 17): a net's step against the floors of the same matrix, in
both number types, many nets at once, and bulk builds.

Nets: N registers and N concepts (~10 links per node, the sources' gates drawn among all their
gates), eight activator nodes (so por..ref are silenced: their activators are 0), 10% of the
nodes start active. Every row is measured in one run, in interleaved blocks (each candidate in
turn, repeated), and reported as the median block; ratios are of medians of the same run. The
load average is recorded with every table (2 shared cores: absolute times are noisy).

Columns: the engine's step in float64 and float32; the *raw kernel* (scipy's C CSR product on
the same matrix into a zeroed vector: the floor of any step that propagates); the *bare CSR
product* (``csr_matrix @ x``, what a plain scipy loop pays); micropsi2's theano engine on this
machine (figures of issue 17).
"""

from __future__ import annotations

import json
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from core.nodenet import Nodenet
from core.nodenet.batch import BatchStepper
from core.nodenet.persist import dumps, net_to_model

RESULTS = Path(__file__).resolve().parent / "results"
LINKS_PER_NODE = 10
SIZES = (1_000, 10_000, 100_000, 1_000_000)
THEANO_US = {1_000: 62.0, 10_000: 50.0, 100_000: 181.0}  # issue 17, measured on this machine
GATES = ("gen", "por", "ret", "sub", "sur", "cat", "exp", "sym", "ref")


def random_links(n_links: int, seed: int) -> tuple[int, int, np.ndarray, np.ndarray, np.ndarray]:
    """Node count, register count and the (source, target, gate) index arrays of a bench net
    (no repeated gate-slot pair)."""
    rng = np.random.default_rng(seed)
    n_nodes = max(2, n_links // LINKS_PER_NODE)
    n_regs = n_nodes - n_nodes // 2
    src = rng.integers(0, n_nodes, n_links)
    dst = rng.integers(0, n_nodes, n_links)
    gate = np.where(src < n_regs, 0, rng.integers(0, len(GATES), n_links))
    first = np.unique((src * len(GATES) + gate) * n_nodes + dst, return_index=True)[1]
    first.sort()
    return n_nodes, n_regs, src[first], dst[first], gate[first]


def build_net(n_links: int, seed: int = 0, dtype: str = "float64") -> tuple[Nodenet, float]:
    """The bench net of ``n_links`` links; returns it and the seconds its API calls took."""
    n_nodes, n_regs, src, dst, gate = random_links(n_links, seed)
    weights = np.random.default_rng(seed + 1).uniform(-0.2, 0.3, src.size)
    gates = np.array(GATES, object)[gate].tolist()
    t0 = time.perf_counter()
    net = Nodenet(seed=seed, dtype=dtype)
    nodes = net.create_nodes("register", net.root, n_regs)
    nodes += net.create_nodes("concept", net.root, n_nodes - n_regs)
    for g in GATES[1:]:
        net.create_node("activator", net.root, params={"gate_type": g})
    net.create_links_from_arrays(nodes, src, dst, gates, "gen", weights)
    seconds = time.perf_counter() - t0
    active = np.random.default_rng(seed + 2).choice(n_nodes, max(1, n_nodes // 10), replace=False)
    for u in active.tolist():
        net.set_gate_output(nodes[u], "gen", 1.0)
    return net, seconds


def _block(fn: Callable[[], Any], min_time: float = 0.05, min_reps: int = 5) -> float:
    """Mean seconds of one call over a block of calls lasting at least ``min_time``."""
    fn()
    reps, total = 0, 0.0
    while total < min_time or reps < min_reps:
        t0 = time.perf_counter()
        fn()
        total += time.perf_counter() - t0
        reps += 1
    return total / reps


def interleaved(fns: dict[str, Callable[[], Any]], rounds: int = 9) -> dict[str, float]:
    """The median block time of each candidate, blocks taken in turn ``rounds`` times."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            times[k].append(_block(fn))
    return {k: statistics.median(v) for k, v in times.items()}


def load() -> float:
    return round(os.getloadavg()[0], 2)


# ---------------------------------------------------------------------- the step
def bench_size(n_links: int) -> dict[str, Any]:
    """One size: both dtypes' steps, the raw kernel and the bare product, interleaved."""
    from core.nodenet.stepper import CSR_MATVEC

    n64, build_s = build_net(n_links)
    n32, _ = build_net(n_links, dtype="float32")
    n64.step(2), n32.step(2)
    m = n64.weight_matrix()
    rows, cols = m.shape
    indptr, indices = m.indptr.astype(np.int32), m.indices.astype(np.int32)
    x = np.random.default_rng(1).uniform(size=cols)
    y = np.zeros(rows)
    x32, y32, d32 = x.astype(np.float32), y.astype(np.float32), m.data.astype(np.float32)
    batch = max(1, 10_000 // n_links)

    def kernel() -> None:
        y.fill(0.0)
        CSR_MATVEC(rows, cols, indptr, indices, m.data, x, y)

    def kernel32() -> None:
        y32.fill(0.0)
        CSR_MATVEC(rows, cols, indptr, indices, d32, x32, y32)

    t = interleaved(
        {
            "step64": lambda: n64.step(batch),
            "step32": lambda: n32.step(batch),
            "kernel": kernel,
            "kernel32": kernel32,
            "bare": lambda: m @ x,
        },
        rounds=9 if n_links < 1_000_000 else 5,
    )
    s64, s32 = t["step64"] / batch * 1e6, t["step32"] / batch * 1e6
    row = {
        "links": n64.link_count,
        "nodes": n64.node_count,
        "step_us": s64,
        "step32_us": s32,
        "kernel_us": t["kernel"] * 1e6,
        "kernel32_us": t["kernel32"] * 1e6,
        "bare_csr_us": t["bare"] * 1e6,
        "step_to_kernel": s64 / (t["kernel"] * 1e6),
        "step32_to_kernel": s32 / (t["kernel"] * 1e6),
        "step_to_bare": s64 / (t["bare"] * 1e6),
        "links_per_s": n64.link_count / s64 * 1e6,
        "build_s": build_s,
    }
    theano = THEANO_US.get(n_links)
    if theano is not None:
        row["theano_us"] = theano
        row["vs_theano"] = theano / s64
        row["vs_theano32"] = theano / s32
    return row


def growth(rows: list[dict[str, Any]], key: str) -> float:
    """The exponent b of step time ~ links^b over the table (least squares in log-log)."""
    x = np.log([r["links"] for r in rows])
    y = np.log([r[key] for r in rows])
    return float(np.polyfit(x, y, 1)[0])


# ---------------------------------------------------------------------- many nets at once
def bench_batch(k: int = 100, n_links: int = 1_000) -> dict[str, Any]:
    """``k`` nets of ``n_links`` links stepped by one BatchStepper, against one net of
    ``k · n_links`` links and against the ``k`` nets stepped one after another."""
    nets = [build_net(n_links, seed=s)[0] for s in range(k)]
    copies = [build_net(n_links, seed=s)[0] for s in range(k)]
    big, _ = build_net(k * n_links, seed=k)
    stepper = BatchStepper(nets)
    stepper.step(2), big.step(2)
    for c in copies:
        c.step(2)

    def alone() -> None:
        for c in copies:
            c.step()

    t = interleaved({"batch": stepper.step, "big": big.step, "alone": alone}, rounds=7)
    behind = nets[0].step_count - copies[0].step_count  # the blocks ran different numbers
    if behind > 0:
        for c in copies:
            c.step(behind)
    else:
        stepper.step(-behind)
    same = all(
        a.snapshot().g_out.tobytes() == b.snapshot().g_out.tobytes()
        for a, b in zip(nets, copies, strict=True)
    )
    return {
        "nets": k,
        "links_each": n_links,
        "batch_us": t["batch"] * 1e6,
        "one_big_net_us": t["big"] * 1e6,
        "alone_us": t["alone"] * 1e6,
        "batch_to_big": t["batch"] / t["big"],
        "alone_to_batch": t["alone"] / t["batch"],
        "groups": len(stepper.groups),
        "bit_for_bit": same
        and all(a.step_count == b.step_count for a, b in zip(nets, copies, strict=True)),
    }


# ---------------------------------------------------------------------- bulk builds
def bench_bulk(n_links: int = 1_000_000) -> dict[str, Any]:
    """Building a net of ``n_links`` links through the array API, and saving and loading it
    (load: reading JSON and checking it, then building the net)."""
    import tempfile

    from core.nodenet.persist import load_net_file, parse_net_text

    times = []
    for seed in range(3):
        net, seconds = build_net(n_links, seed=seed)
        times.append(seconds)
    t0 = time.perf_counter()
    text = dumps(net_to_model(net))
    save_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.json"
        path.write_text(text, encoding="utf-8")
        t0 = time.perf_counter()
        model = parse_net_text(path.read_text(encoding="utf-8"), str(path))
        parse_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        back, _ = load_net_file(path)
        load_s = time.perf_counter() - t0
    del model
    return {
        "links": net.link_count,
        "nodes": net.node_count,
        "build_s": statistics.median(times),
        "build_runs_s": times,
        "save_s": save_s,
        "load_s": load_s,
        "load_parse_s": parse_s,
        "load_build_s": load_s - parse_s,
        "same_links": back.link_count == net.link_count,
    }


# ---------------------------------------------------------------------- sparse kernels
def bench_kernels(n_links: int) -> dict[str, float]:
    """The candidate kernels for ``s_in = W · g_out`` on one bench matrix (docs/engine.md,
    "Propagation"): scipy's C CSR product (rows, the engine's choice) and CSC product
    (columns: scattered writes, no running sum per row), in float64 and float32, and numpy's
    ``bincount`` of the weighted sources."""
    from scipy.sparse._sparsetools import csc_matvec, csr_matvec

    net, _ = build_net(n_links)
    m = net.weight_matrix()
    rows, cols = m.shape
    c = m.tocsc()
    ip, ix = m.indptr.astype(np.int32), m.indices.astype(np.int32)
    cp, ci = c.indptr.astype(np.int32), c.indices.astype(np.int32)
    coo = m.tocoo()
    src, dst, w = coo.col.astype(np.intp), coo.row.astype(np.intp), coo.data
    x = np.random.default_rng(1).uniform(size=cols)
    x32 = x.astype(np.float32)
    d32, c32 = m.data.astype(np.float32), c.data.astype(np.float32)
    y, y32 = np.zeros(rows), np.zeros(rows, np.float32)

    def run(kernel, p, i, d, xx, yy):  # noqa: ANN001, ANN202
        def f() -> None:
            yy.fill(0)
            kernel(rows, cols, p, i, d, xx, yy)

        return f

    t = interleaved(
        {
            "csr64": run(csr_matvec, ip, ix, m.data, x, y),
            "csr32": run(csr_matvec, ip, ix, d32, x32, y32),
            "csc64": run(csc_matvec, cp, ci, c.data, x, y),
            "csc32": run(csc_matvec, cp, ci, c32, x32, y32),
            "bincount": lambda: np.bincount(dst, weights=w * x[src], minlength=rows),
        },
        rounds=7 if n_links < 1_000_000 else 3,
    )
    return {"links": net.link_count, **{k + "_us": v * 1e6 for k, v in t.items()}}


# ---------------------------------------------------------------------- propagation
def bench_propagation(n_links: int) -> dict[str, float]:
    """Why the stepper calls scipy's private CSR kernel (docs/engine.md, "Propagation"): the
    kernel alone, the public ``csr_matrix @ x`` on the same arrays, and a whole step with each
    (the stepper's public fallback), measured alternately."""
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
    fast.step(), slow.step()
    m = fast.weight_matrix()
    rows, cols = m.shape
    indptr, indices = m.indptr.astype(np.int32), m.indices.astype(np.int32)
    x = np.random.default_rng(1).uniform(size=cols)
    y = np.zeros(rows)
    pub = sp.csr_matrix((m.data, indices, indptr), shape=(rows, cols))

    def kernel() -> None:
        y.fill(0.0)
        private(rows, cols, indptr, indices, m.data, x, y)

    batch = max(1, 10_000 // n_links)
    t = interleaved(
        {
            "private": kernel,
            "public": lambda: pub @ x,
            "step_private": lambda: fast.step(batch),
            "step_public": lambda: slow.step(batch),
        },
        rounds=7,
    )
    return {
        "links": fast.link_count,
        "kernel_us": t["private"] * 1e6,
        "public_us": t["public"] * 1e6,
        "overhead_us": (t["public"] - t["private"]) * 1e6,
        "step_private_us": t["step_private"] / batch * 1e6,
        "step_public_us": t["step_public"] / batch * 1e6,
    }


# ---------------------------------------------------------------------- report
def main() -> dict:
    out: dict[str, Any] = {"load_average": {"start": load()}}
    rows = [bench_size(n) for n in SIZES]
    out["load_average"]["after_steps"] = load()
    out["engine"] = rows
    out["growth_exponent"] = {
        "step64": growth(rows, "step_us"),
        "step32": growth(rows, "step32_us"),
        "kernel": growth(rows, "kernel_us"),
    }
    print(f"\nEngine step (µs; medians of interleaved blocks; load average {load()})")
    print(
        f"{'links':>9} {'f64 step':>9} {'f32 step':>9} {'raw kern':>9} {'bare CSR':>9} "
        f"{'f64/kern':>8} {'f32/kern':>8} {'f64/bare':>8} {'theano':>7} {'×theano':>8} "
        f"{'×th f32':>8} {'build s':>8}"
    )
    for r in rows:
        th = r.get("theano_us")
        print(
            f"{r['links']:>9} {r['step_us']:>9.1f} {r['step32_us']:>9.1f} {r['kernel_us']:>9.1f} "
            f"{r['bare_csr_us']:>9.1f} {r['step_to_kernel']:>8.2f} {r['step32_to_kernel']:>8.2f} "
            f"{r['step_to_bare']:>8.2f} {th if th else '-':>7} "
            f"{r.get('vs_theano', float('nan')):>8.2f} {r.get('vs_theano32', float('nan')):>8.2f} "
            f"{r['build_s']:>8.3f}"
        )
    g = out["growth_exponent"]
    print(
        f"growth exponent over 1e3..1e6 links: float64 step {g['step64']:.2f}, float32 step "
        f"{g['step32']:.2f}, raw kernel {g['kernel']:.2f}"
    )
    out["batch"] = bench_batch()
    b = out["batch"]
    out["load_average"]["after_batch"] = load()
    print(
        f"\nMany nets at once ({b['nets']} nets of {b['links_each']} links; load {load()}): "
        f"batched {b['batch_us']:.0f} µs, one {b['nets'] * b['links_each']}-link net "
        f"{b['one_big_net_us']:.0f} µs (ratio {b['batch_to_big']:.2f}), one after another "
        f"{b['alone_us']:.0f} µs ({b['alone_to_batch']:.1f}× the batch); bit-for-bit "
        f"{b['bit_for_bit']}"
    )
    out["bulk"] = bench_bulk()
    k = out["bulk"]
    out["load_average"]["after_bulk"] = load()
    print(
        f"\nBulk build of {k['links']} links, {k['nodes']} nodes (load {load()}): built "
        f"{k['build_s']:.2f} s (median of {len(k['build_runs_s'])}); saved {k['save_s']:.1f} s; "
        f"loaded {k['load_s']:.1f} s (reading and checking the JSON {k['load_parse_s']:.1f} s, "
        f"building {k['load_build_s']:.1f} s)"
    )
    kern = [bench_kernels(n) for n in SIZES]
    out["kernels"] = kern
    out["load_average"]["after_kernels"] = load()
    print(f"\nSparse kernels for W · g_out (µs; load {load()})")
    print(
        f"{'links':>9} {'CSR f64':>9} {'CSR f32':>9} {'CSC f64':>9} {'CSC f32':>9} {'bincount':>9}"
    )
    for r in kern:
        print(
            f"{r['links']:>9} {r['csr64_us']:>9.1f} {r['csr32_us']:>9.1f} {r['csc64_us']:>9.1f} "
            f"{r['csc32_us']:>9.1f} {r['bincount_us']:>9.1f}"
        )
    prop = [bench_propagation(n) for n in (1_000, 10_000, 100_000)]
    out["propagation"] = prop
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
    out["load_average"]["end"] = load()
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "engine.json").write_text(json.dumps(out, indent=2) + "\n")
    return out


if __name__ == "__main__":
    main()
