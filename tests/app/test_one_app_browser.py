"""The editor and the world view as one app, in headless Chromium, driven through the GUI.

Each tab keeps its own camera, tool and selection; opening a net, entering or leaving a node
space and *Fit* frame the content; *Create* re-arms when its type is chosen again; number
fields commit on Enter or on leaving them; the monitor legend is the current net's; an
agent's net opens framed in the Node net tab and its colours follow the running world.
The tests run in order against one app and one page. Screenshots go to test-artifacts/.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.editor.canvas import fit_pose
from app.editor.view import build_layout
from app.tabs import is_initial
from app.worldview.view import ORIGIN
from core.nodenet import Nodenet
from core.nodenet.persist import MonitorModel, save_net

from .browser import (
    back_to_run_tab,
    browser_camera,
    click_canvas,
    on_canvas,
    open_page,
    panel_tab,
    point_colours,
    screen_point,
    wait_drawn,
    wait_framed,
    wait_scene,
)
from .conftest import wait_until
from .worldview_helpers import (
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


@pytest.fixture(autouse=True)
def _starts_on_the_run_tab(page: Any) -> Any:
    yield
    back_to_run_tab(page)


def _wide_net() -> Nodenet:
    """Nodes far from the demo net's, and a node space with two nodes far inside it."""
    net = Nodenet(name="wide")
    a = net.create_node("register", name="far-a", position=(200, 100))
    b = net.create_node("register", name="far-b", position=(260, 140))
    net.create_link(a, "gen", b, "gen", 1.0)
    ns = net.create_nodespace("root", "deep", (230, 60))
    net.create_node("register", ns, name="in-1", position=(-50, -50))
    net.create_node("register", ns, name="in-2", position=(-20, -70))
    return net


@pytest.fixture(scope="module")
def dirs() -> Iterator[tuple[Path, Path]]:
    with tempfile.TemporaryDirectory(prefix="one-app-") as d:
        worlds, nets = Path(d) / "worlds", Path(d) / "nets"
        nets.mkdir()
        save_net(_wide_net(), nets / "wide.json")
        probe = Nodenet(name="probed")
        uid = probe.create_node("register", name="probe", position=(0, 0))
        monitor = MonitorModel(kind="gate", name="probe.gen", node=uid, gate="gen")
        save_net(probe, nets / "with_monitor.json", [monitor])
        save_net(Nodenet(name="bare"), nets / "no_monitor.json")
        yield worlds, nets


@pytest.fixture(scope="module")
def app(dirs: tuple[Path, Path]) -> Iterator[tuple[Any, ...]]:
    with running_app(*dirs) as started:
        yield started


@pytest.fixture(scope="module")
def page(browser: Any, app: tuple[Any, ...]) -> Iterator[Any]:
    server, editor, wv = app
    pg = open_page(browser, server.url, W, H)
    wait_until(lambda: editor.controller.clients and wv.controller.clients, what="both tabs")
    wait_scene(pg, "/net/act/nodes")
    yield pg
    pg.context.close()


def _editor_ui(app: tuple[Any, ...]) -> Any:
    return next(iter(app[1].uis.values()))


def _client(app: tuple[Any, ...]) -> Any:
    return next(iter(app[1].controller.clients.values()))


def _tab(page: Any, app: tuple[Any, ...], title: str) -> None:
    """Open tab ``title`` and wait until the server knows the browser shows it."""
    page.get_by_role("tab", name=title, exact=True).click()
    tabs = next(iter(app[0].tabs.values()))
    wait_until(lambda: tabs.shown == title, what=f"the {title} tab shown")


def _net_framed(page: Any, app: tuple[Any, ...], after: int = 0) -> None:
    """Until the browser shows the Node net tab's camera (sent more than ``after`` times)."""
    ctl = app[1].controller
    ctl.call(None, lambda _cs: ctl.publish())  # framing happens while publishing
    wait_framed(page, _editor_ui(app).view, after, what="the Node net tab")


