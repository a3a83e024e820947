"""The viser front end of the editor: one ``ClientUI`` per browser (its canvas and panels).

Callbacks here only read widget values and ``post`` the controller's bound request methods
(``self.ctl.stepper.step``, ``self.ctl.edits.delete``, ...): a reader follows a button to its
handler, and a misspelled handler fails while the panel is built. The controller calls the
``show_*`` methods back from its own thread (viser's setters are thread-safe). Each browser
has its own canvas (node space, selection, camera), so two editors can look at different
node spaces of the same net.
"""

from __future__ import annotations

import functools
import time
from typing import Any

import numpy as np
import viser
import viser.uplot

from app.tabs import TabView
from core.nodenet.types import ACTIVATION_FUNCTIONS

from .canvas import Canvas
from .controller import NODESPACE_TYPE, Controller
from .forms import CONDITION_KINDS
from .legend import legend_image
from .publishing import Inspector, Status

# Recon nodes' states, then the script-execution module's option states (core's ALL_STATES).
SCRIPT_STATES = (
    "confirmed",
    "failed",
    "requested",
    "requesting",
    "waiting",
    "inactive",
    "accomplished",
    "active",
    "intended",
)
STEP_TEXT_HZ = 4.0
NO_TYPE = "(select)"
PLACE_HELP = (
    "Choose a type, then click the canvas. Link: click a gate port, then a node or slot. "
    "Shift adds to the selection; Escape cancels."
)
LEGEND_HELP = (
    "Fill = activation; ring = node type. Ports (gates below, slots above) appear when "
    "zoomed in. Click a node for its full name and value."
)
PALETTE = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6")


def step_text(st: Status, step: int) -> str:
    """The panel's step line: the step, and whether the editor runs the net, something else
    (``st.driver``, e.g. the world) steps it, or it is paused."""
    if st.running:
        run = f"running at {st.rate:g} steps/s"
    elif st.driver:
        run = f"stepped by {st.driver}"
    else:
        run = "paused"
    return f"**step {step}** · {run}"


