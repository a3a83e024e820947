"""The fuzz loop: mutate a seed file, hand it to the program, sort what happens.

Every mutant must end one of two ways: **loaded** (the kind's check loads it, runs it a few
steps, saves it, loads the save and finds the same state) or **refused** with the project's
error and a one-line message. Anything else is a *finding*: another exception (a crash), a
refusal with a multi-line or overlong message, a save that does not load back equal, a
numpy warning (an overflow: a non-finite value), or a mutant that takes longer than
``timeout`` seconds (a hang; scaled by TEST_TIMEOUT_SCALE, docs/testing.md). Findings are grouped into classes by exception type and the
innermost frame of the project's code, so one bug counts once however often it is hit.
"""

from __future__ import annotations

import logging
import os
import random
import signal
import time
import traceback
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from core.errors import ProjectError

from ..waiting import limit

#: Mutants per kind: FUZZ_MUTANTS overrides every kind's default budget; FUZZ_SEED the seed.
MUTANTS_ENV = "FUZZ_MUTANTS"
SEED_ENV = "FUZZ_SEED"
DUMP_ENV = "FUZZ_DUMP"  # a folder: the full text of the first mutant of each class found
MESSAGE_LIMIT = 600  # a refusal longer than this echoed too much (values are cut at 200)


class Mismatch(AssertionError):
    """A loaded mutant whose save did not load back to the same state (``key``: its class)."""

    def __init__(self, key: str, detail: str = "") -> None:
        super().__init__(key, detail)
        self.key = key
        self.detail = detail

    def __str__(self) -> str:
        return f"{self.key}: {self.detail}" if self.detail else self.key


class _Timeout(BaseException):
    pass


@dataclass
class Kind:
    """One file kind: seed documents, a mutator and the check of one mutant (returns normally
    when it loaded and round-tripped; raises the project's error when refused)."""

    name: str
    seeds: Callable[[], list[tuple[str, str]]]  # (file name, text)
    mutate: Callable[[random.Random, str, str], str]  # (rng, file name, text) -> mutant
    check: Callable[[str, str, Path], None]  # (file name, mutant text, scratch folder)
    default_mutants: int = 100


@dataclass
class Finding:
    key: str
    count: int
    message: str
    mutant: str


@dataclass
class Report:
    kind: str
    seed: int
    mutants: int = 0
    loaded: int = 0
    refused: int = 0
    seconds: float = 0.0
    findings: dict[str, Finding] = field(default_factory=dict)

    def line(self) -> str:
        return (
            f"{self.kind}: {self.mutants} mutants (seed {self.seed}), {self.loaded} loaded, "
            f"{self.refused} refused, {len(self.findings)} classes found, {self.seconds:.1f} s"
        )

    def details(self) -> str:
        out = [self.line()]
        for f in self.findings.values():
            out.append(
                f"  [{f.count}x] {f.key}\n      {f.message[:300]}\n      mutant: {f.mutant!r}"
            )
        return "\n".join(out)


def budget(kind: Kind) -> int:
    return int(os.environ.get(MUTANTS_ENV) or kind.default_mutants)


def fuzz_seed() -> int:
    return int(os.environ.get(SEED_ENV) or 1)


def _site(exc: BaseException) -> str:
    """The innermost frame of the project's code (core/, app/) in the exception's traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    mine = [f for f in frames if "/core/" in f.filename or "/app/" in f.filename]
    f = (mine or frames or [None])[-1]
    if f is None:
        return "?"
    path = f.filename.split("/core/", 1)[-1] if "/core/" in f.filename else f.filename
    return f"{path}:{f.name}"


def _refusal_problem(exc: ProjectError) -> str | None:
    text = str(exc)
    if "\n" in text or "\r" in text:
        return "refusal message has several lines"
    if len(text) > MESSAGE_LIMIT:
        return f"refusal message of {len(text)} characters"
    if "Traceback" in text:
        return "refusal message holds a traceback"
    return None


def run(kind: Kind, mutants: int, seed: int, scratch: Path, timeout: float | None = None) -> Report:
    """Fuzz ``kind`` with ``mutants`` mutants from ``seed``; findings are in the report. A
    mutant taking longer than ``timeout`` (default 30 s times TEST_TIMEOUT_SCALE) is a hang."""
    if timeout is None:
        timeout = limit(30.0)
    rng = random.Random(seed)
    seeds = kind.seeds()
    report = Report(kind.name, seed)
    t0 = time.perf_counter()

    def alarm(signum, frame):  # noqa: ANN001
        raise _Timeout()

    old = signal.signal(signal.SIGALRM, alarm)
    logging.disable(logging.WARNING)  # adapters warn about unknown DataSources of mutants
    try:
        for n in range(mutants):
            name, text = rng.choice(seeds)
            mutant = kind.mutate(rng, name, text)
            work = scratch / f"m{n}"
            work.mkdir(parents=True, exist_ok=True)
            key = message = None
            signal.setitimer(signal.ITIMER_REAL, timeout)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RuntimeWarning)
                    kind.check(name, mutant, work)
                report.loaded += 1
            except ProjectError as exc:
                problem = _refusal_problem(exc)
                if problem is None:
                    report.refused += 1
                else:
                    key, message = problem, str(exc)
            except Mismatch as exc:
                key, message = f"save/reload: {exc.key}", exc.detail
            except _Timeout:
                key, message = f"hang (over {timeout:g} s)", ""
            except RuntimeWarning as exc:
                key, message = f"RuntimeWarning at {_site(exc)}", str(exc)
            except BaseException as exc:  # noqa: BLE001 - every other outcome is a finding
                if isinstance(exc, KeyboardInterrupt):
                    raise
                key = f"{type(exc).__name__} at {_site(exc)}"
                message = f"{exc}"
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
            report.mutants += 1
            if key is not None:
                f = report.findings.get(key)
                if f is None:
                    report.findings[key] = Finding(key, 1, message or "", mutant[:400])
                    dump = os.environ.get(DUMP_ENV)
                    if dump:
                        out = Path(dump) / f"{kind.name}-{seed}-{n}-{name}"
                        out.parent.mkdir(parents=True, exist_ok=True)
                        out.write_text(mutant, encoding="utf-8", errors="surrogatepass")
                else:
                    f.count += 1
    finally:
        signal.signal(signal.SIGALRM, old)
        logging.disable(logging.NOTSET)
    report.seconds = time.perf_counter() - t0
    return report
