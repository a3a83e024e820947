"""The world view as a panel of the app server: one controller, one ClientUI per browser."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import viser

from core.world import default_world

from .controller import WorldController
from .editor_link import EditorLink
from .model import WorldSession
from .nets import NetCatalogue

DEFAULT_WORLDS_DIR = Path(__file__).resolve().parents[2] / "saved_worlds"


def default_session(world_file: Path | None = None, nets_dir: Path | None = None) -> WorldSession:
    """The world file given, else the shipped default island (no agents)."""
    cat = NetCatalogue(nets_dir)
    if world_file is not None:
        return WorldSession.load(Path(world_file), cat)
    return WorldSession(default_world(), cat)


class WorldViewPanel:
    """Owns the world controller thread, the shared world scene and each browser's world tab."""

    title = "World"
    icon = viser.Icon.WORLD

    def __init__(
        self,
        session: WorldSession,
        worlds_dir: Path = DEFAULT_WORLDS_DIR,
        editor: Any = None,
    ) -> None:
        self.controller = WorldController(session, worlds_dir)
        self.link = EditorLink(editor) if editor is not None else None
        if self.link is not None:
            self.controller.tick_hooks.append(self.link.nudge)
        self.uis: dict[int, Any] = {}
        self.scene: Any = None
        self.server: Any = None

    def start(self, server: Any) -> None:
        from .scene import WorldScene

        self.server = server
        self.scene = WorldScene(server.viser, self.controller, self._shown)
        self.controller.scene = self.scene
        self.controller.start()

    def _shown(self, client_id: int) -> bool:
        """Whether browser ``client_id`` shows the World tab."""
        ui = self.uis.get(client_id)
        return ui is not None and ui.view.shown

    def attach(self, client: viser.ClientHandle, tab: Any, view: Any = None) -> None:
        from .ui import ClientUI

        ctl = self.controller
        ui = ClientUI(client, ctl, tab, open_net=self.open_net, view=view)
        self.uis[client.client_id] = ui
        ctl.post(None, ctl.connect, client.client_id, ui)

    def detach(self, client: viser.ClientHandle) -> None:
        self.uis.pop(client.client_id, None)
        self.controller.post(client.client_id, self.controller.disconnect)

    def stop(self) -> None:
        self.controller.stop()

    def open_net(self, client_id: int, aid: int | None) -> None:
        """Show agent ``aid``'s net in the editor tab (posted from a viser callback)."""
        ctl = self.controller

        def go(_cs: Any) -> str:
            if self.link is None:
                raise ValueError("this app has no node-net editor to open the net in")
            a = ctl.session.nets.get(int(aid or 0))
            if a is None or a.net is None:
                raise ValueError(f"agent {aid} has no net to open")
            plan = getattr(a.agent, "plan", None)
            self.link.open(a.net, client_id, getattr(plan, "nodespace", None))
            cs = ctl.clients.get(client_id)
            if cs is not None:
                # Watch both at once: the world stays in view as a floating mini-map.
                cs.minimap, cs.shown_minimap = True, None
                cs.port.notify(
                    "Net opened", f"agent {aid}'s net ({a.name}) is in the Node net tab", "green"
                )
            return a.name

        ctl.post(client_id, go)


def attach(
    panels: list[Any], world_file: Path | None = None, worlds_dir: Path | None = None
) -> WorldViewPanel:
    """Make the world view for an app whose panels are ``panels`` and append it.

    Uses the first panel that has an editor controller (the node-net editor) for "open the
    agent's net in the editor", and that editor's nets folder for the agents' net choices.
    """
    editor = next((p for p in panels if hasattr(p, "controller") and p is not None), None)
    nets_dir = getattr(getattr(editor, "controller", None), "nets_dir", None)
    panel = WorldViewPanel(
        default_session(world_file, nets_dir), worlds_dir or DEFAULT_WORLDS_DIR, editor
    )
    panels.append(panel)
    return panel
