"""The app's viser server: owns the ViserServer, the shared scene settings and the tabs.

Each feature (the node-net editor, the world view) is a ``Panel``: on every browser
connection the server makes one tab per panel and lets the panel fill it. Every browser has
one 3D canvas, so the tabs share it: each panel gets a ``TabView`` per browser that knows
whether its tab is the one shown and keeps that tab's camera (see ``app.tabs``).
"""

from __future__ import annotations

import ipaddress
import threading
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
import viser

from .tabs import INITIAL_CAMERA, BrowserTabs, TabView

__all__ = ["AppServer", "Panel", "TabView", "is_loopback", "keep_point_shader"]


class Panel(Protocol):
    """A part of the app shown in its own tab of every browser."""

    title: str
    icon: Any

    def start(self, server: AppServer) -> None: ...
    def attach(self, client: viser.ClientHandle, tab: Any, view: TabView) -> None: ...
    def detach(self, client: viser.ClientHandle) -> None: ...
    def stop(self) -> None: ...


def is_loopback(host: str) -> bool:
    """True for localhost and loopback addresses (127.0.0.0/8, ::1); False for 0.0.0.0 etc."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name: it may resolve to any interface
        return False


POINT_SHADER_KEEPER = "/point_shader"
FAR = 1e20  # beyond any camera's far plane, in every direction: never drawn


def keep_point_shader(scene: Any) -> None:
    """Add a point cloud that never changes, so recolouring the others compiles nothing.

    viser 1.1.1 builds a point cloud's geometry and material anew whenever its points or
    colours change, and disposes of the old ones. three.js deletes a shader program as soon
    as no material uses it, so in a scene whose point clouds all change (the editor's
    activity dots when nodes are dots, the world view's objects) every update compiled the
    point shader again: in software GL about 25 ms of GPU-process CPU, as much as the rest
    of the frame. This cloud's material holds the program. It has per-point colours, as
    every other cloud of the app does (a single colour is another program), and its two
    points lie so far away that every camera clips them.
    """
    scene.add_point_cloud(
        POINT_SHADER_KEEPER,
        np.array([[0.0, 0.0, -FAR], [0.0, 0.0, -FAR]], np.float32),
        np.array([[0, 0, 0], [255, 255, 255]], np.uint8),
        point_size=1.0,
        precision="float32",  # float16 has no 1e20
    )


class AppServer:
    """A viser server with one tab per panel; binds loopback unless told otherwise."""

    def __init__(
        self,
        panels: Sequence[Panel],
        host: str = "127.0.0.1",
        port: int = 8080,
        label: str = "MicroPsi node nets",
    ) -> None:
        self.host = host
        self.panels = list(panels)
        self.viser = viser.ViserServer(host=host, port=port, label=label, verbose=False)
        self.loopback = is_loopback(host)  # Python-running features only then
        self._lock = threading.Lock()
        self.tabs: dict[int, BrowserTabs] = {}  # client id -> its tabs
        self._configure_scene()
        for p in self.panels:
            p.start(self)
        self.viser.on_client_connect(self._connect)
        self.viser.on_client_disconnect(self._disconnect)

    @property
    def port(self) -> int:
        return self.viser.get_port()

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}/"

    def _configure_scene(self) -> None:
        sc = self.viser.scene
        # Unlit-looking colours: activation colour maps must survive viser's lighting.
        sc.configure_environment_map(None)
        sc.configure_default_lights(enabled=False)
        sc.add_light_ambient("/ambient", intensity=float(np.pi))
        sc.world_axes.visible = False
        keep_point_shader(sc)
        cam = self.viser.initial_camera
        cam.position = INITIAL_CAMERA.position
        cam.look_at = INITIAL_CAMERA.look_at
        cam.up = INITIAL_CAMERA.up
        cam.fov = INITIAL_CAMERA.fov
        self.viser.gui.configure_theme(control_width="large", show_share_button=False)

    def _connect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            titles = [p.title for p in self.panels]
            tabs = BrowserTabs(client, titles)
            self.tabs[client.client_id] = tabs
            if len(self.panels) == 1:
                self.panels[0].attach(client, None, tabs.views[titles[0]])
                return
            group = client.gui.add_tab_group()
            for p in self.panels:
                p.attach(client, group.add_tab(p.title, p.icon), tabs.views[p.title])

    def _disconnect(self, client: viser.ClientHandle) -> None:
        self.tabs.pop(client.client_id, None)
        for p in self.panels:
            p.detach(client)

    def stop(self) -> None:
        for p in self.panels:
            p.stop()
        self.viser.stop()
