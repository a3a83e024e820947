"""A stand-in environment for editor tests (the shipped app has none: a net's sensors are fed
by the world or by nothing)."""

from __future__ import annotations

import math
from collections.abc import Callable

from core.nodenet import Nodenet


def pulse_driver(period: int = 10) -> Callable[[Nodenet], None]:
    """DataSource ``light`` is on for half of every ``period`` steps; ``drive`` is a sine."""

    def before_step(net: Nodenet) -> None:
        on = 1.0 if (net.step_count % period) < period // 2 else 0.0
        net.set_datasources({"light": on, "drive": math.sin(0.4 * net.step_count)})

    return before_step
