"""The plain classes behind the actors (no Ray): the world's host with minds hosted in it is
the in-process run, a failing mind idles its body, and sweeps carry every file by content."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from core.agents.simulation import Simulation
from core.distributed.hosts import WorldHost
from core.distributed.ship import NativeBundle
from core.distributed.specs import Checkpoint, agent_specs
from core.distributed.sweep import expand, load_spec, run_one, run_sweep, table_text
from core.nodenet.errors import NodenetError
from tests.agents.population import mixed
from tests.distributed.material import PUSH, project
from tests.distributed.test_lockstep import same_state


def hosted_world(text: str) -> tuple[WorldHost, list]:
    """A WorldHost hosting every mind of the world's text, as DistributedLockstep(groups=0)."""
    specs = agent_specs(text)
    host = WorldHost(text)
    for s in specs:
        host.bind(s.binding())
    host.layout([], [s.host_args(1) for s in specs])
    return host, specs


def test_world_host_with_hosted_minds_is_the_in_process_run() -> None:
    text = mixed(seed=4).dumps()
    local = Simulation.loads(text)
    host, specs = hosted_world(text)
    for tick in range(1, 26):
        local.tick()
        report, info = host.advance(True, tick % 5 == 0)
        assert report["tick"] == tick
        assert same_state(local.world.state_arrays(), report["state"]), tick
        assert info["errors"] == {}
        if tick % 5 == 0:  # the checkpoint is the in-process save of this tick
            minds = info["minds"]
            ckpt = Checkpoint(tick, info["checkpoint"]["world"], {})
            ckpt.minds = {
                s.agent_id: {
                    **s.mind(1),
                    "net": minds[s.agent_id]["net"],
                    "state": _state(minds[s.agent_id]["state"], info, s.agent_id),
                }
                for s in specs
            }
            assert ckpt.text() == local.dumps()


def _state(state: dict, info: dict, aid: int) -> dict:
    seen = info["checkpoint"]["seen"][aid]
    return {**state, "seen": seen} if "seen" in state else {"seen": seen, **state}


def test_a_failing_mind_is_reported_once_and_its_body_idles() -> None:
    text = mixed(seed=1).dumps()
    host, specs = hosted_world(text)
    victim = specs[2].agent_id  # a grazer on wheels

    def broken(*args: object, **kw: object) -> None:
        raise RuntimeError("a bug in the mind\nsecond line")

    host.advance(False, False)
    host.hosted.hosts[victim].think = broken  # type: ignore[method-assign]
    _, info = host.advance(False, False)
    assert info["errors"] == {victim: "RuntimeError: second line"}
    rows = []
    for _ in range(4):
        report, info = host.advance(False, True)
        assert info["errors"] == {}  # reported once
        assert victim not in info["minds"] and len(info["minds"]) == len(specs) - 1
        rows.append(report["bodies"][victim])
    assert all(r[:2] == rows[0][:2] for r in rows)  # idle: wheels stopped
    others = host.hosted.tick_counts()
    assert victim not in others and set(others.values()) == {6}


def test_sweeps_carry_every_file_by_content(tmp_path: Path) -> None:
    """Nets, the world (its agents' nets inside) and the native module are read once on the
    driver: the runs name no file of this machine, and they run with the folder gone."""
    folder = project(tmp_path / "here")
    spec = load_spec(folder / "sweep.json")
    expected = run_sweep(spec, folder, serial=True)
    runs = expand(spec, folder)
    text = json.dumps(runs)
    assert str(folder) not in text and str(tmp_path) not in text
    assert runs[0]["native_modules"]["files"] == (("push.py", PUSH),)
    world = json.loads(runs[0]["world"]["text"])
    assert all(isinstance(a["mind"]["net"], dict) for a in world["agents"])
    shutil.move(str(folder), str(tmp_path / "gone"))
    rows = [run_one(json.loads(json.dumps(r))) for r in runs]  # as a worker gets them
    same = [{k: row[k] for k in got} for row, got in zip(expected, rows, strict=True)]
    assert table_text(rows) == table_text(same)  # the serial sweep's figures (nan as nan)
    assert rows[0]["gate:push mean"] > 0  # the native module ran


def test_bad_files_in_a_sweep_are_refused_before_anything_runs(tmp_path: Path) -> None:
    folder = project(tmp_path)
    spec = load_spec(folder / "sweep.json")
    (folder / "nets" / "seeker.json").write_text('{"format": "nope"}')
    with pytest.raises(ValueError, match=r"^\$\.agents\[1\]\.net: "):
        expand(spec, folder)
    (folder / "nets" / "seeker.json").unlink()
    with pytest.raises(ValueError, match=r"^\$\.agents\[1\]\.net: cannot read .*seeker\.json"):
        expand(spec, folder)
    with pytest.raises(ValueError, match=r"^--native-modules: no such folder"):
        expand(spec, folder, tmp_path / "nowhere")
    shutil.rmtree(folder / "native_modules")  # the pusher's node type is gone
    with pytest.raises(ValueError, match=r"^\$\.native_modules: no such folder"):
        expand(spec, folder)


def test_a_native_bundle_that_does_not_load_says_which_file_and_why(tmp_path: Path) -> None:
    (tmp_path / "needs.py").write_text("import no_such_package_here\n")
    bundle = NativeBundle.read(tmp_path)
    assert bundle is not None and bundle.names() == ["needs.py"]
    with pytest.raises(NodenetError) as info:
        bundle.registry()
    assert str(info.value) == (
        "native module needs.py does not load here: "
        "ModuleNotFoundError: No module named 'no_such_package_here'"
    )
    assert NativeBundle.read(tmp_path / "nowhere") is None
