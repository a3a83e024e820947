"""World view without a browser: the session's edits, the controller with fake ports, views."""

from __future__ import annotations

import json
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.glb import tone_mapped
from app.worldview.controller import WorldController
from app.worldview.forms import FormError
from app.worldview.model import WorldSession, sidecar
from app.worldview.nets import NetCatalogue
from app.worldview.publishing import MODULATOR_LABELS
from app.worldview.view import (
    ORIGIN,
    agent_frame,
    ground_point,
    hit_test,
    minimap_image,
    object_groups,
    terrain_texture,
)
from core.agents import MODULATORS
from core.world import WorldError
from tests.waiting import limit

from .worldview_helpers import small_world


class FakePort:
    def __init__(self) -> None:
        self.notes: list[tuple[str, str, str]] = []
        self.inspector: Any = None
        self.camera: Any = None
        self.minimap: Any = None

    def show_status(self, status: Any) -> None:
        self.status = status

    def show_inspector(self, insp: Any) -> None:
        self.inspector = insp

    def show_agents_table(self, text: str) -> None:
        self.table = text

    def show_selection(self, pos: Any, radius: float, label: str = "") -> None:
        self.selection, self.label = pos, label

    def show_choices(self, worlds: list[str], nets: list[str], kinds: list[str]) -> None:
        self.choices = (worlds, nets, kinds)

    def look_at(self, x: float, y: float, height: float | None) -> None:
        self.camera = (x, y, height)

    def show_minimap(self, image: Any) -> None:
        self.minimap = image

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.notes.append((title, body, color))


class FakeScene:
    def __init__(self) -> None:
        self.terrain = self.objects = self.agents = None

    def show_terrain(self, image: np.ndarray, width: float, height: float) -> None:
        self.terrain = image

    def show_objects(self, groups: Any) -> None:
        self.objects = groups

    def show_agents(self, frame: Any) -> None:
        self.agents = frame


@pytest.fixture
def ctl(tmp_path: Path) -> Any:
    c = WorldController(WorldSession(small_world(), NetCatalogue(None)), tmp_path)
    c.scene = FakeScene()
    port = FakePort()
    c.handle(None, c.connect, (7, port))
    yield c, c.clients[7], port


def do(c: WorldController, handler: Any, *args: Any) -> Any:
    """Apply one request as the controller thread would; return its result or raise."""
    fut: Future[Any] = Future()
    c.handle(7, handler, args, {}, fut)
    c.publish(force=True)
    return fut.result(timeout=0)


def test_paint_brush_and_refusals(ctl: Any) -> None:
    c, _cs, port = ctl
    w = c.session.world
    do(c, c.set_tool, "paint", {"terrain": "swamp", "brush": 2})
    do(c, c.click, 5.5, 5.5)
    assert (w.terrain.codes[4:7, 4:7] == w.terrain.code_of("swamp")).all()
    with pytest.raises(WorldError):
        do(c, c.set_tool, "paint", {"terrain": "lava"})
    assert port.notes[-1][0] == "Refused"
    aid = c.session.add_agent(2.5, 2.5)
    do(c, c.set_tool, "paint", {"terrain": "cliff", "brush": 1})
    with pytest.raises(WorldError, match="trap"):
        do(c, c.click, 2.5, 2.5)
    assert w.body(aid).alive and w.terrain.codes[2, 2] == 0


def test_place_move_edit_delete_objects(ctl: Any) -> None:
    c, cs, port = ctl
    w = c.session.world
    do(c, c.set_tool, "object", {"kind": "hazel_bush"})
    do(c, c.click, 5.5, 5.5)
    oid = cs.selection[1]
    parts = [int(i) for i in w.objects.ids if i != oid]
    assert len(parts) == 3
    w.objects.amount[w.objects.row_of[parts[0]]] = 0.0  # one nut eaten
    do(c, c.set_tool, "select", {})
    do(c, c.drag, "start", oid, 8.0, 6.0)
    do(c, c.drag, "end", oid, 9.0, 7.0)
    assert tuple(w.objects.pos[w.objects.row_of[oid]]) == (9.0, 7.0)
    assert sorted(int(i) for i in w.objects.ids) == sorted([oid, *parts])  # same ids
    assert w.objects.amount[w.objects.row_of[parts[0]]] == 0.0  # amounts kept
    with pytest.raises(WorldError):  # a part would leave the map: nothing moves
        c.session.move_object(oid, 15.9, 7.0)
    assert tuple(w.objects.pos[w.objects.row_of[oid]]) == (9.0, 7.0)
    nut = parts[1]
    do(c, c.select, "object", nut)
    assert port.inspector.kind == "object"
    for bad in (("x", "nan", "1"), ("1", "1", "-1"), ("1", "1", "5")):
        with pytest.raises((FormError, WorldError)):
            do(c, c.set_object, *bad)
    do(c, c.set_object, "9.5", "7.0", "0.5")
    assert w.objects.amount[w.objects.row_of[nut]] == 0.5
    do(c, c.select, "object", oid)
    assert do(c, c.delete) == f"object {oid}"
    assert len(w.objects.ids) == 0 and cs.selection is None


