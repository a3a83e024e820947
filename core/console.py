"""What the headless commands share: the one-line user error, an argparse parser that raises it,
and the one progress bar (tqdm on stderr).

Subcommands that live next to what they run (``core.distributed.sweep``) import this module,
not ``core.cli``, so the CLI can import them without an import cycle.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from tqdm import tqdm


class CliError(Exception):
    """A user error on the command line or in an input file: one line, exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors raise :class:`CliError` (no usage dump)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise CliError(message)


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


__all__ = ["CliError", "OneLineParser", "progress_bar"]
