"""End-to-end tests in headless Chromium: create, link, step, colours, refuse, save, reopen, undo.

The tests of this module run in order against one server and one page (a session of edits).
Screenshots go to test-artifacts/.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core.nodenet import Nodenet
from core.world.png import read_png

from .browser import (
    back_to_run_tab,
    click_canvas,
    drag_canvas,
    open_page,
    panel_tab,
    point_colours,
    screen_point,
    wait_drawn,
    wait_framed,
    wait_scene,
)
from .conftest import start_editor, wait_until
from .drivers import pulse_driver

pytestmark = pytest.mark.browser
W, H = 1280, 720


def _net() -> Nodenet:
    net = Nodenet(name="e2e")
    s = net.create_node("sensor", name="light", position=(0, 0), params={"datasource": "light"})
    r1 = net.create_node("register", name="r1", position=(8, 0))
    net.create_link(s, "gen", r1, "gen", 1.0)
    c1 = net.create_node("concept", name="c1", position=(4, 6))
    mem = net.create_nodespace("root", "mem", (-4, -4))
    m = net.create_node("register", mem, name="m", position=(0, 0))
    net.create_link(c1, "gen", m, "gen", 0.8)  # crosses into the node space
    return net


@pytest.fixture(scope="module")
def editor(nets_dir: Path) -> Any:
    server, panel = start_editor(_net(), nets_dir, pulse_driver(period=100))
    try:
        yield server, panel
    finally:
        server.stop()


@pytest.fixture(scope="module")
def page(browser: Any, editor: Any) -> Any:
    server, panel = editor
    pg = open_page(browser, server.url, W, H)
    wait_scene(pg, "/net/act/nodes")
    wait_until(lambda: panel.controller.clients, what="client registered")
    _framed(pg, editor)
    yield pg
    pg.context.close()


@pytest.fixture(autouse=True)
def _starts_on_the_run_tab(page: Any) -> Any:
    yield
    back_to_run_tab(page)


def _ctl(editor: Any) -> Any:
    return editor[1].controller


def _net_of(editor: Any) -> Nodenet:
    return _ctl(editor).net


def _ui(editor: Any) -> Any:
    return next(iter(editor[1].uis.values()))


def _framed(page: Any, editor: Any) -> None:
    """Until the browser shows the net where the editor framed it, and has drawn it.

    Publishing (where a new node space is framed) runs as a request, so once it returns
    every camera move it makes has been sent."""
    ctl = _ctl(editor)
    ctl.call(None, lambda _cs: ctl.publish())
    wait_framed(page, _ui(editor).view, what="the Node net tab")


def _px(page: Any, xy: tuple[float, float]) -> tuple[float, float]:
    """Net point -> page pixel, through the browser's own camera."""
    return screen_point(page, (float(xy[0]), float(xy[1]), 0.0))


def _uid(editor: Any, name: str) -> str:
    return _net_of(editor).find_nodes(name)[0]


def _click_world(page: Any, editor: Any, xy: tuple[float, float], **kw: Any) -> None:
    """Click a net point once the browser's camera is where the editor framed it."""
    _framed(page, editor)
    click_canvas(page, _px(page, xy), **kw)


def _shot(page: Any, artifacts: Path, name: str) -> np.ndarray:
    path = artifacts / name
    page.screenshot(path=str(path))
    pixels, _ = read_png(path)
    return pixels[..., :3].astype(int)


def _colour_at(img: np.ndarray, px: tuple[float, float]) -> np.ndarray:
    x, y = int(round(px[0])), int(round(px[1]))
    return img[y - 2 : y + 3, x - 2 : x + 3].reshape(-1, 3).mean(axis=0)


def _field(page: Any, label: str) -> Any:
    """A text field by its label (viser's text inputs are not tied to their labels by id)."""
    return page.locator(
        f"xpath=//label[normalize-space(.)='{label}']"
        "/following::input[not(@type) or @type='text'][1]"
    ).first


