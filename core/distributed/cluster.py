"""Starting or joining Ray. Ray is an optional extra, so it is imported only here, lazily.

``ensure_ray(address)`` takes what ``--address`` takes:

* nothing: a new local instance bound to 127.0.0.1 (``num_cpus`` worker slots);
* ``HOST:PORT``: a running cluster's head (GCS port, 6379 by default); this machine must be one
  of the cluster's nodes (``ray start`` ran here);
* ``auto``: the cluster ``ray start`` started last on this machine (or ``RAY_ADDRESS``);
* ``ray://HOST:PORT``: Ray Client (the head's client server, port 10001 by default), from a
  machine outside the cluster.

Joining a cluster ships this project's code to the workers (``project_runtime_env``), so they
need Python, Ray and the project's dependencies, not the project. A cluster that does not
answer gives ``ClusterUnreachable`` (one line) within ``CONNECT_TIMEOUT`` seconds
(``$MICROPSI_CONNECT_TIMEOUT`` sets another limit).
"""

from __future__ import annotations

import ipaddress
import json
import logging
import os
import shutil
import socket
import tempfile
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType
from typing import Any

from core.errors import ProjectError

INSTALL_HINT = "Ray is not installed; install the extra with: pip install .[distributed]"
CONNECT_TIMEOUT = 15.0  # seconds from the first packet to a joined cluster, or an error
TIMEOUT_VARIABLE = "MICROPSI_CONNECT_TIMEOUT"  # a slow cluster (or a busy machine) waits longer

_LOOPBACK_SWITCH = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
_ADDRESS_FORMS = "HOST:PORT, auto or ray://HOST:PORT"


def connect_timeout() -> float:
    """Seconds to wait for a cluster to answer: ``$MICROPSI_CONNECT_TIMEOUT`` if set (a
    positive number), else ``CONNECT_TIMEOUT``."""
    raw = os.environ.get(TIMEOUT_VARIABLE)
    if raw is None or not raw.strip():
        return CONNECT_TIMEOUT
    try:
        value = float(raw)
    except ValueError:
        value = float("nan")
    if not (value > 0 and value < 1e6):
        raise ClusterUnreachable(
            f"{TIMEOUT_VARIABLE}={raw!r}: expected a positive number of seconds below 1e6"
        )
    return value


class RayMissing(ProjectError, ImportError):
    """Ray is needed for this and is not installed."""


class ClusterUnreachable(ProjectError, ConnectionError):
    """The Ray cluster at an address could not be joined; the message is one line that names
    the address and the reason."""


def import_ray() -> ModuleType:
    """``import ray``, or RayMissing with the install hint."""
    try:
        import ray
    except ImportError:
        raise RayMissing(INSTALL_HINT) from None
    return ray


def parse_address(address: str) -> tuple[bool, str, int]:
    """(Ray Client?, host, port) of ``HOST:PORT`` or ``ray://HOST:PORT``; ValueError else."""
    text = address.strip()
    client = text.startswith("ray://")
    rest = text[len("ray://") :] if client else text
    host, sep, port = rest.rpartition(":")
    host = host.strip("[]")  # [::1]:6379
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536 or "/" in rest:
        raise ValueError(f"--address {address!r}: expected {_ADDRESS_FORMS}")
    return client, host, int(port)