def _assert_camera(page: Any, pose: Any) -> None:
    cam = browser_camera(page)
    assert cam is not None
    tol = 1e-3 * max(1.0, float(np.linalg.norm(pose.position)))
    assert np.allclose(cam[0], pose.position, atol=tol), (cam, pose)
    assert np.allclose(cam[1], pose.look_at, atol=tol), (cam, pose)


def _fit_of(app: tuple[Any, ...], nodespace: str) -> Any:
    """The framing of a node space, computed from the net (not from what the UI sent)."""
    net = app[1].controller.net
    return fit_pose(build_layout(net, nodespace))


def _click_net(page: Any, app: tuple[Any, ...], xy: tuple[float, float]) -> None:
    _net_framed(page, app)
    click_canvas(page, screen_point(page, (float(xy[0]), float(xy[1]), 0.0)))


def _shot(page: Any, artifacts: Path, name: str) -> None:
    wait_drawn(page)
    page.screenshot(path=str(artifacts / name))


def _no_refusal(page: Any) -> bool:
    return page.locator(".mantine-Notification-root", has_text="Refused").count() == 0


def test_first_screen_frames_the_net_and_each_tab_keeps_its_camera(
    page: Any, app: Any, artifacts: Path
) -> None:
    editor_view = _editor_ui(app).view
    world_view = next(iter(app[2].uis.values())).view
    _net_framed(page, app)
    # The Node net tab opens on the net, framed; the world's first camera move was kept
    # for its tab instead of racing the editor's.
    _assert_camera(page, _fit_of(app, "root"))
    assert world_view.frames == 0 and world_view.pose is not None
    _shot(page, artifacts, "one-app-1-first-screen.png")
    # The user zooms into the net ...
    on_canvas(page, (400, 360))
    page.mouse.move(400, 360)
    page.mouse.wheel(0, -400)
    fitted = np.asarray(editor_view.requested.position)

    def zoomed() -> Any:
        wait_drawn(page)
        a, b = browser_camera(page), browser_camera(page)
        moved = np.linalg.norm(a[0] - fitted) > 1.0
        reported = np.allclose(_editor_ui(app).client.camera.position, a[0], atol=1e-3)
        return a if moved and np.allclose(a[0], b[0]) and reported else None

    user_cam = wait_until(zoomed, what="the zoomed camera, reported to the server")
    # ... looks at the world (framed there) ...
    _tab(page, app, "World")
    wait_world_framed(page, app[2])
    cam = browser_camera(page)
    t = app[2].controller.session.world.terrain
    assert ORIGIN[0] < cam[0][0] < ORIGIN[0] + 2 * t.width  # over the map, not the net
    _shot(page, artifacts, "one-app-2-world-tab.png")
    # ... and comes back to the net where they left it.
    n = editor_view.frames
    _tab(page, app, "Node net")
    wait_framed(page, editor_view, n, what="the Node net tab")
    cam = browser_camera(page)
    assert np.allclose(cam[0], user_cam[0], atol=1e-2) and np.allclose(
        cam[1], user_cam[1], atol=1e-2
    )
    # Fit frames the node space again.
    n = editor_view.frames
    button(page, "Fit").click()
    _net_framed(page, app, n)
    _assert_camera(page, _fit_of(app, "root"))


# What viser's Reset view runs, then the camera's position (scene coordinates) between each
# of the next 30 frames: the canvas renders on demand, and the camera controls move the
# camera, and report it to the server, in a frame; the pose sent back arrives in a later one.
RESET_VIEW = """() => new Promise((resolve) => {
  const m = window.__viserMutable, root = m.nodeRefFromName[""], seen = [];
  const look = (k) => {
    root.updateWorldMatrix(true, false);
    seen.push(m.camera.position.clone().applyMatrix4(root.matrixWorld.clone().invert()).toArray());
    if (k >= 30) { resolve(seen); return; }
    m.requestRender();
    requestAnimationFrame(() => look(k + 1));
  };
  m.resetCameraPose(false);
  m.requestRender();
  requestAnimationFrame(() => look(0));
})"""


