"""Every shipped net opens through every entry point: ``python -m core validate`` and ``run``,
the editor's Files → Open, the world view's agent list, a sweep, and a Ray agent actor.

The expected counts come from reading each file as plain JSON, not from the loader under test.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core.nodenet import Nodenet
from core.nodenet.persist import load_net, loads_net
from tests.waiting import limit

ROOT = Path(__file__).resolve().parents[1]
SAVED = ROOT / "saved_nets"
FILES = sorted(SAVED.glob("*.json"))
NAMES = [p.stem for p in FILES]


def facts(path: Path) -> dict[str, Any]:
    """What the file says, read independently of the loader."""
    raw = json.loads(path.read_text(encoding="utf-8"))
    state = raw.get("state") or {}
    return {
        "name": raw["name"],
        "nodes": len(raw["nodes"]),
        "links": len(raw["links"]),
        "monitors": len(raw.get("monitors", [])),
        "step": state.get("step", 0),
        "types": {n["type"] for n in raw["nodes"]},
    }


def test_the_shipped_nets_include_the_script_module_examples() -> None:
    """The two nets that once did not load are still shipped (and so still tested below)."""
    assert {"backtracking", "face_script_module"} <= set(NAMES)
    assert all(
        "script_executor" in facts(SAVED / f"{n}.json")["types"]
        for n in ("backtracking", "face_script_module")
    )


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    return subprocess.run(
        [sys.executable, "-m", "core", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=limit(120),
        env=env,
    )


@pytest.mark.parametrize("path", FILES, ids=NAMES)
def test_cli_validate(path: Path) -> None:
    f = facts(path)
    r = _cli("validate", str(path))
    assert r.returncode == 0, r.stderr
    assert r.stdout == f"{path}: valid ({f['nodes']} nodes, {f['links']} links)\n"


@pytest.mark.parametrize("path", FILES, ids=NAMES)
def test_cli_run(path: Path) -> None:
    f = facts(path)
    r = _cli("run", str(path), "--steps", "12", "--quiet")
    assert r.returncode == 0, r.stderr
    first = r.stdout.splitlines()[0]
    assert first == f"ran 12 steps of {f['name']!r}: now at step {f['step'] + 12}"
    assert len(r.stdout.splitlines()) == 1 + f["monitors"]  # one line per saved monitor
    assert "native-module errors" not in r.stderr


def _editor_open(nets_dir: Path, name: str) -> Any:
    """The code path of the editor's Files → Open (``Controller.files.open``)."""
    from app.editor.controller import Controller
    from app.editor.session import Session

    c = Controller(Session(Nodenet(name="blank")), nets_dir)
    c.files.open(None, name)
    return c


@pytest.mark.parametrize("path", FILES, ids=NAMES)
def test_editor_open(path: Path) -> None:
    f = facts(path)
    c = _editor_open(SAVED, path.stem)
    assert c.net.name == f["name"]
    assert (c.net.node_count, c.net.link_count) == (f["nodes"], f["links"])
    assert c.session.path == path
    assert len(list(c.runner.monitors)) == f["monitors"]  # every saved monitor installed
    c.runner.step(3)  # the opened net runs in the editor's runner
    assert c.net.step_count == f["step"] + 3


def test_world_view_agent_list_offers_and_makes_every_shipped_net() -> None:
    from app.worldview.nets import MOTIVATED, NetCatalogue
    from app.worldview.nets import SAVED as FILE
    from core.world import default_world

    cat = NetCatalogue(SAVED)
    names = cat.names(default_world().objects.kinds)  # what the agent list shows
    for path in FILES:
        entry = FILE + path.name
        assert entry in names
        net = cat.make(entry)
        f = facts(path)
        assert (net.name, net.node_count, net.link_count) == (f["name"], f["nodes"], f["links"])
        net.step(2)
    agents = [p for p in FILES if p.name.startswith("agent")]
    assert agents and all(
        cat.make(MOTIVATED + ("default" if p.name == "agent_default.json" else p.name))
        for p in agents
    )


def test_a_sweep_runs_an_agent_on_every_shipped_net(tmp_path: Path) -> None:
    from core.cli import main

    steps = 4
    spec = {
        "name": "shipped",
        "agents": [{"name": p.stem, "kind": "net", "net": str(p)} for p in FILES],
        "seeds": [1],
        "steps": steps,
        "retries": 0,
        "output": "rows.csv",
    }
    spec_path = tmp_path / "spec.json"
    spec_path.write_text(json.dumps(spec))
    out, err = _Text(), _Text()
    assert main(["sweep", str(spec_path), "--serial", "--quiet"], out, err) == 0, err.text
    assert f"{len(FILES)} runs" in out.text and "0 failed" in out.text
    import csv

    rows = list(csv.DictReader((tmp_path / "rows.csv").open()))
    assert [r["agent"] for r in rows] == NAMES
    for r in rows:
        assert (r["status"], r["attempts"], r["retried_after"]) == ("ok", "1", ""), r
        assert int(r["steps_survived"]) == steps  # nobody dies of hunger in four ticks


class _Text:
    def __init__(self) -> None:
        self.text = ""

    def write(self, s: str) -> int:
        self.text += s
        return len(s)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


@pytest.fixture(scope="module")
def ray_local() -> Any:
    """A local Ray (the distributed tests' instance if it is up; ours otherwise)."""
    required = bool(os.environ.get("REQUIRE_RAY") or os.environ.get("REQUIRE_BROWSER") == "1")
    ray = __import__("ray") if required else pytest.importorskip("ray")
    from core.distributed.cluster import ensure_ray

    was_up = ray.is_initialized()
    ensure_ray(num_cpus=2)
    yield ray
    if not was_up:
        ray.shutdown()


def test_every_shipped_net_loads_in_a_ray_agent_actor(ray_local: Any) -> None:
    """Each file's text goes to an agent actor; it steps as the same net does here, and its
    NetState comes back across the process boundary."""
    from core.distributed.actors import actor_classes

    agent_cls = actor_classes()[1]
    actors = {p.stem: agent_cls.remote(p.read_text(encoding="utf-8"), 2) for p in FILES}
    for path in FILES:
        local = load_net(path)
        readings = {n: 0.5 for n in local.datasource_names()}
        got, state = ray_local.get(actors[path.stem].think.remote(readings, True))
        local.set_datasources(readings)
        local.step(2)
        assert got == local.datatargets()
        assert state.step == local.step_count == facts(path)["step"] + 2
        assert np.array_equal(state.g_out, local.snapshot().g_out)
        twin, _ = loads_net(path.read_text(encoding="utf-8"))
        twin.restore(state)  # the transferred state fits a net loaded from the same file
        assert twin.gates(twin.nodes()[0]) == local.gates(local.nodes()[0])
    for a in actors.values():
        ray_local.kill(a)
