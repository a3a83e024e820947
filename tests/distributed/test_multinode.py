"""A real Ray cluster of two nodes on this machine's loopback interface (a head and a worker
node with its own temp dir and a ``node2`` resource). Drivers in their own processes join it
the ways a researcher does (``127.0.0.1:PORT`` for a sweep, ``auto`` for a lock-step run,
``ray://`` for ``world run``), pin their work to the worker node, and move their files away
once it is submitted; the results must be the in-process ones exactly, and the workers must
run the code the driver shipped."""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from core.agents.simulation import Simulation
from core.cli import main
from core.distributed.sweep import load_spec, run_sweep, table_text
from core.nodenet.native import NativeModules
from tests.distributed.conftest import need_ray
from tests.distributed.material import ROOT, project
from tests.waiting import limit

TICKS = 40


def _read_line(proc: subprocess.Popen, timeout: float) -> str:
    box: list[str] = []
    reader = threading.Thread(target=lambda: box.append(proc.stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    return box[0] if box else ""


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, Any]]:
    """The two-node cluster (core.distributed.loopback), stopped whatever the tests do."""
    need_ray()
    log = tmp_path_factory.mktemp("cluster") / "cluster.log"
    with log.open("w") as err:
        proc = subprocess.Popen(
            [sys.executable, "-m", "core.distributed.loopback", "--workers", "1"]
            + ["--head-cpus", "1", "--worker-cpus", "2", "--resources", '{"node2": 4}'],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            cwd=ROOT,
            env={**os.environ, "RAY_USAGE_STATS_ENABLED": "0"},
        )
    info: dict[str, Any] = {}
    try:
        line = _read_line(proc, limit(240))
        assert line, f"the cluster did not start: {log.read_text()[-2000:]}"
        info = json.loads(line)
        yield info
    finally:
        proc.stdin.close()  # the launcher shuts its nodes down
        try:
            proc.wait(limit(120))
        except subprocess.TimeoutExpired:
            proc.terminate()
            proc.wait(limit(30))
        if info:
            shutil.rmtree(info["tmpdir"], ignore_errors=True)


def driver_env(cluster: dict[str, Any], **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    # joining is slower on a busy machine (and a Ray Client join may be asked again): the
    # limit scales like every other in the suite
    wait = {"MICROPSI_CONNECT_TIMEOUT": str(limit(120))}
    return {
        **env,
        "RAY_USAGE_STATS_ENABLED": "0",
        "RAY_AUTH_TOKEN_PATH": cluster["token"],
        **wait,
        **extra,
    }


def run(args: list[str], env: dict[str, str], timeout: float = 300) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [sys.executable, *args],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=limit(timeout),
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def test_cluster_is_two_loopback_nodes(cluster: dict[str, Any]) -> None:
    assert cluster["address"].startswith("127.0.0.1:")
    assert cluster["client"].startswith("ray://127.0.0.1:")
    assert len(cluster["workers"]) == 1 and cluster["workers"][0] != cluster["head"]


def test_a_sweep_on_the_worker_node_without_the_drivers_files(
    cluster: dict[str, Any], tmp_path: Path
) -> None:
    """127.0.0.1:PORT; nets, world and native module by content; the project moved away
    once the tasks are submitted; the table is the serial one."""
    folder = project(tmp_path / "here")
    expected = table_text(run_sweep(load_spec(folder / "sweep.json"), folder, serial=True))
    out = tmp_path / "result.json"
    args = ["-m", "tests.distributed.drivers", "sweep", str(folder / "sweep.json")]
    run([*args, cluster["address"], str(tmp_path / "gone"), str(out)], driver_env(cluster))
    got = json.loads(out.read_text())
    assert got["moved"] and not folder.exists()
    assert got["table"] == expected
    rows = list(csv.DictReader(io.StringIO(got["table"])))
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    assert float(rows[0]["gate:push mean"]) > 0  # the native module ran on the worker
    assert got["nodes"] == cluster["workers"]  # pinned by the node2 resource
    # the workers imported the project the driver shipped (runtime_env), not this checkout
    assert len(got["code"]) == 1 and not got["code"][0].startswith(str(ROOT))
    assert f"{Path(cluster['tmpdir']).name}/worker1/" in got["code"][0]


def test_a_lockstep_run_on_the_worker_node_without_the_drivers_files(
    cluster: dict[str, Any], tmp_path: Path
) -> None:
    """The island's motivated explorer and grazer and a native-module net, in two groups on
    the worker node, the project moved away after the actors started: every tick's bodies
    and the saved world at the end are the in-process run's, bit for bit."""
    folder = project(tmp_path / "here")
    world = folder / "worlds" / "island.json"
    natives = NativeModules(folder / "native_modules")
    natives.load()
    local = Simulation.load(world, prepare=natives.install)
    expected = []
    for _ in range(TICKS):
        local.tick()
        w = local.world
        expected.append({str(a): list(_body(w, a)) for a in w.agents.row_of})
    out = tmp_path / "result.json"
    args = ["-m", "tests.distributed.drivers", "lockstep", str(world), "auto"]
    # auto: the cluster this machine started last, found through Ray's temp dir
    env = driver_env(cluster, RAY_TMPDIR=cluster["tmpdir"])
    run([*args, str(tmp_path / "gone"), str(TICKS), str(out)], env)
    got = json.loads(out.read_text())
    assert not folder.exists()
    assert got["bodies"] == expected
    assert set(got["placement"]) == {"world", "growth", "group 0", "group 1"}
    assert set(got["placement"].values()) == set(cluster["workers"])
    assert got["save"] == local.dumps()
    moved_x = [b[str(3)][0] for b in got["bodies"]]
    assert moved_x[-1] != moved_x[0]  # the pusher drove


def _body(world: Any, aid: int) -> tuple[float, ...]:
    b = world.body(aid)
    return (b.x, b.y, b.heading, b.food, b.water, b.integrity, float(b.alive))


def test_world_run_joins_by_ray_client(cluster: dict[str, Any], tmp_path: Path) -> None:
    """``python -m core world run --address ray://...``: the trace is the in-process one."""
    island = ROOT / "saved_worlds" / "island.json"
    local = tmp_path / "local.csv"
    args = ["world", "run", str(island), "--ticks", "20", "--quiet"]
    assert main([*args, "--trace", str(local)], io.StringIO(), io.StringIO()) == 0
    remote = tmp_path / "remote.csv"
    address, env = cluster["client"], driver_env(cluster)
    extra = ["--trace", str(remote), "--address", address, "--resources", '{"node2": 1}']
    done = run(["-m", "core", *args, *extra], env)
    assert remote.read_text() == local.read_text()
    assert f"on Ray ({address})" in done.stdout
