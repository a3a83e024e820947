"""The world view's "open its net" shows a motivated agent's live net in the node-net editor,
readable: its node spaces by name, its sensors, features, object schemas, object concepts,
the percepts of its field and its situations (controller level, both controller threads)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

from app.editor.controller import Controller
from app.editor.session import Session
from app.editor.ui import step_text
from app.worldview.model import WorldSession
from app.worldview.nets import NetCatalogue
from app.worldview.panel import WorldViewPanel
from core.agents.worlds import ISLAND
from core.nodenet import Nodenet
from tests.waiting import wait_until


class Port:
    """What a browser would be shown (the parts these tests read)."""

    def __init__(self) -> None:
        self.layouts: list[Any] = []
        self.notes: list[tuple[str, str, str]] = []
        self.statuses: list[Any] = []

    def __getattr__(self, name: str) -> Any:
        return lambda *a, **k: None  # everything else a browser is sent

    def show_layout(self, lay: Any) -> None:
        self.layouts.append(lay)

    def show_status(self, st: Any) -> None:
        self.statuses.append(st)

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.notes.append((title, body, color))


def _wait(cond: Any) -> None:
    wait_until(cond, what="the editor and the world view's state", interval=0.02)


def test_open_its_net_shows_sensors_schemas_percepts_and_situations(tmp_path: Path) -> None:
    session = WorldSession.load(ISLAND, NetCatalogue(None))
    aid = next(a for a, n in session.nets.items() if n.agent is not None)
    agent = session.nets[aid].agent
    session.tick(400)  # it has perceived, learned object schemas and situations
    editor = Controller(Session(Nodenet(name="scratch")), tmp_path)
    panel = WorldViewPanel(session, tmp_path, SimpleNamespace(controller=editor, uis={}))
    world_port, port = Port(), Port()
    editor.start()
    panel.controller.start()
    try:
        editor.call(None, editor.connect, 1, port)
        panel.controller.call(None, panel.controller.connect, 1, world_port)
        panel.open_net(1, aid)
        _wait(lambda: editor.session.net is agent.net)
        _wait(lambda: any(t == "Net opened" for t, _, _ in world_port.notes))
        net = agent.net
        spaces = {net.nodespace(s).name: s for s in net.nodespaces(net.root)}
        editor.call(1, lambda _cs: None)  # the queue has run: the layout is sent
        root = port.layouts[-1]
        # the editor does not run this net, the world does: the panel says so
        st = port.statuses[-1]
        assert st.driver == "the world" and not st.running
        assert step_text(st, st.step) == f"**step {st.step}** · stepped by the world"
        for name in ("senses", "features", "schemas", "objects", "perception", "protocol"):
            assert name in root.ns_names, name

        def shown(space: str) -> list[str]:
            editor.call(1, editor.edits.enter, spaces[space])
            _wait(lambda: port.layouts and port.layouts[-1].nodespace == spaces[space])
            return list(port.layouts[-1].names)

        sensors = shown("senses")
        assert {"att.gestalt.bush", "att.red.2", "att.extent.large", "terrain.3"} <= set(sensors)
        features = shown("features")
        assert "gestalt=bush" in features and any(n.startswith("red=") for n in features)
        schemas = shown("schemas")
        assert any(n.startswith("see ") for n in schemas)
        objects = shown("objects")
        assert any(n.startswith("ground.") for n in objects)
        assert {n.split(".")[0] for n in objects} & {"bush", "tree", "stone", "pool", "nut"}
        situations = shown("protocol")
        assert sum(n.startswith("sit|") for n in situations) > 5
        assert any(n.startswith("do|") for n in situations)
        # the field's percepts, each placed where the object is relative to the agent
        perception = spaces["perception"]
        (percepts,) = [s for s in net.nodespaces(perception) if net.nodespace(s).name == "percepts"]
        editor.call(1, editor.edits.enter, percepts)
        _wait(lambda: port.layouts[-1].nodespace == percepts)
        lay = port.layouts[-1]
        assert len(lay.names) == len(agent.field.tracked) > 0
        assert all(" at " in n for n in lay.names)
    finally:
        panel.controller.stop()
        editor.stop()
