"""World files and world edits as input (issue 16): every crash class refused with
WorldFileError/WorldError and one line; every agent and every pending destination stays on
the map and on passable ground, so a world that loads saves and loads again."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core.cli import main
from core.world import WorldError, WorldFileError, dumps, load_world, save_world
from core.world.island import default_world
from core.world.persistence import parse_world_text, world_from_model

from .helpers import flat, make_world

ROOT = Path(__file__).resolve().parents[2]


def moving_world() -> dict[str, Any]:
    """A 10 x 10 world with a grid agent half-way through move_east and a wheeled one."""
    world = make_world(seed=4)
    g = world.add_agent(2.5, 2.5)
    world.add_agent(6.0, 6.0, locomotion="wheels")
    world.act(g, "move_east")
    world.step(2)
    assert world.body(g).pending == "move_east"
    return json.loads(dumps(world))


def refused(data: Any, text: str | None = None) -> WorldFileError:
    with pytest.raises(WorldFileError) as info:
        world_from_model(parse_world_text(json.dumps(data) if text is None else text, "w.json"))
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < 600, msg
    return info.value


def test_deep_nesting_is_a_world_file_error_also_from_validate(tmp_path: Path) -> None:
    data = moving_world()
    text = json.dumps(data).replace('"name": "world"', '"name": ' + "[" * 1000 + "]" * 1000, 1)
    e = refused(None, text)
    assert e.where == "$" and e.message == "nested deeper than 64 levels"
    data["agents"][0]["mind"] = {"kind": "net", "net": {"a": json.loads("[" * 70 + "]" * 70)}}
    assert refused(data).where.startswith("$.agents[0].mind.net.a")
    path = tmp_path / "deep.json"
    path.write_text(text)
    err = io.StringIO()
    assert main(["validate", str(path)], io.StringIO(), err) == 2
    assert err.getvalue() == f"error: {path}: at $: nested deeper than 64 levels\n"
    done = subprocess.run(
        [sys.executable, "-m", "core", "validate", str(path)], capture_output=True, text=True
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr


@pytest.mark.parametrize(
    ("change", "where", "problem"),
    [
        (lambda d: d.update(seed=-1), "$.seed", "seed must be at least 0, got the number -1"),
        (lambda d: d.update(format_version=True), "$.format_version", "format_version must be the number 1, got true"),
        (lambda d: d.update(format_version=1.0), "$.format_version", "format_version must be the number 1, got the number 1.0"),
        (lambda d: d.update(format_version="1"), "$.format_version", "format_version must be the number 1, got the string '1'"),
        (lambda d: d["rng_state"]["state"].update(state=2**200), "$.rng_state.state.state", "less than"),
        (lambda d: d["rng_state"]["state"].update(inc=-5), "$.rng_state.state.inc", "at least 0"),
        (lambda d: d["rng_state"].update(uinteger=2**40), "$.rng_state.uinteger", "less than"),
        (lambda d: d["agents"][0].update(x=-5.0, pending=None, velocity=[0.0, 0.0]), "$.agents[0]", "off the map"),
        (lambda d: d["agents"][1].update(alive=False, x=-5.0), "$.agents[1]", "a dead agent at (-5.0, 6.0) is off the map"),
        (lambda d: d["agents"][0]["pending"].update(dest=[1e5, 2.5]), "$.agents[0]", "too close to the edge of the map"),
        (lambda d: d["agents"][0]["pending"].update(dest=[2.5, 2.5]), "$.agents[0]", "not one cell along its direction"),
        (lambda d: d["agents"][0]["pending"].update(dest=[3.5, 3.5]), "$.agents[0]", "not one cell along its direction"),
        (lambda d: d["agents"][0].update(velocity=[0.0, 5.0]), "$.agents[0]", "does not reach its destination"),
        (lambda d: d["agents"][0].update(pending=None), "$.agents[0]", "velocity must be 0"),
        (lambda d: d["agents"][1].update(pending=d["agents"][0]["pending"]), "$.agents[1]", "a wheeled agent cannot be doing a grid move"),
        (lambda d: d["agents"][0].update(id=2**60), "$.agents[0].id", "at most 9007199254740991"),
        (lambda d: d["agents"][0].update(name="\ud800"), "$.agents[0].name", "lone surrogate"),
        (lambda d: d["config"].update(max_wheel_speed=1e308), "$.config.max_wheel_speed", "at most 1000000"),
        (lambda d: d["config"].update(max_wheel_speed=50.0), "$.config", "more than the physics can simulate"),
        (lambda d: d["config"].update(grid_move_ticks=True), "$.config.grid_move_ticks", "must be a whole number, got true"),
        (lambda d: d["agents"][0]["results"].append({"action": "eat", "outcome": True, "tick": 1}), "$.agents[0].results[0].outcome", "must be a whole number, got true"),
    ],
)  # fmt: skip
def test_values_and_world_invariants_are_checked(change, where: str, problem: str) -> None:
    data = moving_world()
    change(data)
    e = refused(data)
    assert e.where == where and problem in e.message, (e.where, e.message)


def test_a_mid_move_world_loads_steps_saves_and_loads_equal(tmp_path: Path) -> None:
    data = moving_world()
    world = world_from_model(parse_world_text(json.dumps(data)))
    world.step(5)
    save_world(world, tmp_path / "w.json")
    again = load_world(tmp_path / "w.json")
    assert dumps(again) == (tmp_path / "w.json").read_text()
    assert again.body(1).x == 3.5 and again.body(1).pending is None


def test_add_agent_refuses_points_off_the_map_instead_of_snapping_them_on() -> None:
    world = make_world()
    for x, y in [(-5.0, 2.2), (2.2, -0.01), (10.5, 3.0), (3.0, 11.0)]:
        with pytest.raises(WorldError, match=rf"cannot place an agent at \({x}, {y}\): it is off"):
            world.add_agent(x=x, y=y)
    assert len(world.agents) == 0


def test_a_refusal_names_the_position_asked_for() -> None:
    island = default_world()
    t = island.terrain
    row, col = map(int, np.argwhere(~t.passable[t.codes])[0])  # an impassable cell
    x, y = (col + 0.3) * t.cell_size, (row + 0.8) * t.cell_size
    with pytest.raises(WorldError) as info:
        island.add_agent(x=x, y=y)
    cx, cy = t.cell_centre(row, col)
    assert str(info.value).startswith(
        f"cannot place an agent at ({x}, {y}) (the centre of its cell, ({cx}, {cy})): "
    )


def test_edits_keep_pending_destinations_on_passable_free_ground() -> None:
    world = make_world()
    g = world.add_agent(2.5, 2.5)
    world.act(g, "move_east")
    world.step(1)
    with pytest.raises(WorldError, match="would trap agent 1"):
        world.paint_terrain(2, 3, "cliff")  # the cell the move ends in
    with pytest.raises(WorldError, match="would trap agent 1"):
        world.paint_brush(3.5, 2.5, "deep_water")
    with pytest.raises(WorldError, match="would overlap agent 1"):
        world.add_object("hazel_bush", 3.9, 2.5)  # a solid bush on the destination
    bush = world.add_object("hazel_bush", 7.5, 7.5)
    with pytest.raises(WorldError, match="would overlap agent 1"):
        world.move_object(bush, 3.5, 2.9)
    world.step(5)
    assert world.body(g).x == 3.5
    assert dumps(load_world_text(dumps(world))) == dumps(world)


def load_world_text(text: str):
    return world_from_model(parse_world_text(text))


def test_world_api_seeds_and_names() -> None:
    from core.world import DEFAULT_KINDS, Terrain, World

    with pytest.raises(WorldError, match="seed must be a whole number from 0 to"):
        World(Terrain(flat()), DEFAULT_KINDS, seed=-1)
    world = make_world()
    with pytest.raises(WorldError, match="seed must be a whole number"):
        world.reset(-1)
    with pytest.raises(WorldError, match="name must be text that can be saved"):
        world.add_agent(2.5, 2.5, name="a\udfff")
    with pytest.raises(WorldError, match="finite"):
        world.add_agent(10**400, 2.5)
    assert len(world.agents) == 0


def test_world_run_flags(tmp_path: Path) -> None:
    world = ROOT / "saved_worlds" / "braitenberg.json"
    for flag, value in [("--seed", "-1"), ("--ticks", "-2"), ("--seed", "1e3")]:
        err = io.StringIO()
        args = ["world", "run", str(world), "--ticks", "1", flag, value]
        assert main(args, io.StringIO(), err) == 2
        assert err.getvalue().startswith(f"error: argument {flag}: must be a whole number")


def test_validate_checks_world_files_with_their_nets(tmp_path: Path) -> None:
    out = io.StringIO()
    assert main(["validate", str(ROOT / "saved_worlds" / "island.json")], out, io.StringIO()) == 0
    assert "valid world (2 agents, 2 with nets" in out.getvalue()
    data = json.loads((ROOT / "saved_worlds" / "braitenberg.json").read_text())
    data["agents"][0]["mind"]["net"] = "../no/such.json"
    path = tmp_path / "w.json"
    path.write_text(json.dumps(data))
    err = io.StringIO()
    assert main(["validate", str(path)], io.StringIO(), err) == 2
    assert "at $.agents[0].mind.net: cannot read net file '../no/such.json'" in err.getvalue()
