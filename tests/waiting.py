"""How tests wait: for the condition they need, never for a fixed time.

Every time limit in the suite's waits is a number of seconds times ``TEST_TIMEOUT_SCALE``
(an environment variable, default 1). The limits are generous by default (a wait that
passes returns as soon as its condition holds, so a generous limit costs nothing); raise the
scale on a machine slower or busier than a loaded 2-core one (``make test-load`` runs the
suite beside two CPU-bound processes).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

DEFAULT_TIMEOUT = 60.0  # seconds before scaling: one wait for one condition


def _scale() -> float:
    raw = os.environ.get("TEST_TIMEOUT_SCALE", "1")
    try:
        scale = float(raw)
    except ValueError:
        raise ValueError(f"TEST_TIMEOUT_SCALE={raw!r} is not a number") from None
    if not scale > 0:
        raise ValueError(f"TEST_TIMEOUT_SCALE={raw!r} must be positive")
    return scale


SCALE = _scale()


def limit(seconds: float = DEFAULT_TIMEOUT) -> float:
    """A time limit of ``seconds`` on a loaded 2-core machine, scaled by TEST_TIMEOUT_SCALE."""
    return seconds * SCALE


def wait_until(
    cond: Callable[[], Any],
    timeout: float = DEFAULT_TIMEOUT,
    what: str = "condition",
    interval: float = 0.05,
    detail: Callable[[], object] | None = None,
) -> Any:
    """Poll ``cond()`` until it is truthy and return its value; fail after ``limit(timeout)``,
    naming ``what`` and then what ``detail()`` says of the state then (what was seen)."""
    end = time.monotonic() + limit(timeout)
    while True:
        value = cond()
        if value:
            return value
        if time.monotonic() >= end:
            seen = "" if detail is None else f": {detail()}"
            raise AssertionError(f"timed out after {limit(timeout):g} s waiting for {what}{seen}")
        time.sleep(interval)
