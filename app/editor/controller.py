"""The single controller: one thread applies every edit, in order, and publishes what changed.

viser runs callbacks concurrently in a thread pool, so UI callbacks only ``post`` requests
here: a request is a bound method of one of the controller's roles and its arguments, e.g.
``ctl.post(cid, ctl.stepper.step, 10)``. The roles, each in its own module:

* ``publisher`` (publishing.py): layouts, colours, status, inspector and plots per browser;
* ``stepper`` (running.py): step, run, pause, speed, step back, reset, run-until;
* ``edits`` (editing.py): canvas clicks and drags, create, link, select, delete, undo, ...;
* ``monitors`` (monitoring.py): monitors and their CSV;
* ``files`` (files.py): new, open, save, save as.

The net itself belongs to core: a ``core.nodenet.runtime.Runner`` steps it, records its
monitors, keeps step-back snapshots and stop conditions, and applies every edit as a
``core.nodenet.commands`` command (undo/redo is core's model-level history). The controller
keeps per-client view state (node space, selection, pending link) and pushes changes to each
client's ``ClientPort``. It does not import viser, so tests drive it with a fake port.
"""

from __future__ import annotations

import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.dispatch import RequestQueue
from core.nodenet import ROOT, Nodenet, NodenetError
from core.nodenet.persist import MonitorModel
from core.nodenet.runtime import Runner

from .editing import NODESPACE_TYPE, Editing
from .files import Files
from .forms import ConditionForm, FormError
from .monitoring import MonitorRequests
from .publishing import Activity, ClientPort, Inspector, Publisher, Status
from .running import SYNC_STEPS, Stepper
from .session import Session
from .view import Layout

__all__ = [
    "NODESPACE_TYPE",
    "REFUSED",
    "SYNC_STEPS",
    "Activity",
    "ClientPort",
    "ClientState",
    "Controller",
    "Inspector",
    "Status",
]

REFUSED = (FormError, NodenetError)
STEP_BACK_HISTORY = 200


@dataclass
class ClientState:
    """One browser's view of the net: node space, selection, tools, what it was last sent."""

    id: int
    port: ClientPort
    nodespace: str = ROOT
    selection: list[str] = field(default_factory=list)
    ns_selection: list[str] = field(default_factory=list)
    link: int | None = None
    link_source: tuple[str, str] | None = None
    place_type: str | None = None
    reciprocal: bool = True
    drag: dict[str, Any] | None = None
    layout: Layout | None = None
    framed: str | None = None  # node space the camera was last fitted to (None: fit next)
    shown_step: int = -1
    shown_sel: Any = None
    shown_status: Status | None = None
    shown_insp: Inspector | None = None
    shown_monitors: Any = None


