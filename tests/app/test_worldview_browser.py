"""End-to-end world-view tests in headless Chromium, in order against one app and one page:
paint terrain, place food and an agent, refuse bad input, run and watch the agent eat,
save and reload, open the agent's net in the editor, place a motivated agent (urge and
modulator bars) and drag it. Screenshots go to test-artifacts/.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core.world.png import read_png

from .browser import (
    click_canvas,
    drag_canvas,
    open_page,
    wait_drawn,
    wait_framed,
    wait_scene,
)
from .conftest import wait_until
from .worldview_helpers import (
    agents_drawn,
    button,
    choose,
    field,
    running_app,
    visible,
    wait_world_framed,
    world_frames,
    world_px,
)

pytestmark = pytest.mark.browser
W, H = 1280, 720
AGENT_AT, FOOD_AT = (3.5, 5.5), (9.5, 5.5)


@pytest.fixture(scope="module")
def dirs() -> Iterator[tuple[Path, Path]]:
    with tempfile.TemporaryDirectory(prefix="worldview-") as d:
        worlds, nets = Path(d) / "worlds", Path(d) / "nets"
        nets.mkdir()
        yield worlds, nets


@pytest.fixture(scope="module")
def app(dirs: tuple[Path, Path]) -> Iterator[tuple[Any, ...]]:
    with running_app(*dirs) as started:
        yield started


@pytest.fixture(scope="module")
def page(browser: Any, app: tuple[Any, ...]) -> Iterator[Any]:
    server, _editor, wv = app
    pg = open_page(browser, server.url, W, H)
    wait_until(lambda: wv.controller.clients, what="world client registered")
    pg.get_by_role("tab", name="World").click()
    n = world_frames(wv)
    button(pg, "Look at world").click()
    wait_world_framed(pg, wv, after=n)
    wait_scene(pg, "/world/terrain")
    yield pg
    pg.context.close()


def _world(app: tuple[Any, ...]) -> Any:
    return app[2].controller.session.world


def _click(page: Any, app: tuple[Any, ...], xy: tuple[float, float]) -> None:
    """Click a world point once the browser's camera is where the World tab put it."""
    wait_world_framed(page, app[2])
    click_canvas(page, world_px(page, xy))


def _shot(page: Any, artifacts: Path, name: str) -> np.ndarray:
    path = artifacts / name
    page.screenshot(path=str(path))
    pixels, _ = read_png(path)
    return pixels[..., :3].astype(int)


# The client state field each palette dropdown sets (app/worldview/ui.py, ClientState).
PALETTE = {"Terrain": "terrain", "Object": "kind", "Agent_net": "net"}


def _tool(page: Any, app: tuple[Any, ...], label: str, tool: str, **choices: str) -> None:
    """Pick a tool and palette entries, then wait until the controller has them all."""
    for lab, opt in choices.items():
        choose(page, lab.replace("_", " "), opt)
    choose(page, "Tool", label)
    cs = lambda: next(iter(app[2].controller.clients.values()))  # noqa: E731
    wait_until(lambda: cs().tool == tool, what=f"tool {tool}")
    want = {PALETTE[lab]: opt for lab, opt in choices.items()}
    wait_until(lambda: all(getattr(cs(), k) == v for k, v in want.items()), what=f"palette {want}")


def _refused(page: Any, text: str) -> None:
    note = page.locator(".mantine-Notification-root", has_text=text)
    note.first.wait_for()


def test_paint_terrain_with_click_and_stroke(page: Any, app: Any, artifacts: Path) -> None:
    w = _world(app)
    sand = w.terrain.code_of("sand")
    _tool(page, app, "Paint terrain", "paint", Terrain="sand")
    _click(page, app, (5.5, 8.5))
    wait_until(lambda: w.terrain.codes[8, 5] == sand, what="cell (8, 5) painted")
    a, b = world_px(page, (2.5, 2.5)), world_px(page, (9.5, 2.5))
    drag_canvas(page, a, b, steps=30)
    wait_until(lambda: (w.terrain.codes[2, 2:10] == sand).sum() >= 5, what="stroke painted")
    # The painted cell shows the sand colour, crisply (terrain is an unlit image): the new
    # terrain image reaches the browser and is drawn.
    want = np.round(np.array(w.terrain.types[sand].colour) * 255)
    px = world_px(page, (5.5, 8.5))

    def cell() -> np.ndarray:
        wait_drawn(page)
        img = _shot(page, artifacts, "worldview_1_painted.png")
        return img[int(px[1]) - 3 : int(px[1]) + 4, int(px[0]) - 3 : int(px[0]) + 4]

    wait_until(
        lambda: np.abs(cell().reshape(-1, 3).mean(axis=0) - want).max() < 12,
        what="the painted cell drawn in sand",
        interval=0.2,
    )


