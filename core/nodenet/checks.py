"""Argument checks shared by the engine's public calls (each raises :class:`NodenetError`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import NodenetError


def finite(value: Any, what: str) -> float:
    """Return ``value`` as a float, or raise naming ``what`` if it is not a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise NodenetError(f"{what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise NodenetError(f"{what} must be finite, got {value!r}")
    return v


def floats(values: Any, what: str) -> np.ndarray:
    """``values`` as a float array, or raise naming ``what`` and the values (e.g. a string)."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise NodenetError(f"{what} must be numbers, got {values!r}") from None


def position(value: Sequence[float]) -> tuple[float, float]:
    """An (x, y) position; a third coordinate is accepted and dropped."""
    try:
        vals = list(value)
    except TypeError:
        raise NodenetError(f"position must be a pair of numbers, got {value!r}") from None
    if len(vals) not in (2, 3):
        raise NodenetError(f"position must have 2 coordinates, got {value!r}")
    return (finite(vals[0], "position x"), finite(vals[1], "position y"))


def count(value: Any, what: str) -> int:
    """A non-negative whole number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise NodenetError(f"{what} must be a non-negative integer, got {value!r}")
    return int(value)


def name(value: Any, what: str) -> str | None:
    """An optional name: None or a string."""
    if value is not None and not isinstance(value, str):
        raise NodenetError(f"{what} must be a string, got {value!r}")
    return value