def test_a_camera_reset_to_the_initial_camera_gets_the_tabs_pose_again(page: Any, app: Any) -> None:
    """viser 1.1.1 applies the server's initial camera in a React effect that can run after
    the first pose arrived and was reported (a CI run of 16e597c: the browser stayed at the
    initial camera for a minute), and its Reset view button goes there too. Each tab sends
    its pose again, and the browser shows it."""
    editor_view = _editor_ui(app).view
    world_view = next(iter(app[2].uis.values())).view
    try:
        for title, view in (("Node net", editor_view), ("World", world_view)):
            _tab(page, app, title)
            wait_framed(page, view, what=f"the {title} tab")
            want = view.requested
            seen = page.evaluate(RESET_VIEW)
            assert any(is_initial(p) for p in seen), (title, seen)  # it went there
            wait_framed(page, view, what=f"the {title} tab after the reset")
            assert view.requested == want  # the same pose, sent again
    finally:
        _tab(page, app, "Node net")


def test_create_and_hotkeys_stay_on_their_tab(page: Any, app: Any, artifacts: Path) -> None:
    net, wctl = app[1].controller.net, app[2].controller
    cs = _client(app)
    see = net.find_nodes("see")[0]
    _click_net(page, app, net.node(see).position)
    wait_until(lambda: cs.selection == [see], what="'see' selected")
    panel_tab(page, "Edit")
    choose(page, "Create", "register")
    wait_until(lambda: cs.place_type == "register", what="Create armed")
    n_nodes = net.node_count
    # On the World tab the map takes the clicks and the net's hotkeys do nothing.
    _tab(page, app, "World")
    choose(page, "Object", "champignon")
    choose(page, "Tool", "Place object")
    wait_until(lambda: next(iter(wctl.clients.values())).tool == "object", what="object tool")
    wait_world_framed(page, app[2])
    click_canvas(page, world_px(page, (4.5, 4.5)))
    wait_until(lambda: len(wctl.session.world.objects.ids) == 1, what="a mushroom placed")
    wctl.flush()
    page.mouse.move(*world_px(page, (8.5, 8.5)))
    page.keyboard.press("Delete")  # the editor's hotkey: not on this tab
    click_canvas(page, world_px(page, (8.5, 4.5)))
    wait_until(lambda: len(wctl.session.world.objects.ids) == 2, what="a second mushroom")
    app[1].controller.flush()
    assert net.node_count == n_nodes and net.has_node(see)  # no node made, none deleted
    assert cs.place_type == "register" and cs.selection == [see]  # tool and selection kept
    _shot(page, artifacts, "one-app-3-world-clicks.png")
    # Back on the Node net tab, Create is still armed: the next click makes the node.
    _tab(page, app, "Node net")
    _click_net(page, app, (10.0, 8.0))
    wait_until(lambda: net.node_count == n_nodes + 1, what="the armed node created")
    x, y = net.node(net.nodes()[-1]).position
    assert abs(x - 10.0) < 0.3 and abs(y - 8.0) < 0.3


def test_create_rearms_when_its_type_is_chosen_again(page: Any, app: Any) -> None:
    net, cs = app[1].controller.net, _client(app)
    n = net.node_count
    panel_tab(page, "Edit")
    create = visible(page, page.get_by_label("Create", exact=True))
    # After a node is placed the dropdown shows "(select)" again ...
    wait_until(lambda: create.input_value() == "(select)", what="Create disarmed in the page")
    for k, xy in enumerate([(12.0, 8.0), (14.0, 8.0)]):
        choose(page, "Create", "register")  # ... so the same type again is a new choice
        wait_until(lambda: cs.place_type == "register", what="Create armed again")
        _click_net(page, app, xy)
        wait_until(lambda k=k: net.node_count == n + k + 1, what=f"node {k + 1} created")
        wait_until(lambda: create.input_value() == "(select)", what="Create disarmed")
    _click_net(page, app, (16.0, 8.0))  # disarmed: a click on empty canvas makes nothing
    app[1].controller.flush()
    assert net.node_count == n + 2


