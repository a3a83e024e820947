"""Social signals (DataTarget ``signal``, DataSource ``signal.heard``), what a part looks like
(``seen.<g>`` features) and ``body.wheeled`` (issue 19)."""

from __future__ import annotations

import pytest

from core.nodenet import Nodenet
from core.world import Lockstep, WorldAdapter, WorldError, default_world
from core.world.persistence import dumps, parse_world_text, world_from_model


def test_signals_are_heard_by_living_agents_in_range_and_saved() -> None:
    w = default_world()
    a = w.add_agent(25.5, 20.5)
    b = w.add_agent(26.5, 20.5)
    c = w.add_agent(25.5, 22.5)
    far = w.add_agent(45.5, 40.5)
    w.set_signal(b, 0.75)
    w.set_signal(c, 3.0)  # clipped to 1
    w.set_signal(far, -1.0)  # beyond sensing range (8)
    seen = w.observe(a)
    assert seen["agents.near"] == 2.0 and seen["signal.heard"] == pytest.approx(1.75)
    assert w.observe(b)["signal.heard"] == pytest.approx(1.0)  # c's; b does not hear itself
    assert w.body(c).signal == 1.0
    with pytest.raises(WorldError, match="finite"):
        w.set_signal(a, float("nan"))
    again = world_from_model(parse_world_text(dumps(w)), "<saved>")
    assert again.observe(a)["signal.heard"] == pytest.approx(1.75)  # saved with the bodies
    w.set_levels(c, food=1e-9)
    w.step()  # c starves: a dead body emits nothing
    assert not w.body(c).alive and w.body(c).signal == 0.0
    w.set_signal(c, 1.0)
    assert w.body(c).signal == 0.0 and w.observe(a)["signal.heard"] == pytest.approx(0.75)


def test_an_adapter_emits_its_nets_signal() -> None:
    w = default_world()
    a = w.add_agent(25.5, 20.5)
    b = w.add_agent(26.5, 20.5)
    net = Nodenet()
    near = net.create_node("sensor", net.root, params={"datasource": "agents.near"})
    out = net.create_node("actuator", net.root, params={"datatarget": "signal"})
    net.create_link(near, "gen", out, "gen", weight=0.5)
    listener = Nodenet()
    heard = listener.create_node("sensor", listener.root, params={"datasource": "signal.heard"})
    run = Lockstep(w, [WorldAdapter(w, a, net), WorldAdapter(w, b, listener)])
    run.tick(3)  # sense, net step, act: the signal is out after the first round
    assert w.body(a).signal == pytest.approx(0.5)
    assert listener.gate(heard, "gen") == pytest.approx(0.5)


def test_a_part_is_seen_with_its_looks_and_bodies_report_their_locomotion() -> None:
    w = default_world()
    ob = w.objects
    nut = next(r for r in range(len(ob)) if ob.kinds[ob.kind[r]].name == "hazelnut")
    x, y = ob.pos[int(ob.parent[nut])]
    aid = w.add_agent(locomotion="wheels")
    w.move_agent(aid, float(x) - 1.2, float(y))
    v = w.observe(aid)
    assert v["seen.nut.present"] == 1.0 and v["body.wheeled"] == 1.0
    assert (v["seen.nut.red"], v["seen.nut.green"], v["seen.nut.blue"]) == (0.55, 0.35, 0.15)
    assert v["seen.nut.extent"] == pytest.approx(0.2) and v["seen.nut.weight"] == 0.01
    grid = w.add_agent(25.5, 20.5)
    assert w.observe(grid)["body.wheeled"] == 0.0
