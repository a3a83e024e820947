"""Starting or joining Ray. Ray is an optional extra, so it is imported only here, lazily."""

from __future__ import annotations

import os
from types import ModuleType
from typing import Any

from core.errors import ProjectError

INSTALL_HINT = "Ray is not installed; install the extra with: pip install .[distributed]"


_LOOPBACK_SWITCH = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


class RayMissing(ProjectError, ImportError):
    """Ray is needed for this and is not installed."""


def import_ray() -> ModuleType:
    """``import ray``, or RayMissing with the install hint."""
    try:
        import ray
    except ImportError:
        raise RayMissing(INSTALL_HINT) from None
    return ray


def ensure_ray(address: str | None = None, num_cpus: int | None = None, **kwargs: Any) -> Any:
    """Connect to Ray once per process: a new local instance on 127.0.0.1 by default (with
    ``num_cpus`` worker slots), or the cluster at ``address``. Reuses a running connection."""
    # Ray's usage statistics are sent to an outside server by default: never from here.
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    if not address:
        # Ray on Linux maps 127.0.0.1 to the machine's outward address; this switch (read by
        # Ray and inherited by its processes) keeps a local instance on loopback.
        os.environ[_LOOPBACK_SWITCH] = "0"
    ray = import_ray()
    if ray.is_initialized():
        return ray
    options: dict[str, Any] = {
        "include_dashboard": False,
        "log_to_driver": False,
        "ignore_reinit_error": True,
        "configure_logging": False,
    }
    options.update(kwargs)
    if address:
        ray.init(address=address, **options)
    else:
        # Local only: bind to loopback and never pick up RAY_ADDRESS from the environment.
        os.environ.pop("RAY_ADDRESS", None)
        try:
            from ray._private import ray_constants

            ray_constants.ENABLE_RAY_CLUSTER = False  # when ray was imported before the switch
        except (ImportError, AttributeError):
            pass
        ray.init(
            address="local",
            num_cpus=num_cpus or os.cpu_count() or 1,
            _node_ip_address="127.0.0.1",
            **options,
        )
    return ray