def test_open_enter_and_up_frame_the_content(page: Any, app: Any, artifacts: Path) -> None:
    ctl, view = app[1].controller, _editor_ui(app).view
    old = ctl.net
    n = view.frames
    panel_tab(page, "Files")
    choose(page, "Net", "wide")
    button(page, "Open").click()
    wait_until(lambda: ctl.net is not old, what="wide.json opened")
    _net_framed(page, app, n)
    _assert_camera(page, _fit_of(app, "root"))  # far from where the demo net was
    deep = ctl.net.nodespaces("root")[0]
    _click_net(page, app, ctl.net.nodespace(deep).position)
    wait_until(lambda: _client(app).ns_selection == [deep], what="node space selected")
    n = view.frames
    button(page, "Enter node space").click()
    wait_until(lambda: _client(app).nodespace == deep, what="entered")
    _net_framed(page, app, n)
    _assert_camera(page, _fit_of(app, deep))
    _shot(page, artifacts, "one-app-4-entered.png")
    n = view.frames
    panel_tab(page, "Edit")
    button(page, "Up (leave node space)").click()
    wait_until(lambda: _client(app).nodespace == "root", what="back at the root")
    _net_framed(page, app, n)
    _assert_camera(page, _fit_of(app, "root"))


def test_monitor_legend_is_the_current_nets(page: Any, app: Any, artifacts: Path) -> None:
    ctl = app[1].controller
    legend = page.locator(".u-legend")
    for name, shows in (("with_monitor", True), ("no_monitor", False), ("with_monitor", True)):
        old = ctl.net
        panel_tab(page, "Files")
        choose(page, "Net", name)
        button(page, "Open").click()
        wait_until(lambda old=old: ctl.net is not old, what=f"{name} opened")
        panel_tab(page, "Monitors")
        want = "probe.gen" if shows else "no monitors"
        visible(page, page.get_by_text(want, exact=False)).wait_for()
        wait_until(
            lambda shows=shows: ("probe.gen" in legend.first.inner_text()) == shows,
            what=f"the legend of {name}",
        )
        if not shows:
            _shot(page, artifacts, "one-app-5-no-monitors.png")


def test_rate_commits_on_enter_or_on_leaving_the_field(page: Any, app: Any) -> None:
    wctl = app[2].controller
    ui = next(iter(app[2].uis.values()))
    _tab(page, app, "World")
    rate = field(page, "Ticks per second")
    assert wctl.rate == 20.0
    rate.click()
    rate.press("Control+a")
    page.keyboard.type("0.5", delay=50)  # passes through "0", which alone is refused
    wait_until(lambda: ui.rate.value == "0.5", what="'0.5' typed, on the server")
    wctl.flush()
    assert wctl.rate == 20.0 and _no_refusal(page)  # nothing applied or refused while typing
    rate.press("Enter")
    wait_until(lambda: wctl.rate == 0.5, what="0.5 committed by Enter")
    assert _no_refusal(page)
    # The first keystroke after a commit: with viser's form it could be lost (the form's
    # "dirty" signal replaced it in viser's 50 ms sender; see app/tabs.py), and the server
    # never got the "0" the browser showed.
    rate.press("Control+a")
    page.keyboard.type("0")
    wait_until(
        lambda: ui.rate.value == "0",
        what="'0' in the field, on the server",
        detail=lambda: (  # what the browser has
            f"the browser's field holds {rate.input_value()!r}, the server has "
            f"{ui.rate.value!r}, focused: "
            f"{page.evaluate('() => document.activeElement?.outerHTML.slice(0, 120)')}"
        ),
    )
    rate.press("Tab")  # leaving the field commits: "0" is refused there
    note = page.locator(".mantine-Notification-root", has_text="Refused")
    note.first.wait_for()
    assert "rate" in note.first.inner_text() and wctl.rate == 0.5
    wait_until(lambda: rate.input_value() == "0.5", what="the field back at the rate in force")


