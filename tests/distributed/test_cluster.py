"""Joining Ray: the address forms, the options, and one-line errors within the timeout for
addresses nobody answers at (each CLI call in a fresh process, as a user runs it)."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from core.distributed import cluster
from core.distributed.cluster import (
    CONNECT_TIMEOUT,
    ClusterUnreachable,
    check_address,
    connect_timeout,
    is_loopback,
    parse_address,
    project_runtime_env,
    resources_option,
)
from tests.distributed.conftest import need_ray
from tests.distributed.material import ROOT
from tests.waiting import limit


def test_the_connect_timeout_comes_from_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MICROPSI_CONNECT_TIMEOUT", raising=False)
    assert connect_timeout() == CONNECT_TIMEOUT == 15.0
    monkeypatch.setenv("MICROPSI_CONNECT_TIMEOUT", "42.5")
    assert connect_timeout() == 42.5
    for bad in ("soon", "0", "-3", "nan", "inf", "1e9"):
        monkeypatch.setenv("MICROPSI_CONNECT_TIMEOUT", bad)
        with pytest.raises(ClusterUnreachable) as err:
            connect_timeout()
        assert str(err.value) == (
            f"MICROPSI_CONNECT_TIMEOUT={bad!r}: expected a positive number of seconds below 1e6"
        )


def test_a_silent_address_gives_up_after_the_set_timeout(monkeypatch: pytest.MonkeyPatch) -> None:
    silent = socket.socket()  # a listener whose backlog is full: Linux drops further SYNs
    silent.bind(("127.0.0.1", 0))
    silent.listen(0)
    filler = socket.create_connection(silent.getsockname())
    host, port = silent.getsockname()
    monkeypatch.setenv("MICROPSI_CONNECT_TIMEOUT", "0.5")
    try:
        with pytest.raises(ClusterUnreachable) as err:
            check_address(f"{host}:{port}")
        assert str(err.value) == (
            f"cannot reach the Ray cluster at {host}:{port} (no answer within 0.5 s)"
        )
    finally:
        filler.close()
        silent.close()


@pytest.mark.parametrize(
    ("text", "parsed"),
    [
        ("127.0.0.1:6379", (False, "127.0.0.1", 6379)),
        ("head.example:6379", (False, "head.example", 6379)),
        ("ray://head:10001", (True, "head", 10001)),
        ("[::1]:6379", (False, "::1", 6379)),
    ],
)
def test_addresses_are_parsed(text: str, parsed: tuple) -> None:
    assert parse_address(text) == parsed


@pytest.mark.parametrize("text", ["head", "head:", ":6379", "head:70000", "ray://head", "a/b:1"])
def test_bad_addresses_are_refused(text: str) -> None:
    with pytest.raises(ValueError, match="expected HOST:PORT, auto or ray://HOST:PORT"):
        parse_address(text)


def test_loopback_hosts() -> None:
    assert all(map(is_loopback, ["127.0.0.1", "127.0.0.2", "localhost", "::1"]))
    assert not any(map(is_loopback, ["192.0.2.2", "head", "10.0.0.1"]))


def test_resources_option() -> None:
    assert resources_option('{"node2": 1, "gpu_box": 0.5}') == {"node2": 1.0, "gpu_box": 0.5}
    assert resources_option(None) == {}
    for bad, message in [
        ("[1]", "expected a JSON object"),
        ('{"node2": 0}', "needs a positive amount"),
        ('{"node2": true}', "needs a positive amount"),
        ('{"CPU": 1}', "not a custom resource"),
        ("{", "not JSON"),
    ]:
        with pytest.raises(ValueError, match=message):
            resources_option(bad)


def test_the_project_travels_as_the_working_dir(tmp_path: Path) -> None:
    env = project_runtime_env(tmp_path, {"pip": ["numpy"], "env_vars": {"A": "1"}})
    assert env == {
        "pip": ["numpy"],
        "working_dir": str(tmp_path),
        "env_vars": {"RAY_USAGE_STATS_ENABLED": "0", "A": "1"},
    }
    # with a working directory of the user's own, the project goes in py_modules
    env = project_runtime_env(tmp_path, {"working_dir": "/data"})
    assert env["working_dir"] == "/data" and env["py_modules"] == [str(tmp_path / "core")]


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# A fresh process tries each command line (ensure_ray fails before it joins anything, so one
# process serves them all) and reports exit status, stderr and seconds taken.
PROBE = """
import io, json, sys, time
from core.cli import main
out = []
for argv in json.loads(sys.argv[1]):
    err = io.StringIO()
    t0 = time.monotonic()
    code = main(argv, io.StringIO(), err)
    out.append([code, err.getvalue(), time.monotonic() - t0])
