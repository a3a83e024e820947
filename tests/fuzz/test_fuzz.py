"""Fuzz every file kind the program reads with a fixed budget (issue 16, item 4).

Every mutant must load, step, save and load back to the same state, or be refused with the
project's error and a one-line message. ``FUZZ_MUTANTS=N`` (per kind) and ``FUZZ_SEED=S`` run a
larger or different campaign; ``python -m tests.fuzz`` prints the counts and the classes found.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from .harness import budget, fuzz_seed, run
from .kinds import KINDS


@pytest.mark.parametrize("name", list(KINDS))
def test_every_mutant_loads_and_round_trips_or_is_refused(name: str, tmp_path: Path) -> None:
    kind = KINDS[name]
    report = run(kind, budget(kind), fuzz_seed(), tmp_path)
    assert report.mutants == budget(kind)
    # The budget is spent on both outcomes: mutants that load and mutants that are refused.
    assert report.loaded > 0 and report.refused > 0, report.line()
    assert not report.findings, report.details()


@pytest.mark.parametrize("name", list(KINDS))
def test_every_seed_file_loads_and_round_trips(name: str, tmp_path: Path) -> None:
    kind = KINDS[name]
    for k, (file, text) in enumerate(kind.seeds()):
        work = tmp_path / str(k)
        work.mkdir()
        kind.check(file, text, work)
