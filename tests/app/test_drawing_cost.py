"""What the canvas sends when nodes are dots, and what opening does first (issue 18, item 7).

The figures are the benchmark's (``bench/editor_bench.py``); these tests check the drawing
that the figures rest on: links cut back to the dots' edges, one triangle per link without
arrowheads, all links drawn into one image shown as one see-through quad, the net drawn
before the panel is built, and the panel's icons read before any browser connects.
"""

from __future__ import annotations

import io
import re
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from app.editor.controller import Controller
from app.editor.linkimage import triangles_image
from app.editor.panel import PANEL_ICONS
from app.editor.session import Session
from app.editor.view import build_layout, dot_segments, link_mesh
from app.glb import quad_glb
from core.nodenet import Nodenet

from .gltf import glb_parts


def test_dot_links_run_from_dot_edge_to_dot_edge() -> None:
    net = Nodenet()
    a = net.create_node("register", position=(0, 0))
    b = net.create_node("register", position=(10, 0))
    c = net.create_node("register", position=(1.5, 0))  # closer than two dot radii to a
    net.create_link(a, "gen", b, "gen", 1.0)
    net.create_link(c, "gen", a, "gen", 1.0)
    lay = build_layout(net, "root")
    seg, shown = dot_segments(lay, lay.pos, 1.0)
    source = [lay.uids[lay.gate_node[g]] for g in lay.link_gate]
    ab = seg[source.index(a)]
    np.testing.assert_allclose(ab, [[1.0, 0.0], [9.0, 0.0]], atol=1e-12)
    assert shown.tolist().count(False) == 1  # c -> a: 1.5 apart, hidden under the two dots


def test_links_without_heads_are_one_triangle_each() -> None:
    seg = np.array([[[0, 0], [10, 0]], [[0, 0], [0, 5]]], float)
    v, f = link_mesh(seg, np.full(2, 0.4), seg[:, 1], 0.0, np.array([False, True]), -0.1)
    assert v.shape == (6, 3) and f.tolist() == [[0, 1, 2], [3, 4, 5]]
    np.testing.assert_allclose(v[:3, :2], [[0, -0.2], [10, 0], [0, 0.2]], atol=1e-6)


SQUARE = np.array([[[2.1, 2.1], [5.9, 2.1], [5.9, 5.9]], [[2.1, 2.1], [5.9, 5.9], [2.1, 5.9]]])


def test_link_image_covers_the_texels_of_its_triangles_in_their_colour() -> None:
    # a 3.8-unit square at 1 unit per texel, on a grid from the origin (2 texels of margin
    # below its lowest texel): with 2×2 subpixels, texels 2..5 are covered, no others
    img = triangles_image(SQUARE, np.array([[201, 51, 11]] * 2), 1.0)
    assert img.origin == (0.0, 0.0) and img.texel == 1.0
    assert img.rgba.shape == (10, 10, 4) and img.size == (10.0, 10.0)
    want = np.zeros((10, 10), np.uint8)
    want[2:6, 2:6] = 255
    np.testing.assert_array_equal(img.rgba[..., 3], want)
    assert (img.rgba[2:6, 2:6, :3] == (201, 51, 11)).all()


def test_link_image_edges_keep_their_colour_and_show_coverage_as_alpha() -> None:
    # shifted by half a texel: the square's edge texels are half covered (2 of 4 subpixels)
    img = triangles_image(SQUARE + 0.5, np.array([[201, 51, 11]] * 2), 1.0)
    a = img.rgba[..., 3]
    assert a[3, 3] == 255 and a[2, 3] == 128 and a[3, 2] == 128 and a[2, 2] == 64
    edge = img.rgba[(a > 0) & (a < 255), :3].astype(int)
    assert np.abs(edge - (201, 51, 11)).max() <= 2  # not darkened by the transparent black