def test_place_food_and_agent_refusing_bad_input(page: Any, app: Any, artifacts: Path) -> None:
    w = _world(app)
    _tool(page, app, "Place object", "object", Object="champignon")
    _click(page, app, FOOD_AT)
    wait_until(lambda: len(w.objects.ids) == 1, what="mushroom placed")
    app[2].controller.flush()  # the placing request has finished (kind set, selected)
    assert w.objects.kinds[int(w.objects.kind[0])].name == "champignon"
    _tool(page, app, "Place agent", "agent", Agent_net="forager:mushroom")
    _click(page, app, (6.5, 11.5))  # the deep-water strip: refused
    _refused(page, "Refused")
    assert len(w.agents.ids) == 0
    _click(page, app, AGENT_AT)
    wait_until(lambda: len(w.agents.ids) == 1, what="agent placed")
    app[2].controller.flush()  # the placing request has finished (its net bound)
    aid = int(w.agents.ids[0])
    assert app[2].controller.session.nets[aid].name == "forager:mushroom"
    # The new agent is selected: make it hungry through the inspector; "abc" is refused.
    visible(page, page.get_by_text("Agent 1 · agent1")).wait_for()
    field(page, "food").fill("abc")
    button(page, "Apply").click()
    _refused(page, "food")
    assert w.body(aid).food == 1.0
    field(page, "food").fill("0.5")
    field(page, "food").press("Tab")
    ui = next(iter(app[2].uis.values()))
    wait_until(lambda: ui.fields["food"].value == "0.5", what="food 0.5 on the server")
    button(page, "Apply").click()
    wait_until(lambda: w.body(aid).food == 0.5, what="food set to 0.5")
    _shot(page, artifacts, "worldview_2_placed.png")


def test_run_agent_walks_to_food_and_eats(page: Any, app: Any, artifacts: Path) -> None:
    w, ctl = _world(app), app[2].controller
    aid = int(w.agents.ids[0])
    start_x = w.body(aid).x
    button(page, "Run").click()
    wait_until(lambda: w.body(aid).x > start_x + 2, what="agent walking east")
    moving = _shot(page, artifacts, "worldview_3_running.png")
    wait_until(lambda: w.body(aid).food > 0.7, what="agent ate the mushroom")
    button(page, "Pause").click()
    wait_until(lambda: not ctl.running, what="paused")
    b = w.body(aid)
    assert b.x == pytest.approx(FOOD_AT[0]) and 1 - b.food < 0.5  # its food demand fell
    assert app[2].controller.session.net_steps(aid) >= w.tick - 1
    # The browser shows the world clock and the agent where the world has it.
    visible(page, page.get_by_text(f"World clock: tick {w.tick}")).wait_for()
    ctl.flush()
    wait_until(lambda: agents_drawn(page, app[2]), what="the agent where it ate, in the browser")
    wait_drawn(page)
    img = _shot(page, artifacts, "worldview_4_ate.png")
    px = world_px(page, (b.x, b.y))
    centre = img[int(px[1]) - 2 : int(px[1]) + 3, int(px[0]) - 2 : int(px[0]) + 3]
    assert centre.reshape(-1, 3).mean(axis=0).min() > 200  # the white agent body
    assert moving.shape == img.shape


def test_save_delete_and_reload_world(page: Any, app: Any, artifacts: Path, dirs: Any) -> None:
    w, ctl = _world(app), app[2].controller
    tick, food = w.tick, w.body(int(w.agents.ids[0])).food
    field(page, "World name").fill("e2e world")
    field(page, "World name").press("Tab")
    ui = next(iter(app[2].uis.values()))
    wait_until(lambda: ui.file.value == "e2e world", what="the world name on the server")
    button(page, "Save").click()
    wait_until(lambda: (dirs[0] / "e2e world.json").is_file(), what="world saved")
    button(page, "Delete").click()  # the agent is still selected
    wait_until(lambda: len(w.agents.ids) == 0, what="agent deleted")
    ctl.flush()
    button(page, "Load").click()
    wait_until(lambda: ctl.session.world is not w, what="world reloaded")
    w2 = ctl.session.world
    aid = int(w2.agents.ids[0])
    assert w2.tick == tick and w2.body(aid).food == food
    assert ctl.session.nets[aid].name == "forager:mushroom"
    assert (w2.terrain.codes == w.terrain.codes).all()
    ctl.flush()
    wait_until(lambda: agents_drawn(page, app[2]), what="the reloaded agent in the browser")
    wait_drawn(page)
    _shot(page, artifacts, "worldview_5_reloaded.png")


def test_click_agent_opens_its_net_in_the_editor(page: Any, app: Any, artifacts: Path) -> None:
    _server, editor, wv = app
    w = _world(app)
    aid = int(w.agents.ids[0])
    _tool(page, app, "Select / move", "select")
    b = w.body(aid)
    _click(page, app, (b.x, b.y))
    visible(page, page.get_by_text(f"Agent {aid} · agent{aid}")).wait_for()
    button(page, "Open net in editor").click()
    net = wv.controller.session.nets[aid].net
    wait_until(lambda: editor.controller.session.net is net, what="net shown in the editor")
    button(page, "Step").click()  # the world steps the net the editor shows
    wait_until(lambda: editor.controller.published_step == net.step_count, what="editor redrew")
    page.get_by_role("tab", name="Node net").click()
    wait_framed(page, next(iter(editor.uis.values())).view, what="the Node net tab")
    wait_scene(page, "/net/act/nodes")
    _shot(page, artifacts, "worldview_6_agent_net_in_editor.png")


