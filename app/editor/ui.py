"""The viser front end of the editor: one ``ClientUI`` per browser (its scene and its panels).

Callbacks here only read widget values and ``post`` requests to the controller; the
controller calls the ``show_*`` methods back from its own thread (viser's setters are
thread-safe). Each browser has its own scene (node space, selection), so two editors can
look at different node spaces of the same net.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np
import viser
import viser.uplot

from core.nodenet.types import ACTIVATION_FUNCTIONS

from .controller import NODESPACE_TYPE, Activity, Controller, Inspector, Status
from .forms import CONDITION_KINDS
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

ROOT_NAME = "/net"
SCRIPT_STATES = ("confirmed", "failed", "requested", "requesting", "waiting", "inactive")
WEIGHT_LABEL_LIMIT = 150
# Labels are separate scene nodes; beyond this many nodes only the selected ones are labelled.
NODE_LABEL_LIMIT = int(os.environ.get("EDITOR_NODE_LABEL_LIMIT", "300"))
SELECTED_LABEL_LIMIT = 50
STEP_TEXT_HZ = 4.0
IDLE_FILL = (55, 60, 75)
LINK_WIDTH = (0.05, 0.15)  # link width in node radii: base + per unit |weight|
# toon3 rather than standard: the same colours under the app's ambient-only light, and a
# cheaper fragment shader for software-GL browsers (1,000 merged 10-gons: 87-92 instead of
# 105-111 ms of GPU-process CPU per frame, two interleaved pairs).
_MESH_KW: dict[str, Any] = dict(
    lod="off", cast_shadow=False, receive_shadow=False, side="double", material="toon3"
)


def _xyz(p: np.ndarray, z: float) -> np.ndarray:
    return np.c_[p.reshape(-1, 2), np.full(len(p), z)].astype(np.float32)


class ClientUI:
    """Scene and GUI of the editor for one connected browser."""

    def __init__(
        self, client: viser.ClientHandle, controller: Controller, container: Any = None
    ) -> None:
        self.client = client
        self.ctl = controller
        self.cid = client.client_id
        self.scene = client.scene
        self._meshes = {name: polygon(*spec) for name, spec in SHAPES.items()}
        self._handles: dict[str, Any] = {}
        self._labels: dict[str, Any] = {}
        self._label_state: dict[str, tuple[str, Any]] = {}
        self._label_sel: list[int] = []
        self._step_text_at = 0.0
        self._shape_uids: dict[str, list[str]] = {}
        self._shape_idx: dict[str, np.ndarray] = {}
        self._lay: Layout | None = None
        self._fitted_ns: str | None = None
        self._status: Status | None = None
        self._insp = Inspector("none")
        self._container = container
        # The scene goes out first (the controller draws it on "connect"); the panel's
        # widgets follow in build_gui, and the controller fills them once gui_ready is set.
        self.gui_ready = False
        self._bind_scene()

    def build_gui(self) -> None:
        """Create this browser's panel (about 90 widgets: most of a page's opening time)."""
        self._build_gui(self._container)
        self.gui_ready = True

    # ================================================================== scene
    def _post(self, action: str, *args: Any) -> None:
        self.ctl.post(self.cid, action, *args)

    def _bind_scene(self) -> None:
        sc = self.scene

        for mod in (None, "shift"):

            @sc.on_click(modifier=mod)
            def _(e: viser.SceneClickEvent, mod: str | None = mod) -> None:
                p = ground_point(e.ray_origin, e.ray_direction)
                if p is not None:
                    self._post("click", p[0], p[1], mod)

            @sc.on_rect_select(modifier=mod)
            def _(e: viser.SceneRectSelectEvent, mod: str | None = mod) -> None:
                cam = e.client.camera
                camera = dict(
                    wxyz=tuple(cam.wxyz),
                    position=tuple(cam.position),
                    fov=cam.fov,
                    aspect=cam.aspect,
                )
                self._post(
                    "rect_select", camera, tuple(e.screen_min), tuple(e.screen_max), mod == "shift"
                )

    def _fit_camera(self, lay: Layout) -> None:
        """Top-down view of the whole node space, left of the control panel."""
        lo, hi = lay.bounds()
        c = (lo + hi) / 2
        aspect = 1.2  # the canvas left free by the control panel (about 880 x 720 px)
        ext_y = float(max(hi[1] - lo[1], (hi[0] - lo[0]) / aspect, 6 * lay.r)) * 1.15
        fov = float(np.deg2rad(40))
        h = 0.5 * ext_y / np.tan(fov / 2)
        shift = 0.16 * ext_y * 16 / 9  # move the net left, out from under the panel
        cam = self.client.camera
        cam.fov = fov
        cam.up_direction = (0.0, 1.0, 0.0)
        cam.position = (float(c[0] + shift), float(c[1]), h)
        cam.look_at = (float(c[0] + shift), float(c[1]), 0.0)
        cam.far = 10 * h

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

        @h.on_drag("left")
        async def _(e: viser.SceneNodeDragEvent) -> None:
            uids = self._shape_uids.get(shape, [])
            i = e.instance_index
            uid = uids[i] if i is not None and 0 <= i < len(uids) else None
            p = e.start_position if e.phase == "start" else e.end_position
            self.ctl.post(self.cid, "drag", e.phase, uid, float(p[0]), float(p[1]), kind)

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
        if self._fitted_ns != lay.nodespace:
            self._fitted_ns = lay.nodespace
            self._fit_camera(lay)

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
        """The step counter is GUI text: re-rendering the panel costs the browser more than
        the colours, so while running it follows at most STEP_TEXT_HZ."""
        st = self._status
        now = time.monotonic()
        if st is None or (st.running and now - self._step_text_at < 1 / STEP_TEXT_HZ):
            return
        self._step_text_at = now
        self.step_md.content = self._step_text(st, step)

    _last_sel: tuple[list[int], list[int], int | None, tuple[str, str] | None] | None = None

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

    # ================================================================== GUI
    def _build_gui(self, container: Any) -> None:
        gui = self.client.gui
        ctx = container if container is not None else _Null()
        with ctx:
            self.status_md = gui.add_markdown("…")
            self.crumbs = gui.add_button_group("Node space", ["root"])
            self.crumbs.on_click(lambda e: self._crumb(e.target.value))
            with gui.add_folder("Run"):
                self.step_md = gui.add_markdown("step 0")
                b = gui.add_button("Step", icon=viser.Icon.PLAYER_TRACK_NEXT)
                b.on_click(lambda _: self._post("step", 1))
                self.n_steps = gui.add_text("N steps", "10")
                b = gui.add_button("Step N")
                b.on_click(lambda _: self._post("step", self.n_steps.value))
                self.run_btn = gui.add_button("Run", icon=viser.Icon.PLAYER_PLAY, color="green")
                self.run_btn.on_click(lambda _: self._post("run"))
                self.pause_btn = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE)
                self.pause_btn.on_click(lambda _: self._post("pause"))
                self.speed = gui.add_slider("Steps/s", min=1, max=100, step=1, initial_value=20)
                self.speed.on_update(
                    lambda e: e.client is not None and self._post("set_rate", e.target.value)
                )
                b = gui.add_button("Step back", icon=viser.Icon.PLAYER_TRACK_PREV)
                b.on_click(lambda _: self._post("step_back", 1))
                b = gui.add_button("Reset", icon=viser.Icon.REFRESH)
                b.on_click(lambda _: self._post("reset"))
            with gui.add_folder("Run until", expand_by_default=False):
                self.cond_kind = gui.add_dropdown("Condition", CONDITION_KINDS)
                self.cond_monitor = gui.add_dropdown("Monitor", ("(none)",))
                self.cond_value = gui.add_text("Value", "0.5")
                self.cond_node = gui.add_text("Node uid", "")
                self.cond_state = gui.add_dropdown("State", SCRIPT_STATES)
                self.cond_step = gui.add_text("Stop at step", "100")
                b = gui.add_button("Set condition")
                b.on_click(lambda _: self._set_condition())
                self.cond_md = gui.add_markdown("condition: none")
            with gui.add_folder("Edit"):
                self.place = gui.add_dropdown("Create", ("(select)",))
                self.place.on_update(
                    lambda e: e.client is not None and self._post("set_place", e.target.value)
                )
                self.place_md = gui.add_markdown(
                    "Choose a type, then click the canvas. Click a gate port, then a node or slot, "
                    "to link. Shift-click / shift-drag adds to the selection."
                )
                self.recip = gui.add_checkbox("Reciprocal links", True)
                self.recip.on_update(
                    lambda e: e.client is not None and self._post("set_reciprocal", e.target.value)
                )
                b = gui.add_button("Delete selected", icon=viser.Icon.TRASH, color="red")
                b.on_click(lambda _: self._post("delete"))
                self.undo_btn = gui.add_button("Undo", icon=viser.Icon.ARROW_BACK_UP)
                self.undo_btn.on_click(lambda _: self._post("undo"))
                self.redo_btn = gui.add_button("Redo", icon=viser.Icon.ARROW_FORWARD_UP)
                self.redo_btn.on_click(lambda _: self._post("redo"))
                b = gui.add_button("Up (leave node space)", icon=viser.Icon.ARROW_UP)
                b.on_click(lambda _: self._post("leave"))
            with gui.add_folder("Inspector"):
                self.insp_md = gui.add_markdown("Nothing selected")
                self.f_name = gui.add_text("Name", "")
                self.b_name = gui.add_button("Rename")
                self.b_name.on_click(lambda _: self._post("rename", self.f_name.value))
                self.b_enter = gui.add_button("Enter node space", icon=viser.Icon.ARROW_DOWN)
                self.b_enter.on_click(lambda _: self._post("enter"))
                self.f_params = gui.add_text("Parameters", "{}")
                self.b_params = gui.add_button("Apply parameters")
                self.b_params.on_click(lambda _: self._post("set_params", self.f_params.value))
                self.f_gate = gui.add_dropdown("Gate", ("gen",))
                self.f_gate.on_update(lambda e: e.client is not None and self._fill_gate())
                self.f_theta = gui.add_text("θ (theta)", "0")
                self.f_min = gui.add_text("min", "-1")
                self.f_max = gui.add_text("max", "1")
                self.f_amp = gui.add_text("amp", "1")
                self.f_fact = gui.add_dropdown("Activation function", ACTIVATION_FUNCTIONS)
                self.b_gate = gui.add_button("Apply gate")
                self.b_gate.on_click(lambda _: self._post_gate())
                self.b_mgate = gui.add_button("Monitor gate", icon=viser.Icon.CHART_LINE)
                self.b_mgate.on_click(
                    lambda _: self._post("add_monitor", "gate", self.f_gate.value)
                )
                self.f_slot = gui.add_dropdown("Slot", ("gen",))
                self.b_mslot = gui.add_button("Monitor slot", icon=viser.Icon.CHART_LINE)
                self.b_mslot.on_click(
                    lambda _: self._post("add_monitor", "slot", self.f_slot.value)
                )
                self.f_weight = gui.add_text("Weight", "1")
                self.f_st = gui.add_text("st (x, y, z, t)", "0, 0, 0, 0")
                self.b_link = gui.add_button("Apply link")
                self.b_link.on_click(
                    lambda _: self._post("set_link", self.f_weight.value, self.f_st.value)
                )
                self.b_mlink = gui.add_button("Monitor link", icon=viser.Icon.CHART_LINE)
                self.b_mlink.on_click(lambda _: self._post("add_monitor", "link"))
            with gui.add_folder("Activators", expand_by_default=False):
                self.act_md = gui.add_markdown("")
                self.act_gate = gui.add_dropdown("Gate type", ("gen",))
                self.act_value = gui.add_text("Activator", "1")
                b = gui.add_button("Set activator")
                b.on_click(
                    lambda _: self._post("set_activator", self.act_gate.value, self.act_value.value)
                )
            with gui.add_folder("Monitors"):
                self.plot = gui.add_uplot(
                    (np.zeros(1), np.zeros(1)),
                    (
                        viser.uplot.Series(label="step"),
                        viser.uplot.Series(label="—", stroke="gray"),
                    ),
                    scales={"x": viser.uplot.Scale(time=False, auto=True)},
                    title="monitors",
                    aspect=1.6,
                )
                self.mon_md = gui.add_markdown("no monitors")
                # Python monitors run code on the server: offered on loopback servers only.
                self.py_expr = gui.add_text("Python expression", "", visible=False)
                self.py_name = gui.add_text("Monitor name", "", visible=False)
                self.py_btn = gui.add_button(
                    "Add Python monitor", icon=viser.Icon.CODE, visible=False
                )
                self.py_btn.on_click(
                    lambda _: self._post(
                        "add_custom_monitor", self.py_expr.value, self.py_name.value
                    )
                )
                self.mon_remove = gui.add_dropdown("Monitor", ("(none)",))
                b = gui.add_button("Remove monitor")
                b.on_click(lambda _: self._remove_monitor())
                b = gui.add_button("Export CSV", icon=viser.Icon.DOWNLOAD)
                b.on_click(lambda _: self._post("export_csv"))
            with gui.add_folder("Files"):
                self.f_open = gui.add_dropdown("Net", ("(none)",))
                b = gui.add_button("Open", icon=viser.Icon.FOLDER_OPEN)
                b.on_click(lambda _: self._post("open", self.f_open.value))
                b = gui.add_button("New", icon=viser.Icon.FILE_PLUS)
                b.on_click(lambda _: self._post("new"))
                b = gui.add_button("Save", icon=viser.Icon.DEVICE_FLOPPY)
                b.on_click(lambda _: self._post("save"))
                self.f_saveas = gui.add_text("File name", "my_net")
                b = gui.add_button("Save as")
                b.on_click(lambda _: self._post("save_as", self.f_saveas.value))
        for label, key, mod, action in (
            ("Delete selected", "delete", None, "delete"),
            ("Delete selected ", "backspace", None, "delete"),
            ("Undo", "Z", "cmd/ctrl", "undo"),
            ("Redo", "Y", "cmd/ctrl", "redo"),
            ("Redo ", "Z", "cmd/ctrl+shift", "redo"),
            ("Cancel link / create", "escape", None, "cancel"),
            ("Save", "S", "cmd/ctrl", "save"),
        ):
            cmd = gui.add_command(label, hotkey=key, modifier=mod)
            cmd.on_trigger(lambda _e, a=action: self._post(a))

    def _crumb(self, label: str) -> None:
        st = self._status
        if st is None:
            return
        for uid, name in st.breadcrumb:
            if _crumb_label(uid, name) == label:
                self._post("enter", uid)
                return

    def _set_condition(self) -> None:
        kind = self.cond_kind.value
        kw: dict[str, Any] = {"kind": kind}
        if kind.startswith("monitor"):
            mon = self.cond_monitor.value
            kw["monitor"] = int(mon.split(":")[0]) if mon and mon[0].isdigit() else None
            kw["value"] = self.cond_value.value
        elif kind == "node in state":
            kw["node"] = self.cond_node.value.strip()
            kw["state"] = self.cond_state.value
        elif kind == "at step":
            kw["step"] = self.cond_step.value
        self._post_kw("set_condition", kw)

    def _post_kw(self, action: str, kw: dict[str, Any]) -> None:
        ctl = self.ctl

        def run(cs: Any) -> Any:
            return getattr(ctl, "do_" + action)(cs, **kw)

        ctl.post(self.cid, "call_kw", run)

    def _remove_monitor(self) -> None:
        v = self.mon_remove.value
        if v and v[0].isdigit():
            self._post("remove_monitor", int(v.split(":")[0]))

    def _post_gate(self) -> None:
        self._post_kw(
            "set_gate",
            dict(
                gate=self.f_gate.value,
                theta=self.f_theta.value,
                minimum=self.f_min.value,
                maximum=self.f_max.value,
                amp=self.f_amp.value,
                fact=self.f_fact.value,
            ),
        )

    def _fill_gate(self) -> None:
        gp = self._insp.gate_params.get(self.f_gate.value)
        if gp:
            self.f_theta.value = repr(gp["theta"])
            self.f_min.value = repr(gp["minimum"])
            self.f_max.value = repr(gp["maximum"])
            self.f_amp.value = repr(gp["amp"])
            self.f_fact.value = gp["fact"]

    def _step_text(self, st: Status, step: int) -> str:
        run = f"running at {st.rate:g} steps/s" if st.running else "paused"
        return f"**step {step}** · {run}"

    def show_status(self, st: Status) -> None:
        old = self._status
        self._status = st
        mark = " ●" if st.dirty else ""
        self.status_md.content = f"**{st.file}{mark}** · net `{st.net_name}`" + (
            f" · linking from `{st.link_source}`" if st.link_source else ""
        )
        self._show_step(st.step)
        crumbs = tuple(_crumb_label(u, n) for u, n in st.breadcrumb)
        if old is None or old.breadcrumb != st.breadcrumb:
            self.crumbs.options = crumbs
        self.undo_btn.disabled = not st.can_undo
        self.redo_btn.disabled = not st.can_redo
        self.run_btn.disabled = st.running
        self.pause_btn.disabled = not st.running
        if old is None or old.types != st.types:
            self.place.options = ("(select)", NODESPACE_TYPE, *st.types)
        if old is None or old.gate_types != st.gate_types:
            self.act_gate.options = tuple(st.gate_types)
        if old is None or old.nets != st.nets:
            self.f_open.options = tuple(n.removesuffix(".json") for n in st.nets) or ("(none)",)
        mons = tuple(f"{i}: {label}" for i, label in st.monitors) or ("(none)",)
        if old is None or old.monitors != st.monitors:
            self.cond_monitor.options = mons
            self.mon_remove.options = mons
            self.mon_md.content = (
                "\n".join(f"- {i}: `{label}`" for i, label in st.monitors) or "no monitors"
            )
        if int(self.speed.value) != int(round(st.rate)) and 1 <= st.rate <= 100:
            self.speed.value = int(round(st.rate))
        self.cond_md.content = f"condition: {st.condition}"
        if old is None or old.python_monitors != st.python_monitors:
            for w in (self.py_expr, self.py_name, self.py_btn):
                w.visible = st.python_monitors
        if st.activators:
            rows = "\n".join(f"| {g} | {v:g} |" for g, v in sorted(st.activators.items()))
            self.act_md.content = f"| gate type | activator |\n|---|---|\n{rows}"
        else:
            self.act_md.content = "All activators are 1 (every gate type spreads)."

    def show_inspector(self, insp: Inspector) -> None:
        self._insp = insp
        node, link, space = insp.kind == "node", insp.kind == "link", insp.kind == "nodespace"
        self.insp_md.content = f"**{insp.title}**" + (f"\n\n{insp.details}" if insp.details else "")
        for w in (self.f_name, self.b_name):
            w.visible = node or space
        self.b_enter.visible = space
        gate_widgets = (
            self.f_gate,
            self.f_theta,
            self.f_min,
            self.f_max,
            self.f_amp,
            self.f_fact,
            self.b_gate,
            self.b_mgate,
        )
        for w in (self.f_params, self.b_params, *gate_widgets, self.f_slot, self.b_mslot):
            w.visible = node
        for w in (self.f_weight, self.f_st, self.b_link, self.b_mlink):
            w.visible = link
        if node or space:
            self.f_name.value = insp.name
        if node:
            self.f_params.value = insp.params
            gates = tuple(insp.gates) or ("(none)",)
            self.f_gate.options = gates
            if insp.gates:
                self.f_gate.value = insp.gates[0]
            self.f_slot.options = tuple(insp.slots) or ("(none)",)
            self._fill_gate()
            for w in gate_widgets:
                w.disabled = not insp.gates
            self.b_mslot.disabled = not insp.slots
        if link:
            self.f_weight.value = repr(insp.weight)
            self.f_st.value = ", ".join(f"{v:g}" for v in insp.st)

    def show_monitors(self, series: list[tuple[str, list[int], list[float]]]) -> None:
        if not series:
            return
        steps = sorted({s for _, ss, _ in series for s in ss})
        x = np.asarray(steps, float)
        ys = []
        for _, ss, vs in series:
            d = dict(zip(ss, vs, strict=True))
            ys.append(np.array([d.get(s, np.nan) for s in steps], float))
        palette = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6")
        labels = tuple(s[0] for s in series)
        if getattr(self, "_plot_labels", None) != labels:
            self.plot.series = (
                viser.uplot.Series(label="step"),
                *(
                    viser.uplot.Series(label=lb, stroke=palette[k % len(palette)], width=2)
                    for k, lb in enumerate(labels)
                ),
            )
            self._plot_labels = labels
        self.plot.data = (x, *ys)

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.client.add_notification(title, body, auto_close_seconds=5.0, color=color)  # type: ignore[arg-type]

    def download(self, filename: str, content: bytes) -> None:
        self.client.send_file_download(filename, content)


def _safe(key: str) -> str:
    """A scene-node name part from a label key (no path separators)."""
    return key.replace("/", "_").replace(":", "_")


def _crumb_label(uid: str, name: str) -> str:
    return name if name == uid else f"{name} ({uid})"


class _Null:
    def __enter__(self) -> None:
        return None

    def __exit__(self, *exc: Any) -> None:
        return None