print(json.dumps(out))
"""


def test_unreachable_and_bad_addresses_fail_in_one_line_in_time(tmp_path: Path) -> None:
    need_ray()
    spec = tmp_path / "s.json"
    spec.write_text(
        json.dumps({"agents": [{"name": "r", "kind": "random"}], "seeds": [1], "steps": 2})
    )
    port = _closed_port()
    silent = socket.socket()  # accepts connections and never says a word
    silent.bind(("127.0.0.1", 0))
    silent.listen(8)
    held: list[socket.socket] = []
    threading.Thread(target=lambda: held.append(silent.accept()[0]), daemon=True).start()
    quiet = silent.getsockname()[1]
    cases = [
        (
            f"127.0.0.1:{port}",
            f"cannot reach the Ray cluster at 127.0.0.1:{port} (Connection refused)",
        ),
        (f"ray://127.0.0.1:{port}", "(Connection refused)"),
        ("no-such-host.invalid:6379", "cannot reach the Ray cluster at no-such-host.invalid:6379"),
        ("head", "--address 'head': expected HOST:PORT, auto or ray://HOST:PORT"),
        (f"127.0.0.1:{quiet}", f"did not answer within {CONNECT_TIMEOUT:g} s"),
    ]
    argv = [["sweep", str(spec), "--quiet", "--address", a] for a, _ in cases]
    argv.append(["sweep", str(spec), "--address", "auto", "--workers", "2"])
    argv.append(["sweep", str(spec), "--resources", '{"node2": -1}'])
    argv.append(["sweep", str(spec), "--runtime-env", "[1]"])
    done = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(argv)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=limit(CONNECT_TIMEOUT * 3 + 120),
    )
    silent.close()
    for s in held:
        s.close()
    assert done.returncode == 0, done.stderr[-2000:]
    results = json.loads(done.stdout.strip().splitlines()[-1])
    expected = [m for _, m in cases] + [
        "--workers sizes a local Ray",
        "--resources: 'node2' needs a positive amount",
        "--runtime-env: expected a JSON object",
    ]
    for (code, err, seconds), message in zip(results, expected, strict=True):
        assert code == 2, err
        assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
        assert seconds < CONNECT_TIMEOUT + 5, (message, seconds)
    assert not (tmp_path / "sweep.csv").exists()  # nothing was written


class _FlakyRay:
    """A stand-in for the ``ray`` module whose ``init`` raises the given errors in turn, then
    succeeds (the join logic is ours; what Ray raises is copied from ray.util.client.worker)."""

    def __init__(self, errors: list[BaseException]) -> None:
        self.errors = list(errors)
        self.calls: list[dict] = []

    def init(self, **kw: object) -> None:
        self.calls.append(kw)
        if self.errors:
            raise self.errors.pop(0)


_SERVER_TRACE = (
    "Initialization failure from server:\nTraceback (most recent call last):\n"
    '  File "proxier.py", line 760, in Datapath\n'
    "RuntimeError: Starting Ray client server failed. See ray_client_server_23000.err for "
    "detailed logs."
)


def test_a_client_server_that_failed_to_start_is_asked_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A busy head may fail to start the per-driver server Ray Client needs: the join tries
    again (a new connection gets a new server) and succeeds."""

    monkeypatch.setattr(cluster, "RETRY_PAUSE", 0.01)
    ray = _FlakyRay([ConnectionAbortedError(_SERVER_TRACE)] * 2)
    cluster._join(ray, "ray://127.0.0.1:1", {"log_to_driver": False}, time.monotonic() + 5)
    assert len(ray.calls) == 3
    assert ray.calls == [{"address": "ray://127.0.0.1:1", "log_to_driver": False}] * 3


def test_a_join_gives_up_at_the_deadline_naming_the_servers_reason(
    monkeypatch: pytest.MonkeyPatch,
) -> None:

    monkeypatch.setattr(cluster, "RETRY_PAUSE", 0.05)
    ray = _FlakyRay([ConnectionAbortedError(_SERVER_TRACE)] * 1000)
    start = time.monotonic()
    with pytest.raises(ClusterUnreachable) as err:
        cluster._join(ray, "ray://127.0.0.1:1", {}, start + 0.5)
    assert time.monotonic() - start < limit(5)
    assert 2 <= len(ray.calls) <= 11  # asked again every 0.05 s, not after the deadline
    assert str(err.value) == (
        "cannot join the Ray cluster at ray://127.0.0.1:1: ConnectionAbortedError: "
        "Initialization failure from server: RuntimeError: Starting Ray client server failed. "
        "See ray_client_server_23000.err for detailed logs."
    )


def test_other_join_errors_are_not_retried(monkeypatch: pytest.MonkeyPatch) -> None:

    monkeypatch.setattr(cluster, "RETRY_PAUSE", 0.01)
    ray = _FlakyRay([RuntimeError("Version mismatch: the client has 2.9, the cluster 2.40")])
    with pytest.raises(ClusterUnreachable) as err:
        cluster._join(ray, "ray://127.0.0.1:1", {}, time.monotonic() + 5)
    assert len(ray.calls) == 1
    assert str(err.value) == (
        "cannot join the Ray cluster at ray://127.0.0.1:1: RuntimeError: "
        "Version mismatch: the client has 2.9, the cluster 2.40"
    )