def is_loopback(host: str) -> bool:
    """True for localhost and every 127.x.x.x / ::1 address."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def resources_option(text: str | None) -> dict[str, float]:
    """``--resources '{"NAME": AMOUNT, ...}'``: the Ray resources every task and actor of a run
    asks for (custom resources pin work to the nodes started with them); ValueError names
    the problem."""
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"--resources: not JSON ({exc.msg})") from None
    if not isinstance(value, dict):
        raise ValueError("--resources: expected a JSON object of resource name -> amount")
    out: dict[str, float] = {}
    for name, amount in value.items():
        if name in ("CPU", "GPU", "memory"):
            raise ValueError(f"--resources: {name!r} is not a custom resource")
        if isinstance(amount, bool) or not isinstance(amount, int | float) or not amount > 0:
            raise ValueError(f"--resources: {name!r} needs a positive amount, got {amount!r}")
        out[str(name)] = float(amount)
    return out


def _stage_project(root: Path) -> Path:
    """A folder holding a copy of the ``core`` package (what workers import), without caches."""
    import core

    stage = Path(tempfile.mkdtemp(prefix="micropsi-ship-", dir=root))
    shutil.copytree(
        Path(core.__file__).resolve().parent,
        stage / "core",
        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
    )
    return stage


def project_runtime_env(stage: Path, extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``runtime_env`` that carries the project's code to workers: ``stage`` (a copy of
    the ``core`` package) as the working directory, merged with the user's ``extra`` (e.g.
    ``{"pip": [...]}`` to install the dependencies on nodes that lack them). Given their own
    ``working_dir``, the copy goes in ``py_modules`` instead. Workers import this copy before
    anything installed on the node, so they run exactly the driver's code."""
    env = dict(extra or {})
    if "working_dir" in env:
        env["py_modules"] = [*env.get("py_modules", []), str(stage / "core")]
    else:
        env["working_dir"] = str(stage)
    env["env_vars"] = {"RAY_USAGE_STATS_ENABLED": "0", **dict(env.get("env_vars") or {})}
    return env


def _one_line(exc: BaseException) -> str:
    """The exception's first line, and its last when it has more (a server's traceback ends
    with the reason)."""
    lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
    text = lines[0] if lines else ""
    if len(lines) > 1:
        text = f"{text} {lines[-1]}"
    return f"{type(exc).__name__}: {text}"[:300]


def _server_start_failed(exc: BaseException) -> bool:
    """Ray Client's head could not start this driver's server (it starts one per driver; a
    busy head can miss its own deadline for that): a new connection gets a new server."""
    return isinstance(exc, ConnectionAbortedError) and "Initialization failure from server" in str(
        exc
    )


class _HideThreadWarning(logging.Filter):
    """Ray warns that it sets no SIGTERM handler when it connects from a thread: expected."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "SIGTERM handler is not set" not in record.getMessage()


def _resolve_auto() -> str:
    env = os.environ.get("RAY_ADDRESS", "").strip()
    if env and env != "auto":
        return env
    try:
        from ray._private.services import get_ray_address_from_environment
    except ImportError:  # another Ray version: let ray.init find it
        return "auto"
    try:
        found = get_ray_address_from_environment("auto", None)
    except ConnectionError:
        found = None
    except Exception:  # a changed private API: let ray.init find it
        return "auto"
    if not found or found == "auto":
        raise ClusterUnreachable(
            "--address auto: no Ray cluster runs on this machine (start one with "
            "`ray start --head`, or give HOST:PORT)"
        )
    return str(found)


def check_address(address: str) -> None:
    """Refuse at once an ``--address`` that is not HOST:PORT, auto or ray://HOST:PORT, or at
    which nothing listens (ClusterUnreachable, one line); needs no Ray. ``auto`` is left to
    :func:`ensure_ray`."""
    target = address.strip()
    if target == "auto":
        return
    try:
        _, host, port = parse_address(target)
    except ValueError as exc:
        raise ClusterUnreachable(str(exc)) from None
    _probe(target, host, port, time.monotonic() + connect_timeout())


def _probe(address: str, host: str, port: int, deadline: float) -> None:
    """Fail fast when nothing listens at host:port (Ray itself would retry for minutes)."""
    try:
        with socket.create_connection((host, port), timeout=max(0.1, deadline - time.monotonic())):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        if isinstance(exc, TimeoutError | socket.timeout):
            reason = f"no answer within {connect_timeout():g} s"
        raise ClusterUnreachable(f"cannot reach the Ray cluster at {address} ({reason})") from None


def _local_only(ray: ModuleType) -> None:
    """Keep Ray's node on loopback: Ray on Linux maps 127.0.0.1 to the machine's outward
    address unless this switch (read by Ray and inherited by its processes) is off."""
    os.environ[_LOOPBACK_SWITCH] = "0"
    try:
        from ray._private import ray_constants

        ray_constants.ENABLE_RAY_CLUSTER = False  # when ray was imported before the switch
    except (ImportError, AttributeError):
        pass


RETRY_PAUSE = 1.0  # seconds between two tries to join through Ray Client


def _join(ray: ModuleType, address: str, options: dict[str, Any], deadline: float) -> None:
    """``ray.init(address)`` with a deadline: Ray retries a silent cluster for minutes. A Ray
    Client head that failed to start this driver's server is asked again until the deadline."""
    while True:
        exc = _join_once(ray, address, options, deadline)
        if exc is None:
            return
        if _server_start_failed(exc) and time.monotonic() + RETRY_PAUSE < deadline:
            time.sleep(RETRY_PAUSE)
            continue
        hint = f" ({INSTALL_HINT})" if isinstance(exc, ImportError) else ""
        raise ClusterUnreachable(
            f"cannot join the Ray cluster at {address}: {_one_line(exc)}{hint}"
        ) from None


