"""The world as drawn in viser: terrain, objects and agents on the server's scene.

The world is drawn once on ``server.scene`` (every browser sees the same world); pointer
events on it go to the controller. Per-browser parts (panels, camera, selection halo) are
``ui.ClientUI``'s.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from app.glb import quad_glb

from .controller import WorldController
from .publishing import MIN_AGENT_PX, MIN_OBJECT_PX
from .view import (
    BAR_W,
    GESTALT_SHAPES,
    ORIGIN,
    AgentFrame,
    ObjectGroup,
    agent_mesh,
    bar_mesh,
    dart_mesh,
    from_scene,
    polygon,
)

ROOT = "/world"
# toon3 shows the same colours as "standard" under the app's ambient-only lighting, but its
# shader is much cheaper: with software WebGL (SwiftShader) 1,000 12-gons re-rendered in
# 179 instead of 303 ms of GPU-process CPU per frame (docs/worldview.md).
MESH_KW: dict[str, Any] = dict(
    lod="off",
    cast_shadow=False,
    receive_shadow=False,
    side="double",
    flat_shading=True,
    material="toon3",
)
# Objects without detail are dots of one point cloud per (point shape, size): one vertex
# each instead of a 3-12-gon's triangles, in exact colours (point clouds are not
# tone-mapped). viser has five point shapes; Gestalts map onto them in their order.
DOT_SHAPES = ("circle", "sparkle", "square", "diamond", "rounded", "circle", "circle")


class WorldScene:
    """The world on the shared scene: terrain image, objects by Gestalt, agents and bars."""

    def __init__(
        self,
        server: viser.ViserServer,
        controller: WorldController,
        shown: Callable[[int], bool] = lambda _cid: True,
    ) -> None:
        self.server = server
        self.shown = shown  # whether a browser shows the World tab (drags count only then)
        self.scene = server.scene
        self.ctl = controller
        self._terrain: Any = None  # the first quad of this map size: it takes the drags
        self._terrain_size: tuple[float, float] | None = None
        self._overlays: list[Any] = []  # repainted terrain above it (show_terrain)
        self._paints = 0
        self._objects: dict[tuple[int, float], Any] = {}
        self._object_ids: dict[tuple[int, float], np.ndarray] = {}
        self._dots: dict[tuple[str, float], Any] = {}
        self._agent_ids = np.zeros(0, np.int64)
        self._agent_detail: bool | None = None  # the agents mesh's level (body or dart)
        self._bars: dict[str, Any] = {}
        self.min_size = 0.0  # world units per pixel of the last zoom (``WorldPublisher.zoom``)
        self.detail = True  # level of detail (view.detailed), set with min_size
        self.selected_agents: frozenset[int] = frozenset()  # with bars when not detailed
        self.clock = self.scene.add_label(
            f"{ROOT}/clock", "tick 0", position=(*ORIGIN, 0.2), anchor="bottom-left"
        )

    # ------------------------------------------------------------------ callbacks
    def _drag(self, phase: str, client_id: int, oid: int | None, end: Any) -> None:
        if not self.shown(client_id):
            return
        x, y = from_scene(float(end[0]), float(end[1]))
        self.ctl.post(client_id, self.ctl.drag, phase, oid, x, y)

    def _bind_terrain(self, h: Any) -> None:
        @h.on_drag("left")
        async def _(e: viser.SceneNodeDragEvent) -> None:
            self._drag(e.phase, e.client_id, None, e.end_position)

    def _bind_agents(self, h: Any) -> None:
        @h.on_drag("left")
        async def _(e: viser.SceneNodeDragEvent) -> None:
            ids = self._agent_ids
            aid = None
            if e.instance_index is not None and e.instance_index < len(ids):
                aid = int(ids[e.instance_index])
            if not self.shown(e.client_id):
                return
            x, y = from_scene(float(e.end_position[0]), float(e.end_position[1]))
            self.ctl.post(e.client_id, self.ctl.drag, e.phase, aid, x, y, "agent")

    def _bind_objects(self, key: tuple[int, float], h: Any) -> None:
        @h.on_drag("left")
        async def _(e: viser.SceneNodeDragEvent) -> None:
            ids = self._object_ids.get(key)
            oid = None
            if ids is not None and e.instance_index is not None and e.instance_index < len(ids):
                oid = int(ids[e.instance_index])
            self._drag(e.phase, e.client_id, oid, e.end_position)

    # ------------------------------------------------------------------ drawing
    def show_terrain(self, image: np.ndarray, width: float, height: float) -> None:
        """The terrain: one opaque unlit quad, a texel per cell (glb.py; view.terrain_texture).

        A re-sent glTF node is absent while the browser parses it, and a drag that starts
        then would move the camera instead of painting. So the first quad of a map size
        stays (it takes the drags) and a repainted terrain is an overlay just above it
        without drag handlers (those let the pointer through); the newest of two overlays
        lies on top, so the older one shows until the newer has arrived.
        """
        glb = quad_glb(image, width, height)
        x0, y0 = float(ORIGIN[0]), float(ORIGIN[1])
        kw: dict[str, Any] = dict(cast_shadow=False, receive_shadow=False)
        if self._terrain is None or self._terrain_size != (width, height):
            for h in (self._terrain, *self._overlays):
                if h is not None:
                    h.remove()
            self._overlays = []
            self._terrain_size = (width, height)
            self._terrain = self.scene.add_glb(f"{ROOT}/terrain", glb, position=(x0, y0, 0.0), **kw)
            self._bind_terrain(self._terrain)
        else:
            if len(self._overlays) == 2:
                self._overlays.pop(0).remove()
            for h in self._overlays:
                h.position = (x0, y0, 0.001)
            self._paints += 1
            self._overlays.append(
                self.scene.add_glb(
                    f"{ROOT}/terrain_painted/{self._paints % 2}",
                    glb,
                    position=(x0, y0, 0.002),
                    **kw,
                )
            )
        self.clock.position = (x0, float(ORIGIN[1] + height + 0.3), 0.2)

    def show_objects(self, groups: list[ObjectGroup]) -> None:
        """Objects by Gestalt: shapes (batched meshes) in detail, else dots."""
        with self.server.atomic():
            if self.detail:
                self._clear(self._dots)
                self._show_shapes(groups)
            else:
                self._clear(self._objects)
                self._object_ids.clear()
                self._show_dots(groups)

    @staticmethod
    def _clear(handles: dict[Any, Any]) -> None:
        for h in handles.values():
            h.remove()
        handles.clear()

    def _show_dots(self, groups: list[ObjectGroup]) -> None:
        """One point cloud per (shape, drawn radius); faint objects blended over the
        terrain beforehand (point clouds are opaque)."""
        parts: dict[tuple[str, float], list[tuple[np.ndarray, np.ndarray]]] = {}
        floor = MIN_OBJECT_PX * self.min_size
        for g in groups:
            if not len(g.ids):
                continue
            shape = DOT_SHAPES[GESTALT_SHAPES.index(g.shape) % len(DOT_SHAPES)]
            radii = np.round(np.maximum(g.scales, floor), 3)
            colours = g.blended()
            for r in np.unique(radii):
                m = radii == r
                parts.setdefault((shape, float(r)), []).append((g.positions[m], colours[m]))
        for key in list(self._dots):
            if key not in parts:
                self._dots.pop(key).remove()
        for key, chunks in parts.items():
            pos = np.concatenate([c[0] for c in chunks]).astype(np.float32)
            col = np.concatenate([c[1] for c in chunks]).astype(np.uint8)
            h = self._dots.get(key)
            if h is not None and len(h.points) == len(pos):
                h.points, h.colors = pos, col
                continue
            if h is not None:
                h.remove()
            # viser sizes a point at 2 * point_size on screen: point_size is the radius.
            self._dots[key] = self.scene.add_point_cloud(
                f"{ROOT}/object_dots/{key[0]}_{key[1]:g}",
                pos,
                col,
                point_size=key[1],
                point_shape=key[0],  # type: ignore[arg-type]
                precision="float32",  # float16 would round x near -1000 to 0.5 units
            )

    def _show_shapes(self, groups: list[ObjectGroup]) -> None:
        """One batched mesh per Gestalt, its shape (view.GESTALT_SHAPES)."""
        seen = set()
        for g in groups:
            key = g.shape
            # Gestalts sharing a shape after the palette wraps get their own node.
            while key in seen:
                key = (key[0], key[1] + 1e-3)
            seen.add(key)
            h = self._objects.get(key)
            n = len(g.ids)
            self._object_ids[key] = g.ids
            if n == 0:
                if h is not None:
                    h.remove()
                    del self._objects[key]
                continue
            wx = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)).astype(np.float32)
            # Per-instance opacities make viser draw the whole group in the transparent
            # pass (blended, depth-sorted every frame): only send them when one is faint.
            opac = g.opacities if bool(np.any(g.opacities < 1.0)) else None
            scales = np.maximum(g.scales, MIN_OBJECT_PX * self.min_size).astype(np.float32)
            if h is None:
                v, f = polygon(*g.shape)
                h = self.scene.add_batched_meshes_simple(
                    f"{ROOT}/objects/{len(self._objects)}_{g.gestalt}",
                    v,
                    f,
                    batched_wxyzs=wx,
                    batched_positions=g.positions,
                    batched_scales=scales,
                    batched_colors=g.colours,
                    batched_opacities=opac,
                    **MESH_KW,
                )
                self._objects[key] = h
                self._bind_objects(key, h)
            else:
                h.batched_wxyzs = wx
                h.batched_positions = g.positions
                h.batched_scales = scales
                h.batched_colors = g.colours
                h.batched_opacities = opac
        for key in list(self._objects):
            if key not in seen:
                self._objects.pop(key).remove()

    def _batch(self, name: str, mesh: tuple[np.ndarray, np.ndarray], **arrays: Any) -> None:
        n = len(arrays["batched_positions"])
        h = self._bars.get(name)
        if n == 0:
            if h is not None:
                h.remove()
                del self._bars[name]
            return
        if h is None:
            self._bars[name] = h = self.scene.add_batched_meshes_simple(
                f"{ROOT}/{name}", mesh[0], mesh[1], **arrays, **MESH_KW
            )
            if name == "agents":
                self._bind_agents(h)
            return
        # Only what changed goes to the browsers (viser would compare again, but each
        # skipped assignment also saves a copy on the way).
        for k, v in arrays.items():
            old = getattr(h, k)
            if old is None or old.shape != v.shape or not np.array_equal(old, v):
                setattr(h, k, v)

    def show_agents(self, fr: AgentFrame) -> None:
        """Agents (a body with a nose in detail, else an arrowhead: one batched mesh either
        way) and their bars (every agent's in detail, else only the selected agents')."""
        self._agent_ids = fr.ids
        n = len(fr.ids)
        r = self.ctl.session.world.config.agent_radius
        keep = slice(None) if self.detail else np.isin(fr.bar_agent, list(self.selected_agents))
        bar_pos, back_pos = fr.bar_positions[keep], fr.back_positions[keep]
        bar_scales, bar_colours = fr.bar_scales[keep], fr.bar_colours[keep]
        nb = len(bar_pos)
        ident = np.tile([1.0, 0.0, 0.0, 0.0], (2 * nb, 1)).astype(np.float32)
        # the backgrounds are the bars' full length
        back_scale = np.c_[np.full(nb, BAR_W * fr.bar_scale), bar_scales[:, 1:]]
        with self.server.atomic():
            if self._agent_detail is not None and self._agent_detail != self.detail:
                h = self._bars.pop("agents", None)
                if h is not None:
                    h.remove()  # another mesh: a new node (same name)
            self._agent_detail = self.detail
            self._batch(
                "agents",
                agent_mesh() if self.detail else dart_mesh(),
                batched_wxyzs=fr.wxyzs,
                batched_positions=fr.positions,
                batched_scales=np.full(n, max(r, MIN_AGENT_PX * self.min_size), np.float32),
                batched_colors=fr.colours,
            )
            # Backgrounds and fills are one batch (backgrounds first, fills just above
            # them): one draw call fewer on every re-render.
            self._batch(
                "bars",
                bar_mesh(),
                batched_wxyzs=ident,
                batched_positions=np.r_[back_pos, bar_pos],
                batched_scales=np.r_[back_scale, bar_scales].astype(np.float32),
                batched_colors=np.r_[np.full((nb, 3), 40, np.uint8), bar_colours],
            )
            self.clock.text = f"tick {fr.tick}"
