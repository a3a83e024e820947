"""The world view's level of detail and its terrain quad (no browser: a viser server without
clients records what the scene holds). See docs/worldview.md, "Level of detail"."""

from __future__ import annotations

import io
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from app.glb import precompensate, quad_glb, tone_mapped
from app.worldview.controller import WorldController
from app.worldview.model import WorldSession
from app.worldview.nets import NetCatalogue
from app.worldview.scene import DOT_SHAPES
from app.worldview.view import (
    BAR_W,
    ORIGIN,
    agent_frame,
    dart_mesh,
    detailed,
    hit_test,
    selected_bar_scale,
    terrain_texture,
)
from core.world import DEFAULT_TERRAIN_TYPES

from .gltf import glb_parts
from .worldview_helpers import small_world


def test_terrain_quad_is_an_unlit_nearest_filtered_gltf_of_the_image() -> None:
    img = np.zeros((3, 5, 3), np.uint8)
    img[0, 0] = (255, 0, 0)  # the south-west cell
    img[2, 4] = (0, 0, 255)  # the north-east cell
    doc, blob = glb_parts(quad_glb(img, 10.0, 6.0))
    assert doc["extensionsUsed"] == ["KHR_materials_unlit"]
    assert "KHR_materials_unlit" in doc["materials"][0]["extensions"]
    assert doc["samplers"][0]["magFilter"] == doc["samplers"][0]["minFilter"] == 9728  # NEAREST
    views = doc["bufferViews"]
    pos = np.frombuffer(blob, np.float32, 12, views[0]["byteOffset"]).reshape(4, 3)
    uv = np.frombuffer(blob, np.float32, 8, views[1]["byteOffset"]).reshape(4, 2)
    idx = np.frombuffer(blob, np.uint16, 6, views[2]["byteOffset"])
    assert pos.tolist() == [[0, 0, 0], [10, 0, 0], [10, 6, 0], [0, 6, 0]]
    # texture v = 0 (image row 0) at y = 0: the first image row is the south edge
    assert uv[pos[:, 1] == 0][:, 1].tolist() == [0, 0] and uv[pos[:, 1] == 6][:, 1].tolist() == [
        1,
        1,
    ]
    assert sorted(idx.tolist()) == [0, 0, 1, 2, 2, 3]
    png = blob[views[3]["byteOffset"] : views[3]["byteOffset"] + views[3]["byteLength"]]
    back = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    assert np.array_equal(back, img)


# Texture colours and what headless Chromium showed for them on viser's canvas (GLB
# quad, measured in a screenshot for this module; the inverse below must reproduce them).
SHOWN = [
    ((107, 168, 69), (127, 182, 79)),
    ((232, 214, 145), (220, 212, 172)),
    ((36, 76, 153), (0, 68, 163)),
    ((143, 135, 128), (158, 149, 142)),
    ((76, 69, 64), (67, 58, 52)),
]


def test_tone_mapping_model_matches_the_browser_and_precompensation_inverts_it() -> None:
    for tex, shown in SHOWN:
        assert np.abs(tone_mapped(np.array(tex)) - shown).max() <= 1.0
    pal = np.round(np.array([t.colour for t in DEFAULT_TERRAIN_TYPES]) * 255).astype(np.uint8)
    comp = precompensate(pal)
    assert comp.shape == pal.shape and comp.dtype == np.uint8
    assert np.abs(tone_mapped(comp) - pal).max() <= 4.0  # every default terrain colour
    white = precompensate(np.array([[255, 255, 255]], np.uint8))
    assert (white == 255).all()  # brighter than the mapping reaches: its closest


def test_terrain_texture_is_one_texel_per_cell() -> None:
    w = small_world()
    img, width, height = terrain_texture(w)
    assert img.shape == (w.terrain.rows, w.terrain.cols, 3)
    assert (width, height) == (w.terrain.width, w.terrain.height)
    water = w.terrain.types[4].colour
    assert np.abs(tone_mapped(img[-1, 0]) - np.array(water) * 255).max() <= 4.0


def test_detail_follows_the_zoom_with_hysteresis() -> None:
    assert detailed(1 / 20) and not detailed(1 / 10)
    assert detailed(1 / 14, was=True) and not detailed(1 / 14, was=False)
    assert detailed(0.0) and detailed(float("nan"))  # no zoom known yet: detail
    assert selected_bar_scale(0.2, detail=False) == pytest.approx(60 * 0.2 / BAR_W)
    assert selected_bar_scale(0.2, detail=True) == 1.0
    assert selected_bar_scale(0.001, detail=False) == 1.0  # never smaller


def test_agent_frame_bars_name_their_agent_and_scale() -> None:
    w = small_world()
    a = w.add_agent(3.5, 3.5)
    b = w.add_agent(8.5, 5.5)
    w.set_levels(a, food=0.25, water=0.5, integrity=0.9)  # demands 0.75, 0.5, 0.1
    one, big = agent_frame(w), agent_frame(w, bar_scale=3.0)
    assert one.bar_agent.tolist() == [a, a, a, b, b, b]
    assert big.bar_scale == 3.0
    # lengths, heights and the offsets from the agent grow three times (x from the agent,
    # y above the body, which keeps its radius)
    assert np.allclose(one.bar_scales[:3, 0], [0.75 * BAR_W, 0.5 * BAR_W, 0.1 * BAR_W])
    assert np.allclose(big.bar_scales[:3, :2], 3 * one.bar_scales[:3, :2])
    r = w.config.agent_radius
    off1 = one.bar_positions[:, :2] - np.repeat(one.positions[:, :2], 3, axis=0)
    off3 = big.bar_positions[:, :2] - np.repeat(big.positions[:, :2], 3, axis=0)
    assert np.allclose(off3[:, 0], 3 * off1[:, 0])
    assert np.allclose(off3[:, 1] - r, 3 * (off1[:, 1] - r), atol=1e-5)