def _join_once(
    ray: ModuleType, address: str, options: dict[str, Any], deadline: float
) -> BaseException | None:
    """One ``ray.init``: None when joined, else what it raised; raises ClusterUnreachable
    when it did not return by the deadline."""
    box: dict[str, BaseException] = {}

    def connect() -> None:
        try:
            ray.init(address=address, **options)
        except BaseException as exc:  # handed to the caller's thread
            box["error"] = exc

    hide = _HideThreadWarning()
    ray_log = logging.getLogger("ray._private.worker")
    ray_log.addFilter(hide)
    try:
        thread = threading.Thread(target=connect, name="ray-connect", daemon=True)
        thread.start()
        thread.join(max(0.1, deadline - time.monotonic()))
    finally:
        ray_log.removeFilter(hide)
    if thread.is_alive():
        hint = (
            ""
            if address.startswith("ray://")
            else ("; is this machine one of its nodes? From elsewhere use ray://HEAD:10001")
        )
        raise ClusterUnreachable(
            f"the Ray cluster at {address} did not answer within {connect_timeout():g} s{hint}"
        )
    return box.get("error")


def ensure_ray(
    address: str | None = None,
    num_cpus: int | None = None,
    *,
    runtime_env: Mapping[str, Any] | None = None,
    ship_code: bool = True,
    **kwargs: Any,
) -> Any:
    """Connect to Ray once per process and return the ``ray`` module: a new local instance on
    127.0.0.1 by default, or the cluster at ``address`` (see the module docstring). Joining a
    cluster ships the project's code (``ship_code``) with the user's ``runtime_env``. Reuses a
    running connection. ClusterUnreachable when the cluster cannot be joined."""
    # Ray's usage statistics are sent to an outside server by default: never from here.
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    ray = import_ray()
    if ray.is_initialized():
        return ray
    options: dict[str, Any] = {
        "log_to_driver": False,
        "ignore_reinit_error": True,
        "configure_logging": False,
    }
    options.update(kwargs)
    if not address:
        _local_only(ray)
        # Local only: bind to loopback and never pick up RAY_ADDRESS from the environment.
        os.environ.pop("RAY_ADDRESS", None)
        if runtime_env:
            options["runtime_env"] = dict(runtime_env)
        ray.init(
            address="local",
            num_cpus=num_cpus or os.cpu_count() or 1,
            include_dashboard=False,
            _node_ip_address="127.0.0.1",
            **options,
        )
        return ray
    deadline = time.monotonic() + connect_timeout()
    target = _resolve_auto() if address.strip() == "auto" else address.strip()
    if target != "auto":
        try:
            client, host, port = parse_address(target)
        except ValueError as exc:
            raise ClusterUnreachable(str(exc)) from None
        _probe(target, host, port, deadline)
        if not client and is_loopback(host):
            # A cluster on loopback: this driver's node is on loopback too (else Ray looks for
            # the cluster at the machine's outward address and waits for ever).
            _local_only(ray)
            options["_node_ip_address"] = "127.0.0.1" if host == "localhost" else host
    stage = _stage_project(Path(tempfile.gettempdir())) if ship_code else None
    try:
        if stage is not None:
            options["runtime_env"] = project_runtime_env(stage, runtime_env)
        elif runtime_env:
            options["runtime_env"] = dict(runtime_env)
        _join(ray, target, options, deadline)
    finally:
        if stage is not None:  # uploaded by ray.init; the workers fetch it from the cluster
            shutil.rmtree(stage, ignore_errors=True)
    return ray


def node_id() -> str:
    """The Ray node this process runs on (for tests and reports)."""
    return import_ray().get_runtime_context().get_node_id()
