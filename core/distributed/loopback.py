"""A Ray cluster of several nodes on this machine's loopback interface, for trying the cluster
path (``--address``) on one machine and for the multi-node tests::

    python -m core.distributed.loopback --workers 1 --resources '{"node2": 2}'

prints one JSON line (the head's ``address``, the Ray Client ``client`` address, the
``token`` file drivers need in ``RAY_AUTH_TOKEN_PATH``, ``tmpdir`` for ``RAY_TMPDIR`` so that
``--address auto`` finds it, and the node ids) and keeps the cluster up until its standard
input closes or it gets SIGINT/SIGTERM.

Every node binds to 127.0.0.1 only, on free ports, with its own temp dir, token
authentication and no dashboard. ``ray start`` cannot do this on Linux: it maps 127.0.0.1
to the machine's outward address unless Ray's loopback switch is on, and with the switch on
it refuses to start a second node; Ray's own ``ray.cluster_utils.Cluster`` starts the nodes.
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import signal
import socket
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any


def free_port() -> int:
    """A port nobody listens on at 127.0.0.1 just now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _environment(root: Path) -> Path:
    """This process's Ray settings (inherited by the nodes): no usage statistics, loopback,
    a token of this cluster's own, Ray's files under ``root``."""
    (root / "ray").mkdir(exist_ok=True)  # where Ray keeps the address `auto` reads
    token = root / "auth_token"
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    os.environ.update(
        {
            "RAY_USAGE_STATS_ENABLED": "0",
            "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
            "RAY_AUTH_MODE": "token",
            "RAY_AUTH_TOKEN_PATH": str(token),
            "RAY_TMPDIR": str(root),
        }
    )
    return token


def start(
    root: Path, head_cpus: int, workers: int, worker_cpus: int, resources: dict[str, float]
) -> tuple[Any, dict[str, Any]]:
    """Start the head and ``workers`` worker nodes (each with ``resources``); returns Ray's
    Cluster object and the JSON-able description printed by ``main``."""
    token = _environment(root)
    from ray.cluster_utils import Cluster

    loopback = {"node_ip_address": "127.0.0.1"}
    client_port = free_port()
    head = {
        **loopback,
        "num_cpus": head_cpus,
        "include_dashboard": False,
        "gcs_server_port": free_port(),
        "ray_client_server_port": client_port,
        # The client server starts its per-driver servers through this agent: a fixed port.
        "runtime_env_agent_port": free_port(),
        "dashboard_agent_listen_port": free_port(),
        "temp_dir": str(root / "head"),
    }
    try:
        cluster = Cluster(initialize_head=True, head_node_args=head, enable_token_auth=True)
    except TypeError:  # a Ray without token authentication
        cluster = Cluster(initialize_head=True, head_node_args=head)
    nodes = []
    try:
        for i in range(workers):
            nodes.append(
                cluster.add_node(
                    **loopback,
                    num_cpus=worker_cpus,
                    resources=dict(resources),
                    runtime_env_agent_port=free_port(),
                    dashboard_agent_listen_port=free_port(),
                    temp_dir=str(root / f"worker{i + 1}"),
                )
            )
        cluster.wait_for_nodes()
    except BaseException:
        cluster.shutdown()
        raise
    info = {
        "address": cluster.address,
        "client": f"ray://127.0.0.1:{client_port}",
        "token": str(token),
        "tmpdir": str(root),
        "head": cluster.head_node.node_id,
        "workers": [n.node_id for n in nodes],
    }
    return cluster, info


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m core.distributed.loopback", description=__doc__)
    p.add_argument("--workers", type=int, default=1, help="worker nodes besides the head")
    p.add_argument("--head-cpus", type=int, default=1, help="CPU slots of the head node")
    p.add_argument("--worker-cpus", type=int, default=2, help="CPU slots of each worker node")
    p.add_argument("--resources", default="{}", help="JSON: custom resources of each worker")
    p.add_argument("--root", help="folder for Ray's files (default: a new one in /tmp)")
    args = p.parse_args(argv)
    from .cluster import resources_option

    try:
        resources = resources_option(args.resources)
    except ValueError as exc:
        p.error(str(exc))
    # Ray's socket paths must stay short: the default root is a short folder in /tmp.
    root = Path(args.root or tempfile.mkdtemp(prefix="mpray-", dir="/tmp")).resolve()
    root.mkdir(parents=True, exist_ok=True)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    cluster, info = start(root, args.head_cpus, args.workers, args.worker_cpus, resources)
    try:
        print(json.dumps(info), flush=True)

        def until_stdin_closes() -> None:
            sys.stdin.read()
            stop.set()

        threading.Thread(target=until_stdin_closes, daemon=True).start()
        stop.wait()
    finally:
        cluster.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
