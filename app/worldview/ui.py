"""The viser front end of the world view: one ClientUI per browser (the world's drawing is
``scene.WorldScene``).

Callbacks here only read widget values and ``post`` requests to the controller; the
controller calls the ``show_*`` methods back from its own thread (viser's setters are
thread-safe). The world itself is drawn once on ``server.scene`` (every browser sees the
same world); the selection halo, camera and panels are per browser.
"""

from __future__ import annotations

import html
import re
from concurrent.futures import Future
from typing import Any

import numpy as np
import viser

from app.editor.screen import world_per_px
from app.tabs import CameraPose, TabView, is_initial

from .controller import TOOLS, Inspector, Status, WorldController
from .scene import MESH_KW
from .view import (
    BAR_W,
    ORIGIN,
    fit_view,
    ground_point,
    ring_mesh,
)

FOV = float(np.deg2rad(40))
# Panel bars of the selected agent: demands (every agent), then a motivated agent's urges and
# modulators (colours match the scene bars where there is one).
BAR_WIDGETS = (
    ("food demand", "orange"),
    ("water demand", "blue"),
    ("integrity demand", "green"),
    ("urge food", "orange"),
    ("urge water", "blue"),
    ("urge integrity", "green"),
    ("urge competence", "grape"),
    ("urge certainty", "yellow"),
    ("urge affiliation", "cyan"),
    ("activation", "red"),
    ("resolution", "indigo"),
    ("selection threshold", "pink"),
    ("securing level", "lime"),
)
TOOL_LABELS = {
    "select": "Select / move",
    "paint": "Paint terrain",
    "object": "Place object",
    "agent": "Place agent",
}


_TABLE_STYLE = (
    "<style>.wv-table{border-collapse:collapse;font-size:0.8em}"
    ".wv-table th,.wv-table td{padding:1px 4px;border-bottom:1px solid #ddd;text-align:left}"
    "</style>"
)


def _inline(text: str) -> str:
    """Escape ``text`` and turn markdown **bold** and *italic* into HTML."""
    t = html.escape(text)
    t = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", t)
    return re.sub(r"\*(.+?)\*", r"<i>\1</i>", t)


def markdown_table_html(text: str) -> str:
    """The agents table (a paragraph and a markdown table, as the controller writes it) as
    HTML. The panel refreshes it 4 times per second: viser renders markdown through a full
    parser on every change, raw HTML only by setting it, which costs the page far less."""
    out, rows = [], []
    for line in text.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= {"-", ":"} for c in cells):
                rows.append(cells)
        elif line.strip():
            out.append(f"<p style='margin:0 0 4px 0'>{_inline(line)}</p>")
    if rows:
        head = "".join(f"<th>{_inline(c)}</th>" for c in rows[0])
        body = "".join(
            "<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows[1:]
        )
        out.append(
            f"{_TABLE_STYLE}<table class='wv-table'><thead><tr>{head}</tr></thead>"
            f"<tbody>{body}</tbody></table>"
        )
    # Inset and sized like viser's markdown blocks, so the panel looks as before.
    return f"<div style='padding:0 10px;font-size:0.875rem'>{''.join(out)}</div>"


