"""UI input through the world view's controller (issue 16): clicks and forms go through the
world's checks and the validation layer; refusals change nothing; what was accepted saves and
loads again."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest

from app.forms import FormError
from app.worldview.controller import WorldController
from app.worldview.model import WorldSession
from app.worldview.nets import NetCatalogue
from core.world import WorldError, dumps

from .test_worldview import FakePort, FakeScene, do
from .worldview_helpers import small_world


@pytest.fixture
def ctl(tmp_path: Path) -> Any:
    c = WorldController(WorldSession(small_world(), NetCatalogue(None)), tmp_path)
    c.scene = FakeScene()
    port = FakePort()
    c.handle(None, c.connect, (7, port))
    yield c, c.clients[7], port


@pytest.mark.parametrize("x", [math.nan, math.inf, -5.0, 1e300])
def test_placing_off_the_map_or_at_no_number_changes_nothing(ctl: Any, x: float) -> None:
    c, _cs, _port = ctl
    w = c.session.world
    before = dumps(w)
    for tool, options in (("agent", {}), ("object", {"kind": "hazelnut"})):
        do(c, c.set_tool, tool, options)
        try:
            result = do(c, c.click, x, 2.2)
        except (WorldError, FormError):
            result = "refused"
        assert result in ("outside", "refused")
    assert dumps(w) == before


def test_form_numbers_beyond_the_layers_bounds_are_refused(ctl: Any) -> None:
    c, cs, port = ctl
    w = c.session.world
    do(c, c.set_tool, "object", {"kind": "hazelnut"})
    do(c, c.click, 5.5, 5.5)
    before = dumps(w)
    for bad in (("1e999", "5", "1"), ("5", "2e6", "1"), ("5", "5", "9" * 400), ("5", "5", "nan")):
        with pytest.raises((FormError, WorldError)):
            do(c, c.set_object, *bad)
        assert port.notes[-1][0] == "Refused" and "\n" not in port.notes[-1][1]
    assert dumps(w) == before


def test_an_edited_world_saves_and_loads_equal(ctl: Any, tmp_path: Path) -> None:
    c, _cs, _port = ctl
    c.session.add_agent(2.5, 2.5)
    do(c, c.set_tool, "object", {"kind": "hazel_bush"})
    do(c, c.click, 6.5, 6.5)
    do(c, c.step, 3)
    path = Path(do(c, c.save, "edited"))
    text = path.read_text()
    do(c, c.load, "edited")
    assert dumps(c.session.world) == text
