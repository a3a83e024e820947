"""``python -m tests.fuzz [KIND ...] [--mutants N] [--seed S]``: fuzz and print the counts
(mutants, loaded, refused, classes found) and every class found with one mutant of it."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from .harness import budget, fuzz_seed, run
from .kinds import KINDS


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.fuzz", description=__doc__)
    p.add_argument("kinds", nargs="*", choices=[*KINDS, []], default=[])
    p.add_argument("--mutants", type=int, help="per kind (default: FUZZ_MUTANTS or the kind's)")
    p.add_argument("--seed", type=int, default=None, help="default: FUZZ_SEED or 1")
    args = p.parse_args(argv)
    found = 0
    for name in args.kinds or list(KINDS):
        kind = KINDS[name]
        n = args.mutants or budget(kind)
        seed = fuzz_seed() if args.seed is None else args.seed
        with tempfile.TemporaryDirectory() as tmp:
            report = run(kind, n, seed, Path(tmp))
        print(report.details(), flush=True)
        found += len(report.findings)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
