"""Suite-wide: every test's hard time limit (pytest-timeout) scales with TEST_TIMEOUT_SCALE.

pyproject.toml sets ``timeout`` (seconds per test, a backstop against a hung test); a test
may set its own with ``@pytest.mark.timeout(s)``. Both are multiplied by the scale, as the
waits in ``tests/waiting.py`` are.
"""

from __future__ import annotations

from typing import Any

import pytest

from tests.waiting import SCALE


def pytest_collection_modifyitems(config: Any, items: list[pytest.Item]) -> None:
    if SCALE == 1:
        return
    base = float(config.getini("timeout") or 0)
    for item in items:
        own = item.get_closest_marker("timeout")
        seconds = float(own.args[0]) if own is not None and own.args else base
        if seconds > 0:
            item.add_marker(pytest.mark.timeout(seconds * SCALE), append=False)
