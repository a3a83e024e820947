"""One browser's tabs: which one is shown, and a camera of its own for each.

A browser has one 3D canvas, and the editor and the world view draw on it side by side (the
world is shifted far from the nets, see ``app.worldview.view.ORIGIN``). So that the tabs do
not disturb each other, each panel sees the browser through a ``TabView``: pointer events
and hotkeys are the panel's only while its tab is shown, and the panel's camera moves
(``TabView.frame``) only reach the browser while its tab is shown; otherwise they are kept
and applied when the user opens the tab. Leaving a tab keeps its camera as the user left it.

viser 1.1.1 does not tell the server which tab a browser shows. A short script sent to each
browser (``TAB_SCRIPT``) watches the tab strip and reports the shown tab through a hidden
text field. The same script commits text fields (``TabView.on_commit``): on Enter, or when
the field loses focus, it sends the field's value through a second hidden field. viser's own
forms are not used for that: the browser sends every GUI message through one sender that
keeps only the newest message of each 50 ms, so the first keystroke after a submit (its value
and the form's "dirty" signal) or a submit right after a keystroke could be lost, and a
commit then applied an older value (seen as a browser test waiting a minute for a "0" the
browser showed). The script's messages bypass that sender, and a commit carries its value.
These are the only places the app relies on viser internals (``RunJavascriptMessage``,
``window.__viserMutable``, the label's ``for`` that names its field); the browser tests
cover them.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser
from viser import _messages

FOV = float(np.deg2rad(40))

TAB_SCRIPT = """
(() => {
  const uuid = %(uuid)s, titles = new Set(%(titles)s);
  window.__micropsiCommitField = %(commit)s;  // this connection's field (a new one on reconnect)
  const sendTo = (field, value) => {
    const m = window.__viserMutable;
    if (m && m.sendMessage) {
      m.sendMessage({type: "GuiUpdateMessage", uuid: field, updates: {value: value}});
    } else {
      setTimeout(() => sendTo(field, value), 100);
    }
  };
  let shown = new Set();
  const look = () => {
    const now = new Set();
    for (const el of document.querySelectorAll('[role="tab"][aria-selected="true"]')) {
      const t = el.getAttribute("title");
      if (titles.has(t)) now.add(t);
    }
    for (const t of now) if (!shown.has(t)) sendTo(uuid, t);
    shown = now;
  };
  if (window.__micropsiTabs) window.__micropsiTabs.disconnect();
  const obs = new MutationObserver(look);
  obs.observe(document.body, {subtree: true, childList: true, attributes: true,
                              attributeFilter: ["aria-selected"]});
  window.__micropsiTabs = obs;
  look();
  if (!window.__micropsiCommits) {
    window.__micropsiCommits = {count: 0, last: {}};
    const c = window.__micropsiCommits;
    // A text field's GUI uuid: its row's label is "for" it. The row is the nearest ancestor
    // with a label; one that holds other inputs too is not a field's row.
    const fieldOf = (el) => {
      if (!(el instanceof HTMLInputElement) || (el.type && el.type !== "text")) return null;
      for (let p = el.parentElement; p; p = p.parentElement) {
        const label = p.querySelector("label[for]");
        if (label) return p.querySelectorAll("input").length === 1 ? label.getAttribute("for") : null;
      }
      return null;
    };
    const commit = (el, always) => {
      const field = fieldOf(el);
      if (field === null || (!always && c.last[field] === el.value)) return;
      c.last[field] = el.value;
      c.count += 1;
      sendTo(window.__micropsiCommitField, JSON.stringify([field, el.value, c.count]));
    };
    // Enter commits; leaving the field commits an edit (since it was entered or committed).
    document.addEventListener("focusin", (e) => {
      const field = fieldOf(e.target);
      if (field !== null) c.last[field] = e.target.value;
    }, true);
    document.addEventListener("keydown", (e) => {
      if (e.key === "Enter" && !e.isComposing) commit(e.target, true);
    }, true);
    document.addEventListener("focusout", (e) => commit(e.target, false), true);
  }
})();
"""


@dataclass(frozen=True)
class CameraPose:
    """A camera in scene coordinates: where it is, what it looks at, its up and lens."""

    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = FOV
    far: float | None = None


# Where a new browser's camera starts (viser's initial camera, set in app/server.py): a browser
# that still reports it has not taken the first pose the server sent, nor been moved by its user.
INITIAL_CAMERA = CameraPose((0.0, 0.0, 30.0), (0.0, 0.0, 0.0))


def at_pose(position: Sequence[float] | np.ndarray, pose: CameraPose) -> bool:
    """True for a camera the browser reports at ``pose``'s position (to float precision)."""
    return bool(np.allclose(np.asarray(position, float), pose.position, rtol=1e-3, atol=1e-6))


