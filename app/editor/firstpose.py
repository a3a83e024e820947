"""A browser's pose of the Node net tab, until the browser shows it.

A new browser first reports the server's initial camera, and only later the pose the canvas
sent it. Those early reports are ignored, so that the canvas does not draw everything at a
zoom the user never sees and then draw it again. A browser that set up its camera after the
pose arrived has dropped it: the pose is sent again until the browser reports it.

viser 1.1.1 applies a pose as it arrives, but the server's initial camera only in a React
effect that may run later (``InitialCameraSetter``), and its *Reset view* button goes to the
initial camera too. So a browser can report the pose and then the initial camera: the initial
camera is never the user's, and whenever the browser reports it the pose is sent again until
the browser reports the pose.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from app.tabs import TabView, at_pose, is_initial

STALE_S = 10.0  # a new browser's camera reports from before its first pose: ignored this long
INSIST_S = 120.0  # a browser that reports nothing is sent the pose again for this long
RESEND_S = 0.5  # meanwhile, the pose is sent again at most this often


class FirstPose:
    """The pose one browser's tab (``view``) was sent, until the browser reports it."""

    def __init__(self, view: TabView) -> None:
        self.view = view
        self.seen = False  # the browser has reported a pose the server sent
        self.sent_at: float | None = None  # when the pose was (first, or again) insisted on
        self._resent = -RESEND_S  # when it was last sent again
        self._lock = threading.Lock()
        self._insisting = False  # a thread runs ``insist``

    def framed(self) -> None:
        """The tab was framed: the first time, start sending the pose again until it is seen."""
        if self.sent_at is None and self.view.requested is not None:
            self._start(time.monotonic())

    def stale(self, cam: Any) -> bool:
        """True for a camera report to ignore: one of the initial camera (the browser reset
        its camera after the pose arrived, or has not taken the pose yet), or a new browser's
        report of another camera before the pose arrived. Either way the pose is sent again,
        at most every RESEND_S, until the browser reports it. A camera other than the initial
        one counts as the user's once the browser has reported the pose, or after STALE_S."""
        req = self.view.requested
        if req is None:
            return False
        if at_pose(cam.position, req):
            self.seen = True
            return False
        now = time.monotonic()
        if is_initial(cam.position):
            self.seen = False
            self._start(now)  # insist (again) from now: the browser may drop this resend too
            self._resend_due(now)
            return True
        if self.seen:
            return False
        if self.sent_at is None:
            self._start(now)
        if now - self.sent_at >= STALE_S:
            self.seen = True  # the user's camera from now on
            return False
        self._resend_due(now)
        return True

    def insist(self) -> bool:
        """Send the pose again if RESEND_S has passed and the browser has not reported it
        (nor a camera of its user's) within INSIST_S: a browser that dropped the pose may
        never report a camera again, so reports alone cannot trigger this. False when there
        is nothing more to do (``_insist`` runs it every RESEND_S)."""
        sent = self.sent_at
        if self.seen or sent is None:
            return False
        now = time.monotonic()
        if now - sent >= INSIST_S:
            return False
        self._resend_due(now)
        return True

    def _resend_due(self, now: float) -> None:
        if now - self._resent >= RESEND_S:
            self._resent = now
            self.view.resend()

    def _start(self, now: float) -> None:
        with self._lock:
            self.sent_at = now
            if self._insisting:
                return  # the running thread goes on, from ``now``
            self._insisting = True
        threading.Thread(target=self._insist, name="first-pose", daemon=True).start()

    def _insist(self) -> None:
        try:
            while True:
                with self._lock:  # decided under the lock, so a new start is never lost
                    if not self.insist():
                        self._insisting = False
                        return
                time.sleep(RESEND_S)
        except Exception:  # noqa: BLE001 - the browser went away: nothing to insist on
            with self._lock:
                self._insisting = False
