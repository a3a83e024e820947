"""Showing an agent's net in the node-net editor tab.

The editor (app/editor) has no public "show this net" request, so this module posts a
``call_kw`` request to the editor's controller that replaces its session with one holding
the agent's live net (the editor's own ``_replace_session``, the same path its Open button
takes). While a world net is shown, each world tick nudges the editor to redraw, so its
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

    def open(self, net: Nodenet, client_id: int | None = None) -> Future[Any]:
        """Show ``net`` in the editor (replacing its current net); the world keeps stepping it.

        The editor frames a node space only the first time a browser shows it, so the asking
        browser's editor UI is told to frame again (its ``_fitted_ns``): its camera moves
        to the net.
        """
        from app.editor.session import Session

        ctl = self.editor.controller

        def swap(_cs: Any) -> None:
            ctl._replace_session(Session(net))
            # The world feeds this net's DataSources; an editor-side driver must not.
            ctl.session.before_step = None
            self.shown = net
            ui = getattr(self.editor, "uis", {}).get(client_id)
            if ui is not None and hasattr(ui, "_fitted_ns"):
                ui._fitted_ns = None

        return ctl.post(None, "call_kw", swap)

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