def is_initial(position: Sequence[float] | np.ndarray) -> bool:
    """True for a camera at INITIAL_CAMERA's position: the browser has not taken a pose the
    server sent, or has gone back to the initial camera (viser 1.1.1 applies the initial
    camera in a React effect that may run after a pose arrived, and its *Reset view* button
    goes there); no user moves the camera there by hand."""
    return at_pose(position, INITIAL_CAMERA)


class TabView:
    """One panel's part of one browser: whether its tab is shown, and its camera."""

    def __init__(
        self,
        client: viser.ClientHandle,
        title: str,
        shown: bool,
        commits: dict[str, Callable[[str], None]] | None = None,
    ) -> None:
        self.client = client
        self.title = title
        self.shown = shown
        # text field uuid -> what committing it does (shared by a browser's tabs)
        self.commits: dict[str, Callable[[str], None]] = {} if commits is None else commits
        self.pose: CameraPose | None = None  # this tab's camera (applied while shown)
        self.requested: CameraPose | None = None  # the pose last sent to the browser
        self.frames = 0  # how many poses were sent (tests wait for the browser to match)
        self._lock = threading.Lock()

    def on_commit(self, field: Any, fn: Callable[[str], None]) -> None:
        """Call ``fn(value)`` when the user commits text field ``field``, pressing Enter in it
        or leaving it after an edit, with the value the browser shows then (BrowserTabs)."""
        self.commits[field._impl.uuid] = fn

    def frame(self, pose: CameraPose) -> None:
        """Move this tab's camera to ``pose``: now if the tab is shown, else when it is."""
        with self._lock:
            self.pose = pose
            if self.shown:
                self._apply(pose)

    def resend(self) -> None:
        """Send the pose last sent again, if the tab is shown (a browser that set up its
        camera after the pose arrived has dropped it); ``frames`` does not count it."""
        with self._lock:
            if self.shown and self.requested is not None:
                self._send(self.requested)

    def _apply(self, pose: CameraPose) -> None:
        self._send(pose)
        self.requested = pose
        self.frames += 1

    def _send(self, pose: CameraPose) -> None:
        cam = self.client.camera
        with self.client.atomic():  # the browser applies the whole pose at once
            cam.fov = pose.fov
            cam.up_direction = pose.up
            cam.position = pose.position
            cam.look_at = pose.look_at
            if pose.far is not None:
                cam.far = pose.far

    def _hide(self) -> None:
        with self._lock:
            self.shown = False
            cam = self.client.camera
            try:
                self.pose = CameraPose(
                    tuple(float(v) for v in cam.position),  # type: ignore[arg-type]
                    tuple(float(v) for v in cam.look_at),  # type: ignore[arg-type]
                    tuple(float(v) for v in cam.up_direction),  # type: ignore[arg-type]
                    float(cam.fov),
                    self.pose.far if self.pose is not None else None,
                )
            except AssertionError:  # the browser has not reported a camera yet
                pass

    def _show(self) -> None:
        with self._lock:
            self.shown = True
            if self.pose is not None:
                self._apply(self.pose)


class BrowserTabs:
    """The tabs of one browser: a view per panel, the first one shown at the start."""

    def __init__(self, client: viser.ClientHandle, titles: Sequence[str]) -> None:
        self.client = client
        self.commits: dict[str, Callable[[str], None]] = {}
        self.views = {
            t: TabView(client, t, shown=(k == 0), commits=self.commits)
            for k, t in enumerate(titles)
        }
        self.shown = titles[0]
        self._lock = threading.Lock()
        field = client.gui.add_text("Shown tab", titles[0], visible=False)
        field.on_update(lambda e: self.show(str(e.target.value)))
        commit = client.gui.add_text("Commit", "", visible=False)
        commit.on_update(lambda e: self.commit(str(e.target.value)))
        script = TAB_SCRIPT % {
            "uuid": json.dumps(field._impl.uuid),
            "titles": json.dumps(titles),
            "commit": json.dumps(commit._impl.uuid),
        }
        client._websock_connection.queue_message(_messages.RunJavascriptMessage(source=script))

    def commit(self, message: str) -> None:
        """The browser committed a text field: ``message`` is ``[uuid, value, count]`` in
        JSON (the count makes each commit a change of the hidden field). Anything else, or a
        field nobody committed, is ignored: only the app's own script writes this field."""
        try:
            got = json.loads(message)
        except ValueError:
            return
        if not (isinstance(got, list) and len(got) == 3):
            return
        uuid, value, _count = got
        fn = self.commits.get(uuid) if isinstance(uuid, str) else None
        if fn is not None and isinstance(value, str):
            fn(value)

    def show(self, title: str) -> None:
        """The user opened tab ``title``: keep the old tab's camera, restore the new one's."""
        with self._lock:
            if title not in self.views or title == self.shown:
                return
            self.views[self.shown]._hide()
            self.shown = title
            self.views[title]._show()