def _type(page: Any, editor: Any, label: str, attr: str, text: str) -> None:
    """Fill a text field and wait until the server has the new value (it syncs asynchronously)."""
    f = _field(page, label)
    f.fill(text)
    f.press("Tab")
    ui = _ui(editor)
    # number fields hold numbers: 3 for "3"
    wait_until(
        lambda: str(getattr(ui, attr).value) == text, what=f"{label} = {text!r} on the server"
    )


def _choose(page: Any, label: str, option: str) -> None:
    page.get_by_label(label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def test_open_shows_the_net(page: Any, editor: Any, artifacts: Path) -> None:
    tree = page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")
    for name in ("/net/body/triangle", "/net/body/disc", "/net/body/hexagon", "/net/act/nodes"):
        assert name in tree
    assert "/net/links/gen" in tree  # one mesh per link type, arrowheads included
    _shot(page, artifacts, "editor-01-open.png")


def test_create_node_at_clicked_point(page: Any, editor: Any, artifacts: Path) -> None:
    n0 = _net_of(editor).node_count
    panel_tab(page, "Edit")
    _choose(page, "Create", "register")
    wait_until(lambda: next(iter(_ctl(editor).clients.values())).place_type == "register")
    _click_world(page, editor, (8.0, 5.0))
    wait_until(lambda: _net_of(editor).node_count == n0 + 1, what="node created")
    net = _net_of(editor)
    new = net.nodes()[-1]
    x, y = net.node(new).position
    assert abs(x - 8.0) < 0.3 and abs(y - 5.0) < 0.3
    ctl = _ctl(editor)
    ctl.flush()
    ctl.post(next(iter(ctl.clients)), ctl.edits.rename, "new")
    wait_until(lambda: net.node(new).name == "new", what="rename")
    page.wait_for_function(
        "(n) => !!window.__viserSceneTree.getState()[n]", arg=f"/net/labels/n_{new}"
    )
    _shot(page, artifacts, "editor-02-created.png")


def test_link_from_gate_port_to_node(page: Any, editor: Any, artifacts: Path) -> None:
    net = _net_of(editor)
    r1, new = _uid(editor, "r1"), _uid(editor, "new")
    lay = next(iter(_ctl(editor).clients.values())).layout
    k = next(i for i, u in enumerate(lay.uids) if u == r1)
    gate_xy = tuple(lay.gate_pos()[list(lay.gate_node).index(k)])
    _click_world(page, editor, gate_xy)
    wait_until(lambda: next(iter(_ctl(editor).clients.values())).link_source == (r1, "gen"))
    _click_world(page, editor, net.node(new).position)
    wait_until(lambda: net.find_link(r1, "gen", new, "gen") is not None, what="link created")
    _shot(page, artifacts, "editor-03-linked.png")


def test_step_changes_activation_colours(page: Any, editor: Any, artifacts: Path) -> None:
    net = _net_of(editor)
    s, r1 = _uid(editor, "light"), _uid(editor, "r1")
    _click_world(page, editor, (0.0, 7.0))  # empty space: clear the selection halo
    cs = next(iter(_ctl(editor).clients.values()))
    wait_until(lambda: not cs.selection and not cs.ns_selection, what="selection cleared")
    page.wait_for_function("() => !window.__viserSceneTree.getState()['/net/halo']")
    wait_drawn(page)
    before = _shot(page, artifacts, "editor-04-before-step.png")
    c_s0 = _colour_at(before, _px(page, net.node(s).position))
    c_r0 = _colour_at(before, _px(page, net.node(r1).position))
    _type(page, editor, "N steps", "n_steps", "3")
    page.get_by_role("button", name="Step N", exact=True).click()
    wait_until(lambda: net.step_count == 3 and _ctl(editor).published_step == 3, what="3 steps")
    page.wait_for_function("() => document.body.innerText.includes('step 3')")
    # The browser's scene holds the colours of step 3 (as sent), then draws them.
    sent = _ui(editor)._handles["act/nodes"].colors
    wait_until(
        lambda: np.array_equal(point_colours(page, "/net/act/nodes"), sent),
        what="step 3's colours in the browser's scene",
    )
    wait_drawn(page)
    after = _shot(page, artifacts, "editor-05-after-step.png")
    assert net.activation(s) == 1.0 and net.activation(r1) == 1.0
    c_s1 = _colour_at(after, _px(page, net.node(s).position))
    c_r1 = _colour_at(after, _px(page, net.node(r1).position))
    assert np.abs(c_s1 - c_s0).sum() > 60, (c_s0, c_s1)
    assert np.abs(c_r1 - c_r0).sum() > 60, (c_r0, c_r1)


def test_bad_gate_input_is_refused(page: Any, editor: Any, artifacts: Path) -> None:
    net = _net_of(editor)
    r1 = _uid(editor, "r1")
    _click_world(page, editor, net.node(r1).position)
    _field(page, "θ (theta)").wait_for(state="visible")
    before = net.gate_params(r1, "gen")
    _type(page, editor, "θ (theta)", "f_theta", "abc")
    page.get_by_role("button", name="Apply gate").click()
    note = page.locator(".mantine-Notification-root", has_text="Refused")
    note.first.wait_for()
    assert "not a number" in note.first.inner_text()
    _shot(page, artifacts, "editor-06-refused.png")
    _ctl(editor).flush()
    assert net.gate_params(r1, "gen") == before
    _type(page, editor, "θ (theta)", "f_theta", "0.25")
    page.get_by_role("button", name="Apply gate").click()
    wait_until(lambda: net.gate_params(r1, "gen")["theta"] == 0.25, what="theta applied")


def test_save_delete_undo_reopen(page: Any, editor: Any, artifacts: Path, nets_dir: Path) -> None:
    net = _net_of(editor)
    panel_tab(page, "Files")
    _type(page, editor, "File name", "f_saveas", "e2e_net")
    page.get_by_role("button", name="Save as").click()
    wait_until(lambda: (nets_dir / "e2e_net.json").is_file(), what="saved file")
    page.wait_for_function("() => document.body.innerText.includes('e2e_net.json')")
    n0 = net.node_count
    r1 = _uid(editor, "r1")
    _click_world(page, editor, net.node(r1).position)
    wait_until(lambda: next(iter(_ctl(editor).clients.values())).selection == [r1])
    page.mouse.move(*_px(page, (0.0, 7.0)))
    page.keyboard.press("Delete")
    wait_until(lambda: not net.has_node(r1), what="node deleted")
    assert net.node_count == n0 - 1
    page.wait_for_function("() => document.body.innerText.includes('●')")  # unsaved mark
    _shot(page, artifacts, "editor-07-deleted.png")
    page.keyboard.press("Control+z")
    wait_until(lambda: net.has_node(r1), what="undo restores the node")
    assert net.find_link(_uid(editor, "light"), "gen", r1, "gen") is not None
    page.keyboard.press("Delete")  # r1 is no longer selected after undo: nothing happens
    _click_world(page, editor, net.node(r1).position)
    wait_until(lambda: next(iter(_ctl(editor).clients.values())).selection == [r1])
    panel_tab(page, "Edit")
    page.get_by_role("button", name="Delete selected").click()
    wait_until(lambda: not net.has_node(r1), what="deleted again")
    panel_tab(page, "Files")
    _choose(page, "Net", "e2e_net")
    page.get_by_role("button", name="Open").click()
    wait_until(lambda: _ctl(editor).net is not net, what="reopened")
    reopened = _ctl(editor).net
    assert reopened.has_node(r1) and reopened.node_count == n0
    assert reopened.gate_params(r1, "gen")["theta"] == 0.25
    page.wait_for_function(
        "(n) => !!window.__viserSceneTree.getState()[n]", arg=f"/net/labels/n_{r1}"
    )
    _shot(page, artifacts, "editor-08-reopened.png")


def test_second_browser_sees_edits_live(
    page: Any, browser: Any, editor: Any, artifacts: Path
) -> None:
    server, panel = editor
    other = open_page(browser, server.url, W, H)
    try:
        wait_until(lambda: len(panel.controller.clients) == 2, what="second client")
        cid2 = max(panel.controller.clients)
        ctl = panel.controller
        uid = ctl.call(cid2, ctl.edits.create, "concept", -4.0, 6.0, "from-second")
        page.wait_for_function(
            "(n) => !!window.__viserSceneTree.getState()[n]", arg=f"/net/labels/n_{uid}"
        )
        other.wait_for_function(
            "(n) => !!window.__viserSceneTree.getState()[n]", arg=f"/net/labels/n_{uid}"
        )
        _shot(other, artifacts, "editor-09-second-browser.png")
    finally:
        other.context.close()


def test_python_monitor_and_links_into_node_spaces(page: Any, editor: Any, artifacts: Path) -> None:
    """On loopback the Python monitor is offered; a link into a node space shows from both sides."""
    ctl = _ctl(editor)
    cid = next(iter(ctl.clients))
    tree = page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")
    assert any(n.startswith("/net/links/") for n in tree)
    panel_tab(page, "Monitors")
    page.get_by_role("button", name="Add Python monitor").wait_for(state="visible")
    _type(page, editor, "Python expression", "py_expr", "net.step_count / 10")
    page.get_by_role("button", name="Add Python monitor").click()
    wait_until(lambda: any(m.model.kind == "custom" for m in ctl.runner.monitors), what="monitor")
    mem = _net_of(editor).find_nodes("m")[0]
    ctl.call(cid, ctl.edits.enter, _net_of(editor).node(mem).nodespace)
    wait_scene(page, "/net/portals", "/net/labels/p_root")
    _framed(page, editor)  # entering a node space frames it
    _shot(page, artifacts, "editor-10-link-from-portal.png")
    ctl.call(cid, ctl.edits.enter, "root")
    page.wait_for_function("() => !window.__viserSceneTree.getState()['/net/portals']")
    _framed(page, editor)


def _drag_world(page: Any, editor: Any, a: tuple[float, float], b: tuple[float, float]) -> None:
    _framed(page, editor)
    drag_canvas(page, _px(page, a), _px(page, b), steps=15)


def test_drag_node_space_with_the_selection(page: Any, editor: Any, artifacts: Path) -> None:
    """Dragging a node space moves it and the rest of the selection; one undo step."""
    ctl = _ctl(editor)
    net = _net_of(editor)
    cs = next(iter(ctl.clients.values()))
    mem = next(u for u in net.nodespaces("root") if net.nodespace(u).name == "mem")
    c1 = _uid(editor, "c1")
    ns0, c0 = net.nodespace(mem).position, net.node(c1).position
    _click_world(page, editor, ns0)
    wait_until(lambda: cs.ns_selection == [mem] and cs.selection == [], what="space selected")
    page.keyboard.down("Shift")
    _click_world(page, editor, c0)
    page.keyboard.up("Shift")
    wait_until(lambda: cs.selection == [c1] and cs.ns_selection == [mem], what="both selected")
    _drag_world(page, editor, ns0, (ns0[0] + 3.0, ns0[1] - 2.0))
    wait_until(lambda: net.nodespace(mem).position != ns0, what="node space moved")
    x, y = net.nodespace(mem).position
    assert abs(x - (ns0[0] + 3.0)) < 0.3 and abs(y - (ns0[1] - 2.0)) < 0.3
    cx, cy = net.node(c1).position  # the selected node moved by the same amount
    assert abs((cx - c0[0]) - (x - ns0[0])) < 1e-9 and abs((cy - c0[1]) - (y - ns0[1])) < 1e-9
    wait_until(lambda: cs.layout is not None and cs.layout.ns_pos.tolist() == [[x, y]])
    wait_drawn(page)
    _shot(page, artifacts, "editor-11-dragged-node-space.png")
    page.mouse.move(*_px(page, (0.0, 9.0)))
    page.keyboard.press("Control+z")
    wait_until(lambda: net.nodespace(mem).position == ns0, what="undo moves the space back")
    assert net.node(c1).position == c0
