"""Suite-wide time limits: none that judge speed, and the rest scaled by TEST_TIMEOUT_SCALE.

* pyproject.toml sets ``timeout`` (seconds per test, a backstop against a hung test); a test
  may set its own with ``@pytest.mark.timeout(s)``. Both are multiplied by the scale, as the
  waits in ``tests/waiting.py`` are.
* Hypothesis judges no example by its duration (``deadline=None``) and does not fail a test
  because generating its data was slow (``HealthCheck.too_slow``): on a busy machine an example
  took 430 ms against the default 200 ms deadline. Speed is the benchmarks' business; a test's
  own ``@settings`` still override this.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

from tests.waiting import SCALE

settings.register_profile("suite", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("suite")


def _xdist_group(item: pytest.Item) -> str | None:
    """The group of tests one pytest-xdist worker runs together (``--dist loadgroup``).

    Tests that use Ray run in one worker (one local Ray instance, one loopback cluster at a
    time); the tests of a module with a module-scoped fixture (a browser, a server, a cluster)
    stay in one worker, so the fixture is built once. Other tests go wherever a worker is free.
    """
    defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
    path = Path(str(item.fspath))
    if "distributed" in path.parts or {"ray_session", "ray_local"} & set(defs):
        return "ray"
    for fixturedefs in defs.values():
        fixture = fixturedefs[-1]
        if fixture.scope == "module" and fixture.baseid:
            return item.nodeid.split("::")[0]
    return None


def pytest_collection_modifyitems(config: Any, items: list[pytest.Item]) -> None:
    for item in items:
        group = _xdist_group(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
    if SCALE == 1:
        return
    base = float(config.getini("timeout") or 0)
    for item in items:
        own = item.get_closest_marker("timeout")
        seconds = float(own.args[0]) if own is not None and own.args else base
        if seconds > 0:
            item.add_marker(pytest.mark.timeout(seconds * SCALE), append=False)
