"""What ``python -m app`` opens: the island with living agents in the world view, and no
stand-in driver for any net (a net's sensors are fed by the world or by nothing)."""

from __future__ import annotations

import app.editor.demo as demo
from app.__main__ import DEFAULT_WORLD, build_panels, parser, world_file


def test_the_app_opens_the_island_with_its_agents_and_installs_no_driver() -> None:
    args = parser().parse_args([])
    assert world_file(args) == DEFAULT_WORLD and DEFAULT_WORLD.name == "island.json"
    assert DEFAULT_WORLD.parent.name == "saved_worlds"
    editor, world = build_panels(args)
    assert editor.before_step is None and editor.controller.session.before_step is None
    assert not hasattr(demo, "pulse_driver")
    session = world.controller.session
    names = {aid: a.name for aid, a in session.nets.items()}
    assert names == {1: "motivated:default", 2: "file:grazer.json"}
    assert session.nets[1].agent is not None and session.nets[2].agent is None
    before = session.world.agents.pos.copy()
    session.tick(30)
    assert session.world.tick == 30 and session.net_steps(2) == 30
    assert (abs(session.world.agents.pos - before).sum(axis=1) > 0.5).all()  # both moved


def test_no_world_leaves_the_world_tab_out() -> None:
    panels = build_panels(parser().parse_args(["--no-world"]))
    assert len(panels) == 1 and panels[0].before_step is None
