"""World files: round trip, continuing after load, atomic saves and clear errors."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from core.world import WorldFileError, dumps, load_world, save_world
from core.world.world import World

from .helpers import make_world


def busy_world() -> World:
    world = make_world(seed=3)
    bush = world.add_object("hazel_bush", 5.5, 6.6)
    world.add_object("waterhole", 2.0, 8.0, amount=3.5)
    g = world.add_agent(5.5, 5.5, name="walker")
    w = world.add_agent(2.0, 2.0, locomotion="wheels", heading=0.3)
    world.set_wheels(w, 0.8, 1.0)
    world.act(g, "focus")
    world.step(2)
    world.act(g, "eat")
    world.step(1)  # save in the middle of eating
    assert world.body(g).pending == "eat"
    assert world.agents.focus[0] == bush
    return world


def test_save_load_round_trip_gives_the_same_file(tmp_path: Path) -> None:
    world = busy_world()
    path = tmp_path / "w.json"
    save_world(world, path)
    again = load_world(path)
    assert dumps(again) == path.read_text()
    assert again.tick == world.tick and again.body(1) == world.body(1)
    assert again.body(2) == world.body(2)
    assert again.results(1) == world.results(1)


def test_a_loaded_world_runs_on_like_the_original(tmp_path: Path) -> None:
    world = busy_world()
    path = tmp_path / "w.json"
    save_world(world, path)
    copies = [load_world(path), load_world(path)]
    for w in [world, *copies]:
        w.step(30)
    a, b, c = (w.state_arrays() for w in [world, *copies])
    for key in ("levels", "object_amount", "alive"):
        assert np.array_equal(a[key], b[key]), key
    assert world.results(1)["eat"] == copies[0].results(1)["eat"]
    # Two loads of one file are bit for bit the same run.
    for key in a:
        assert np.array_equal(b[key], c[key]) if key != "rng" else b[key] == c[key]
    # The original's wheeled agent had no contacts, so it agrees exactly too.
    assert np.array_equal(a["agent_pos"], b["agent_pos"])


def test_save_is_atomic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    world = busy_world()
    path = tmp_path / "w.json"
    save_world(world, path)
    before = path.read_text()
    world.step(5)

    def broken(*args: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        save_world(world, path)
    assert path.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.json"]


def _write(tmp_path: Path, data: object) -> Path:
    path = tmp_path / "bad.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def _good(tmp_path: Path) -> dict:
    path = tmp_path / "good.json"
    save_world(busy_world(), path)
    return json.loads(path.read_text())


@pytest.mark.parametrize(
    ("edit", "where", "message"),
    [
        (lambda d: d.update(format_version=2), "$.format_version", "unsupported format version 2"),
        (lambda d: d.update(format="micropsi-net"), "$.format", "not a world file"),
        (lambda d: d["objects"][1].update(kind="unicorn"), "$.objects[1]", "unknown object kind"),
        (lambda d: d["objects"][0].update(x="east"), "$.objects[0].x", "must be a number"),
        (lambda d: d["agents"][0].update(food=1.5), "$.agents[0].food", "at most 1"),
        (lambda d: d["agents"][0].update(locomotion="legs"), "$.agents[0].locomotion", "grid"),
        (lambda d: d["agents"][1].update(x=-3.0), "$.agents[1]", "off the map"),
        (
            lambda d: d["terrain"]["rows"].__setitem__(0, "x" * 10),
            "$.terrain",
            "'x' is not a terrain code",
        ),
        (lambda d: d["terrain"]["rows"].__setitem__(2, "0" * 9), "$.terrain", "row 2 has 9 cells"),
        (lambda d: d["objects"][1].update(parent=99), "$.objects[1]", "not an earlier object"),
        (
            lambda d: d["kinds"][0].update(parts=[{"kind": "ghost", "dx": 0, "dy": 0}]),
            "$.kinds",
            "part kind 'ghost'",
        ),
        (lambda d: d.update(extra=1), "$.extra", "not a field"),
        (
            lambda d: d["terrain"]["types"][0].update(name="Grass!"),
            "$.terrain.types[0].name",
            "must match",
        ),
    ],
)
def test_bad_files_are_refused_with_file_and_json_path(tmp_path, edit, where, message) -> None:
    data = _good(tmp_path)
    edit(data)
    path = _write(tmp_path, data)
    with pytest.raises(WorldFileError) as err:
        load_world(path)
    assert err.value.where == where
    assert message in err.value.message
    assert str(path) in str(err.value)


def test_nan_and_broken_json_are_refused(tmp_path: Path) -> None:
    text = json.dumps(_good(tmp_path)).replace('"x": 5.5', '"x": NaN', 1)
    with pytest.raises(WorldFileError, match="NaN is not a number JSON allows"):
        load_world(_write(tmp_path, text))
    with pytest.raises(WorldFileError, match="line 1 column"):
        load_world(_write(tmp_path, '{"format": '))
    with pytest.raises(WorldFileError, match="cannot read"):
        load_world(tmp_path / "missing.json")
    with pytest.raises(WorldFileError, match="a world file is an object, got the list"):
        load_world(_write(tmp_path, "[1, 2]"))


def test_a_world_saved_while_a_wheeled_body_presses_on_a_bush_loads_again(tmp_path: Path) -> None:
    world = make_world()
    bush = world.add_object("hazel_bush", 6.0, 5.0)
    aid = world.add_agent(3.0, 5.0, locomotion="wheels")
    world.set_wheels(aid, 1.0, 1.0)
    world.step(40)  # it drove into the bush and keeps pressing on it
    b = world.body(aid)
    gap = math.hypot(b.x - 6.0, b.y - 5.0) - 0.6 - world.config.agent_radius
    assert -2 * world.config.max_wheel_speed < gap < 0  # overlapping, as contacts allow
    path = tmp_path / "w.json"
    save_world(world, path)
    again = load_world(path)
    assert again.body(aid) == world.body(aid) and dumps(again) == path.read_text()
    # A body placed deeper into the bush than any contact goes is still refused.
    data = json.loads(path.read_text())
    data["agents"][0]["x"] = 6.0 - 0.3  # 0.65 into it: more than 2 ticks at full speed
    path.write_text(json.dumps(data))
    with pytest.raises(WorldFileError, match=f"overlaps hazel_bush {bush}"):
        load_world(path)
