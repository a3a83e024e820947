"""Deprecated alias: experiment sweeps live in :mod:`core.distributed.sweep`."""

from __future__ import annotations

import warnings

from core.distributed.sweep import *  # noqa: F403
from core.distributed.sweep import __all__  # noqa: F401

warnings.warn(
    "core.sweep moved to core.distributed.sweep; import it from there",
    DeprecationWarning,
    stacklevel=2,
)
