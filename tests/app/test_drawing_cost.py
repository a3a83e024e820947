"""What the canvas sends when nodes are dots, and what opening does first (issue 18, item 7).

The figures are the benchmark's (``bench/editor_bench.py``); these tests check the drawing
that the figures rest on: links cut back to the dots' edges, one triangle per link without
arrowheads, one unlit glTF for all link types, the net drawn before the panel is built, and
the panel's icons read before any browser connects.
"""

from __future__ import annotations

import re
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np

from app.editor.controller import Controller
from app.editor.panel import PANEL_ICONS
from app.editor.session import Session
from app.editor.unlit import UNLIT, srgb_to_linear, unlit_glb
from app.editor.view import build_layout, dot_segments, link_mesh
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


def test_unlit_glb_holds_the_triangles_their_linear_colours_and_an_unlit_material() -> None:
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 2, 0], [3, 2, 0], [2, 3, 0]], np.float32)
    f = np.array([[0, 1, 2], [3, 4, 5]])
    rgb = np.repeat(np.array([[150, 150, 150], [20, 110, 40]], np.uint8), 3, axis=0)
    doc, binary = glb_parts(unlit_glb(v, f, rgb))
    assert UNLIT in doc["extensionsUsed"]
    (mat,) = doc["materials"]
    assert UNLIT in mat["extensions"] and mat["doubleSided"]
    (prim,) = doc["meshes"][0]["primitives"]
    assert prim["material"] == 0 and prim.get("mode", 4) == 4  # triangles
    acc = doc["accessors"]

    def read(k: int, dtype: Any, width: int) -> np.ndarray:
        bv = doc["bufferViews"][acc[k]["bufferView"]]
        start = bv.get("byteOffset", 0) + acc[k].get("byteOffset", 0)
        n = acc[k]["count"] * width
        return np.frombuffer(binary, dtype, n, start).reshape(-1, width)

    np.testing.assert_array_equal(read(prim["attributes"]["POSITION"], np.float32, 3), v)
    np.testing.assert_array_equal(read(prim["indices"], np.uint32, 1).reshape(-1, 3), f)
    colors = read(prim["attributes"]["COLOR_0"], np.uint8, 4)
    # sRGB 150 -> linear 0.3050 -> 78; 20 -> 0.00699 -> 2; 110 -> 0.1559 -> 40; 40 -> 0.0212 -> 5
    assert colors[0].tolist() == [78, 78, 78, 255] and colors[3].tolist() == [2, 40, 5, 255]


def test_srgb_to_linear_keeps_the_ends_and_is_monotonic() -> None:
    c = srgb_to_linear(np.arange(256, dtype=np.uint8))
    assert c[0] == 0 and c[255] == 255 and np.all(np.diff(c.astype(int)) >= 0)
    assert c[10] == 1  # the linear segment: 10 / 255 / 12.92 * 255 = 0.77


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
