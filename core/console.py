"""What the headless commands share: the one-line user error, an argparse parser that raises it,
and the one progress bar (tqdm on stderr).

Subcommands that live next to what they run (``core.distributed.sweep``) import this module,
not ``core.cli``, so the CLI can import them without an import cycle.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from tqdm import tqdm

from .errors import ProjectError, cut
from .validation import MAX_SEED


class CliError(ProjectError):
    """A user error on the command line or in an input file: one line, exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors raise :class:`CliError` (no usage dump)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise CliError(message)


def whole_number(text: str, low: int = 0, high: int | None = None) -> int:
    """An option's value as a whole number in ``low .. high``; argparse names the option."""
    try:
        value = int(text.strip(), 10) if text.strip().lstrip("+-").isdigit() else None
    except ValueError:  # more than Python's 4,300 digits
        value = None
    span = f"from {low} to {high}" if high is not None else f"of at least {low}"
    if value is None or value < low or (high is not None and value > high):
        raise argparse.ArgumentTypeError(
            f"must be a whole number {span}, got {cut(repr(text), 60)}"
        )
    return value


def count_arg(text: str) -> int:
    """``--steps``, ``--ticks``: a whole number >= 0."""
    return whole_number(text, 0)


def seed_arg(text: str) -> int:
    """``--seed``: a whole number 0 .. 2**63 - 1 (what the file formats accept as a seed)."""
    return whole_number(text, 0, MAX_SEED)


def positive_arg(text: str) -> int:
    """``--workers``: a whole number >= 1."""
    return whole_number(text, 1)


def progress_bar(total: int, unit: str, stream: TextIO, show: bool) -> tqdm:
    """A bar ``[####......] 7/12 runs, 1 retried (00:03<00:02)`` on ``stream``; a no-op unless
    ``show`` (callers pass "stream is a terminal, or asked for, and not --quiet").

    The bar is 30 characters wide whatever the terminal, so logs of it stay comparable.
    """
    return tqdm(
        total=total,
        unit=unit,
        file=stream,
        disable=not show,
        ascii=".#",
        bar_format="[{bar:30}] {n_fmt}/{total_fmt} " + unit + "{postfix} ({elapsed}<{remaining})",
        mininterval=0.1,
        leave=True,
    )


__all__ = [
    "CliError",
    "OneLineParser",
    "count_arg",
    "positive_arg",
    "progress_bar",
    "seed_arg",
    "whole_number",
]
