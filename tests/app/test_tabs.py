"""BrowserTabs' commit channel: the script sends ``[uuid, value, count]`` through a hidden
field, and the commit registered for that text field (``TabView.on_commit``) gets the value.
Anything else in that field is ignored, since only the app's script writes it."""

from __future__ import annotations

import json
from types import SimpleNamespace
from typing import Any

from app.tabs import BrowserTabs


class _Field:
    def __init__(self, label: str) -> None:
        self.label = label
        self._impl = SimpleNamespace(uuid=f"uuid-{label}")
        self.callbacks: list[Any] = []

    def on_update(self, fn: Any) -> Any:
        self.callbacks.append(fn)
        return fn


class _Client:
    def __init__(self) -> None:
        self.fields: dict[str, _Field] = {}
        self.sent: list[Any] = []
        self.gui = SimpleNamespace(add_text=self._add_text)
        self._websock_connection = SimpleNamespace(queue_message=self.sent.append)

    def _add_text(self, label: str, value: str, visible: bool = True) -> _Field:
        assert not visible  # the tabs' fields are hidden
        self.fields[label] = _Field(label)
        return self.fields[label]


def test_a_commit_reaches_the_fields_commit_with_the_browsers_value() -> None:
    client = _Client()
    tabs = BrowserTabs(client, ["Node net", "World"])  # type: ignore[arg-type]
    script = client.sent[0].source
    assert json.dumps("uuid-Commit") in script  # the script writes the commit field
    got: list[tuple[str, str]] = []
    rate = SimpleNamespace(_impl=SimpleNamespace(uuid="rate-uuid"))
    tabs.views["World"].on_commit(rate, lambda v: got.append(("rate", v)))
    assert tabs.views["Node net"].commits is tabs.views["World"].commits  # one per browser
    fire = client.fields["Commit"].callbacks[0]
    fire(SimpleNamespace(target=SimpleNamespace(value=json.dumps(["rate-uuid", "0.5", 1]))))
    assert got == [("rate", "0.5")]
    for bad in (
        "not json",
        json.dumps(["rate-uuid", "0.5"]),  # no count
        json.dumps({"rate-uuid": 1, "0.5": 2, "x": 3}),  # three keys are not a commit
        json.dumps([7, "0.5", 2]),  # not a uuid
        json.dumps(["rate-uuid", 0.5, 3]),  # not a field's text
        json.dumps(["other-uuid", "1", 4]),  # a field nobody commits
    ):
        tabs.commit(bad)
    assert got == [("rate", "0.5")]
    tabs.commit(json.dumps(["rate-uuid", "", 5]))  # an empty field is a value too
    assert got == [("rate", "0.5"), ("rate", "")]
