"""The app as ``python -m app`` starts it, and one browser page on it, driven as a user would.

Every user action goes through the page: clicks on tabs, buttons and the canvas, typing into
fields, keys. Controls are found by their label text, never by their place in the panel, so
a reworked panel layout only needs this module adapted. Server state is read only to wait
for an outcome or to check it. Nothing sleeps for a fixed time: each wait is for a condition
(the scene drawn, the camera framed, a value on the server), limited by TEST_TIMEOUT_SCALE.

Screenshots go to the folder named by ``JOURNEY_ARTIFACTS`` (default: a pytest tmp dir).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from app.__main__ import build_panels, parser
from app.server import AppServer
from app.worldview.view import ORIGIN
from core.nodenet.native import NativeModules
from tests.waiting import wait_until

from .browser import (
    click_canvas,
    open_page,
    point_colours,
    scene_floats,
    screen_point,
    wait_drawn,
    wait_framed,
    wait_scene,
)
from .worldview_helpers import agents_drawn

ROOT = Path(__file__).resolve().parents[2]
# Keep the text of every notification shown (for a failure's report: they close by themselves).
KEEP_NOTICES = """() => {
  window.__journeyNotes = [];
  const seen = new WeakSet();
  new MutationObserver(() => {
    for (const el of document.querySelectorAll('.mantine-Notification-root')) {
      if (!seen.has(el)) { seen.add(el); window.__journeyNotes.push(el.innerText); }
    }
  }).observe(document, {childList: true, subtree: true});
}"""
W, H = 1280, 720

# The editor panel's tabs, in the order a user looks through them (app/editor/ui.py).
PANEL_TABS = ("Run", "Edit", "Monitors", "Files", "Legend")


@contextmanager
def default_app(tmp: Path, *argv: str) -> Iterator[tuple[Any, Any, Any]]:
    """(server, editor panel, world panel) as ``python -m app`` makes them, on a free port.

    The nets and worlds folders are copies of saved_nets/ and saved_worlds/ in ``tmp`` (what
    the user saves goes there, not into the repository); the default net and world are the
    shipped ones, as ``make run`` opens them."""
    nets, worlds = tmp / "nets", tmp / "worlds"
    shutil.copytree(ROOT / "saved_nets", nets)
    shutil.copytree(ROOT / "saved_worlds", worlds)
    args = parser().parse_args(["--nets-dir", str(nets), "--worlds-dir", str(worlds), *argv])
    natives = NativeModules(args.native_modules)
    natives.load()
    panels = build_panels(args, natives)
    server = AppServer(panels, host=args.host, port=0)
    try:
        yield server, panels[0], panels[1]
    finally:
        server.stop()
        natives.stop()


def artifacts_dir(tmp_path_factory: Any) -> Path:
    """JOURNEY_ARTIFACTS, else a pytest tmp dir."""
    named = os.environ.get("JOURNEY_ARTIFACTS")
    d = Path(named) if named else tmp_path_factory.mktemp("journeys")
    d.mkdir(parents=True, exist_ok=True)
    return d


class AppPage:
    """One browser page on the app, with the user's actions and the waits they need."""

    def __init__(self, browser: Any, app: tuple[Any, Any, Any], shots: Path) -> None:
        self.server, self.editor, self.world = app
        self.shots = shots
        self.page = open_page(browser, self.server.url, W, H)
        wait_until(
            lambda: self.editor.controller.clients and self.world.controller.clients,
            what="both tabs connected",
        )
        wait_scene(self.page, "/net/act/nodes")
        self.page.evaluate(KEEP_NOTICES)

    def notices(self) -> list[str]:
        """Every notification the page has shown so far (they close by themselves)."""
        return list(self.page.evaluate("() => window.__journeyNotes || []"))

    def close(self) -> None:
        self.page.context.close()

    # ------------------------------------------------------------------ server-side views
    @property
    def ectl(self) -> Any:
        return self.editor.controller

    @property
    def wctl(self) -> Any:
        return self.world.controller

    @property
    def net(self) -> Any:
        """The net the editor shows now."""
        return self.ectl.net

    @property
    def eui(self) -> Any:
        return next(iter(self.editor.uis.values()))

    @property
    def wui(self) -> Any:
        return next(iter(self.world.uis.values()))

    @property
    def ecs(self) -> Any:
        """This browser's editor state (selection, armed type, pending link)."""
        return next(iter(self.ectl.clients.values()))

    @property
    def wcs(self) -> Any:
        return next(iter(self.wctl.clients.values()))

    # ------------------------------------------------------------------ controls by label
    def visible(self, locator: Any) -> Any:
        """The visible match (both tabs' widgets are in the page; one tab is shown)."""
        return locator.filter(visible=True).first

    def tab(self, title: str) -> None:
        """Open tab ``title`` and wait until the server knows the browser shows it."""
        self.page.get_by_role("tab", name=title, exact=True).click()
        tabs = next(iter(self.server.tabs.values()))
        wait_until(lambda: tabs.shown == title, what=f"the {title} tab shown")

    def reveal(self, find: Any) -> Any:
        """``find()`` (a visible locator), opening the editor panel's tab that holds it when
        it is not in view, as a user looks through Run, Edit, Monitors, Files."""
        loc = find()
        if loc.count():
            return loc
        for name in PANEL_TABS:
            tab = self.page.get_by_role("tab", name=name, exact=True).filter(visible=True)
            if not tab.count():
                continue
            tab.first.click()
            # A tab's panel is shown in the same render that selects the tab: once it is
            # selected, what is not visible is not on this tab (no time-boxed look).
            wait_until(
                lambda t=tab.first: t.get_attribute("aria-selected") == "true",
                what=f"the {name} tab selected",
            )
            loc = find()
            if loc.count():
                return loc
        return find()

    def button(self, name: str) -> Any:
        return self.reveal(
            lambda: self.visible(self.page.get_by_role("button", name=name, exact=True))
        )

    def click(self, name: str) -> None:
        """Click the visible button ``name`` once it is enabled."""
        b = self.button(name)
        b.wait_for()
        wait_until(lambda: b.is_enabled(), what=f"button {name!r} enabled")
        b.click()

    def press(self, name: str) -> None:
        """Activate the visible button ``name`` from the keyboard (focus it, press Enter):
        immune to the panel's layout moving under the pointer while it clicks."""
        b = self.button(name)
        b.wait_for()
        wait_until(lambda: b.is_enabled(), what=f"button {name!r} enabled")
        b.focus()
        b.press("Enter")

    def folder(self, title: str, inside: str) -> None:
        """Open folder ``title`` unless the control labelled ``inside`` already shows."""
        # the folder may be open on a panel tab not in view: look there before toggling it
        probe = self.reveal(lambda: self.visible(self.page.get_by_text(inside, exact=True)))
        if probe.count() and probe.is_visible():
            return
        self.reveal(lambda: self.visible(self.page.get_by_text(title, exact=True))).click()
        probe.wait_for()

    def choose(self, label: str, option: str) -> None:
        self.reveal(lambda: self.visible(self.page.get_by_label(label, exact=True))).click()
        self.page.get_by_role("option", name=option, exact=True).click()

    def field(self, label: str) -> Any:
        """A visible text field by its label (viser's inputs are not tied to labels by id)."""
        return self.reveal(
            lambda: self.visible(
                self.page.locator(
                    f"xpath=//label[normalize-space(.)='{label}']"
                    "/following::input[not(@type) or @type='text'][1]"
                )
            )
        )

    def type_into(self, label: str, text: str, ui: Any, commit: str = "Tab") -> None:
        """Select what field ``label`` holds, type ``text`` with the keyboard, commit with
        ``commit``, and wait until the server has the value (``ui``'s widget of that label)."""
        f = self.field(label)
        f.click()
        f.press("Control+a")
        self.page.keyboard.type(text)
        f.press(commit)
        wait_until(
            lambda: str(_widget(ui, label).value) == text, what=f"{label} = {text!r} on the server"
        )

    def text_shown(self, text: str) -> Any:
        loc = self.visible(self.page.get_by_text(text, exact=False))
        loc.wait_for()
        return loc

    def notice(self, title: str) -> str:
        """The text of the newest notification whose text has ``title``, once shown."""
        note = self.page.locator(".mantine-Notification-root", has_text=title)
        note.last.wait_for()
        return str(note.last.inner_text())

    def no_refusal(self) -> bool:
        loc = self.page.locator(".mantine-Notification-root", has_text="Refused")
        return loc.count() == 0

    # ------------------------------------------------------------------ the Node net canvas
    def net_framed(self, after: int = 0) -> None:
        """Until the browser's camera is the Node net tab's last one (sent > ``after`` times)."""
        self.ectl.call(None, lambda _cs: self.ectl.publish())  # framing happens while publishing
        wait_framed(self.page, self.eui.view, after, what="the Node net tab")

    def net_px(self, xy: Any) -> tuple[float, float]:
        """Net point -> page pixel, through the browser's camera once the tab is framed."""
        self.net_framed()
        return screen_point(self.page, (float(xy[0]), float(xy[1]), 0.0))

    def click_net(self, xy: Any) -> None:
        click_canvas(self.page, self.net_px(xy))

    def click_node(self, name: str) -> str:
        """Click node ``name``'s body on the canvas; returns its uid once it is selected."""
        (uid,) = self.net.find_nodes(name)
        return self.click_uid(str(uid))

    def click_uid(self, uid: str) -> str:
        """Click node ``uid``'s body on the canvas and wait until it is selected."""
        self.click_net(self.ecs.layout.pos[self.ecs.layout.index[uid]])
        wait_until(lambda: self.ecs.selection == [uid], what=f"node {uid} selected")
        return uid

    def gate_port(self, uid: str, gate: str = "gen") -> tuple[float, float]:
        lay = self.ecs.layout
        k = lay.index[uid]
        gates = list(self.net.types[self.net.node(uid).type].gates)
        rows = [i for i, n in enumerate(lay.gate_node) if n == k]
        return tuple(lay.gate_pos()[rows[gates.index(gate)]])

    def net_colours(self, uids: list[str]) -> np.ndarray | None:
        """The node fills the browser shows for ``uids`` (rows of uint8 RGB)."""
        c = point_colours(self.page, "/net/act/nodes")
        lay = self.ecs.layout
        if c is None or len(c) != len(lay.uids):
            return None
        return c[[lay.index[u] for u in uids]]

    def sent_colours(self, uids: list[str]) -> np.ndarray:
        """The node fills the server last sent for ``uids``."""
        sent = self.eui._handles["act/nodes"].colors
        lay = self.ecs.layout
        return np.asarray(sent)[[lay.index[u] for u in uids]]

    def badges(self, uids: list[str]) -> dict[str, tuple[int, ...]] | None:
        """Script-state badge colour per node of ``uids`` (the nodes that have a state), as the
        browser's scene has them: the canvas draws one badge per such node, in layout order,
        at the node's top-left. None while the page's badges are elsewhere or fewer."""
        pos = scene_floats(self.page, "/net/script", "batched_positions")
        col = self.page.evaluate(
            """() => { const s = window.__viserSceneTree.getState()['/net/script'];
                       return s ? Array.from(s.message.props.batched_colors) : null; }"""
        )
        lay = self.ecs.layout
        order = sorted(uids, key=lambda u: lay.index[u])
        if not order and (pos is None or len(pos) == 0):
            return {}
        if pos is None or col is None or len(pos) != 3 * len(order):
            return None
        want = lay.pos[[lay.index[u] for u in order]] + np.array([-0.95 * lay.r, 0.95 * lay.r])
        if not np.allclose(pos.reshape(-1, 3)[:, :2], want, atol=1e-3 * max(1.0, lay.r)):
            return None
        cols = np.asarray(col, np.uint8).reshape(-1, 3)
        return {u: tuple(int(v) for v in c) for u, c in zip(order, cols, strict=True)}

    # ------------------------------------------------------------------ the World canvas
    def world_framed(self, after: int = 0) -> None:
        wait_framed(self.page, self.wui.view, after, what="the World tab")

    def world_px(self, xy: Any) -> tuple[float, float]:
        self.world_framed()
        return screen_point(self.page, (float(xy[0] + ORIGIN[0]), float(xy[1] + ORIGIN[1]), 0.0))

    def click_world(self, xy: Any) -> None:
        click_canvas(self.page, self.world_px(xy))

    def agents_in_page(self) -> np.ndarray | None:
        """Agent positions (world x, y) as the browser's scene has them."""
        got = scene_floats(self.page, "/world/agents", "batched_positions")
        if got is None:
            return None
        return got.reshape(-1, 3)[:, :2] - np.asarray(ORIGIN[:2], np.float32)

    def agents_drawn(self) -> bool:
        return agents_drawn(self.page, self.world)

    def world_running(self, on: bool) -> None:
        self.click("Run" if on else "Pause")
        wait_until(
            lambda: self.wctl.running == on, what=f"the world {'running' if on else 'paused'}"
        )

    # ------------------------------------------------------------------ screenshots
    def shot(self, name: str) -> Path:
        wait_drawn(self.page)
        path = self.shots / name
        self.page.screenshot(path=str(path))
        return path


def _widget(ui: Any, label: str) -> Any:
    """``ui``'s input widget labelled ``label`` (server side)."""
    for v in vars(ui).values():
        if getattr(v, "label", None) == label and hasattr(v, "value"):
            return v
        if isinstance(v, dict):
            for w in v.values():
                if getattr(w, "label", None) == label and hasattr(w, "value"):
                    return w
    raise KeyError(f"no widget labelled {label!r}")


def until(cond: Callable[[], Any], what: str, timeout: float = 60.0) -> Any:
    """``wait_until`` (re-exported so journeys import their waits from one place)."""
    return wait_until(cond, timeout=timeout, what=what)
