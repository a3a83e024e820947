"""A new browser's first pose of the Node net tab, until the browser shows it.

A new browser first reports the server's initial camera, and only later the pose the canvas
sent it. Those early reports are ignored, so that the canvas does not draw everything at a
zoom the user never sees and then draw it again. A browser that set up its camera after the
pose arrived has dropped it: the pose is sent again until the browser reports it.
"""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from app.tabs import INITIAL_CAMERA, TabView

STALE_S = 10.0  # a new browser's camera reports from before its first pose: ignored this long
INITIAL_S = 120.0  # reports of the initial camera (INITIAL_CAMERA): ignored this long
RESEND_S = 0.5  # meanwhile, the first pose is sent again at most this often


class FirstPose:
    """The first pose one browser's tab (``view``) was sent, until the browser reports it."""

    def __init__(self, view: TabView) -> None:
        self.view = view
        self.seen = False  # the browser has reported a pose the server sent
        self.sent_at: float | None = None  # when the first pose was sent
        self._resent = -RESEND_S  # when it was last sent again

    def framed(self) -> None:
        """The tab was framed: the first time, start sending the pose again until it is seen."""
        if self.sent_at is None and self.view.requested is not None:
            self._start(time.monotonic())

    def stale(self, cam: Any) -> bool:
        """True for a camera report to ignore: a new browser's report of another camera
        than the pose sent to it, before that pose arrived. A browser that reports another
        camera after the pose was sent may have set up its camera after the pose arrived
        (and so dropped it): the pose is sent again, at most every RESEND_S, until the
        browser reports it. Any other camera counts as the user's after STALE_S; the
        initial camera (INITIAL_CAMERA, which no user moves to) after INITIAL_S."""
        if self.seen:
            return False
        req = self.view.requested
        if req is None:
            return False
        pos = np.asarray(cam.position, float)
        if np.allclose(pos, req.position, rtol=1e-3, atol=1e-6):
            self.seen = True
            return False
        now = time.monotonic()
        if self.sent_at is None:
            self._start(now)
        initial = np.allclose(pos, INITIAL_CAMERA.position, rtol=1e-3, atol=1e-6)
        if now - self.sent_at >= (INITIAL_S if initial else STALE_S):
            self.seen = True  # the user's camera from now on
            return False
        self._resend_due(now)
        return True

    def insist(self) -> bool:
        """Send the first pose again if RESEND_S has passed and the browser has not reported
        it (nor a camera of its user's) within INITIAL_S: a browser that dropped the pose
        may never report a camera again, so reports alone cannot trigger this. False when
        there is nothing more to do (``_insist`` runs it every RESEND_S)."""
        sent = self.sent_at
        if self.seen or sent is None:
            return False
        now = time.monotonic()
        if now - sent >= INITIAL_S:
            return False
        self._resend_due(now)
        return True

    def _resend_due(self, now: float) -> None:
        if now - self._resent >= RESEND_S:
            self._resent = now
            self.view.resend()

    def _start(self, now: float) -> None:
        self.sent_at = now
        threading.Thread(target=self._insist, name="first-pose", daemon=True).start()

    def _insist(self) -> None:
        try:
            while self.insist():
                time.sleep(RESEND_S)
        except Exception:  # noqa: BLE001 - the browser went away: nothing to insist on
            return
