"""Nets without positions, or whose nodes overlap, open laid out; positioned nets keep
their positions exactly (issue 18, item 1)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from app.editor.session import open_session
from core.nodenet import Nodenet
from core.nodenet.layout import overlapping
from core.nodenet.persist import save_net


def _chain_without_positions(tmp_path: Path) -> Path:
    """A sensor -> 3 concepts (por chain) -> actuator net whose file has no positions."""
    net = Nodenet(name="nopos")
    s = net.create_node("sensor", name="s", params={"datasource": "x"})
    cs = [net.create_node("concept", name=f"c{k}") for k in range(3)]
    a = net.create_node("actuator", name="a", params={"datatarget": "y"})
    net.create_link(s, "gen", cs[0], "gen", 1.0)
    for u, v in zip(cs, cs[1:], strict=False):
        net.link_with_reciprocal(u, v, "por", 1.0)
    net.create_link(cs[-1], "gen", a, "gen", 1.0)
    path = tmp_path / "nopos.json"
    save_net(net, path)
    raw = json.loads(path.read_text())
    for n in raw["nodes"]:
        n.pop("position", None)  # as a hand-written or generated file would have it
    path.write_text(json.dumps(raw))
    return path


def test_a_net_file_without_positions_opens_laid_out_without_overlapping_nodes(
    tmp_path: Path,
) -> None:
    path = _chain_without_positions(tmp_path)
    raw = json.loads(path.read_text())
    assert all("position" not in n for n in raw["nodes"])
    session = open_session(path)
    net = session.net
    assert session.laid_out == ["root"]
    pos = np.array([net.node(u).position for u in net.nodes()], float)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2) + np.eye(len(pos)) * 1e9
    spacing = float(d.min())
    assert spacing > 0.5  # a node's body is a fifth of the spacing: bodies never touch
    assert not overlapping(net, "root")
    # por/ret runs left to right: the three concepts in order along x
    xs = [net.node(net.find_nodes(f"c{k}")[0]).position[0] for k in range(3)]
    assert xs[0] < xs[1] < xs[2]
    assert json.loads(path.read_text()) == raw  # the file is not touched


def test_a_positioned_net_keeps_its_positions_exactly(tmp_path: Path) -> None:
    net = Nodenet(name="placed")
    a = net.create_node("concept", name="a", position=(3.25, -1.5))
    b = net.create_node("concept", name="b", position=(0.0, 0.0))  # one at the origin is fine
    c = net.create_node("register", name="c", position=(7.125, 4.0))
    net.create_link(a, "gen", b, "gen", 1.0)
    net.create_link(b, "gen", c, "gen", 1.0)
    path = tmp_path / "placed.json"
    save_net(net, path)
    session = open_session(path)
    assert session.laid_out == []
    got = {session.net.node(u).name: session.net.node(u).position for u in session.net.nodes()}
    assert got == {"a": (3.25, -1.5), "b": (0.0, 0.0), "c": (7.125, 4.0)}


def test_overlap_rule_needs_half_of_the_items_sharing_a_place() -> None:
    net = Nodenet()
    for p in [(0, 0), (0, 0), (1, 0), (2, 0), (3, 0)]:  # 2 of 5 share a place: left alone
        net.create_node("register", position=p)
    assert not overlapping(net, "root")
    net.create_node("register", position=(1, 0))  # now 4 of 6 share: laid out
    assert overlapping(net, "root")
    one = Nodenet()
    one.create_node("register")
    assert not overlapping(one, "root")  # a single node is never "overlapping"
