"""One local Ray instance for all distributed tests (Ray startup is the expensive part)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

import pytest


def ray_required() -> bool:
    """In CI a missing Ray must fail the tests, not skip them."""
    return bool(
        os.environ.get("REQUIRE_RAY")
        or os.environ.get("REQUIRE_BROWSER") == "1"
        or os.environ.get("CI", "").lower() == "true"
    )


def need_ray() -> Any:
    if ray_required():
        import ray  # fails loudly in CI

        return ray
    return pytest.importorskip("ray")


@pytest.fixture(scope="session")
def ray_session() -> Iterator[Any]:
    ray = need_ray()
    from core.distributed.cluster import ensure_ray

    ensure_ray(num_cpus=2)
    yield ray
    ray.shutdown()