class Controller(RequestQueue):
    """Applies requests from all clients one at a time; the runner steps the net."""

    thread_name = "editor-controller"
    refused = REFUSED

    def __init__(
        self,
        session: Session,
        nets_dir: Path,
        make_net: Callable[[], Nodenet] | None = None,
        setup_net: Callable[[Nodenet], None] | None = None,
        session_hook: Callable[[Session], None] | None = None,
        allow_python: bool = False,
    ) -> None:
        self._session_hook = session_hook
        self.nets_dir = Path(nets_dir)
        self.make_net = make_net or Nodenet
        self.setup_net = setup_net
        self.clients: dict[int, ClientState] = {}
        self.rate = 20.0
        self.condition: ConditionForm = ConditionForm(kind="none")
        self._init_queue()
        # Called with the step number after every step, in the runner's thread (benchmark).
        self.step_hooks: list[Callable[[int], None]] = []
        self.stepped = threading.Event()  # steps happened that are not published yet
        self.watching_run = False  # a run is going on whose end must be reported
        self.kept_monitors: list[MonitorModel] = []  # from the file, not evaluated here
        self.saved_revision = 0
        self.publisher = Publisher(self)
        self.stepper = Stepper(self)
        self.edits = Editing(self)
        self.monitors = MonitorRequests(self)
        self.files = Files(self)
        if session_hook is not None:
            session_hook(session)  # environment driver and native types, before installing
        self.runner = Runner(session.net, history=STEP_BACK_HISTORY, allow_python=allow_python)
        self.runner.add_step_hook(self._after_step)
        self.session = session
        self._install(session)

    @property
    def net(self) -> Nodenet:
        return self.runner.net

    @property
    def allow_python(self) -> bool:
        return self.runner.monitors.allow_python

    @property
    def running(self) -> bool:
        return self.runner.running

    @property
    def dirty(self) -> bool:
        return self.runner.history.revision != self.saved_revision

    @property
    def published_step(self) -> int:
        """Step of the colours last handed to the browsers."""
        return self.publisher.published_step

    def set_allow_python(self, allow: bool) -> None:
        """Enable custom (Python) monitors or not; call before the controller starts.

        The runner is rebuilt with the flag (core fixes it at construction) and the file's
        monitors are installed again, so custom monitors refused before now load.
        """
        if allow == self.allow_python:
            return
        self.runner.pause()
        self.runner = Runner(self.net, history=STEP_BACK_HISTORY, allow_python=allow)
        self.runner.add_step_hook(self._after_step)
        self._install(self.session)

    # ------------------------------------------------------------------ public, thread-safe
    def show_net(self, net: Nodenet, path: Path | None = None) -> Future[Any]:
        """Show ``net`` (e.g. an agent's live net) instead of the current one."""
        return self.post(None, lambda _cs: self.replace_session(Session(net, path)))

    def frame(self, client_id: int) -> Future[None]:
        """Fit browser ``client_id``'s camera to the node space it shows."""
        return self.post(client_id, self.publisher.fit)

    def publish(self, force_activity: bool = False) -> None:
        """Send each client what changed (the controller thread does this after requests)."""
        self.publisher.publish(force_activity)

    # ------------------------------------------------------------------ clients
    def connect(self, _cs: ClientState | None, client_id: int, port: ClientPort) -> None:
        """A new browser: its net is drawn now, before its panel is built (the scene's
        messages go out first, so the browser draws the net while the panel follows)."""
        self.clients[client_id] = ClientState(client_id, port)
        self.publish()

    def disconnect(self, cs: ClientState | None) -> None:
        if cs is not None:
            self.clients.pop(cs.id, None)

    def notify_all(
        self, cs: ClientState | None, title: str, body: str, color: str = "blue"
    ) -> None:
        for c in self.clients.values():
            c.port.notify(title, body, color)

    def native_reloaded(self, cs: ClientState | None, body: str, color: str) -> None:
        """Native module files changed: their node types may have new gates or slots."""
        self.publisher.forget()
        self.notify_all(cs, "Native modules", body, color)

    # ------------------------------------------------------------------ threading
    def stop(self) -> None:
        self.runner.pause()
        super().stop()

    def _after_step(self, net: Nodenet) -> None:
        """Runner step hook (runner thread, net lock held): environment, then wake publishing."""
        drive = self.session.before_step
        if drive is not None:
            drive(net)  # writes the DataSources the next step reads
        for hook in self.step_hooks:
            hook(net.step_count)
        if not self.stepped.is_set():
            self.stepped.set()
            self.wake()

    def _loop(self) -> None:
        try:
            self.publisher.layout(ROOT)  # ready before the first browser connects
        except Exception:  # noqa: BLE001 - drawing must not keep the controller from starting
            traceback.print_exc()
        pub = self.publisher
        while not self._stop.is_set():
            # colours are waiting: come back when they are due
            timeout = pub.colours_due_in() if self.stepped.is_set() else 0.5
            self._drain(timeout)
            self._check_run_end()
            try:
                pub.publish()
            except Exception:  # noqa: BLE001 - a drawing bug must not stop the editor
                traceback.print_exc()

    def _check_run_end(self) -> None:
        """Tell everyone why a background run ended by itself (condition met, error)."""
        if not self.watching_run or self.runner.running:
            return
        self.watching_run = False
        self.report_stop()

    def report_stop(self) -> None:
        """Notify every browser why the last run or Step N stopped early, if it did."""
        reason = self.runner.stop_reason
        if not reason or reason.startswith("ran "):
            return
        err = reason.startswith("error")
        for cs in self.clients.values():
            cs.port.notify(
                "Run stopped" if err else "Condition met",
                f"{reason} (step {self.net.step_count})",
                "red" if err else "green",
            )

    # ------------------------------------------------------------------ the session
    def prime(self) -> None:
        """Let the environment write the DataSources the next step reads."""
        drive = self.session.before_step
        if drive is not None:
            with self.runner.lock:
                drive(self.net)

    def _install(self, session: Session) -> None:
        """Give the runner ``session``'s net and install the monitors from its file."""
        r = self.runner
        if r.net is not session.net:
            r.replace_net(session.net)  # pauses; clears undo, step-back, monitors, conditions
        self.condition = ConditionForm(kind="none")
        self.kept_monitors = []
        refused: list[str] = []
        with r.lock:
            for m in session.monitors:
                try:
                    r.monitors.add(session.net, m)
                except NodenetError as exc:
                    # kept as written so that saving does not drop it (e.g. a custom monitor
                    # opened on a server that is not on loopback)
                    self.kept_monitors.append(m)
                    refused.append(f"{m.name or m.kind}: {exc}")
        self.saved_revision = r.history.revision
        self.prime()
        for cs in self.clients.values():
            for text in refused:
                cs.port.notify("Monitor not loaded", text, "orange")

    def replace_session(self, session: Session) -> None:
        """Show another net: every browser goes to its root node space and frames it."""
        self.watching_run = False
        if self._session_hook is not None:
            self._session_hook(session)
        self.session = session
        self._install(session)
        self.publisher.forget()
        for cs in self.clients.values():
            cs.nodespace = ROOT
            cs.selection, cs.ns_selection, cs.link, cs.link_source = [], [], None, None
            cs.layout = None
            cs.framed = None