class ClientUI(Canvas):
    """Canvas and panels of the editor for one connected browser."""

    def __init__(
        self,
        client: viser.ClientHandle,
        controller: Controller,
        container: Any = None,
        view: TabView | None = None,
    ) -> None:
        super().__init__(client, controller, view or TabView(client, "Node net", shown=True))
        self._step_text_at = 0.0
        self._status: Status | None = None
        self._insp = Inspector("none")
        self._plot_labels: tuple[str, ...] | None = None
        self._container = container
        # The scene goes out first (the controller draws it on connect); the panel's
        # widgets follow in build_gui, and the controller fills them once gui_ready is set.
        self.gui_ready = False

    def build_gui(self) -> None:
        """Create this browser's panel (about 90 widgets: most of a page's opening time)."""
        gui = self.client.gui
        if self._container is None:
            self._build(gui)
        else:
            with self._container:
                self._build(gui)
        self.gui_ready = True

    def _post(self, handler: Any, *args: Any, **kwargs: Any) -> None:
        self.ctl.post(self.cid, handler, *args, **kwargs)

    def _on_click(self, button: Any, handler: Any, *args: Any) -> Any:
        """Post ``handler(*args)`` when ``button`` is clicked; an argument that is an input
        widget is read at the click. The handler is looked up now, so a misspelled one fails
        while the panel is built, not when the user clicks."""

        def click(_e: Any) -> None:
            self._post(handler, *(_read(a) for a in args))

        button.on_click(click)
        return button

    def _on_change(self, widget: Any, handler: Any) -> Any:
        """Post ``handler(value)`` when the user changes ``widget`` (not when the server sets it)."""

        def changed(e: Any) -> None:
            if e.client is not None:
                self._post(handler, e.target.value)

        widget.on_update(changed)
        return widget

    # ================================================================== GUI
    def _build(self, gui: Any) -> None:
        ctl, click, change = self.ctl, self._on_click, self._on_change
        run, edits, mons, files = ctl.stepper, ctl.edits, ctl.monitors, ctl.files
        self.status_md = gui.add_markdown("…")
        self.crumbs = gui.add_button_group("Node space", ["root"])
        self.crumbs.on_click(lambda e: self._crumb(e.target.value))
        fit = gui.add_button("Fit", icon=viser.Icon.FOCUS_CENTERED, hint="Frame the node space")
        click(fit, ctl.publisher.fit)
        # Tabs keep the panel short enough for a 1366×768 screen: Run, Edit (Create) and
        # the Inspector below them are all in view without scrolling.
        tabs = gui.add_tab_group()
        with tabs.add_tab("Run", viser.Icon.PLAYER_PLAY):
            self.step_md = gui.add_markdown("step 0")
            click(gui.add_button("Step", icon=viser.Icon.PLAYER_TRACK_NEXT), run.step, 1)
            self.n_steps = gui.add_number("N steps", 10, min=1, step=1)
            click(gui.add_button("Step N"), run.step, self.n_steps)
            # Run and Pause share a row: only the one that applies is shown
            self.run_btn = gui.add_button("Run", icon=viser.Icon.PLAYER_PLAY, color="green")
            click(self.run_btn, run.run)
            self.pause_btn = click(gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE), run.pause)
            self.pause_btn.visible = False
            self.speed = gui.add_slider("Steps/s", min=1, max=100, step=1, initial_value=20)
            change(self.speed, run.set_rate)
            click(gui.add_button("Step back", icon=viser.Icon.PLAYER_TRACK_PREV), run.step_back, 1)
            click(gui.add_button("Reset", icon=viser.Icon.REFRESH), run.reset)
            with gui.add_folder("Run until", expand_by_default=False):
                self.cond_kind = gui.add_dropdown("Condition", CONDITION_KINDS)
                self.cond_monitor = gui.add_dropdown("Monitor", ("(none)",))
                self.cond_value = gui.add_text("Value", "0.5")
                self.cond_node = gui.add_text("Node uid", "")
                self.cond_state = gui.add_dropdown("State", SCRIPT_STATES)
                self.cond_step = gui.add_number("Stop at step", 100, min=0, step=1)
                gui.add_button("Set condition").on_click(lambda _: self._set_condition())
                self.cond_md = gui.add_markdown("condition: none")
            with gui.add_folder("DataSources", expand_by_default=False):
                # What sensors read when no world feeds the net (an agent's net gets the world's).
                self.ds_md = gui.add_markdown("this net reads no DataSources")
                self.ds_values = gui.add_text("DataSource values", "")
                click(gui.add_button("Set DataSources"), run.set_datasources, self.ds_values)
        with tabs.add_tab("Edit", viser.Icon.PENCIL):
            self.place = change(gui.add_dropdown("Create", (NO_TYPE,)), edits.set_place)
            self.place_md = gui.add_markdown(PLACE_HELP)
            self.recip = change(gui.add_checkbox("Reciprocal links", True), edits.set_reciprocal)
            delete = gui.add_button("Delete selected", icon=viser.Icon.TRASH, color="red")
            click(delete, edits.delete)
            self.undo_btn = click(gui.add_button("Undo", icon=viser.Icon.ARROW_BACK_UP), edits.undo)
            self.redo_btn = gui.add_button("Redo", icon=viser.Icon.ARROW_FORWARD_UP)
            click(self.redo_btn, edits.redo)
            layout = gui.add_button(
                "Layout", icon=viser.Icon.HIERARCHY, hint="Lay out the selection (or all)"
            )
            click(layout, edits.layout)
            click(gui.add_button("Up (leave node space)", icon=viser.Icon.ARROW_UP), edits.leave)
            with gui.add_folder("Activators", expand_by_default=False):
                self.act_md = gui.add_markdown("")
                self.act_gate = gui.add_dropdown("Gate type", ("gen",))
                self.act_value = gui.add_text("Activator", "1")
                click(
                    gui.add_button("Set activator"),
                    edits.set_activator,
                    self.act_gate,
                    self.act_value,
                )
        with tabs.add_tab("Monitors", viser.Icon.CHART_LINE):
            self.plot = gui.add_uplot(*_empty_plot(), title="monitors", aspect=1.6)
            self.mon_md = gui.add_markdown("no monitors")
            # Python monitors run code on the server: offered on loopback servers only.
            self.py_expr = gui.add_text("Python expression", "", visible=False)
            self.py_name = gui.add_text("Monitor name", "", visible=False)
            self.py_btn = gui.add_button("Add Python monitor", icon=viser.Icon.CODE, visible=False)
            click(self.py_btn, mons.add_custom, self.py_expr, self.py_name)
            self.mon_remove = gui.add_dropdown("Monitor", ("(none)",))
            gui.add_button("Remove monitor").on_click(lambda _: self._remove_monitor())
            click(gui.add_button("Export CSV", icon=viser.Icon.DOWNLOAD), mons.export_csv)
        with tabs.add_tab("Files", viser.Icon.FOLDER):
            self.f_open = gui.add_dropdown("Net", ("(none)",))
            click(gui.add_button("Open", icon=viser.Icon.FOLDER_OPEN), files.open, self.f_open)
            click(gui.add_button("New", icon=viser.Icon.FILE_PLUS), files.new)
            click(gui.add_button("Save", icon=viser.Icon.DEVICE_FLOPPY), files.save)
            self.f_saveas = gui.add_text("File name", "my_net")
            click(gui.add_button("Save as"), files.save_as, self.f_saveas)
        with tabs.add_tab("Legend", viser.Icon.INFO_CIRCLE):
            gui.add_markdown(LEGEND_HELP)
            self.legend = gui.add_image(_legend(), format="png")
        with gui.add_folder("Inspector"):
            self.insp_md = gui.add_markdown("Nothing selected")
            self.f_name = gui.add_text("Name", "")
            self.b_name = click(gui.add_button("Rename"), edits.rename, self.f_name)
            self.b_enter = gui.add_button("Enter node space", icon=viser.Icon.ARROW_DOWN)
            click(self.b_enter, edits.enter)
            self.f_params = gui.add_text("Parameters", "{}")
            self.b_params = click(
                gui.add_button("Apply parameters"), edits.set_params, self.f_params
            )
            self.f_gate = gui.add_dropdown("Gate", ("gen",))
            self.f_gate.on_update(lambda e: e.client is not None and self._fill_gate())
            # Gate parameters stay text: what was typed reaches the form, which names the
            # problem ("'abc' is not a number") instead of the field silently dropping it.
            self.f_theta = gui.add_text("θ (theta)", "0")
            self.f_min = gui.add_text("min", "-1")
            self.f_max = gui.add_text("max", "1")
            self.f_amp = gui.add_text("amp", "1")
            self.f_fact = gui.add_dropdown("Activation function", ACTIVATION_FUNCTIONS)
            self.b_gate = gui.add_button("Apply gate")
            self.b_gate.on_click(lambda _: self._post_gate())
            self.b_mgate = gui.add_button("Monitor gate", icon=viser.Icon.CHART_LINE)
            click(self.b_mgate, mons.add, "gate", self.f_gate)
            # A gate output by hand: switch a script's request source on, or start a spread.
            self.f_output = gui.add_text("Gate output", "1")
            self.b_output = click(
                gui.add_button("Set gate output"), run.set_output, self.f_gate, self.f_output
            )
            self.f_slot = gui.add_dropdown("Slot", ("gen",))
            self.b_mslot = gui.add_button("Monitor slot", icon=viser.Icon.CHART_LINE)
            click(self.b_mslot, mons.add, "slot", self.f_slot)
            self.f_weight = gui.add_text("Weight", "1")
            self.f_st = gui.add_text("st (x, y, z, t)", "0, 0, 0, 0")
            self.b_link = click(
                gui.add_button("Apply link"), edits.set_link, self.f_weight, self.f_st
            )
            self.b_mlink = gui.add_button("Monitor link", icon=viser.Icon.CHART_LINE)
            click(self.b_mlink, mons.add, "link")
        # Hotkeys are the browser's, whatever tab it shows: they act only on the Node net tab.
        for label, key, mod, handler in (
            ("Delete selected", "delete", None, edits.delete),
            ("Delete selected ", "backspace", None, edits.delete),
            ("Undo", "Z", "cmd/ctrl", edits.undo),
            ("Redo", "Y", "cmd/ctrl", edits.redo),
            ("Redo ", "Z", "cmd/ctrl+shift", edits.redo),
            ("Cancel link / create", "escape", None, edits.cancel),
            ("Save", "S", "cmd/ctrl", files.save),
        ):
            cmd = gui.add_command(label, hotkey=key, modifier=mod)
            cmd.on_trigger(lambda _e, h=handler: self.view.shown and self._post(h))

    def _crumb(self, label: str) -> None:
        st = self._status
        if st is None:
            return
        for uid, name in st.breadcrumb:
            if _crumb_label(uid, name) == label:
                self._post(self.ctl.edits.enter, uid)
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
        self._post(self.ctl.stepper.set_condition, **kw)

    def _remove_monitor(self) -> None:
        v = self.mon_remove.value
        if v and v[0].isdigit():
            self._post(self.ctl.monitors.remove, int(v.split(":")[0]))

    def _post_gate(self) -> None:
        self._post(
            self.ctl.edits.set_gate,
            self.f_gate.value,
            theta=self.f_theta.value,
            minimum=self.f_min.value,
            maximum=self.f_max.value,
            amp=self.f_amp.value,
            fact=self.f_fact.value,
        )

    def _fill_gate(self) -> None:
        gp = self._insp.gate_params.get(self.f_gate.value)
        if gp:
            self.f_theta.value = repr(gp["theta"])
            self.f_min.value = repr(gp["minimum"])
            self.f_max.value = repr(gp["maximum"])
            self.f_amp.value = repr(gp["amp"])
            self.f_fact.value = gp["fact"]

    def _show_step(self, step: int) -> None:
        """The step counter is GUI text: re-rendering the panel costs the browser more than
        the colours, so while running it follows at most STEP_TEXT_HZ."""
        st = self._status
        now = time.monotonic()
        moving = st is not None and (st.running or bool(st.driver))
        if st is None or (moving and now - self._step_text_at < 1 / STEP_TEXT_HZ):
            return
        self._step_text_at = now
        self.step_md.content = step_text(st, step)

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
        self.run_btn.visible = not st.running
        self.pause_btn.visible = st.running
        if old is None or old.types != st.types:
            self.place.options = (NO_TYPE, NODESPACE_TYPE, *st.types)
        if old is None or old.armed != st.armed:
            # Disarmed (a node was placed, or Escape): the dropdown goes back to "(select)",
            # so choosing the same type again is a change and re-arms Create.
            if not st.armed and self.place.value != NO_TYPE:
                self.place.value = NO_TYPE
            self.place_md.content = (
                f"Click empty canvas to place a **{st.armed}** (Escape cancels)."
                if st.armed
                else PLACE_HELP
            )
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
        if old is None or old.datasources != st.datasources:
            names = st.datasources
            self.ds_md.content = (
                "Sensors read: " + ", ".join(f"`{n}`" for n in names) + " (name=value, ...)"
                if names
                else "this net reads no DataSources"
            )
            self.ds_values.value = ", ".join(f"{n}=0" for n in names)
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
            self.f_output,
            self.b_output,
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
        """The plot of the current net's monitors (none: an empty plot with no legend)."""
        labels = tuple(s[0] for s in series)
        if not series:
            if self._plot_labels != labels:
                data, plot_series = _empty_plot()
                self.plot.series = plot_series
                self.plot.data = data
                self._plot_labels = labels
            return
        steps = sorted({s for _, ss, _ in series for s in ss})
        x = np.asarray(steps, float)
        ys = []
        for _, ss, vs in series:
            d = dict(zip(ss, vs, strict=True))
            ys.append(np.array([d.get(s, np.nan) for s in steps], float))
        if self._plot_labels != labels:
            self.plot.series = (
                viser.uplot.Series(label="step"),
                *(
                    viser.uplot.Series(label=lb, stroke=PALETTE[k % len(PALETTE)], width=2)
                    for k, lb in enumerate(labels)
                ),
            )
            self._plot_labels = labels
        self.plot.data = (x, *ys)

    def notify(self, title: str, body: str, color: str = "blue") -> None:
        self.client.add_notification(title, body, auto_close_seconds=5.0, color=color)  # type: ignore[arg-type]

    def download(self, filename: str, content: bytes) -> None:
        self.client.send_file_download(filename, content)


@functools.cache
def _legend() -> np.ndarray:
    """The legend picture (the same for every browser: drawn once)."""
    return legend_image()


def _crumb_label(uid: str, name: str) -> str:
    return name if name == uid else f"{name} ({uid})"


def _read(arg: Any) -> Any:
    """An input widget's value now (a widget is what has a value and an on_update), or
    ``arg`` itself."""
    return arg.value if hasattr(arg, "on_update") and hasattr(arg, "value") else arg


def _empty_plot() -> tuple[tuple[np.ndarray, np.ndarray], tuple[Any, ...]]:
    """Plot data and series for a net without monitors: one grey placeholder line."""
    series = (viser.uplot.Series(label="step"), viser.uplot.Series(label="—", stroke="gray"))
    return (np.zeros(1), np.zeros(1)), series
