"""The editor controller's framing, *Create* arming and request forms (fake port, no browser)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from app.editor.controller import Controller
from app.editor.session import Session

from .test_controller import FakePort, _net, do


@pytest.fixture
def ctl(tmp_path: Path) -> tuple[Controller, FakePort]:
    c = Controller(Session(_net()), tmp_path)
    port = FakePort()
    do(c, None, c.connect, 1, port)
    return c, port


def test_open_enter_leave_and_fit_frame_the_node_space(ctl: Any) -> None:
    c, port = ctl
    assert port.framed == ["root"]  # the first layout a browser gets
    do(c, 1, c.edits.create, "register", 1.0, 1.0, "extra")
    assert port.framed == ["root"]  # an edit redraws but keeps the camera
    ns = do(c, 1, c.edits.create, "node space", 5.0, 5.0, "inner")
    do(c, 1, c.edits.enter, ns)
    assert port.framed == ["root", ns]
    do(c, 1, c.edits.leave)
    assert port.framed == ["root", ns, "root"]
    do(c, 1, c.publisher.fit)  # the Fit button
    assert port.framed == ["root", ns, "root", "root"]
    do(c, 1, c.files.save_as, "framed")
    do(c, 1, c.files.open, "framed")  # a net opened is framed even at the same node space
    assert port.framed[-1] == "root" and len(port.framed) == 5
    c.frame(1)  # the public call (the world view's "open net in editor") posts a fit
    c.handle(*c._q.get_nowait())
    assert len(port.framed) == 6


def test_create_disarms_after_one_node_and_status_says_so(ctl: Any) -> None:
    c, port = ctl
    do(c, 1, c.edits.set_place, "register")
    assert port.status.armed == "register"
    assert do(c, 1, c.edits.click, 20.0, 20.0) == "create"
    assert port.status.armed == ""  # the UI shows "(select)" again, so choosing re-arms
    do(c, 1, c.edits.set_place, "register")
    assert do(c, 1, c.edits.click, 25.0, 20.0) == "create"
    do(c, 1, c.edits.set_place, "concept")
    do(c, 1, c.edits.cancel)  # Escape
    assert port.status.armed == "" and do(c, 1, c.edits.click, 30.0, 30.0) == "none"
    assert c.net.node_count == 5


def test_requests_take_keyword_arguments_and_flush_waits_for_them(tmp_path: Path) -> None:
    c = Controller(Session(_net()), tmp_path)
    c.start()
    try:
        port = FakePort()
        c.post(None, c.connect, 1, port)
        fut = c.post(1, c.stepper.set_condition, kind="at step", step="7")
        c.flush()
        assert fut.done() and c.runner.conditions[0].step == 7
        bad = c.post(1, c.stepper.set_condition, kind="at step", step="x")
        c.flush()
        assert isinstance(bad.exception(), Exception) and port.notes[-1][0] == "Refused"
    finally:
        c.stop()