def test_hit_test_uses_the_drawn_minimum_size() -> None:
    w = small_world()
    aid = w.add_agent(3.5, 3.5)
    oid = w.add_object("champignon", 9.5, 5.5)
    assert hit_test(w, 4.4, 3.5).kind == "ground"  # 0.9 from the body of radius 0.35
    assert hit_test(w, 4.4, 3.5, min_agent=1.0).id == aid  # drawn 1 unit wide: hit
    r = float(w.objects.radius[w.objects.row_of[oid]])
    assert hit_test(w, 9.5 + r + 0.5, 5.5).kind == "ground"
    assert hit_test(w, 9.5 + r + 0.5, 5.5, min_object=r + 0.5).id == oid


def test_dart_is_two_triangles_pointing_east() -> None:
    v, f = dart_mesh()
    assert f.shape == (2, 3) and v[:, 0].argmax() == 0 and v[0, 1] == 0


# ---------------------------------------------------------------------------- the scene
@pytest.fixture
def scene(tmp_path: Path) -> Any:
    import viser

    from app.worldview.scene import WorldScene

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    w = small_world(24, 32)
    ctl = WorldController(WorldSession(w, NetCatalogue(None)), tmp_path)
    sc = WorldScene(server, ctl)
    ctl.scene = sc
    try:
        yield ctl, sc, w
    finally:
        server.stop()


def _do(c: WorldController, handler: Any, *args: Any, cid: int | None = None) -> Any:
    fut: Future[Any] = Future()
    c.handle(cid, handler, args, {}, fut)
    c.publish(force=True)
    return fut.result(timeout=0)


class _Port:
    """A browser as the controller sees it (selection and panels are not looked at)."""

    def __getattr__(self, name: str) -> Any:
        return lambda *a, **k: None


def test_full_map_zoom_draws_dots_arrowheads_and_only_the_selected_agents_bars(
    scene: Any,
) -> None:
    ctl, sc, w = scene
    ctl.handle(None, ctl.connect, (5, _Port()))
    for x in (3.5, 6.5, 9.5):
        w.add_object("champignon", x, 5.5)
    w.add_object("hazelnut", 12.5, 7.5)
    a = w.add_agent(3.5, 9.5)
    w.add_agent(8.5, 12.5)
    _do(ctl, ctl.publisher.zoom, 1 / 40, cid=5)  # close: detail
    assert sc.detail and sc._objects and not sc._dots
    assert len(sc._bars["agents"].faces) == 11  # body and nose
    assert len(sc._bars["bars"].batched_positions) == 2 * 6  # every agent's 3 bars, twice
    _do(ctl, ctl.publisher.zoom, 1 / 8, cid=5)  # the whole map: no detail
    assert not sc.detail and not sc._objects
    dots = {k: len(h.points) for k, h in sc._dots.items()}
    gestalt = {k.name: list(w.gestalts).index(k.gestalt) for k in w.objects.kinds}
    want = {DOT_SHAPES[gestalt[n]] for n in ("champignon", "hazelnut")}
    assert sum(dots.values()) == 4 and {k[0] for k in dots} == want and len(want) == 2
    for (_shape, r), h in sc._dots.items():
        assert r >= 3 / 8 - 1e-6  # at least MIN_OBJECT_PX = 3 px
        assert h.precision == "float32"
    assert len(sc._bars["agents"].faces) == 2  # arrowheads
    assert "bars" not in sc._bars  # nobody selected: no bars at all
    _do(ctl, ctl.click, 3.5, 9.5, cid=5)  # select agent a
    assert ctl.clients[5].selection == ("agent", a)
    bars = sc._bars["bars"]
    assert len(bars.batched_positions) == 2 * 3  # its 3 demand bars only
    k = selected_bar_scale(1 / 8, detail=False)
    assert np.allclose(bars.batched_scales[:3, 0], BAR_W * k)  # enlarged backgrounds
    # Dragging from a dot (the drag starts on the terrain) moves that object.
    oid = int(w.objects.ids[1])
    ctl.handle(5, ctl.drag, ("start", None, 6.7, 5.6), {}, Future())
    ctl.handle(5, ctl.drag, ("end", None, 6.5, 9.5), {}, Future())
    assert tuple(w.objects.pos[w.objects.row_of[oid]]) == (6.5, 9.5)
    _do(ctl, ctl.publisher.zoom, 1 / 40, cid=5)  # back in: shapes again
    assert sc.detail and not sc._dots and len(sc._bars["agents"].faces) == 11


def test_faint_objects_as_dots_are_blended_over_the_terrain(scene: Any) -> None:
    ctl, sc, w = scene
    bush = w.add_object("hazel_bush", 5.0, 5.0)
    row = int(np.flatnonzero(w.objects.parent == w.objects.row_of[bush])[0])
    nut = int(w.objects.ids[row])
    w.set_object_amount(nut, 0.0)  # eaten: not perceivable, drawn faint
    assert not w.objects_view()["perceivable"][row]
    _do(ctl, ctl.publisher.zoom, 1 / 8)
    x, y = w.objects.pos[row]
    got = [
        np.asarray(h.colors, float)[i]
        for h in sc._dots.values()
        for i in np.flatnonzero(
            np.all(np.abs(h.points[:, :2] - (x + ORIGIN[0], y + ORIGIN[1])) < 1e-4, axis=1)
        )
    ]
    kind = w.objects.kinds[int(w.objects.kind[row])]
    grass = np.array(w.terrain.types[0].colour) * 255
    want = 0.25 * np.array(kind.colour) * 255 + 0.75 * grass
    assert len(got) == 1 and np.abs(got[0] - want).max() <= 1.0
