"""The API reference (docs/reference/) covers the public surface: every public name has a
docstring, and the pages are what ``python -m tools.apiref`` generates from the code now."""

from __future__ import annotations

import inspect
import sys
import types

import pytest

from tools import apiref


def test_every_public_name_has_a_docstring() -> None:
    assert apiref.missing_docstrings() == []


def test_the_reference_pages_are_up_to_date() -> None:
    stale = apiref.stale()
    assert stale == [], f"regenerate with: python -m tools.apiref ({stale})"


def test_the_reference_covers_the_surface_the_issue_names() -> None:
    pages = apiref.pages()
    text = {p.stem: t for p, t in pages.items()}
    for page in ("net", "files", "runner", "monitors", "commands", "world", "agents"):
        assert page in text
    assert "sweeps" in text and "learning" in text
    # a few names a user meets first, each on its page with its signature
    assert "### class `Nodenet(" in text["net"]
    assert "* `set_gate_output(self, uid: str, gate: str, value: float) -> None`" in text["net"]
    assert "### `load_net(" in text["files"]
    assert "### class `Runner(" in text["runner"]
    assert "### class `World(" in text["world"] and "### class `Controller(" in text["world"]
    assert "### `translate(" in text["learning"]
    assert "### class `SweepSpec` (pydantic model" in text["sweeps"]
    for page in apiref.PAGES:
        assert f"({page}.md)" in text["index"]


@pytest.fixture
def toy_module(monkeypatch: pytest.MonkeyPatch) -> types.ModuleType:
    mod = types.ModuleType("core.toy_for_reference")
    src = '''
class Good:
    """Documented."""

    def method(self, x: int = 1) -> int:
        """Documented too."""
        return x

    @property
    def prop(self) -> int:
        return 1


def bare(a, *, b: str = "x"):
    return a
'''
    exec(compile(src, "<toy>", "exec"), mod.__dict__)
    for obj in (mod.Good, mod.bare):
        obj.__module__ = mod.__name__
    monkeypatch.setitem(sys.modules, mod.__name__, mod)
    monkeypatch.setattr(inspect, "getsourcelines", lambda obj: ([], 1 if obj is mod.Good else 2))
    return mod


def test_a_missing_docstring_is_named_and_a_signature_rendered(toy_module) -> None:
    assert apiref.public_names(toy_module) == ["Good", "bare"]
    assert apiref.missing_docstrings([toy_module.__name__]) == [
        "core.toy_for_reference.Good.prop",
        "core.toy_for_reference.bare",
    ]
    lines = apiref._render_object("bare", toy_module.bare, toy_module.__name__)
    assert lines[0] == "### `bare(a, *, b: str = 'x')`"
    cls = "\n".join(apiref._render_object("Good", toy_module.Good, toy_module.__name__))
    assert "* `method(self, x: int = 1) -> int`: Documented too." in cls