def test_agent_with_forager_walks_eats_and_shows_steps(ctl: Any) -> None:
    c, cs, port = ctl
    w = c.session.world
    w.add_object("champignon", 8.5, 3.5)
    do(c, c.set_tool, "agent", {"net": "forager:mushroom", "locomotion": "grid"})
    do(c, c.click, 3.5, 3.5)
    aid = cs.selection[1]
    with pytest.raises(FormError):
        do(c, c.set_levels, "2", "1", "1")
    do(c, c.set_levels, "0.5", "1", "1")
    do(c, c.step, 40)
    b = w.body(aid)
    assert b.x == 8.5 and b.food > 0.7
    assert c.session.net_steps(aid) == 40 and w.tick == 40
    assert port.inspector.bars["food demand"] == pytest.approx(1 - b.food)
    assert "40 net steps" in port.inspector.text
    assert port.status.tick == 40
    assert "forager:mushroom" in port.table
    do(c, c.set_follow, True)
    assert port.camera[:2] == (8.5, 3.5)
    with pytest.raises(FormError):
        do(c, c.set_tool, "agent", {"net": "nonsense"})


def test_save_and_load_keeps_world_and_nets(ctl: Any, tmp_path: Path) -> None:
    c, cs, port = ctl
    w = c.session.world
    c.session.add_agent(2.5, 2.5, "forager:nut")
    c.session.paint(6.5, 6.5, "sand")
    do(c, c.step, 5)
    path = Path(do(c, c.save, "my world"))
    assert path.is_file() and not sidecar(path).exists()  # the world file names the nets
    saved = json.loads(path.read_text())["agents"][0]["mind"]
    assert saved["name"] == "forager:nut" and saved["net"]["nodes"]  # the net by content
    assert "my world" in port.choices[0]
    for bad in ("../x", "", "a/b"):
        with pytest.raises(FormError):
            do(c, c.save, bad)
    with pytest.raises(FormError):
        do(c, c.load, "missing")
    (tmp_path / "broken.json").write_text("{not json")
    with pytest.raises(Exception, match="broken"):
        do(c, c.load, "broken")
    assert c.session.world is w  # a refused load changes nothing
    do(c, c.load, "my world")
    w2 = c.session.world
    assert w2 is not w and w2.tick == 5
    assert (w2.terrain.codes == w.terrain.codes).all()
    assert c.session.nets[int(w2.agents.ids[0])].name == "forager:nut"


def test_views_terrain_objects_agents_hits() -> None:
    w = small_world()
    s = WorldSession(w)
    img, width, height = terrain_texture(w)  # a texel per cell, drawn nearest-filtered
    assert img.shape == (12, 16, 3) and (width, height) == (16, 12)
    water = np.round(np.array(w.terrain.types[4].colour) * 255)
    # the north row is the last image row; the canvas shows it in the palette colour
    assert np.abs(tone_mapped(img[-1, 0]) - water).max() <= 4
    assert np.abs(tone_mapped(img[0, 0]) - water).max() > 40  # grass in the south
    s.add_object("hazel_bush", 5.0, 5.0)
    s.add_object("champignon", 10.0, 5.0)
    aid = s.add_agent(2.5, 2.5)
    groups = object_groups(w)
    assert [g.gestalt for g in groups] == list(w.gestalts)
    assert sum(len(g.ids) for g in groups) == 5
    fr = agent_frame(w)
    assert fr.positions[0, 0] == pytest.approx(ORIGIN[0] + 2.5)
    assert fr.bar_scales.shape == (3, 3) and fr.bar_scales[0, 0] == pytest.approx(1e-3)
    assert hit_test(w, 2.6, 2.5).kind == "agent"
    nut = hit_test(w, 5.35, 5.2)
    assert nut.kind == "object" and nut.id != 1  # the nut, not the bush around it
    assert hit_test(w, 5.0, 5.0).id == 1
    assert hit_test(w, 14.0, 9.0).kind == "ground" and hit_test(w, -3, 0).kind == "outside"
    gp = ground_point((ORIGIN[0] + 3.0, 4.0, 20.0), (0.0, 0.0, -1.0))
    assert gp == pytest.approx((3.0, 4.0))
    mini = minimap_image(w, aid)
    assert mini.ndim == 3 and (mini == (255, 60, 200)).all(axis=2).any()


