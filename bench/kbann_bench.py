"""Promoter benchmark: leave-one-out errors of the theory, KBANN and plain backprop.

Run with ``python -m bench.kbann_bench``; prints the table, writes bench/results/kbann.json
and saves the trained KBANN net to saved_nets/promoters_kbann.json.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from core.learning.promoters import run_benchmark

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "kbann.json"
SAVED = ROOT / "saved_nets" / "promoters_kbann.json"
PUBLISHED = {"untrained_theory": None, "kbann": 4, "backprop": 8}


def main() -> dict:
    """Run the benchmark, print the table and write the results; returns them."""
    t0 = time.perf_counter()
    result = run_benchmark(save_to=SAVED)
    result["wall_seconds"] = time.perf_counter() - t0
    n = result["examples"]
    print(f"Promoter leave-one-out errors ({n} examples)")
    print(f"{'system':<18} {'ours':>8} {'published':>10} {'seconds':>8}")
    for key, label in (
        ("untrained_theory", "untrained theory"),
        ("kbann", "KBANN"),
        ("backprop", "backprop (MLP)"),
    ):
        pub = PUBLISHED[key]
        pub_s = f"{pub}/{n}" if pub is not None else "-"
        row = result[key]
        print(f"{label:<18} {row['errors']:>4}/{n} {pub_s:>10} {row['seconds']:>8.1f}")
    if "kbann_seed_spread" in result:
        spread = result["kbann_seed_spread"]
        print(f"KBANN over seeds {spread['seeds']}: {spread['errors']}")
    final = result["final_net"]
    print(
        f"final net: {final['nodes']} nodes, {final['links']} links, "
        f"training errors {final['training_errors']}/{n}, saved to {final.get('saved')}"
    )
    print(f"wall time {result['wall_seconds']:.1f} s")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    return result


if __name__ == "__main__":
    main()
