"""Promoter benchmark: leave-one-out errors of the theory, KBANN and plain backprop.

Run with ``python -m bench.kbann_bench [--seeds N]``; prints the table, writes
bench/results/kbann.json and saves the trained KBANN net to saved_nets/promoters_kbann.json.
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


def main(spread_seeds: int = 1) -> dict:
    """Run the benchmark, print the table and write the results; returns them."""
    t0 = time.perf_counter()
    result = run_benchmark(save_to=SAVED, spread_seeds=spread_seeds)
    result["wall_seconds"] = time.perf_counter() - t0
    n = result["examples"]
    print(f"Promoter leave-one-out errors ({n} examples)")
    print(f"{'system':<34} {'ours':>8} {'published':>10} {'seconds':>8}")
    kb = result["kbann"]
    rows = [
        ("untrained theory (omega 4)", result["untrained_theory"], PUBLISHED["untrained_theory"]),
        ("KBANN, omega by inner 5-fold CV", kb, PUBLISHED["kbann"]),
        ("backprop (MLP 228-4-1)", result["backprop"], PUBLISHED["backprop"]),
    ]
    for label, row, pub in rows:
        pub_s = f"{pub}/{n}" if pub is not None else "-"
        print(f"{label:<34} {row['errors']:>4}/{n} {pub_s:>10} {row['seconds']:>8.1f}")
    print(f"  omega chosen by the 106 folds: {kb['chosen']}; misclassified: {kb['wrong']}")
    fixed = ", ".join(f"omega {om}: {e}" for om, e in kb["fixed_omega_errors"].items())
    print(f"  (for information, fixed omega for every fold: {fixed})")
    if "kbann_seed_spread" in result:
        spread = result["kbann_seed_spread"]
        print(f"KBANN over seeds {spread['seeds']}: {spread['errors']}")
    final = result["final_net"]
    print(
        f"final net: omega {final['omega']} (inner-CV log-loss {final['omega_scores']}), "
        f"{final['nodes']} nodes, {final['links']} links, "
        f"training errors {final['training_errors']}/{n}, saved to {final.get('saved')}"
    )
    print(f"wall time {result['wall_seconds']:.1f} s")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    return result


def cli(argv: list[str] | None = None) -> int:
    """``python -m bench.kbann_bench``: exit 0, or 2 with one ``error:`` line for bad input
    (a bad ``--seeds``, a missing or malformed data file or theory; the data directory is
    ``$MICROPSI_DATA_DIR`` when set)."""
    import argparse
    import sys

    from core.console import positive_arg
    from core.errors import ProjectError

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--seeds",
        type=positive_arg,
        default=1,
        help="repeat the KBANN leave-one-out for this many seeds",
    )
    args = parser.parse_args(argv)
    try:
        main(args.seeds)
    except ProjectError as exc:  # TheoryError, DataError: the input, not the program
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(cli())