def test_motivated_agent_bars_and_dragging_it(page: Any, app: Any, artifacts: Path) -> None:
    wv = app[2]
    w, ctl = _world(app), wv.controller
    page.get_by_role("tab", name="World", exact=True).click()
    n = world_frames(wv)
    button(page, "Look at world").click()
    wait_world_framed(page, wv, after=n)
    _tool(page, app, "Place agent", "agent", Agent_net="motivated:default")
    start = (3.5, 9.5)
    _click(page, app, start)
    wait_until(lambda: len(w.agents.ids) == 2, what="motivated agent placed")
    # The body exists before the request has bound its motivated mind: wait for the request.
    ctl.flush()
    aid = int(w.agents.ids[-1])
    assert ctl.session.nets[aid].agent is not None
    button(page, "Step").click()
    wait_until(lambda: ctl.session.net_steps(aid) >= 1, what="motivated agent stepped")
    # The selected agent's urges and modulators are shown as bars, named in order.
    visible(page, page.get_by_text("urge competence", exact=False)).wait_for()
    securing = visible(page, page.get_by_text("securing level", exact=False))
    securing.wait_for()
    securing.scroll_into_view_if_needed()
    _shot(page, artifacts, "worldview_7_motivated_bars.png")
    # Drag it with the select tool: it moves to the cell under the pointer. The drag starts
    # on the agent as the browser draws it (where the step left it).
    _tool(page, app, "Select / move", "select")
    ctl.flush()
    wait_until(lambda: agents_drawn(page, wv), what="the agents where the server has them")
    wait_world_framed(page, wv)
    wait_drawn(page)
    here = w.body(aid)
    a, b = world_px(page, (here.x, here.y)), world_px(page, (7.5, 9.5))
    drag_canvas(page, a, b, steps=20)
    wait_until(lambda: w.body(aid).x == 7.5, what="agent dragged east")
    assert w.body(aid).y == 9.5
    ctl.flush()
    wait_until(lambda: agents_drawn(page, wv), what="the dragged agent in the browser")
    wait_drawn(page)
    _shot(page, artifacts, "worldview_8_agent_dragged.png")


_NODES_UNDER = """(prefix) => {
  const s = window.__viserSceneTree && window.__viserSceneTree.getState();
  return s ? Object.keys(s).filter((k) => k.startsWith(prefix)).length : 0;
}"""


def test_full_map_zoom_draws_dots_and_a_dot_drags_its_object(
    page: Any, app: Any, artifacts: Path
) -> None:
    """Without detail (a zoom of 5 px per unit, as on the whole 128 × 128 map) objects are
    point-cloud dots, which viser gives no drag events: a drag from a dot still moves it."""
    wv = app[2]
    w, ctl = _world(app), wv.controller
    before = set(int(i) for i in w.objects.ids)
    _tool(page, app, "Place object", "object", Object="champignon")
    _click(page, app, (9.5, 3.5))
    wait_until(lambda: len(w.objects.ids) > len(before), what="mushroom placed")
    ctl.flush()
    oid = max(set(int(i) for i in w.objects.ids) - before)
    at = tuple(float(v) for v in w.objects.pos[w.objects.row_of[oid]])
    cid = next(iter(wv.uis))
    ctl.call(cid, ctl.publisher.zoom, 0.2)  # as the camera reports a far zoom
    ctl.flush()
    page.wait_for_function(f"() => ({_NODES_UNDER})('/world/object_dots/') > 0", polling=50)
    page.wait_for_function(f"() => ({_NODES_UNDER})('/world/objects/') === 0", polling=50)
    agents = wv.scene._bars.get("agents")  # (the earlier tests placed two)
    assert agents is None or len(agents.faces) == 2  # arrowheads
    wait_drawn(page)
    _shot(page, artifacts, "worldview_9_no_detail.png")
    _tool(page, app, "Select / move", "select")
    a, b = world_px(page, at), world_px(page, (12.5, 3.5))
    drag_canvas(page, a, b, steps=20)
    # the object follows the pointer: where the drag ended (within a pixel's width)
    wait_until(
        lambda: abs(w.objects.pos[w.objects.row_of[oid]][0] - 12.5) < 0.1, what="dot dragged"
    )
    ctl.call(cid, ctl.publisher.zoom, 1 / 40)  # zoomed in again: shapes
    ctl.flush()
    page.wait_for_function(f"() => ({_NODES_UNDER})('/world/object_dots/') === 0", polling=50)
    agents = wv.scene._bars.get("agents")
    assert wv.scene.detail and (agents is None or len(agents.faces) == 11)
