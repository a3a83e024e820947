"""The editor as a panel of the app server: one controller, one ClientUI per browser."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import viser

from core.nodenet import Nodenet

from .controller import Controller
from .session import Session, open_session

DEFAULT_NETS_DIR = Path(__file__).resolve().parents[2] / "saved_nets"
DEFAULT_NET_NAMES = ("braitenberg.json",)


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
        ctl.post(None, ctl.connect, client.client_id, ui)  # draws the net now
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
