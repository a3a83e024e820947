"""A new browser that reports another camera after the first pose was sent gets the pose
again (it may have set up its camera after the pose arrived, and dropped it), at most every
``RESEND_S`` and only until it reports the pose or ``STALE_S`` has passed; a browser that
reports nothing gets it again all the same, for ``INSIST_S`` (issue 22: the first screen's
race, seen as browser tests waiting a minute for a camera that never came, the browser still
at the initial camera). The initial camera is never the user's: a browser that reports it,
even after it reported the pose, gets the pose again until it reports it (a CI run of 16e597c:
viser applied its initial camera after the pose, the browser stayed there)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any

import pytest

import app.editor.firstpose as firstpose
from app.editor.firstpose import INSIST_S, RESEND_S, STALE_S, FirstPose
from app.tabs import INITIAL_CAMERA, CameraPose, TabView
from tests.waiting import wait_until


class _Client:
    def __init__(self) -> None:
        self.sent: list[tuple[float, ...]] = []
        client = self

        class Camera:
            fov = up_direction = look_at = far = None

            @property
            def position(self) -> Any:
                return None

            @position.setter
            def position(self, p: Any) -> None:
                client.sent.append(tuple(p))

        self.camera = Camera()

    @contextlib.contextmanager
    def atomic(self) -> Iterator[None]:
        yield


POSE = CameraPose((1.0, 2.0, 30.0), (1.0, 2.0, 0.0), (0.0, 1.0, 0.0), 0.8)


def _framed(monkeypatch: pytest.MonkeyPatch) -> tuple[_Client, TabView, FirstPose, list[float]]:
    """A shown tab that has sent POSE once, its first pose sent at ``now[0]`` (without the
    thread that insists: the tests call ``insist``), and the clock ``now[0]`` it reads."""
    client = _Client()
    view = TabView(client, "Node net", shown=True)  # type: ignore[arg-type]
    view.frame(POSE)
    now = [100.0]
    monkeypatch.setattr(firstpose.time, "monotonic", lambda: now[0])
    c = FirstPose(view)
    c.sent_at = now[0]
    c._insisting = True  # as if its thread ran: the tests call ``insist`` themselves
    return client, view, c, now


def test_a_browser_that_reports_another_camera_gets_the_first_pose_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    client, view, c, now = _framed(monkeypatch)
    assert client.sent == [POSE.position] and view.frames == 1
    initial = SimpleNamespace(position=(0.0, 0.0, 5.0))
    assert c.stale(initial)  # ignored, and the pose sent again
    assert client.sent == [POSE.position] * 2 and view.frames == 1  # a resend is not a frame
    now[0] += RESEND_S / 2
    assert c.stale(initial) and len(client.sent) == 2  # not more often than RESEND_S
    now[0] += RESEND_S
    assert c.stale(initial) and len(client.sent) == 3
    assert not c.stale(SimpleNamespace(position=POSE.position))  # the pose arrived
    assert not c.stale(initial) and len(client.sent) == 3  # from now on: the user's camera


def test_after_stale_s_or_on_another_tab_nothing_is_sent_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    client, _view, c, now = _framed(monkeypatch)
    now[0] += STALE_S
    assert not c.stale(SimpleNamespace(position=(0.0, 0.0, 5.0)))  # trusted after STALE_S
    assert len(client.sent) == 1
    hidden = TabView(client, "Node net", shown=False)  # type: ignore[arg-type]
    hidden.requested = POSE
    hidden.resend()
    assert len(client.sent) == 1  # a hidden tab's pose waits until it is shown


def test_the_initial_camera_is_never_the_users(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A busy browser may still show the initial camera long after STALE_S (and INSIST_S):
    its reports are still ignored and answered with the pose."""
    client, _view, c, now = _framed(monkeypatch)
    initial = SimpleNamespace(position=INITIAL_CAMERA.position)
    now[0] += STALE_S + 1
    assert c.stale(initial) and len(client.sent) == 2  # ignored, the pose sent again
    now[0] += INSIST_S
    assert c.stale(initial) and len(client.sent) == 3  # still not the user's
    assert c.insist()  # and insisted on from that report on


def test_the_initial_camera_after_the_pose_makes_it_insist_again(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """viser 1.1.1 applies its initial camera in an effect that can run after the pose
    arrived and was reported; its Reset view button goes there too."""
    client, _view, c, now = _framed(monkeypatch)
    assert not c.stale(SimpleNamespace(position=POSE.position))  # the pose arrived
    assert not c.insist() and len(client.sent) == 1
    now[0] += 3 * INSIST_S  # however late
    assert c.stale(SimpleNamespace(position=INITIAL_CAMERA.position))
    assert len(client.sent) == 2  # sent again at once
    now[0] += RESEND_S
    assert c.insist() and len(client.sent) == 3  # and again until the browser reports it
    assert not c.stale(SimpleNamespace(position=POSE.position))
    now[0] += RESEND_S
    assert not c.insist() and len(client.sent) == 3
    moved = SimpleNamespace(position=(4.0, 2.0, 9.0))
    assert not c.stale(moved) and len(client.sent) == 3  # the user's camera again


def test_a_browser_that_reports_nothing_gets_the_pose_again_until_it_reports_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    client, _view, c, now = _framed(monkeypatch)
    assert c.insist() and len(client.sent) == 2  # no report needed
    assert c.insist() and len(client.sent) == 2  # not more often than RESEND_S
    now[0] += RESEND_S
    assert c.insist() and len(client.sent) == 3
    now[0] += RESEND_S
    assert not c.stale(SimpleNamespace(position=POSE.position))  # the pose arrived
    assert not c.insist() and len(client.sent) == 3  # nothing more to do


def test_resending_stops_after_insist_s_and_waits_while_hidden(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    client, view, c, now = _framed(monkeypatch)
    view.shown = False  # the World tab is shown: the Node net tab's pose waits
    assert c.insist() and len(client.sent) == 1
    view.shown = True
    now[0] += INSIST_S
    assert not c.insist() and len(client.sent) == 1


def test_the_thread_insists_again_after_a_reset_and_stops_when_the_pose_is_back() -> None:
    """With the real clock and thread: after the pose was seen, a report of the initial
    camera starts a thread that sends the pose every RESEND_S until the browser reports it."""
    client = _Client()
    view = TabView(client, "Node net", shown=True)  # type: ignore[arg-type]
    view.frame(POSE)
    c = FirstPose(view)
    assert not c.stale(SimpleNamespace(position=POSE.position))  # seen, no thread yet
    assert not c._insisting and len(client.sent) == 1
    assert c.stale(SimpleNamespace(position=INITIAL_CAMERA.position))
    assert c._insisting
    wait_until(lambda: len(client.sent) >= 4, what="the pose sent again by the thread")
    assert not c.stale(SimpleNamespace(position=POSE.position))
    wait_until(lambda: not c._insisting, what="the thread to stop")
    n = len(client.sent)
    assert c.stale(SimpleNamespace(position=INITIAL_CAMERA.position)) and c._insisting
    wait_until(lambda: len(client.sent) > n, what="a new reset's pose sent again")
    c.seen = True  # (as if the pose were reported) so the thread stops
    wait_until(lambda: not c._insisting, what="the thread to stop")
