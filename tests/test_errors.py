"""Every error the project raises crosses processes intact and reads as one short line."""

from __future__ import annotations

import importlib
import inspect
import pickle
import pkgutil
import warnings
from typing import Any

import pytest

import app
import core
from core.errors import MESSAGE_LIMIT, VALUE_LIMIT, ProjectError, cut, one_line


def project_error_classes() -> list[type[BaseException]]:
    """Every exception class defined in core/ and app/ (all modules imported)."""
    for pkg in (core, app):
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            if info.name.endswith("__main__"):
                continue
            with warnings.catch_warnings():  # core.sweep, the deprecated alias, warns
                warnings.simplefilter("ignore", DeprecationWarning)
                importlib.import_module(info.name)
    found: dict[str, type[BaseException]] = {}
    stack: list[type] = [BaseException]
    while stack:
        cls = stack.pop()
        for sub in cls.__subclasses__():
            stack.append(sub)
            if sub.__module__.split(".")[0] in ("core", "app") and "<" not in sub.__qualname__:
                found[f"{sub.__module__}.{sub.__qualname__}"] = sub
    return [found[k] for k in sorted(found)]


def sample(cls: type[BaseException]) -> BaseException:
    """An instance made with a plausible value for each constructor parameter."""
    values = {int: 3, float: 1.5, str: "x" * 5}
    args: list[Any] = []
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    if not params or params[0].kind is inspect.Parameter.VAR_POSITIONAL:
        return cls("a problem with 'thing'")
    hints = {n: t for n, t in inspect.get_annotations(cls.__init__, eval_str=True).items()}
    for k, p in enumerate(params):
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        t = hints.get(p.name, str)
        kinds = getattr(t, "__args__", (t,))
        base = next((b for b in kinds if b in values), str)
        args.append(values[base] if base is not str else f"{p.name}-{k}")
    return cls(*args)


CLASSES = project_error_classes()


def test_the_project_has_the_error_classes_it_documents() -> None:
    names = {c.__name__ for c in CLASSES}
    assert {"NodenetError", "NetFileError", "WorldError", "WorldFileError", "CliError"} <= names
    assert {"TheoryError", "DataError", "FormError", "SweepSpecError", "DocumentError"} <= names


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_project_error_is_a_project_error_and_pickles_equal(cls) -> None:
    assert issubclass(cls, ProjectError), f"{cls.__name__} must derive from ProjectError"
    exc = sample(cls)
    back = pickle.loads(pickle.dumps(exc))
    assert type(back) is cls
    assert back == exc and hash(back) == hash(exc)
    assert str(back) == str(exc) and vars(back) == vars(exc)


def test_structured_errors_keep_their_fields_through_pickle() -> None:
    from core.learning.theory import TheoryError
    from core.nodenet.errors import NetFileError
    from core.world.errors import WorldFileError

    e = NetFileError("net.json", "$.nodes[2].uid", "duplicate uid 'a'")
    back = pickle.loads(pickle.dumps(e))
    assert (back.path, back.where, back.problem) == (
        "net.json",
        "$.nodes[2].uid",
        "duplicate uid 'a'",
    )
    assert str(back) == "net.json: at $.nodes[2].uid: duplicate uid 'a'"
    w = pickle.loads(pickle.dumps(WorldFileError("w.json", "$.seed", "must be at least 0")))
    assert str(w) == "w.json: at $.seed: must be at least 0" and w.message == "must be at least 0"
    t = pickle.loads(pickle.dumps(TheoryError("expected '.'", 3, 7, "p.theory")))
    assert str(t) == "p.theory: line 3, column 7: expected '.'" and (t.line, t.column) == (3, 7)
    assert str(TheoryError("too deep")) == "too deep"
    assert NetFileError("a", "b", "c") != NetFileError("a", "b", "d")


def test_messages_cut_long_values_and_stay_on_one_line() -> None:
    from core.nodenet.errors import NodenetError

    long = "v" * 100_067
    msg = str(NodenetError(f"unknown node {long!r}"))
    assert len(msg) < 300 and "(100,069 characters)" in msg and msg.startswith("unknown node 'vvv")
    assert str(NodenetError("first\nsecond")) == "first second"
    words = " ".join(["word"] * 1000)
    assert len(str(NodenetError(words))) <= MESSAGE_LIMIT + 40
    assert cut("x" * VALUE_LIMIT) == "x" * VALUE_LIMIT
    assert cut("x" * (VALUE_LIMIT + 1)).endswith(f"... ({VALUE_LIMIT + 1} characters)")
    assert one_line("short 'quoted' message") == "short 'quoted' message"
