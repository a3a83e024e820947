"""The command-line options every distributed command shares (``sweep``, ``world run --ray``)."""

from __future__ import annotations

import argparse
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from core.console import CliError

from .cluster import CONNECT_TIMEOUT, TIMEOUT_VARIABLE, resources_option


@dataclass(frozen=True)
class ClusterOptions:
    """Where a run goes (``address``), which nodes it may use (``resources``) and what its
    workers get besides the project's code (``runtime_env``)."""

    address: str | None
    resources: dict[str, float]
    runtime_env: dict[str, Any] | None


def add_cluster_options(p: argparse.ArgumentParser) -> None:
    """``--address``, ``--resources`` and ``--runtime-env``."""
    p.add_argument(
        "--address",
        help="Ray cluster to join: HOST:PORT (this machine is a node), auto, or "
        f"ray://HOST:PORT (Ray Client); default: a local Ray. Gives up after {CONNECT_TIMEOUT:g} s "
        f"(or ${TIMEOUT_VARIABLE})",
    )
    p.add_argument(
        "--resources",
        metavar="JSON",
        help="custom Ray resources every task and actor asks for, e.g. '{\"node2\": 1}'",
    )
    p.add_argument(
        "--runtime-env",
        metavar="JSON|FILE",
        help="Ray runtime_env for the workers besides the project's code, e.g. "
        '\'{"pip": ["numpy", "scipy"]}\' (a JSON object or a file holding one)',
    )


def cluster_options(args: argparse.Namespace) -> ClusterOptions:
    """The parsed options; CliError (one line) for bad ones."""
    try:
        resources = resources_option(args.resources)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    env = None
    if args.runtime_env:
        text = args.runtime_env
        if not text.lstrip().startswith(("{", "[")):  # else the name of a JSON file
            try:
                text = Path(text).read_text(encoding="utf-8")
            except OSError as exc:
                problem = exc.strerror or exc
                raise CliError(
                    f"--runtime-env {args.runtime_env}: cannot read ({problem})"
                ) from None
        try:
            env = json.loads(text)
        except json.JSONDecodeError as exc:
            raise CliError(f"--runtime-env: not JSON ({exc.msg})") from None
        if not isinstance(env, dict):
            raise CliError("--runtime-env: expected a JSON object (Ray's runtime_env)")
    address = args.address.strip() if args.address else None
    return ClusterOptions(address or None, resources, env)