def test_motivated_agent_urges_modulators_bars_and_files(ctl: Any, tmp_path: Path) -> None:
    c, cs, port = ctl
    w = c.session.world
    assert "motivated:default" in c.net_names()
    do(c, c.set_tool, "agent", {"net": "motivated:default"})
    do(c, c.click, 3.5, 3.5)
    mid = cs.selection[1]
    do(c, c.set_tool, "agent", {"net": "forager:mushroom"})
    do(c, c.click, 9.5, 3.5)
    fid = cs.selection[1]
    do(c, c.select, "agent", mid)
    do(c, c.step, 30)
    assert w.tick == 30 and c.session.net_steps(mid) == 30 and c.session.net_steps(fid) == 30
    insp = port.inspector
    for name in ("urge competence", "urge certainty", "urge affiliation", "urge food"):
        assert 0.0 <= insp.bars[name] <= 1.0
    for name in ("activation", "resolution", "selection threshold", "securing level"):
        assert 0.0 <= insp.bars[name] <= 1.0
    m = c.session.nets[mid].agent.motivation
    assert insp.bars["activation"] == pytest.approx(m.modulators["activation"])
    assert "motive" in insp.text
    # the selection's label names the scene bars top to bottom, with their values
    name, *bars = port.label.split("\n")
    assert name == "agent1 · motivated:default"
    levels = w.agents_view()["levels"][w.agents.row_of[mid]]
    assert bars == [
        *(f"urge {u} {m.urges[u]:.2f}" for u in ("competence", "certainty", "affiliation")),
        *(f"{MODULATOR_LABELS[k]} {m.modulators[k]:.2f}" for k in MODULATORS),
        *(f"{d} demand {1 - v:.2f}" for d, v in zip(DEMANDS, levels, strict=True)),
    ]
    assert "| motive |" in port.table
    # Scene: 3 demand bars for the forager, 3 + 7 for the motivated agent.
    fr = c.scene.agents
    assert len(fr.bar_positions) == 3 + 10
    # The motivated agent keeps its kind of net over save and load (fresh memory).
    do(c, c.save, "mot")
    do(c, c.load, "mot")
    a = c.session.nets[mid]
    assert a.name == "motivated:default" and a.agent is not None
    assert c.session.nets[fid].agent is None


def test_drag_agents_and_drags_follow_the_active_tool(ctl: Any) -> None:
    c, cs, port = ctl
    w = c.session.world
    do(c, c.set_tool, "agent", {"net": "forager:mushroom"})
    do(c, c.click, 3.5, 3.5)
    aid = cs.selection[1]
    oid = do(c, lambda _cs: c.session.add_object("champignon", 8.5, 5.5))
    do(c, c.set_tool, "select", {})
    do(c, c.drag, "start", aid, 3.5, 3.5, "agent")
    do(c, c.drag, "end", aid, 6.2, 4.4, "agent")
    b = w.body(aid)
    assert (b.x, b.y) == (6.5, 4.5) and cs.selection == ("agent", aid)  # grid: cell centre
    # Onto deep water: refused with a notification, the agent stays.
    with pytest.raises(WorldError):
        do(c, c.drag, "start", aid, 6.5, 4.5, "agent")
        do(c, c.drag, "end", aid, 6.5, 11.5, "agent")
    assert (w.body(aid).x, w.body(aid).y) == (6.5, 4.5)
    assert port.notes[-1][2] == "red"
    # With the paint tool a drag that starts on an object paints; the object stays.
    do(c, c.set_tool, "paint", {"terrain": "sand"})
    do(c, c.drag, "start", oid, 8.5, 5.5, "object")
    do(c, c.drag, "end", oid, 9.5, 5.5, "object")
    sand = w.terrain.code_of("sand")
    assert w.terrain.codes[5, 8] == sand and w.terrain.codes[5, 9] == sand
    assert tuple(w.objects.pos[w.objects.row_of[oid]]) == (8.5, 5.5)


