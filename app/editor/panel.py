"""The editor as a panel of the app server: one controller, one ClientUI per browser."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import viser

from core.nodenet import Nodenet

from .controller import Controller
from .session import Session, open_session

DEFAULT_NETS_DIR = Path(__file__).resolve().parents[2] / "saved_nets"
DEFAULT_NET_NAMES = ("braitenberg.json",)
SCENE_FIRST_S = 5.0  # a new browser's panel waits at most this long for its net to be drawn
# The icons of the panel (ui.py), read before the first browser connects (a test checks
# that every icon the panel uses is here).
PANEL_ICONS = (
    viser.Icon.ARROW_BACK_UP,
    viser.Icon.ARROW_DOWN,
    viser.Icon.ARROW_FORWARD_UP,
    viser.Icon.ARROW_UP,
    viser.Icon.CHART_LINE,
    viser.Icon.CODE,
    viser.Icon.DEVICE_FLOPPY,
    viser.Icon.DOWNLOAD,
    viser.Icon.FILE_PLUS,
    viser.Icon.FOCUS_CENTERED,
    viser.Icon.FOLDER,
    viser.Icon.FOLDER_OPEN,
    viser.Icon.GRAPH,
    viser.Icon.HIERARCHY,
    viser.Icon.INFO_CIRCLE,
    viser.Icon.PENCIL,
    viser.Icon.PLAYER_PAUSE,
    viser.Icon.PLAYER_PLAY,
    viser.Icon.PLAYER_TRACK_NEXT,
    viser.Icon.PLAYER_TRACK_PREV,
    viser.Icon.REFRESH,
    viser.Icon.TRASH,
)


def warm_icons() -> None:
    """Read the panel's icons before the first browser connects.

    viser reads each icon from its icon zip on first use and parses the zip's index of
    4,285 files every time (0.04-0.15 s per icon here), which made the first browser's
    panel take 1-3.5 s to build; later reads come from viser's cache. Only a cache warm-up:
    without it (another viser) the panel is built the same way, more slowly.
    """
    try:
        from viser._icons import svg_from_icon
    except ImportError:
        return
    for icon in PANEL_ICONS:
        svg_from_icon(icon)


def default_session(
    net_file: Path | None, nets_dir: Path, prepare: Callable[[Nodenet], None] | None = None
) -> Session:
    """The net given on the command line, else saved_nets/braitenberg.json, else the demo net."""
    from .demo import demo_net

    if net_file is not None:
        return open_session(Path(net_file), prepare)
    for name in DEFAULT_NET_NAMES:
        p = nets_dir / name
        if p.is_file():
            try:
                return open_session(p, prepare)
            except Exception as exc:  # noqa: BLE001 - fall back, but say why
                print(f"could not open the default net {p}: {exc}")
    return Session(demo_net())


class EditorPanel:
    """Owns the controller thread and creates the editor UI for each browser.

    ``allow_python`` (custom Python monitors) defaults to whether the app server is bound
    to loopback; it is never enabled on a server reachable from other machines.
    """

    title = "Node net"
    icon = viser.Icon.GRAPH

    def __init__(
        self,
        session: Session,
        nets_dir: Path = DEFAULT_NETS_DIR,
        before_step: Callable[[Nodenet], None] | None = None,
        natives: Any = None,
        allow_python: bool | None = None,
    ) -> None:
        self.before_step = before_step
        self.natives = natives  # core.nodenet.native.NativeModules, or None
        self.allow_python = allow_python
        setup = natives.install if natives is not None else None
        self.controller = Controller(
            session, nets_dir, setup_net=setup, session_hook=self._hook_session
        )
        if natives is not None:
            natives.add_listener(self._reloaded)
        self.uis: dict[int, Any] = {}
        self.server: Any = None

    def _hook_session(self, session: Session) -> None:
        if session.before_step is None:
            session.before_step = self.before_step
        if self.natives is not None:
            self.natives.install(session.net)

    def _reloaded(self, report: Any) -> None:
        """The notice when native modules reload (called from the watcher thread)."""
        loaded = ", ".join(n for names in report.loaded.values() for n in names) or "nothing"
        if report.errors:
            files = ", ".join(Path(f).name for f in report.errors)
            body = f"Failed: {files} (their old types stay active)"
            self.controller.post(None, self.controller.native_reloaded, body, "red")
        else:
            body = f"Reloaded: {loaded}"
            self.controller.post(None, self.controller.native_reloaded, body, "green")

    def start(self, server: Any) -> None:
        self.server = server
        threading.Thread(target=warm_icons, name="editor-icons", daemon=True).start()
        loopback = bool(getattr(server, "loopback", False))
        # an explicit True cannot override a non-loopback bind: Python would run for anyone
        allow = loopback if self.allow_python is None else (self.allow_python and loopback)
        self.controller.set_allow_python(allow)
        self.controller.start()

    def attach(self, client: viser.ClientHandle, tab: Any, view: Any = None) -> None:
        from .ui import ClientUI

        ctl = self.controller
        ui = ClientUI(client, ctl, tab, view)
        self.uis[client.client_id] = ui
        drawn = ctl.post(None, ctl.connect, client.client_id, ui)  # draws the net now
        with contextlib.suppress(TimeoutError):  # the panel is built after the scene is sent
            drawn.result(timeout=SCENE_FIRST_S)
        ui.build_gui()
        ctl.wake()  # publish the panel's contents

    def detach(self, client: viser.ClientHandle) -> None:
        self.uis.pop(client.client_id, None)
        self.controller.post(client.client_id, self.controller.disconnect)

    def frame(self, client_id: int) -> Any:
        """Fit browser ``client_id``'s Node net camera to its node space (thread-safe)."""
        return self.controller.frame(client_id)

    def stop(self) -> None:
        self.controller.stop()
