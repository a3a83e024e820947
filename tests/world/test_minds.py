"""Minds in world files: nets named by path (relative to the world file) are read in at load
time and carried by content from then on; bad references are refused naming where."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from core.world import WorldFileError, dumps, load_world, parse_world_text, save_world
from core.world.persistence import world_from_model
from core.world.schema import MindModel

from .helpers import make_world

NET = {"format_version": 1, "name": "tiny", "nodespaces": [{"uid": "root", "name": "root"}]}


def world_file(tmp_path: Path, mind: dict | None, name: str = "w.json") -> Path:
    world = make_world()
    world.add_agent(5.5, 5.5, name="walker")
    data = json.loads(dumps(world))
    data["agents"][0]["mind"] = mind
    path = tmp_path / "worlds" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))
    return path


def test_a_net_named_by_path_is_read_relative_to_the_world_file_and_kept_by_content(
    tmp_path: Path,
) -> None:
    (tmp_path / "nets").mkdir()
    (tmp_path / "nets" / "tiny.json").write_text(json.dumps(NET))
    path = world_file(tmp_path, {"kind": "net", "net": "../nets/tiny.json", "name": "file:tiny"})
    world = load_world(path)
    mind = world.minds[1]
    assert mind.net == NET and mind.source == "../nets/tiny.json" and mind.name == "file:tiny"
    assert (mind.net_steps, mind.threshold, mind.near_slots, mind.state) == (1, 0.5, 3, None)
    # Saved anywhere, the world carries the net itself: it loads without the nets folder.
    elsewhere = tmp_path / "other" / "copy.json"
    elsewhere.parent.mkdir()
    save_world(world, elsewhere)
    (tmp_path / "nets" / "tiny.json").unlink()
    again = load_world(elsewhere)
    assert again.minds[1] == mind
    assert dumps(again) == elsewhere.read_text()  # save -> load -> save is a fixed point


def test_minds_go_with_their_bodies_and_back_with_reset(tmp_path: Path) -> None:
    path = world_file(tmp_path, {"kind": "motivated", "net": NET, "seed": 4})
    world = load_world(path)
    assert world.minds[1].kind == "motivated" and world.minds[1].seed == 4
    world.step(3)
    world.remove_agent(1)
    assert world.minds == {}
    world.reset()
    assert world.minds[1].net == NET and world.tick == 0


@pytest.mark.parametrize(
    ("mind", "where", "message"),
    [
        ({"kind": "net", "net": "../nets/missing.json"}, "mind.net", "cannot read net file"),
        ({"kind": "net", "net": "../nets/bad.json"}, "mind.net", "not valid JSON"),
        ({"kind": "net", "net": "../nets/list.json"}, "mind.net", "does not hold a JSON object"),
        ({"kind": "wizard", "net": NET}, "mind.kind", "'net' or 'motivated'"),
        ({"kind": "net", "net": NET, "net_steps": 0}, "mind.net_steps", "at least 1"),
        ({"kind": "motivated", "net": NET, "net_steps": 2}, "mind", "once per tick"),
        ({"kind": "net", "net": NET, "colour": 1}, "mind.colour", "not a field"),
        ({"kind": "net", "net": NET, "threshold": 0}, "mind.threshold", "greater than 0"),
    ],
)
def test_bad_minds_are_refused_naming_the_file_and_the_json_path(
    tmp_path: Path, mind: dict, where: str, message: str
) -> None:
    (tmp_path / "nets").mkdir()
    (tmp_path / "nets" / "bad.json").write_text("{not json")
    (tmp_path / "nets" / "list.json").write_text("[1, 2]")
    path = world_file(tmp_path, mind)
    with pytest.raises(WorldFileError) as err:
        load_world(path)
    assert err.value.where == f"$.agents[0].{where}"
    assert message in str(err.value) and str(path) in str(err.value)
    assert "\n" not in str(err.value)


def test_world_text_with_a_net_named_by_path_needs_its_file() -> None:
    world = make_world()
    world.add_agent(5.5, 5.5)
    world.minds[1] = MindModel(kind="net", net="nets/x.json")
    model = parse_world_text(dumps(world))  # valid as text ...
    with pytest.raises(WorldFileError, match="named by path; load the world from its file"):
        world_from_model(model)  # ... but the path cannot be resolved without the file
