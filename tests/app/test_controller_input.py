"""UI input through the editor's controller (issue 16): the forms apply the project's
validation layer, a refusal is one red note and changes nothing, and whatever a form accepted
saves and opens again."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from app.editor.controller import Controller
from app.editor.session import Session

from .test_controller import FakePort, _net, do, uid


@pytest.fixture
def ctl(tmp_path: Path) -> tuple[Controller, FakePort]:
    c = Controller(Session(_net()), tmp_path)
    port = FakePort()
    do(c, None, c.connect, 1, port)
    return c, port


@pytest.mark.parametrize(
    ("action", "args"),
    [
        ("rename", ("a\ud800",)),  # a browser can send a lone surrogate in JSON
        ("rename", ("\udfff",)),
        ("set_params", ('{"x": ' + "[" * 3000 + "]" * 3000 + "}",)),
        ("set_params", ('{"x": 1e999}',)),
        ("set_link", ("2e6", "0,0,0,0")),
        ("set_link", ("0.5", "0,0,0,1e7")),
        ("set_activator", ("por", "1e9")),
        ("set_activator", ("por", "9" * 5000)),
    ],
)
def test_what_could_not_be_saved_is_refused_and_changes_nothing(
    ctl: Any, action: str, args: tuple
) -> None:
    c, port = ctl
    net = c.net
    do(c, 1, c.edits.select, [uid(c, "a")])
    c.clients[1].link = net.links()[0]
    before = (net.version, c.runner.history.can_undo, net.name)
    res = do(c, 1, getattr(c.edits, action), *args)
    assert isinstance(res, Exception)
    title, body, colour = port.notes[-1]
    assert title == "Refused" and colour == "red"
    assert "\n" not in body and len(body) < 700, body
    assert (net.version, c.runner.history.can_undo, net.name) == before


def test_what_the_forms_accept_saves_and_opens_again(ctl: Any, tmp_path: Path) -> None:
    c, port = ctl
    do(c, 1, c.edits.select, [uid(c, "a")])
    do(c, 1, c.edits.rename, "café \U0001f600")
    c.clients[1].link = c.net.links()[0]
    do(c, 1, c.edits.set_link, "-1e6", "0,0,0,1e6")
    do(c, 1, c.files.save_as, "edited")
    do(c, 1, c.files.open, "edited")
    assert c.net.find_nodes("café \U0001f600")
    li = c.net.link_info(c.net.links()[0])
    assert li.weight == -1e6 and li.st == (0.0, 0.0, 0.0, 1e6)
    assert all(colour != "red" for _, _, colour in port.notes)
