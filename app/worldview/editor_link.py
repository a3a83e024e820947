"""Showing an agent's net in the node-net editor tab.

Uses only the editor's public, thread-safe calls: ``Controller.show_net(net)`` (the editor's
session becomes one holding the agent's live net), ``Controller.frame(client_id)`` (fit that
browser's Node net camera to its node space) and the ``edits.enter`` request. The editor's
requests run in order on its own thread, so what is posted after ``show_net`` sees the new
net. Two things are done here:

* the editor's panel installs its own ``before_step`` driver on every new session; the world
  feeds this net's DataSources, so a follow-up request clears the driver for this net;
* the asking browser is framed, also when the net was already shown (opening a new net
  frames every browser, since its old node space is gone), and for a motivated agent it
  enters the running plan's node space; other browsers keep their node spaces.

While a world net is shown, each world tick nudges the editor to redraw (throttled), so its
activations and script-state colours follow the running agent.
"""

from __future__ import annotations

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
        """Show ``net`` in the editor (the world keeps stepping it) and frame it in browser
        ``client_id``; the future is done when the editor has done all of it.

        ``nodespace`` (a motivated agent's running plan) is entered in the asking browser, so
        the plan's request/confirm script and its state colours are what that browser sees;
        if the plan ends and its node space is deleted, the editor falls back to the root.
        A net already shown is not opened again (its monitors and undo history stay).
        """
        ctl = self.editor.controller

        def world_drives(_cs: Any) -> None:
            if ctl.session.net is net:
                ctl.session.before_step = None  # the world drives this net
                ctl.session.driver = "the world"
            self.shown = net

        if not self.showing(net):
            ctl.show_net(net)  # every browser showing the editor goes to the new net's root
        last: Future[Any] = ctl.post(None, world_drives)
        if client_id is not None:
            if nodespace is not None:
                ctl.post(client_id, ctl.edits.enter, nodespace)
            last = ctl.frame(client_id)
        return last

    def showing(self, net: Nodenet | None) -> bool:
        return net is not None and self.shown is net and self.editor.controller.session.net is net

    def nudge(self, _tick: int) -> None:
        """After a world tick: let the editor redraw (throttled) if it shows a world net."""
        if self.shown is None:
            return
        now = time.monotonic()
        if now - self._last >= self.redraw_interval:
            self._last = now
            self.editor.controller.wake()
