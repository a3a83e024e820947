"""Showing an agent's net in the node-net editor tab.

Uses the editor's public ``Controller.show_net(net)`` (thread-safe; it replaces the editor's
session by one holding the agent's live net). Two things it does not cover are done here:

* the editor's panel installs its own ``before_step`` driver on every new session; the world
  feeds this net's DataSources, so a follow-up request clears the driver for this net only;
* the editor frames a node space only the first time a browser shows it. Only the asking
  browser's editor UI is told to frame again (its private ``_fitted_ns``), so other
  browsers' cameras stay where they are. The editor has no public "frame this browser" call.

While a world net is shown, each world tick nudges the editor to redraw (throttled), so its
activations and script-state colours follow the running agent.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import Future
from typing import Any

from core.nodenet import Nodenet


class EditorLink:
    """Opens nets in an EditorPanel and keeps its canvas in step with the world."""

    def __init__(self, editor_panel: Any, redraw_interval: float = 0.1) -> None:
        self.editor = editor_panel
        self.redraw_interval = redraw_interval
        self.shown: Nodenet | None = None
        self._last = 0.0

    def open(
        self, net: Nodenet, client_id: int | None = None, nodespace: str | None = None
    ) -> Future[Any]:
        """Show ``net`` in the editor (replacing its current net); the world keeps stepping it.

        ``nodespace`` (a motivated agent's running plan) is entered in the asking browser
        through the editor's public ``enter`` request, so the plan's request/confirm script
        and its state colours are what that browser sees; if the plan ends and its node space
        is deleted, the editor falls back to the root node space.
        """
        ctl = self.editor.controller
        done: Future[Any] = Future()
        caller = threading.current_thread()

        def after(_cs: Any = None) -> None:
            if ctl.session.net is net:
                ctl.session.before_step = None  # the world drives this net
            self.shown = net
            ui = getattr(self.editor, "uis", {}).get(client_id)
            if ui is not None and hasattr(ui, "_fitted_ns"):
                ui._fitted_ns = None  # frame the net in the asking browser only
            if not done.done():
                done.set_result(None)

        def swapped(f: Future[Any]) -> None:
            if f.exception() is not None:
                done.set_exception(f.exception())  # type: ignore[arg-type]
            elif threading.current_thread() is not caller:
                after()  # on the editor's thread, before it draws the new net
            else:  # the swap finished before we listened: run it there, in order
                ctl.post(None, "call_kw", after)

        ctl.show_net(net).add_done_callback(swapped)
        if nodespace is not None and client_id is not None:
            ctl.post(client_id, "enter", nodespace)  # runs after the swap: requests are ordered
        return done

    def showing(self, net: Nodenet | None) -> bool:
        return net is not None and self.shown is net and self.editor.controller.session.net is net

    def nudge(self, _tick: int) -> None:
        """After a world tick: let the editor redraw (throttled) if it shows a world net."""
        if self.shown is None:
            return
        now = time.monotonic()
        if now - self._last >= self.redraw_interval:
            self._last = now
            self.editor.controller.post(None, "noop")
