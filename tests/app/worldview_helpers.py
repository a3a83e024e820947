"""Helpers for the world-view tests: a small world, an app with editor + world tabs, pixels."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from app.worldview.model import WorldSession
from app.worldview.nets import NetCatalogue
from app.worldview.view import ORIGIN
from core.world import DEFAULT_KINDS, DEFAULT_TERRAIN_TYPES, Terrain, World

from .conftest import wait_until


def small_world(rows: int = 12, cols: int = 16) -> World:
    """All grass with a deep-water strip along the north edge (for a refused placement)."""
    codes = np.zeros((rows, cols), int)
    codes[-1, :] = 4
    return World(Terrain(codes, DEFAULT_TERRAIN_TYPES), DEFAULT_KINDS, seed=1, name="e2e")


def start_app(worlds_dir: Path, nets_dir: Path, world: World | None = None) -> tuple[Any, ...]:
    """An in-process app (editor tab + world tab) on a free loopback port."""
    from app.editor import EditorPanel
    from app.editor.demo import demo_net
    from app.editor.session import Session
    from app.server import AppServer
    from app.worldview import WorldViewPanel

    editor = EditorPanel(Session(demo_net()), nets_dir)
    session = WorldSession(world or small_world(), NetCatalogue(nets_dir))
    wv = WorldViewPanel(session, worlds_dir, editor)
    server = AppServer([editor, wv], host="127.0.0.1", port=0)
    return server, editor, wv


def world_px(wv: Any, xy: tuple[float, float], width: int, height: int) -> tuple[float, float]:
    """World point -> page pixel for the top-down camera the browser reported."""
    cam = next(iter(wv.uis.values())).client.camera
    cx, cy, h = (float(v) for v in cam.position)
    ppu = (height / 2) / (h * np.tan(cam.fov / 2))
    sx, sy = xy[0] + ORIGIN[0], xy[1] + ORIGIN[1]
    return width / 2 + (sx - cx) * ppu, height / 2 - (sy - cy) * ppu


def wait_camera_on_world(wv: Any) -> None:
    """Until the browser reports a top-down camera over the world (after Look at world)."""

    def ok() -> bool:
        uis = list(wv.uis.values())
        if not uis:
            return False
        cam = uis[0].client.camera
        p, t = np.asarray(cam.position), np.asarray(cam.look_at)
        return p[0] < ORIGIN[0] / 2 and abs(p[0] - t[0]) < 1e-3 and abs(p[1] - t[1]) < 1e-3

    wait_until(ok, what="camera over the world")


def visible(page: Any, locator: Any) -> Any:
    """The visible match (both tabs' widgets are in the page; only one tab is shown)."""
    return locator.filter(visible=True).first


def field(page: Any, label: str) -> Any:
    """A visible text field by its label."""
    return visible(
        page,
        page.locator(
            f"xpath=//label[normalize-space(.)='{label}']"
            "/following::input[not(@type) or @type='text'][1]"
        ),
    )


def choose(page: Any, label: str, option: str) -> None:
    visible(page, page.get_by_label(label, exact=True)).click()
    page.get_by_role("option", name=option, exact=True).click()


def button(page: Any, name: str) -> Any:
    return visible(page, page.get_by_role("button", name=name, exact=True))