# In one task of the page: ``look`` is clicked (a GUI message goes out, and viser's sender
# holds the next ones for 50 ms, keeping only the newest), text field ``input`` is given
# ``value`` as typing would, and Enter is pressed in it.
TYPE_AND_ENTER_AFTER_A_CLICK = """([input, look, value]) => {
  input.focus();
  look.click();
  Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, "value").set.call(input, value);
  input.dispatchEvent(new Event("input", {bubbles: true}));
  input.dispatchEvent(new KeyboardEvent("keydown", {key: "Enter", bubbles: true}));
  return input.value;
}"""


def test_a_commit_right_after_another_gui_message_applies_the_value_shown(
    page: Any, app: Any
) -> None:
    """viser 1.1.1 sends the GUI's messages through one sender that keeps only the newest
    message of each 50 ms; a commit that went that way could replace the value typed just
    before it (and so commit an older one). The app's commit carries the value itself."""
    wctl = app[2].controller
    ui = next(iter(app[2].uis.values()))
    _tab(page, app, "World")
    refusals = page.locator(".mantine-Notification-root", has_text="Refused")
    before = refusals.count()  # another test's may still show
    rate, look = field(page, "Ticks per second"), button(page, "Look at world")
    try:
        frames = world_frames(app[2])
        shown = page.evaluate(
            TYPE_AND_ENTER_AFTER_A_CLICK, [rate.element_handle(), look.element_handle(), "2.5"]
        )
        assert shown == "2.5"
        wait_until(lambda: wctl.rate == 2.5, what="2.5 committed by Enter")
        wait_until(lambda: ui.rate.value == "2.5", what="'2.5' on the server")
        wait_until(lambda: world_frames(app[2]) > frames, what="the click's camera move")
        assert refusals.count() == before
    finally:
        rate.fill("20")
        rate.press("Enter")
        wait_until(lambda: wctl.rate == 20.0, what="the rate back at 20")


def test_agent_net_opens_framed_and_follows_the_running_world(
    page: Any, app: Any, artifacts: Path
) -> None:
    editor, wv = app[1], app[2]
    wctl = wv.controller
    w = wctl.session.world
    choose(page, "Agent net", "forager:mushroom")
    choose(page, "Tool", "Place agent")
    wait_until(lambda: next(iter(wctl.clients.values())).tool == "agent", what="agent tool")
    wait_world_framed(page, wv)
    click_canvas(page, world_px(page, (1.5, 4.5)))
    wait_until(lambda: len(w.agents.ids) == 1, what="agent placed")
    wctl.flush()  # the body exists before the request has bound its net
    aid = int(w.agents.ids[0])
    visible(page, page.get_by_text(f"Agent {aid} · agent{aid}")).wait_for()  # selected
    n = _editor_ui(app).view.frames
    button(page, "Open net in editor").click()
    net = wctl.session.nets[aid].net
    wait_until(lambda: editor.controller.session.net is net, what="the agent's net in the editor")
    # The editor framed it for the Node net tab while the World tab is shown: kept, not sent.
    editor.controller.call(None, lambda _cs: editor.controller.publish())
    assert _editor_ui(app).view.frames == n
    # The browser's scene has the agent's net, at step 0 (the world is paused) ...
    sent = _editor_ui(app)._handles["act/nodes"]
    wait_until(
        lambda: np.array_equal(point_colours(page, "/net/act/nodes"), sent.colors),
        what="the agent's net in the browser's scene",
    )
    first = point_colours(page, "/net/act/nodes")
    assert net.step_count == 0
    # ... and while the world runs, the agent walks to the mushrooms: its sensors change,
    # and so do the colours in the browser.
    button(page, "Run").click()
    wait_until(
        lambda: (
            net.step_count > 0 and not np.array_equal(point_colours(page, "/net/act/nodes"), first)
        ),
        what="the net's colours changing with the running world",
    )
    _tab(page, app, "Node net")
    _net_framed(page, app, n)
    _assert_camera(page, _fit_of(app, "root"))
    _shot(page, artifacts, "one-app-6-agent-net-live.png")
    _tab(page, app, "World")
    button(page, "Pause").click()
    wait_until(lambda: not wctl.running, what="paused")