def test_change_object_kind(ctl: Any) -> None:
    c, cs, port = ctl
    w = c.session.world
    do(c, c.set_tool, "object", {"kind": "champignon"})
    do(c, c.click, 5.5, 5.5)
    oid = cs.selection[1]
    assert port.inspector.object_kind == "champignon"
    do(c, c.set_kind, "fly_agaric")
    r = w.objects.row_of[oid]
    assert w.objects.kinds[int(w.objects.kind[r])].name == "fly_agaric"
    assert tuple(w.objects.pos[r]) == (5.5, 5.5)
    assert port.inspector.object_kind == "fly_agaric"
    with pytest.raises(WorldError):
        do(c, c.set_kind, "dragon")
    assert w.objects.kinds[int(w.objects.kind[w.objects.row_of[oid]])].name == "fly_agaric"


def test_editor_link_uses_show_net_and_reframes_only_the_asking_browser() -> None:
    import threading
    from types import SimpleNamespace

    from app.worldview.editor_link import EditorLink
    from app.worldview.nets import forager_net

    class FakeEditorController:
        """Runs posted requests on its own thread, like the editor's controller."""

        def __init__(self) -> None:
            self.session = SimpleNamespace(net=None, before_step="demo driver")
            self.calls: list[str] = []
            self.framed: list[int] = []
            self.edits = SimpleNamespace(enter=lambda _cs, uid: None)

        def _run(self, fn: Any, *args: Any) -> Future[Any]:
            fut: Future[Any] = Future()

            def go() -> None:
                fut.set_result(fn(None, *args))

            t = threading.Thread(target=go)
            t.start()
            t.join()
            return fut

        def show_net(self, net: Any) -> Future[Any]:
            self.calls.append("show_net")

            def swap(_cs: Any) -> None:
                self.session = SimpleNamespace(net=net, before_step="demo driver")

            return self._run(swap)

        def post(self, cid: Any, handler: Any, *args: Any) -> Future[Any]:
            self.calls.append("enter" if handler is self.edits.enter else "post")
            if handler is self.edits.enter:
                self.entered = (cid, args[0])
            return self._run(handler, *args)

        def frame(self, cid: int) -> Future[Any]:
            self.calls.append("frame")
            self.framed.append(cid)
            return self._run(lambda _cs: None)

    ctl = FakeEditorController()
    link = EditorLink(SimpleNamespace(controller=ctl))
    net = forager_net("mushroom")
    link.open(net, client_id=1).result(timeout=limit())
    assert ctl.calls[0] == "show_net"
    assert ctl.session.net is net and ctl.session.before_step is None
    assert ctl.framed == [1]  # only the asking browser is framed
    assert link.showing(net)
    # A motivated agent's running plan: its node space is entered in the asking browser.
    link.open(net, client_id=2, nodespace="plan-space").result(timeout=limit())
    assert ctl.entered == (2, "plan-space")
    assert ctl.calls.count("show_net") == 1 and ctl.framed == [1, 2]  # shown once, framed


DEMANDS = ("food", "water", "integrity")


def test_status_line_counts_one_agent_and_zoom_keeps_a_minimum_size(ctl: Any) -> None:
    c, cs, port = ctl
    do(c, c.set_tool, "agent", {"net": "forager:mushroom"})
    do(c, c.click, 3.5, 3.5)
    assert "1 agent · 0 objects" in port.status.html()
    do(c, c.set_tool, "object", {"kind": "champignon"})
    do(c, c.click, 6.5, 6.5)
    assert "1 agent · 1 object ·" in port.status.html()
    c.scene.min_size = 0.0
    do(c, c.publisher.zoom, 0.25)  # a far zoom: a quarter unit per pixel
    assert c.scene.min_size == 0.25
    do(c, c.publisher.zoom, 0.26)  # under 15 % more: nothing to redraw
    assert c.scene.min_size == 0.25
