"""Argument checks shared by the engine's public calls (each raises :class:`NodenetError`).

They apply the project's validation layer (core/validation.py) to the engine's values:
numbers that configure a net are finite and at most ``MAX_MAGNITUDE`` in size, names are text
that can be saved, node states are JSON values that can be saved and read back equal."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..validation import (
    MAX_MAGNITUDE,
    NET_DEPTH,
    DocumentError,
    check_tree,
    describe,
    text_error,
)
from .errors import NodenetError

#: How deep a node's state may nest: a net file keeps it at $.nodes[k].state, three parts
#: down, and nests at most NET_DEPTH levels.
STATE_DEPTH = NET_DEPTH - 3


def finite(value: Any, what: str, bounded: bool = True) -> float:
    """Return ``value`` as a float, or raise naming ``what`` if it is not a finite number (or,
    when ``bounded``, larger in size than ``MAX_MAGNITUDE``: what configures a net)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise NodenetError(f"{what} must be a number, got {describe(value)}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond float's range
        raise NodenetError(f"{what} must be finite, got {describe(value)}") from None
    if not math.isfinite(v):
        raise NodenetError(f"{what} must be finite, got {value!r}")
    if bounded and abs(v) > MAX_MAGNITUDE:
        raise NodenetError(
            f"{what} must be between -{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g}, got {v!r}"
        )
    return v


def bounded(values: np.ndarray, what: str) -> None:
    """Raise unless every value is finite and at most ``MAX_MAGNITUDE`` in size."""
    bad = ~np.isfinite(values) | (np.abs(values) > MAX_MAGNITUDE)
    if bad.any():
        v = values[bad].flat[0]
        limit = f"between -{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g}"
        raise NodenetError(f"{what} must be finite and {limit}, got {float(v)!r}")


def state(value: Any, what: str) -> dict[str, Any]:
    """A node state: a mapping of JSON values that can be saved and read back equal."""
    if not isinstance(value, dict):
        try:
            value = dict(value)
        except (TypeError, ValueError):
            raise NodenetError(f"{what} must be a mapping, got {describe(value)}") from None
    try:
        check_tree(value, max_depth=STATE_DEPTH)
    except DocumentError as exc:
        where = exc.where.removeprefix("$").removeprefix(".")
        raise NodenetError(f"{what}{' at ' + where if where else ''}: {exc.problem}") from None
    return value


def floats(values: Any, what: str) -> np.ndarray:
    """``values`` as a float array, or raise naming ``what`` and the values (e.g. a string)."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise NodenetError(f"{what} must be numbers, got {describe(values)}") from None


def position(value: Sequence[float]) -> tuple[float, float]:
    """An (x, y) position; a third coordinate is accepted and dropped."""
    try:
        vals = list(value)
    except TypeError:
        raise NodenetError(f"position must be a pair of numbers, got {describe(value)}") from None
    if len(vals) not in (2, 3):
        raise NodenetError(f"position must have 2 coordinates, got {describe(value)}")
    return (finite(vals[0], "position x"), finite(vals[1], "position y"))


def text(value: Any, what: str) -> str:
    """A string that can be saved (no lone surrogates)."""
    if not isinstance(value, str):
        raise NodenetError(f"{what} must be a string, got {describe(value)}")
    bad = text_error(value)
    if bad:
        raise NodenetError(f"{what}: {bad}")
    return value


def count(value: Any, what: str) -> int:
    """A non-negative whole number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise NodenetError(f"{what} must be a non-negative integer, got {describe(value)}")
    return int(value)


def name(value: Any, what: str) -> str | None:
    """An optional name: None or a string that can be saved."""
    return None if value is None else text(value, what)
