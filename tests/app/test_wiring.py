"""Every control of both panels posts a real controller handler that runs.

The panels are built against a recording stand-in for viser's GUI; then every recorded
callback (buttons, fields, dropdowns, forms, hotkeys) is fired once and every request it
posted is applied by the real controller. A misspelled handler, a wrong argument count or a
handler that breaks shows up as an "Error" notification (refused input is fine: nothing is
selected, no file is open).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from app.dispatch import Request
from app.tabs import TabView

CALLBACKS = ("on_click", "on_update", "on_trigger", "on_submit")


class FakeWidget:
    """A GUI handle: remembers its value and its callbacks, works as a context."""

    def __init__(self, kind: str, args: tuple[Any, ...], kw: dict[str, Any]) -> None:
        self.kind = kind
        self._impl = SimpleNamespace(uuid=f"{kind}-{id(self)}")  # TabView.on_commit keys
        self.value: Any = kw.get("initial_value")
        if self.value is None and kind in ("add_text", "add_number", "add_checkbox"):
            self.value = args[1] if len(args) > 1 else kw.get("initial_value")
        self.options: tuple[Any, ...] = ()
        if kind in ("add_dropdown", "add_button_group"):
            self.options = tuple(args[1])
            if self.value is None:
                self.value = self.options[0]
        self.callbacks: list[Any] = []

    def _record(self, fn: Any = None, **_kw: Any) -> Any:
        if fn is None:  # used as a decorator factory
            return self._record
        self.callbacks.append(fn)
        return fn

    on_click = on_update = on_trigger = on_submit = _record

    def add_tab(self, *args: Any, **kw: Any) -> FakeWidget:  # a tab group's tabs
        return FakeWidget("add_tab", args, kw)

    def __enter__(self) -> FakeWidget:
        return self

    def __exit__(self, *exc: Any) -> None:
        return None


class FakeGui:
    """Every ``add_*`` makes a FakeWidget; they are all kept, in order."""

    def __init__(self) -> None:
        self.widgets: list[FakeWidget] = []

    def __getattr__(self, name: str) -> Any:
        if name.startswith("on_"):  # scene.on_click(...) and friends: record, do not fire
            return FakeWidget(name, (), {})._record

        def add(*args: Any, **kw: Any) -> FakeWidget:
            w = FakeWidget(name, args, kw)
            self.widgets.append(w)
            return w

        return add


class FakeClient:
    client_id = 1

    def __init__(self) -> None:
        self.gui = FakeGui()
        self.scene = FakeGui()  # scene callbacks are recorded too, but not fired here
        self.camera = FakeWidget("camera", (), {})  # camera updates are recorded, not fired
        self.camera.image_height = 0

    def add_notification(self, *a: Any, **kw: Any) -> None:
        pass

    @contextlib.contextmanager
    def atomic(self) -> Iterator[None]:
        yield


class Port:
    def __init__(self) -> None:
        self.notes: list[tuple[str, str]] = []

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.notes.append((title, body))

    def __getattr__(self, name: str) -> Any:
        return lambda *a, **kw: None  # show_* and friends: not looked at here


def _fire(widgets: list[FakeWidget], target_event: Any, view: TabView | None = None) -> int:
    """Fire every callback once, a button group's or dropdown's once per option, and commit
    every text field ``view`` commits (TabView.on_commit) with its value."""
    n = 0
    for w in widgets:
        options = w.options if w.kind in ("add_button_group", "add_dropdown") else (w.value,)
        for value in options:
            w.value = value
            for fn in w.callbacks:
                fn(target_event(w))
                n += 1
            if view is not None and w._impl.uuid in view.commits:
                view.commits[w._impl.uuid](str(w.value))
                n += 1
    return n


def _apply_all(ctl: Any) -> list[Request]:
    done = []
    while not ctl._q.empty():
        req = ctl._q.get_nowait()
        ctl.handle(*req)
        done.append(req)
    return done


def _event(w: FakeWidget) -> Any:
    return SimpleNamespace(client=object(), client_id=1, target=w)


def test_every_editor_control_posts_a_handler_that_runs(tmp_path: Path) -> None:
    from app.editor.controller import Controller
    from app.editor.demo import demo_net
    from app.editor.session import Session
    from app.editor.ui import ClientUI

    ctl = Controller(Session(demo_net()), tmp_path)
    port = Port()
    ctl.connect(None, 1, port)
    client = FakeClient()
    ui = ClientUI(client, ctl, None, TabView(client, "Node net", shown=True))  # type: ignore[arg-type]
    ui.build_gui()
    _fire(client.gui.widgets, _event)
    try:
        requests = _apply_all(ctl)
    finally:
        ctl.runner.pause()
    handlers = {r.handler for r in requests if r.handler is not None}  # None: a wake-up
    roles = (ctl.publisher, ctl.stepper, ctl.edits, ctl.monitors, ctl.files)
    for h in handlers:  # every request is a role's bound method
        assert getattr(h, "__self__", None) in roles, h
    reached = {f"{type(h.__self__).__name__}.{h.__name__}" for h in handlers}
    assert reached == {
        *("Editing." + n for n in ("cancel", "delete", "enter", "layout", "leave", "redo")),
        "Editing.rename",
        *("Editing." + n for n in ("set_activator", "set_gate", "set_link", "set_params")),
        *("Editing." + n for n in ("set_place", "set_reciprocal", "undo")),
        *("Files." + n for n in ("new", "open", "save", "save_as")),
        *("MonitorRequests." + n for n in ("add", "add_custom", "export_csv")),
        "Publisher.fit",
        *("Stepper." + n for n in ("pause", "reset", "run", "set_condition", "set_rate")),
        *("Stepper." + n for n in ("step", "step_back", "set_output", "set_datasources")),
    }
    assert not [n for n in port.notes if n[0] == "Error"], port.notes
    assert (tmp_path / "my_net.json").is_file()  # Save as ran with the field's value


def test_every_world_control_posts_a_handler_that_runs(tmp_path: Path) -> None:
    from app.worldview.controller import WorldController
    from app.worldview.model import WorldSession
    from app.worldview.nets import NetCatalogue
    from app.worldview.ui import ClientUI

    from .worldview_helpers import small_world

    ctl = WorldController(WorldSession(small_world(), NetCatalogue(None)), tmp_path)
    port = Port()
    ctl.connect(None, 1, port)
    client = FakeClient()
    opened: list[Any] = []
    view = TabView(client, "World", True)  # type: ignore[arg-type]
    ClientUI(client, ctl, None, open_net=lambda *a: opened.append(a), view=view)  # type: ignore[arg-type]
    assert len(view.commits) == 1  # the rate field commits
    _fire(client.gui.widgets, _event, view)
    requests = _apply_all(ctl)
    ctl.running = False
    for r in requests:
        assert getattr(r.handler, "__self__", None) is ctl, r.handler
    assert {r.handler.__name__ for r in requests} == {
        *("delete", "load", "look_world", "pause", "run", "save", "set_follow", "set_kind"),
        *("set_minimap", "set_net", "set_rate", "set_tool", "step"),
    }
    assert not [n for n in port.notes if n[0] == "Error"], port.notes
    assert (tmp_path / "world.json").is_file()  # Save ran with the field's value