class ClientUI:
    """The world tab and the per-browser scene parts (halo, camera) of one browser."""

    def __init__(
        self,
        client: viser.ClientHandle,
        controller: WorldController,
        container: Any = None,
        open_net: Any = None,
        view: TabView | None = None,
    ) -> None:
        self.client = client
        self.ctl = controller
        self.cid = client.client_id
        self._open_net = open_net
        self.view = view or TabView(client, "World", shown=True)
        self._halo: Any = None
        self._label: Any = None
        self._mini_panel: Any = None
        self._mini: Any = None
        self._insp = Inspector("none")
        self._build_gui(container)
        self._bind_scene()

    def _post(self, handler: Any, *args: Any) -> Future[Any]:
        return self.ctl.post(self.cid, handler, *args)

    def _bind_scene(self) -> None:
        zoom = self.ctl.publisher.zoom

        @self.client.camera.on_update
        def _(cam: Any) -> None:
            if not self.view.shown:  # the Node net tab moves the same camera
                return
            if is_initial(cam.position):  # viser's Reset view, or its late initial camera
                self.view.resend()
            else:
                self._post(
                    zoom, world_per_px(float(cam.position[2]), float(cam.fov), cam.image_height)
                )

        @self.client.scene.on_click()
        def _(e: viser.SceneClickEvent) -> None:
            p = ground_point(e.ray_origin, e.ray_direction)
            if p is not None and self.view.shown:
                self._post(self.ctl.click, p[0], p[1])

    # ------------------------------------------------------------------ gui
    def _build_gui(self, container: Any) -> None:
        gui = self.client.gui
        if container is not None:
            with container:
                self._build(gui)
        else:
            self._build(gui)

    def _rate_refused(self, fut: Future[Any]) -> None:
        """A refused rate: the field shows the rate in force again."""
        if fut.exception() is not None:
            self.rate.value = f"{self.ctl.rate:g}"

    def _build(self, gui: Any) -> None:
        ctl = self.ctl
        # The handlers the callbacks post, looked up now: a misspelled one fails while the
        # panel is built, not when the user clicks.
        run_, pause, step = ctl.run, ctl.pause, ctl.step
        set_rate, look_world, delete = ctl.set_rate, ctl.look_world, ctl.delete
        set_object, set_levels = ctl.set_object, ctl.set_levels
        set_kind, set_net = ctl.set_kind, ctl.set_net
        set_follow, set_minimap = ctl.set_follow, ctl.set_minimap
        save_world, load_world = ctl.save, ctl.load
        # Status and agents table change 4 times per second while running: HTML, not
        # markdown (see markdown_table_html).
        self.status = gui.add_html("<b>World clock: tick 0</b>")
        run = gui.add_button_group("Run", ("Run", "Pause", "Step"))

        @run.on_click
        def _(e: Any) -> None:
            v = e.target.value
            self._post(run_ if v == "Run" else pause if v == "Pause" else step)

        # The rate is validated when committed (Enter, or leaving the field), not per
        # keystroke: typing "0.5" passes through "0", which alone would be refused.
        self.rate = gui.add_text("Ticks per second", "20")

        def commit_rate(value: str) -> None:
            self.rate.value = value  # what the browser showed, should a keystroke be late
            self._post(set_rate, value).add_done_callback(self._rate_refused)

        self.view.on_commit(self.rate, commit_rate)

        look = gui.add_button("Look at world", icon=viser.Icon.MAP)

        @look.on_click
        def _(_e: Any) -> None:
            self._post(look_world)

        with gui.add_folder("Tools", expand_by_default=True):
            self.tool = gui.add_dropdown(
                "Tool", [TOOL_LABELS[t] for t in TOOLS], initial_value=TOOL_LABELS["select"]
            )
            self.terrain = gui.add_dropdown("Terrain", ["grass"])
            self.brush = gui.add_slider("Brush", min=1, max=8, step=1, initial_value=1)
            self.kind = gui.add_dropdown("Object", ["-"])
            self.net = gui.add_dropdown("Agent net", ["none"])
            self.locomotion = gui.add_dropdown("Locomotion", ["grid", "wheels"])
            for h in (self.tool, self.terrain, self.brush, self.kind, self.net, self.locomotion):

                @h.on_update
                def _(e: Any) -> None:
                    if e.client is not None:
                        self._send_tool()

        with gui.add_folder("Selection", expand_by_default=True):
            self.insp_md = gui.add_markdown("Nothing selected")
            self.bars = {
                name: gui.add_progress_bar(0.0, color=c, visible=False) for name, c in BAR_WIDGETS
            }
            self.bars_md = gui.add_markdown("", visible=False)
            self.fields = {
                k: gui.add_text(k, "", visible=False)
                for k in ("x", "y", "amount", "food", "water", "integrity")
            }
            self.apply = gui.add_button("Apply", visible=False)
            self.sel_kind = gui.add_dropdown("Kind", ["-"], visible=False)
            self.set_kind = gui.add_button("Change kind", visible=False)
            self.sel_net = gui.add_dropdown("Net", ["none"], visible=False)
            self.set_net = gui.add_button("Give this net", visible=False)
            self.follow = gui.add_checkbox("Follow with camera", False, visible=False)
            self.open = gui.add_button("Open net in editor", visible=False, icon=viser.Icon.GRAPH)
            self.minimap = gui.add_checkbox("World mini-map window", False)
            self.delete = gui.add_button("Delete", color="red", visible=False)

        @self.apply.on_click
        def _(_e: Any) -> None:
            f = {k: h.value for k, h in self.fields.items()}
            if self._insp.kind == "object":
                self._post(set_object, f["x"], f["y"], f["amount"])
            elif self._insp.kind == "agent":
                self._post(set_levels, f["food"], f["water"], f["integrity"])

        @self.set_kind.on_click
        def _(_e: Any) -> None:
            self._post(set_kind, self.sel_kind.value)

        @self.set_net.on_click
        def _(_e: Any) -> None:
            self._post(set_net, self.sel_net.value)

        @self.follow.on_update
        def _(e: Any) -> None:
            if e.client is not None:
                self._post(set_follow, self.follow.value)

        @self.minimap.on_update
        def _(e: Any) -> None:
            if e.client is not None:
                self._post(set_minimap, self.minimap.value)

        @self.open.on_click
        def _(_e: Any) -> None:
            if self._insp.kind == "agent" and self._open_net is not None:
                self._open_net(self.cid, self._insp.id)

        @self.delete.on_click
        def _(_e: Any) -> None:
            self._post(delete)

        with gui.add_folder("World file", expand_by_default=True):
            self.file = gui.add_text("World name", "world")
            self.files = gui.add_dropdown("Saved worlds", ["-"])
            save, load = gui.add_button("Save"), gui.add_button("Load")

        @self.files.on_update
        def _(e: Any) -> None:
            if e.client is not None and self.files.value != "-":
                self.file.value = self.files.value

        @save.on_click
        def _(_e: Any) -> None:
            self._post(save_world, self.file.value)

        @load.on_click
        def _(_e: Any) -> None:
            self._post(load_world, self.file.value)

        with gui.add_folder("Agents", expand_by_default=False):
            self.table = gui.add_html("")

    def _send_tool(self) -> None:
        tool = next(t for t, lab in TOOL_LABELS.items() if lab == self.tool.value)
        kw: dict[str, Any] = {"tool": tool, "brush": int(self.brush.value)}
        if self.terrain.value != "-":
            kw["terrain"] = self.terrain.value
        if self.kind.value != "-":
            kw["kind"] = self.kind.value
        kw["net"], kw["locomotion"] = self.net.value, self.locomotion.value
        self._post(self.ctl.set_tool, kw.pop("tool"), kw)

    # ------------------------------------------------------------------ ClientPort
    def show_status(self, status: Status) -> None:
        self.status.content = status.html()

    def show_choices(self, worlds: list[str], nets: list[str], kinds: list[str]) -> None:
        self.files.options = ["-", *worlds]
        self.net.options = nets
        self.sel_net.options = nets
        self.kind.options = kinds or ["-"]
        self.sel_kind.options = kinds or ["-"]
        types = [t.name for t in self.ctl.session.world.terrain.types]
        self.terrain.options = types

    def show_inspector(self, insp: Inspector) -> None:
        old = self._insp
        self._insp = insp
        self.insp_md.content = f"**{insp.title}**  \n{insp.text}" if insp.text else insp.title
        agent, obj = insp.kind == "agent", insp.kind == "object"
        for name, bar in self.bars.items():
            bar.visible = agent and name in insp.bars
            if bar.visible:
                bar.value = float(np.clip(insp.bars[name], 0, 1) * 100)
        # Progress bars have no caption: a small table names them, in the same order.
        shown = [n for n, _c in BAR_WIDGETS if agent and n in insp.bars]
        self.bars_md.visible = bool(shown)
        if shown:
            rows = "\n".join(f"| {n} | {insp.bars[n]:.2f} |" for n in shown)
            self.bars_md.content = "| bars, top to bottom | value |\n|---|---|\n" + rows
        fresh = (old.kind, old.id) != (insp.kind, insp.id)
        for k, h in self.fields.items():
            h.visible = k in insp.values
            # Refill only for a new selection, so typing is not overwritten while it runs.
            if (
                k in insp.values
                and (fresh or old.values.get(k) != insp.values[k])
                and (fresh or obj)
            ):
                h.value = f"{insp.values[k]:.4g}"
        self.apply.visible = agent or obj
        for h in (self.sel_net, self.set_net, self.follow, self.open):
            h.visible = agent
        if agent and fresh:
            self.sel_net.value = insp.net
        self.sel_kind.visible = self.set_kind.visible = obj
        if obj and fresh and insp.object_kind in self.sel_kind.options:
            self.sel_kind.value = insp.object_kind
        self.delete.visible = agent or obj

    def show_agents_table(self, text: str) -> None:
        self.table.content = markdown_table_html(text)

    def show_selection(self, pos: np.ndarray | None, radius: float, label: str = "") -> None:
        """The per-browser halo and the one name label (labels are one scene node each, so
        only the selection is labelled)."""
        if pos is None:
            if self._halo is not None:
                self._halo.visible = False
            if self._label is not None:
                self._label.visible = False
            return
        if "\n" in label:  # an agent: its name, then its bars named, beside the bars
            k = self.ctl.publisher.bar_scale()  # the bars' enlargement without detail
            r = self.ctl.session.world.config.agent_radius
            lp = (
                float(pos[0]) + k * (BAR_W / 2 + 0.15),
                float(pos[1]) + max(radius, r + 0.2 * k),
                0.2,
            )
            anchor = "bottom-left"
        else:
            lp = (float(pos[0]), float(pos[1]) - radius - 0.1, 0.2)
            anchor = "top-center"
        if self._label is None:
            self._label = self.client.scene.add_label(
                "/world_selection_label", label, position=lp, anchor=anchor
            )
        else:
            self._label.text, self._label.position, self._label.visible = label, lp, True
            self._label.anchor = anchor
        wx = np.array([[1.0, 0, 0, 0]], np.float32)
        p = np.asarray(pos, np.float32).reshape(1, 3)
        s = np.array([radius], np.float32)
        if self._halo is None:
            v, f = ring_mesh()
            self._halo = self.client.scene.add_batched_meshes_simple(
                "/world_selection",
                v,
                f,
                batched_wxyzs=wx,
                batched_positions=p,
                batched_scales=s,
                batched_colors=np.array([[255, 60, 200]], np.uint8),
                **MESH_KW,
            )
        else:
            self._halo.batched_positions = p
            self._halo.batched_scales = s
            self._halo.visible = True

    def look_at(self, x: float, y: float, height: float | None) -> None:
        """Point the World tab's camera down at world (x, y) from ``height`` (None: the map)."""
        t = self.ctl.session.world.terrain
        if height is None:
            h, shift = fit_view(t.width, t.height, FOV)
        else:
            h = height
            shift = 0.16 * (2 * h * np.tan(FOV / 2)) * 16 / 9
        sx, sy = float(ORIGIN[0] + x + shift), float(ORIGIN[1] + y)
        self.view.frame(
            CameraPose((sx, sy, float(h)), (sx, sy, 0.0), (0.0, 1.0, 0.0), FOV, float(10 * h))
        )

    def show_minimap(self, image: np.ndarray | None) -> None:
        if image is None:
            if self._mini_panel is not None:
                self._mini_panel.remove()
                self._mini_panel = self._mini = None
            if self.minimap.value:
                self.minimap.value = False
            return
        if self._mini_panel is None:
            gui = self.client.gui
            self._mini_panel = gui.add_panel()
            with self._mini_panel.add_tab("World map", viser.Icon.MAP):
                self._mini = gui.add_image(image, format="png")
            self._mini_panel.float(x=15, y=-15, width=300, height=300)
            if not self.minimap.value:
                self.minimap.value = True
        else:
            self._mini.image = image

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.client.add_notification(
            title, body, color=color, auto_close_seconds=6.0, with_close_button=True
        )
