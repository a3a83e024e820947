"""Helpers for the world-view tests: a small world, an app with editor + world tabs, pixels."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from app.worldview.model import WorldSession
from app.worldview.nets import NetCatalogue
from app.worldview.view import ORIGIN
from core.world import DEFAULT_KINDS, DEFAULT_TERRAIN_TYPES, Terrain, World

from .browser import scene_floats, screen_point, wait_framed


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


@contextmanager
def running_app(worlds_dir: Path, nets_dir: Path) -> Iterator[tuple[Any, ...]]:
    """``start_app`` for a test module: (server, editor panel, world panel), stopped after."""
    server, editor, wv = start_app(worlds_dir, nets_dir)
    try:
        yield server, editor, wv
    finally:
        server.stop()


def world_px(page: Any, xy: tuple[float, float]) -> tuple[float, float]:
    """World point -> page pixel, through the browser's own camera."""
    return screen_point(page, (float(xy[0] + ORIGIN[0]), float(xy[1] + ORIGIN[1]), 0.0))


def wait_world_framed(page: Any, wv: Any, after: int = 0) -> None:
    """Until the browser's camera is where the World tab put it last (after ``after`` moves)."""
    wait_framed(page, next(iter(wv.uis.values())).view, after, what="the World tab")


def world_frames(wv: Any) -> int:
    """How many camera moves the World tab has sent so far."""
    return next(iter(wv.uis.values())).view.frames


def agents_drawn(page: Any, wv: Any) -> bool:
    """Whether the browser's scene has the agents where the server last sent them."""
    h = wv.scene._bars.get("agents")
    got = scene_floats(page, "/world/agents", "batched_positions")
    if h is None or got is None:
        return False
    return bool(np.array_equal(got, np.asarray(h.batched_positions, np.float32).ravel()))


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
