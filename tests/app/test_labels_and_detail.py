"""Label placement, level of detail and the Layout edit, without a browser."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.editor.controller import Controller
from app.editor.labels import Candidate, box, overlaps, place, shorten, text_size_px
from app.editor.screen import MIN_BODY_PX, PORTS_PX, detail, world_per_px
from app.editor.session import Session
from app.editor.view import build_layout
from core.nodenet import Nodenet

from .test_controller import FakePort, do


def test_place_keeps_the_higher_priority_label_and_tries_the_short_text() -> None:
    wpp = 0.1  # 10 px per unit
    a = Candidate("a", "first", (0.0, 0.0, 0.0))
    b = Candidate("b", "a long second label", (0.5, 0.0, 0.0), short="a…")
    far = Candidate("c", "far away", (100.0, 0.0, 0.0))
    got = place([a, b, far], wpp)
    assert got["a"][0] == "first" and got["c"][0] == "far away"
    assert "b" not in got  # even "a…" overlaps "first" half a unit (5 px) away
    got = place([a, Candidate("b", "long text here", (6.0, 0.0, 0.0), short="lo…")], wpp)
    # "first" is 5 chars: at most 5 * 0.66 * 12 + 3 + 2 = 44.6 px wide, 22.3 px either side
    assert got["b"][0] == "lo…"  # the long text would reach into it, the short one does not
    kept = [box(Candidate(k, v[0], v[1], v[2], v[3]), v[0], wpp) for k, v in got.items()]
    assert overlaps(np.array(kept)) == []


def test_place_keeps_blocked_boxes_free_and_sizes_are_upper_bounds() -> None:
    c = Candidate("n", "x", (0.0, 0.0, 0.0))
    assert place([c], 1.0, blocked=np.array([[-5.0, -5.0, 5.0, 5.0]])) == {}
    w, h = text_size_px("ab\ncdef", 2.0)
    assert w == 4 * 0.66 * 24 + 0.25 * 24 and h == 2 * 1.25 * 24 + 0.25 * 24
    assert shorten("a very long name", 8) == "a very …" and shorten("short") == "short"


def test_detail_keeps_minimum_sizes_and_drops_ports_when_small() -> None:
    net = Nodenet(name="t")
    for k in range(3):
        net.create_node("register", name=f"r{k}", position=(5.0 * k, 0.0))
    lay = build_layout(net, "root")
    assert lay.r == 1.0  # a fifth of the 5-unit spacing
    near = detail(lay, 1.0 / 20)  # 20 px per unit: r = 20 px
    assert near.ports and near.heads and near.node_labels and near.weight_labels
    assert near.body == lay.r
    far = detail(lay, 1.0)  # 1 px per unit: r = 1 px
    assert not (far.ports or far.heads or far.node_labels or far.weight_labels)
    assert far.body == MIN_BODY_PX * 1.0 and far.dots  # a dot of the minimum radius
    assert not near.dots
    edge = detail(lay, 1.0 / PORTS_PX)
    assert edge.ports and not detail(lay, 1.0 / (PORTS_PX - 0.5)).ports
    # 2 * 10 * tan(20°) units over 728 px
    assert np.isclose(world_per_px(10.0, np.deg2rad(40), 728), 20 * np.tan(np.deg2rad(20)) / 728)


def test_layout_is_one_undo_step_and_lays_out_only_the_selection(tmp_path: Path) -> None:
    net = Nodenet(name="t")
    top = net.create_node("concept", name="top", position=(0, 0))
    kids = [net.create_node("concept", name=f"k{i}", position=(0, 0)) for i in range(3)]
    other = net.create_node("register", name="other", position=(50, 50))
    for k in kids:
        net.create_link(top, "sub", k, "gen")
    net.create_link(kids[0], "por", kids[1], "gen")
    net.create_link(kids[1], "por", kids[2], "gen")
    c = Controller(Session(net), tmp_path)
    port = FakePort()
    do(c, None, c.connect, 1, port)
    do(c, 1, c.edits.select, [top, *kids])
    assert do(c, 1, c.edits.layout) == 4
    pos = {u: net.node(u).position for u in (top, *kids)}
    assert pos[kids[0]][0] < pos[kids[1]][0] < pos[kids[2]][0]
    assert pos[top][1] > pos[kids[0]][1] == pos[kids[1]][1]
    assert net.node(other).position == (50.0, 50.0)  # not selected: not moved
    do(c, 1, c.edits.undo)
    assert all(net.node(u).position == (0.0, 0.0) for u in (top, *kids))