def test_link_image_rows_run_up_later_triangles_on_top_and_size_is_capped() -> None:
    low = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]])
    high = np.array([[[0.0, 20.0], [1.0, 20.0], [0.0, 21.0]]])
    img = triangles_image(np.r_[low, high], np.array([[10, 20, 30], [40, 50, 60]]), 1.0)
    assert img.rgba[22, 2, 3] == 255 and tuple(img.rgba[22, 2, :3]) == (40, 50, 60)  # y = 20
    assert img.rgba[2, 2, 3] == 255 and tuple(img.rgba[2, 2, :3]) == (10, 20, 30)  # y = 0
    both = triangles_image(np.r_[SQUARE[:1], SQUARE[:1]], np.array([[1, 2, 3], [4, 5, 6]]), 1.0)
    assert tuple(both.rgba[2, 5, :3]) == (4, 5, 6)  # the later one
    wide = np.array([[[0.0, 0.0], [10_000.0, 0.0], [0.0, 3.0]]])
    capped = triangles_image(wide, np.array([[1, 2, 3]]), 1.0, max_texels=256)
    assert max(capped.rgba.shape[:2]) <= 256 and capped.texel == 10_000.0 / 252
    assert capped.size[0] == capped.rgba.shape[1] * capped.texel
    with pytest.raises(ValueError, match="finite triangle or disc"):
        triangles_image(np.zeros((0, 3, 2)), np.zeros((0, 3)), 1.0)  # nothing to draw


def test_link_image_draws_the_node_dots_on_top_of_the_links() -> None:
    # a disc of radius 1.5 at (4, 4) over the square: texels 3..4 (3 to 5 in x and y) are
    # inside it whole; its colour covers the square's there, the square shows elsewhere
    img = triangles_image(
        SQUARE,
        np.array([[201, 51, 11]] * 2),
        1.0,
        discs=np.array([[4.0, 4.0], [20.0, 4.0]]),
        radius=1.5,
        disc_colors=np.array([[7, 77, 177], [1, 2, 3]]),
    )
    assert img.origin == (0.0, 0.0) and img.rgba.shape[1] == 26  # ceil(21.5 + 2) + 2 texels
    assert (img.rgba[3:5, 3:5] == (7, 77, 177, 255)).all()
    assert tuple(img.rgba[2, 2]) == (201, 51, 11, 255)  # the square's corner, outside
    assert tuple(img.rgba[4, 20]) == (1, 2, 3, 255) and img.rgba[4, 10, 3] == 0
    # nodes without links: the dots alone
    alone = triangles_image(
        np.zeros((0, 3, 2)),
        np.zeros((0, 3)),
        1.0,
        np.array([[0.0, 0.0]]),
        1.0,
        np.array([[5, 5, 5]]),
    )
    assert alone.rgba[..., 3].max() == 255


def test_link_quad_is_blended_by_the_alpha_of_its_rgba_texture() -> None:
    img = np.zeros((2, 3, 4), np.uint8)
    img[1, 2] = (9, 8, 7, 128)
    doc, blob = glb_parts(quad_glb(img, 3.0, 2.0, alpha="BLEND", compress_level=1))
    assert doc["materials"][0]["alphaMode"] == "BLEND"
    view = doc["bufferViews"][3]
    png = blob[view["byteOffset"] : view["byteOffset"] + view["byteLength"]]
    np.testing.assert_array_equal(np.asarray(Image.open(io.BytesIO(png))), img)
    assert glb_parts(quad_glb(img[..., :3], 3.0, 2.0))[0]["materials"][0]["alphaMode"] == "OPAQUE"


class _Port:
    def __init__(self) -> None:
        self.calls: list[str] = []
        self.gui_ready = False  # its panel is not built yet: scene only

    def __getattr__(self, name: str) -> Any:
        if name.startswith("show_") or name in ("frame", "notify", "download"):
            return lambda *a, **k: self.calls.append(name)
        raise AttributeError(name)


def test_connect_draws_the_net_before_the_panel_exists(tmp_path: Path) -> None:
    net = Nodenet()
    net.create_node("register", position=(0, 0))
    c = Controller(Session(net), tmp_path)
    port = _Port()
    fut: Future[Any] = Future()
    c.handle(None, c.connect, (7, port), {}, fut)  # the request alone, no publish after it
    fut.result()
    assert port.calls[:2] == ["frame", "show_layout"]
    assert "show_activity" in port.calls and "show_status" not in port.calls


def test_every_icon_the_panel_uses_is_read_at_start() -> None:
    root = Path(__file__).resolve().parents[2] / "app" / "editor"
    used = set()
    for name in ("ui.py", "panel.py"):
        used |= set(re.findall(r"viser\.Icon\.([A-Z0-9_]+)", (root / name).read_text()))
    import viser

    assert {getattr(viser.Icon, n) for n in used} <= set(PANEL_ICONS)
    assert len(set(PANEL_ICONS)) <= 32  # viser caches 32 icons: more would be read again
