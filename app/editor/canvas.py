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

from app.glb import precompensate, quad_glb
from app.tabs import CameraPose, TabView

from .firstpose import FirstPose
from .labels import Candidate, place, shorten
from .linkimage import triangles_image
from .publishing import Activity
from .screen import Detail, detail, ground_point, world_per_px
from .view import (
    NODESPACE_COLOR,
    NS_SIZE,
    PORTAL_COLOR,
    PORTAL_SIZE,
    SHAPES,
    Layout,
    arrowheads,
    dot_segments,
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
FILL = 1.0  # activation disc diameter in drawn node radii: the type's shape rings it
CANVAS_PX = 720  # canvas height assumed until the browser reports its own
SQUARE = float(np.sqrt(2))  # the "square" shape's corners are at radius 1: its half side is 1/√2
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
        self._wpp: float | None = None  # world units per pixel of this browser's camera
        self._level: Any = None  # the level of detail last drawn
        self._act: Activity | None = None
        self.first = FirstPose(view)  # camera reports before the first pose are ignored
        self._bind_scene()
        self._bind_camera()

    def _bind_camera(self) -> None:
        """Zooming changes what is drawn (sizes kept on screen, details by level): a camera
        update that changes the level asks the controller to redraw this browser."""
        redraw = self.ctl.publisher.redraw

        @self.client.camera.on_update
        def _(cam: Any) -> None:
            if not self.view.shown or self.first.stale(cam):
                return  # the World tab moves the same camera
            self._wpp = world_per_px(float(cam.position[2]), float(cam.fov), cam.image_height)
            lay = self._lay
            if lay is not None and detail(lay, self._wpp).level != self._level:
                self.ctl.post(self.cid, redraw)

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
        pose = fit_pose(lay)
        self.view.frame(pose)
        self.first.framed()
        self._wpp = world_per_px(pose.position[2], pose.fov, _canvas_px(self.client))

    def detail(self, lay: Layout) -> Detail:
        """The level of detail this browser draws ``lay`` at now."""
        if self._wpp is None:
            self._wpp = world_per_px(fit_pose(lay).position[2], FOV, CANVAS_PX)
        return detail(lay, self._wpp)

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
            self._sync_labels(lay, lay.pos, self.detail(lay))

    # ------------------------------------------------------------------ labels
    def _wanted_labels(
        self, lay: Layout, pos: np.ndarray, d: Detail, ns_pos: np.ndarray | None = None
    ) -> dict[str, tuple[str, Any, str, float]]:
        """key -> (text, position, anchor, scale) of every label to show at this zoom.

        Candidates in priority order (the selection with its activation, node spaces,
        portals, node names by number of links, weights other than 1, other weights) are
        kept while they overlap nothing kept before them (``labels.place``): shortened
        names get a second try, the selection shows the full text. Labels are one scene
        node each (not batched in viser 1.1.1), so large node spaces label the selection only.
        """
        r = lay.r
        nsp = lay.ns_pos if ns_pos is None else ns_pos
        top = max(d.body, 1.18 * r + d.port) if d.ports else d.body
        lift = top + 2 * d.wpp
        sel = [k for k in self._label_sel if k < len(lay.uids)][:SELECTED_LABEL_LIMIT]
        values = self._act.values if self._act is not None else None
        cands: list[Candidate] = []
        for k in sel:
            text = lay.names[k]
            if values is not None and len(values) == len(lay.uids):
                text += f" = {values[k]:.3g}"
            p = (float(pos[k, 0]), float(pos[k, 1] + lift), 0.03 * r)
            cands.append(Candidate(f"n:{lay.uids[k]}", text, p, "bottom-center"))
        for k, u in enumerate(lay.ns_uids):
            n, m = lay.ns_counts[k] if k < len(lay.ns_counts) else (0, 0)
            inside = f"{n} node{'s' if n != 1 else ''}" + (f", {m} node spaces" if m else "")
            first = lay.ns_first[k] if k < len(lay.ns_first) else []
            more = shorten(", ".join(first) + (", …" if n > len(first) else ""), 28)
            text = f"{lay.ns_names[k]}\n{inside}" + (f"\n{more}" if first else "")
            p = (float(nsp[k, 0]), float(nsp[k, 1] - NS_SIZE * r - 2 * d.wpp), 0.03 * r)
            cands.append(Candidate(f"ns:{u}", text, p, "top-center", short=lay.ns_names[k]))
        for k, u in enumerate(lay.portal_uids):
            into, out = lay.portal_counts[k] if k < len(lay.portal_counts) else (0, 0)
            ways = " · ".join(
                s for s in (f"{out} out" if out else "", f"{into} in" if into else "") if s
            )
            name = lay.portal_names[k]
            p = (float(lay.portal_pos[k, 0]), float(lay.portal_pos[k, 1]), 0.03 * r)
            cands.append(
                Candidate(f"p:{u}", f"↗ {name}\n{ways} link(s)", p, short=f"↗ {shorten(name)}")
            )
        chosen = set(sel)
        if d.node_labels and len(lay.uids) <= NODE_LABEL_LIMIT:
            deg = np.bincount(lay.gate_node[lay.link_gate], minlength=len(lay.uids))
            deg = deg + np.bincount(lay.slot_node[lay.link_slot], minlength=len(lay.uids))
            for k in np.argsort(-deg, kind="stable"):
                if int(k) in chosen:
                    continue
                p = (float(pos[k, 0]), float(pos[k, 1] + lift), 0.02 * r)
                name = lay.names[k]
                cands.append(
                    Candidate(f"n:{lay.uids[k]}", name, p, "bottom-center", short=shorten(name, 8))
                )
        if d.weight_labels and 0 < len(lay.link_ids) <= WEIGHT_LABEL_LIMIT:
            seg = lay.segments(pos)
            at = seg[:, 0] + 0.38 * (seg[:, 1] - seg[:, 0])  # along the link, near its source
            w = lay.link_weight
            for k in [*np.nonzero(w != 1)[0], *np.nonzero(w == 1)[0]]:
                p = (float(at[k, 0]), float(at[k, 1]), 0.02 * r)
                cands.append(Candidate(f"w:{lay.link_ids[k]}", f"{w[k]:.3g}", p, scale=0.8))
        # node bodies (with their ports) are kept free, so no label covers a node
        blocked = np.c_[pos[:, 0] - d.body, pos[:, 1] - top, pos[:, 0] + d.body, pos[:, 1] + top]
        if len(nsp):
            h = NS_SIZE * r
            blocked = np.r_[blocked, np.c_[nsp - h, nsp + h]]
        return place(cands, d.wpp, blocked)

    def _sync_labels(
        self, lay: Layout, pos: np.ndarray, d: Detail, ns_pos: np.ndarray | None = None
    ) -> None:
        """Add, change or remove label nodes so they match; unchanged ones send nothing."""
        want = self._wanted_labels(lay, pos, d, ns_pos)
        for key in [k for k in self._labels if k not in want]:
            self._labels.pop(key).remove()
            self._label_state.pop(key, None)
        for key, (text, p, anchor, scale) in want.items():
            h = self._labels.get(key)
            if h is None:
                self._labels[key] = self.scene.add_label(
                    f"{ROOT_NAME}/labels/{_safe(key)}",
                    text,
                    position=p,
                    font_size_mode="screen",  # cheap in software GL; readable at any zoom
                    font_screen_scale=scale,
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
        d = self.detail(lay)
        self._level = d.level
        # Zoomed out, a body is a dot in its type's colour (one vertex: software GL draws
        # batched meshes instance by instance); clicks and box selection still work (they
        # are hit-tested on the server), dragging needs the shapes: zoom in.
        for shape, ix in self._shape_idx.items():
            ix = ix[:0] if d.dots else ix
            tc = lay.type_colors[ix] if len(ix) else np.zeros((0, 3), np.uint8)
            self._batch(f"body/{shape}", shape, pos[ix], d.body, tc, 0.0, drag=True)
        # (zoomed out, the type-coloured dots are drawn into the links' image: ``_dot_links``)
        # Ports only where they are big enough to read and click (the level of detail);
        # the activation is a disc inside the node's shape, which rings it in its colour.
        gp, sp = lay.gate_pos(pos), lay.slot_pos(pos)
        if not d.ports:
            gp, sp = gp[:0], sp[:0]
        port = d.port
        # Ports and activity fills are point clouds: one vertex per dot, where a batched mesh
        # costs a polygon's vertices, each reading its transform from a texture. Software-GL
        # browsers redraw the whole scene after every change, so this is most of a frame.
        self._points(
            "gates/outer", gp, type_colors(lay.gate_name), 2.84 * port, "square", 0.006 * r
        )
        self._points("slots/outer", sp, (200, 200, 210), 2.0 * port, "circle", 0.006 * r)
        act = self._act
        self._points(
            "act/nodes", pos, self._kept("act/nodes", len(pos)), FILL * d.body, "circle", 0.008 * r
        )
        self._points(
            "act/gates", gp, self._kept("act/gates", len(gp)), 1.8 * port, "circle", 0.008 * r
        )
        self._points(
            "act/slots", sp, self._kept("act/slots", len(sp)), 1.3 * port, "circle", 0.008 * r
        )
        del act
        # node spaces: large squares with their nodes as dots inside; portals: smaller
        # darker squares for the other node spaces links lead to
        ns = SQUARE * max(NS_SIZE * r, 2 * d.body)  # a half side of NS_SIZE radii
        self._batch("spaces", "square", lay.ns_pos, ns, NODESPACE_COLOR, 0.0, drag=True)
        dot = max(0.14 * r, 2.5 * d.wpp)
        self._points("ns_dots", lay.ns_dots(), lay.ns_dot_colors, dot, "circle", 0.004 * r)
        pw = max(PORTAL_SIZE * r, 1.5 * d.body)
        self._batch("portals", "square", lay.portal_pos, pw, PORTAL_COLOR, 0.0)
        # Links (inside and border-crossing) with their arrowheads (bars for negative
        # weights) are plain meshes, one per link type (its colour), rebuilt when the layout
        # changes: viser's screen-space line segments and batched meshes cost software-GL
        # browsers far more per frame. Width shows |weight|. Zoomed out to dots, all links
        # are one image (``_dot_links``).
        types = [*lay.link_type, *lay.x_type]
        weight = np.r_[lay.link_weight, lay.x_weight]
        width = r * (LINK_WIDTH[0] + LINK_WIDTH[1] * np.minimum(np.abs(weight), 1.0))
        width = np.maximum(width, d.link_min)
        tarr = np.asarray(types, dtype=object)
        present = set() if d.dots else set(types)
        for key in [k for k in self._handles if k.startswith("links/") and k[6:] not in present]:
            self._handles.pop(key).remove()
        if d.dots:
            self._dot_links(lay, pos, d, tarr, width)
            return
        seg = np.r_[lay.segments(pos), lay.xsegments(pos)]
        tip = np.r_[arrowheads(lay, pos)[0], xheads(lay, pos)[0]]
        head = 1.6 * port if d.heads else 0.0  # zoomed out: plain wedges
        for t in sorted(present):
            m = tarr == t
            v, f = link_mesh(seg[m], width[m], tip[m], head, weight[m] < 0, -0.01 * r)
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

    def _dot_links(
        self, lay: Layout, pos: np.ndarray, d: Detail, types: np.ndarray, width: np.ndarray
    ) -> None:
        """Every link as a plain wedge, dot edge to dot edge (there are no ports to start from,
        and no arrowheads at this size), and every node as a dot in its type's colour, drawn
        into one image of a texel per screen pixel and shown as one see-through quad
        (``linkimage``): the browser's cost no longer grows with the number of links and
        nodes. Nodes cannot be dragged at this zoom, so the image changes only with the
        layout or the zoom level; the activity dots on top are recoloured every step."""
        seg, shown = dot_segments(lay, pos, d.body)
        key = "links/dots"
        h = self._handles.get(key)
        if not len(pos):
            if h is not None:
                self._handles.pop(key).remove()
            return
        seg, types, width = seg[shown], types[shown], width[shown]
        v, _ = link_mesh(seg, width, seg[:, 1], 0.0, np.zeros(len(seg), bool), 0.0)
        # glTF materials are tone-mapped by the canvas: precompensated, they show the link
        # and node types' own colours (those of the legend)
        img = triangles_image(
            v[:, :2].reshape(-1, 3, 2),
            precompensate(type_colors(list(types))),
            d.wpp,
            discs=pos,
            radius=d.body,
            disc_colors=precompensate(lay.type_colors),
        )
        data = quad_glb(img.rgba, img.size[0], img.size[1], alpha="BLEND", compress_level=1)
        at = (img.origin[0], img.origin[1], -0.01 * lay.r)
        if h is None:
            self._handles[key] = self.scene.add_glb(
                f"{ROOT_NAME}/{key}", data, position=at, cast_shadow=False, receive_shadow=False
            )
        else:
            with self.client.atomic():
                h.glb_data = data
                h.position = at

    def _kept(self, key: str, n: int) -> Any:
        """The colours a point cloud shows now if it keeps its size, else those of the last
        step if they fit (activity survives a redraw and a change of detail)."""
        h = self._handles.get(key)
        if h is not None and len(h.colors) == n:
            return h.colors
        act = self._act
        if act is not None:
            c = {"act/nodes": act.node, "act/gates": act.gate, "act/slots": act.slot}[key]
            if len(c) == n:
                return c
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
            self._sync_labels(lay, pos, self.detail(lay))
            if self._last_sel is not None:
                self._draw_selection(lay, pos, *self._last_sel)

    def show_activity(self, lay: Layout, act: Activity) -> None:
        """Colours only: positions, shapes and labels are not resent on a step (the
        selected nodes' labels, which show their activation, follow)."""
        self._act = act
        with self.client.atomic():
            if self._label_sel:
                self._sync_labels(lay, lay.pos, self.detail(lay))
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
            if self._label_sel != list(nodes):  # selected nodes: full name and activation
                self._label_sel = list(nodes)
                self._sync_labels(lay, lay.pos, self.detail(lay))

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
            body = self.detail(lay).body
            self._batch("halo", "disc", pos[nodes], 1.22 * body, (255, 255, 255), -0.004 * r)
            h = SQUARE * (max(NS_SIZE * r, 2 * body) + 0.25 * r)
            self._batch("halo_ns", "square", lay.ns_pos[spaces], h, (255, 255, 255), -0.004 * r)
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


def _canvas_px(client: Any) -> int:
    """The browser's canvas height, or CANVAS_PX before its camera has reported (viser
    asserts on reading it then)."""
    try:
        return int(client.camera.image_height) or CANVAS_PX
    except (AssertionError, AttributeError):
        return CANVAS_PX


def _safe(key: str) -> str:
    """A scene-node name part from a label key (no path separators)."""
    return key.replace("/", "_").replace(":", "_")
