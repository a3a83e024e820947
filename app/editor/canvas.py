"""The editor's canvas in one browser: the net drawn in the scene, clicks and drags on it.

Positions are net coordinates, used directly as world x/y of a top-down view. Everything is
drawn with a few batched meshes and point clouds (software-GL browsers redraw the whole scene
after every change); the controller calls the ``show_*`` methods from its own thread (viser's
setters are thread-safe). Pointer events go to the controller only while the browser shows the
Node net tab (``TabView``), so the world view's tools never reach the net.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from app.tabs import CameraPose, TabView

from .publishing import Activity
from .view import (
    NODESPACE_COLOR,
    PORTAL_COLOR,
    PORTAL_SIZE,
    SHAPES,
    Layout,
    arrowheads,
    ground_point,
    link_mesh,
    polygon,
    type_colors,
    xheads,
)

if TYPE_CHECKING:
    from .controller import Controller

ROOT_NAME = "/net"
WEIGHT_LABEL_LIMIT = 150
# Labels are separate scene nodes; beyond this many nodes only the selected ones are labelled.
NODE_LABEL_LIMIT = int(os.environ.get("EDITOR_NODE_LABEL_LIMIT", "300"))
SELECTED_LABEL_LIMIT = 50
IDLE_FILL = (55, 60, 75)
LINK_WIDTH = (0.05, 0.15)  # link width in node radii: base + per unit |weight|
FOV = float(np.deg2rad(40))
# toon3 rather than standard: the same colours under the app's ambient-only light, and a
# cheaper fragment shader for software-GL browsers (1,000 merged 10-gons: 87-92 instead of
# 105-111 ms of GPU-process CPU per frame, two interleaved pairs).
_MESH_KW: dict[str, Any] = dict(
    lod="off", cast_shadow=False, receive_shadow=False, side="double", material="toon3"
)


def _xyz(p: np.ndarray, z: float) -> np.ndarray:
    return np.c_[p.reshape(-1, 2), np.full(len(p), z)].astype(np.float32)


def fit_pose(lay: Layout) -> CameraPose:
    """A top-down view of the whole node space, left of the control panel."""
    lo, hi = lay.bounds()
    c = (lo + hi) / 2
    aspect = 1.2  # the canvas left free by the control panel (about 880 x 720 px)
    ext_y = float(max(hi[1] - lo[1], (hi[0] - lo[0]) / aspect, 6 * lay.r)) * 1.15
    h = 0.5 * ext_y / np.tan(FOV / 2)
    shift = 0.16 * ext_y * 16 / 9  # move the net left, out from under the panel
    x, y = float(c[0] + shift), float(c[1])
    return CameraPose((x, y, float(h)), (x, y, 0.0), (0.0, 1.0, 0.0), FOV, float(10 * h))


class Canvas:
    """The net in one browser's scene (its node space and selection are its own)."""

    def __init__(self, client: viser.ClientHandle, controller: Controller, view: TabView) -> None:
        self.client = client
        self.ctl = controller
        self.cid = client.client_id
        self.view = view
        self.scene = client.scene
        self._meshes = {name: polygon(*spec) for name, spec in SHAPES.items()}
        self._handles: dict[str, Any] = {}
        self._labels: dict[str, Any] = {}
        self._label_state: dict[str, tuple[str, Any]] = {}
        self._label_sel: list[int] = []
        self._shape_uids: dict[str, list[str]] = {}
        self._shape_idx: dict[str, np.ndarray] = {}
        self._lay: Layout | None = None
        self._last_sel: tuple[list[int], list[int], int | None, tuple[str, str] | None] | None = (
            None
        )
        self._bind_scene()

    def _bind_scene(self) -> None:
        sc = self.scene
        click, rect_select = self.ctl.edits.click, self.ctl.edits.rect_select  # looked up now

        for mod in (None, "shift"):

            @sc.on_click(modifier=mod)
            def _(e: viser.SceneClickEvent, mod: str | None = mod) -> None:
                p = ground_point(e.ray_origin, e.ray_direction)
                if p is not None and self.view.shown:
                    self.ctl.post(self.cid, click, p[0], p[1], mod)

            @sc.on_rect_select(modifier=mod)
            def _(e: viser.SceneRectSelectEvent, mod: str | None = mod) -> None:
                if not self.view.shown:
                    return
                cam = e.client.camera
                camera = dict(
                    wxyz=tuple(cam.wxyz),
                    position=tuple(cam.position),
                    fov=cam.fov,
                    aspect=cam.aspect,
                )
                lo, hi = tuple(e.screen_min), tuple(e.screen_max)
                self.ctl.post(self.cid, rect_select, camera, lo, hi, mod == "shift")

    def frame(self, lay: Layout) -> None:
        """Fit the Node net tab's camera to the node space (applied when the tab is shown)."""
        self.view.frame(fit_pose(lay))

    def _set(self, key: str, make: Any, n: int, **props: Any) -> None:
        """Create, update or remove one batched scene node so it shows ``n`` instances."""
        h = self._handles.get(key)
        if n == 0:
            if h is not None:
                h.remove()
                del self._handles[key]
            return
        if h is None:
            self._handles[key] = make()
            return
        for k, v in props.items():
            setattr(h, k, v)

    def _batch(
        self,
        key: str,
        shape: str,
        pos: np.ndarray,
        scale: float | np.ndarray,
        colors: Any,
        z: float,
        drag: bool = False,
        wxyz: np.ndarray | None = None,
    ) -> None:
        n = len(pos)
        v, f = self._meshes[shape]
        P = _xyz(pos, z)
        W = (
            np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)).astype(np.float32)
            if wxyz is None
            else wxyz.astype(np.float32)
        )
        S = np.full(n, scale, np.float32) if np.isscalar(scale) else np.asarray(scale, np.float32)
        C = np.broadcast_to(np.asarray(colors, np.uint8), (n, 3)).copy() if n else colors

        def make() -> Any:
            h = self.scene.add_batched_meshes_simple(
                f"{ROOT_NAME}/{key}",
                v,
                f,
                batched_wxyzs=W,
                batched_positions=P,
                batched_scales=S,
                batched_colors=C,
                **_MESH_KW,
            )
            if drag:
                self._bind_drag(h, key)
            return h

        old = self._handles.get(key)
        if old is not None and n and len(old.batched_positions) != n:
            with self.client.atomic():
                old.batched_wxyzs, old.batched_positions = W, P
                old.batched_scales, old.batched_colors = S, C
            return
        self._set(
            key, make, n, batched_wxyzs=W, batched_positions=P, batched_scales=S, batched_colors=C
        )

    def _bind_drag(self, h: Any, key: str) -> None:
        """Drags of a node body batch (uids per shape) or of the node-space squares."""
        shape = key.split("/")[-1]
        kind = "nodespace" if key == "spaces" else "node"
        drag = self.ctl.edits.drag

        @h.on_drag("left")
        async def _(e: viser.SceneNodeDragEvent) -> None:
            uids = self._shape_uids.get(shape, [])
            i = e.instance_index
            uid = uids[i] if i is not None and 0 <= i < len(uids) else None
            p = e.start_position if e.phase == "start" else e.end_position
            self.ctl.post(self.cid, drag, e.phase, uid, float(p[0]), float(p[1]), kind)

    def show_layout(self, lay: Layout) -> None:
        with self.client.atomic():
            self._lay = lay
            self._shape_idx = {
                s: np.array([i for i, x in enumerate(lay.shapes) if x == s], np.int64)
                for s in SHAPES
            }
            self._shape_uids = {s: [lay.uids[i] for i in ix] for s, ix in self._shape_idx.items()}
            self._shape_uids["spaces"] = list(lay.ns_uids)
            self._draw_positions(lay, lay.pos, full=True)
            self._sync_labels(lay, lay.pos)

    # ------------------------------------------------------------------ labels
    def _wanted_labels(self, lay: Layout, pos: np.ndarray) -> dict[str, tuple[str, Any, str]]:
        """key -> (text, position, anchor) of every label to show.

        Labels are one scene node each (not batched in viser 1.1.1), so large node spaces
        label only the selected nodes; node spaces, portals and (few) weights always.
        """
        r = lay.r
        want: dict[str, tuple[str, Any, str]] = {}
        if len(lay.uids) <= NODE_LABEL_LIMIT:
            ks: Any = range(len(lay.uids))
        else:
            ks = self._label_sel[:SELECTED_LABEL_LIMIT]
        for k in ks:
            p = (float(pos[k, 0]), float(pos[k, 1] + 1.38 * r), 0.02 * r)
            want[f"n:{lay.uids[k]}"] = (lay.names[k], p, "bottom-center")
        for k, u in enumerate(lay.ns_uids):
            p = (float(lay.ns_pos[k, 0]), float(lay.ns_pos[k, 1]), 0.03 * r)
            want[f"ns:{u}"] = (f"[{lay.ns_names[k]}]", p, "center-center")
        for k, u in enumerate(lay.portal_uids):
            p = (float(lay.portal_pos[k, 0]), float(lay.portal_pos[k, 1]), 0.03 * r)
            want[f"p:{u}"] = (f"↗ {lay.portal_names[k]}", p, "center-center")
        if len(lay.link_ids) <= WEIGHT_LABEL_LIMIT:
            mids = lay.segments(pos).mean(axis=1) if len(lay.link_ids) else np.zeros((0, 2))
            for k, lid in enumerate(lay.link_ids):
                p = (float(mids[k, 0]), float(mids[k, 1]), 0.02 * r)
                want[f"w:{lid}"] = (f"{lay.link_weight[k]:.3g}", p, "center-center")
        return want

    def _sync_labels(self, lay: Layout, pos: np.ndarray) -> None:
        """Add, change or remove label nodes so they match; unchanged ones send nothing."""
        want = self._wanted_labels(lay, pos)
        for key in [k for k in self._labels if k not in want]:
            self._labels.pop(key).remove()
            self._label_state.pop(key, None)
        for key, (text, p, anchor) in want.items():
            h = self._labels.get(key)
            if h is None:
                self._labels[key] = self.scene.add_label(
                    f"{ROOT_NAME}/labels/{_safe(key)}",
                    text,
                    position=p,
                    font_size_mode="screen",  # cheap in software GL; readable at any zoom
                    font_screen_scale=0.8 if key.startswith("w:") else 1.0,
                    anchor=anchor,  # type: ignore[arg-type]
                )
                self._label_state[key] = (text, p)
                continue
            old_text, old_p = self._label_state[key]
            if old_text != text:
                h.text = text
            if old_p != p:
                h.position = p
            self._label_state[key] = (text, p)

    # ------------------------------------------------------------------ shapes
    def _draw_positions(self, lay: Layout, pos: np.ndarray, full: bool = False) -> None:
        r = lay.r
        for shape, ix in self._shape_idx.items():
            tc = lay.type_colors[ix] if len(ix) else np.zeros((0, 3), np.uint8)
            self._batch(f"body/{shape}", shape, pos[ix], r, tc, 0.0, drag=True)
        gp, sp = lay.gate_pos(pos), lay.slot_pos(pos)
        port = lay.port
        # Ports and activity fills are point clouds: one vertex per dot, where a batched mesh
        # costs a polygon's vertices, each reading its transform from a texture. Software-GL
        # browsers redraw the whole scene after every change, so this is most of a frame.
        self._points(
            "gates/outer", gp, type_colors(lay.gate_name), 2.84 * port, "square", 0.006 * r
        )
        self._points("slots/outer", sp, (200, 200, 210), 2.0 * port, "circle", 0.006 * r)
        self._points(
            "act/nodes", pos, self._kept_pc("act/nodes", len(pos)), 1.4 * r, "circle", 0.008 * r
        )
        self._points(
            "act/gates", gp, self._kept_pc("act/gates", len(gp)), 1.8 * port, "circle", 0.008 * r
        )
        self._points(
            "act/slots", sp, self._kept_pc("act/slots", len(sp)), 1.3 * port, "circle", 0.008 * r
        )
        # node spaces: large squares; portals: smaller darker squares for other node spaces
        self._batch("spaces", "square", lay.ns_pos, 1.35 * r, NODESPACE_COLOR, 0.0, drag=True)
        self._batch("portals", "square", lay.portal_pos, PORTAL_SIZE * r, PORTAL_COLOR, 0.0)
        # Links (inside and border-crossing) with their arrowheads (bars for negative
        # weights) are plain meshes, one per link type (its colour), rebuilt when the layout
        # changes: viser's screen-space line segments and batched meshes cost software-GL
        # browsers far more per frame. Width shows |weight|.
        seg = np.r_[lay.segments(pos), lay.xsegments(pos)]
        types = [*lay.link_type, *lay.x_type]
        weight = np.r_[lay.link_weight, lay.x_weight]
        width = r * (LINK_WIDTH[0] + LINK_WIDTH[1] * np.minimum(np.abs(weight), 1.0))
        t1, _ = arrowheads(lay, pos)
        t2, _ = xheads(lay, pos)
        tip = np.r_[t1, t2]
        tarr = np.asarray(types, dtype=object)
        present = set(types)
        for key in [k for k in self._handles if k.startswith("links/") and k[6:] not in present]:
            self._handles.pop(key).remove()
        for t in sorted(present):
            m = tarr == t
            v, f = link_mesh(seg[m], width[m], tip[m], 1.6 * port, weight[m] < 0, -0.01 * r)
            key = f"links/{t}"
            h = self._handles.get(key)
            if h is None:
                self._handles[key] = self.scene.add_mesh_simple(
                    f"{ROOT_NAME}/{key}",
                    v,
                    f,
                    color=tuple(int(c) for c in type_colors([t])[0]),
                    material="toon3",
                    side="double",
                    cast_shadow=False,
                    receive_shadow=False,
                )
            else:
                with self.client.atomic():
                    h.vertices, h.faces = v, f

    def _kept_pc(self, key: str, n: int) -> Any:
        """The colours a point cloud shows now if it keeps its size (activity survives a redraw)."""
        h = self._handles.get(key)
        if h is not None and len(h.colors) == n:
            return h.colors
        return IDLE_FILL

    def _points(
        self, key: str, pos: np.ndarray, colors: Any, size: float, shape: str, z: float
    ) -> None:
        """Create, update or remove one point cloud of ``len(pos)`` dots ``size`` wide."""
        n = len(pos)
        h = self._handles.get(key)
        if n == 0:
            if h is not None:
                h.remove()
                del self._handles[key]
            return
        P = _xyz(pos, z)
        C = np.broadcast_to(np.asarray(colors, np.uint8), (n, 3)).copy()
        size = 0.5 * size  # viser draws a point twice point_size wide (in world units)
        if h is None:
            self._handles[key] = self.scene.add_point_cloud(
                f"{ROOT_NAME}/{key}",
                P,
                C,
                point_size=float(size),
                point_shape=shape,  # type: ignore[arg-type]
                precision="float32",  # nets laid out in pixels need more than float16
            )
            return
        with self.client.atomic():
            h.points, h.colors = P, C
            if h.point_size != float(size):
                h.point_size = float(size)

    def show_positions(self, lay: Layout, pos: np.ndarray) -> None:
        with self.client.atomic():
            self._draw_positions(lay, pos)
            self._sync_labels(lay, pos)
            if self._last_sel is not None:
                self._draw_selection(lay, pos, *self._last_sel)

    def show_activity(self, lay: Layout, act: Activity) -> None:
        """Colours only: positions, shapes and labels are not resent on a step."""
        with self.client.atomic():
            for key, colours in (
                ("act/nodes", act.node),
                ("act/gates", act.gate),
                ("act/slots", act.slot),
            ):
                h = self._handles.get(key)
                if h is not None and len(colours) == len(h.colors):
                    h.colors = colours
            if act.script or "script" in self._handles:
                ks = sorted(act.script)
                p = (
                    lay.pos[ks] + np.array([-0.95 * lay.r, 0.95 * lay.r])
                    if ks
                    else np.zeros((0, 2))
                )
                cols = np.array([act.script[k] for k in ks], np.uint8).reshape(-1, 3)
                self._batch("script", "disc", p, 0.3 * lay.r, cols, 0.01 * lay.r)
        self._show_step(act.step)

    def _show_step(self, step: int) -> None:
        """The step counter of the panel (``ClientUI``); the canvas alone has none."""

    def show_selection(
        self,
        lay: Layout,
        nodes: list[int],
        spaces: list[int],
        link: int | None,
        source: tuple[str, str] | None,
    ) -> None:
        self._last_sel = (nodes, spaces, link, source)
        with self.client.atomic():
            self._draw_selection(lay, lay.pos, nodes, spaces, link, source)
            if len(lay.uids) > NODE_LABEL_LIMIT:  # only selected nodes are labelled
                self._label_sel = list(nodes)
                self._sync_labels(lay, lay.pos)

    def _draw_selection(
        self,
        lay: Layout,
        pos: np.ndarray,
        nodes: list[int],
        spaces: list[int],
        link: int | None,
        source: tuple[str, str] | None,
    ) -> None:
        r = lay.r
        with self.client.atomic():
            self._batch("halo", "disc", pos[nodes], 1.22 * r, (255, 255, 255), -0.004 * r)
            self._batch(
                "halo_ns", "square", lay.ns_pos[spaces], 1.6 * r, (255, 255, 255), -0.004 * r
            )
            segs = lay.segments(pos)[[link]] if link is not None else np.zeros((0, 2, 2))
            pts = np.concatenate([segs, np.full((len(segs), 2, 1), -0.005 * r)], axis=2).astype(
                np.float32
            )
            key = "sel_link"
            h = self._handles.get(key)
            if len(pts) == 0:
                if h is not None:
                    h.remove()
                    del self._handles[key]
            elif h is None:
                self._handles[key] = self.scene.add_line_segments(
                    f"{ROOT_NAME}/{key}",
                    pts,
                    (255, 255, 255),
                    thickness=9.0,
                    thickness_units="screen",
                )
            else:
                h.points = pts
            src = np.zeros((0, 2))
            if source is not None:
                ix = lay.index.get(source[0])
                if ix is not None:
                    gk = [
                        g
                        for g in range(len(lay.gate_name))
                        if lay.gate_node[g] == ix and lay.gate_name[g] == source[1]
                    ]
                    src = lay.gate_pos(pos)[gk]
            self._batch("link_source", "square", src, 2.4 * lay.port, (255, 255, 255), 0.005 * r)


def _safe(key: str) -> str:
    """A scene-node name part from a label key (no path separators)."""
    return key.replace("/", "_").replace(":", "_")
