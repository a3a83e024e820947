"""What the editor's controller sends each browser: layouts, colours, status, inspector, plots.

``Publisher.publish`` runs on the controller thread after every batch of requests (and while
running, when colours are due); it sends each client only what changed since its last update.
A client is framed (its camera fitted to the node space) when it first shows a node space,
after a net is opened or a node space entered or left, and when it asks (``fit``).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from core.nodenet import ROOT, NodenetError

from .session import script_states
from .view import SCRIPT_STATE_COLORS, Layout, activation_colors, build_layout

if TYPE_CHECKING:
    from .controller import ClientState, Controller

# While running, monitor plots are resent at most this often (each resend is all series).
PLOT_INTERVAL = 0.25


@dataclass
class Activity:
    """Colours for one layout after a step."""

    step: int
    node: np.ndarray
    gate: np.ndarray
    slot: np.ndarray
    script: dict[int, tuple[int, int, int]]  # node index -> state colour
    script_names: dict[int, str]
    values: np.ndarray = field(default_factory=lambda: np.zeros(0))  # node activations


@dataclass
class Status:
    step: int
    running: bool
    rate: float
    dirty: bool
    file: str
    net_name: str
    breadcrumb: list[tuple[str, str]]  # (uid, name) root first
    can_undo: bool
    can_redo: bool
    can_step_back: bool
    nets: list[str]
    types: list[str]
    gate_types: list[str]
    condition: str
    monitors: list[tuple[int, str]]
    activators: dict[str, float]
    link_source: str
    python_monitors: bool
    datasources: tuple[str, ...] = ()  # the names the net's sensors (and feedback) read
    armed: str = ""  # the type Create will place at the next click on empty canvas
    driver: str = ""  # who steps the net when the editor's runner does not (Session.driver)


@dataclass
class Inspector:
    """What the inspector shows for a client's selection."""

    kind: str  # "none" | "node" | "nodes" | "nodespace" | "link"
    title: str = ""
    uid: str = ""
    name: str = ""
    type: str = ""
    params: str = "{}"
    gates: list[str] = field(default_factory=list)
    slots: list[str] = field(default_factory=list)
    gate_params: dict[str, dict[str, Any]] = field(default_factory=dict)
    weight: float = 0.0
    st: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    link: tuple[str, str, str, str] | None = None
    details: str = ""


class ClientPort(Protocol):
    """What the controller needs from one browser's UI (implemented by app.editor.ui)."""

    def show_layout(self, lay: Layout) -> None: ...
    def frame(self, lay: Layout) -> None: ...
    def show_positions(self, lay: Layout, pos: np.ndarray) -> None: ...
    def show_activity(self, lay: Layout, act: Activity) -> None: ...
    def show_selection(
        self,
        lay: Layout,
        nodes: list[int],
        spaces: list[int],
        link: int | None,
        source: tuple[str, str] | None,
    ) -> None: ...
    def show_status(self, status: Status) -> None: ...
    def show_inspector(self, insp: Inspector) -> None: ...
    def show_monitors(self, series: list[tuple[str, list[int], list[float]]]) -> None: ...
    def notify(self, title: str, body: str, color: str = "blue") -> None: ...
    def download(self, filename: str, content: bytes) -> None: ...


class Publisher:
    """Layouts and colours per node space (cached), and what each client is shown."""

    def __init__(self, controller: Controller) -> None:
        self.c = controller
        self._layouts: dict[str, Layout] = {}
        self._activity: dict[str, Activity] = {}
        self._last_activity = 0.0
        self._last_plot = 0.0
        self.publish_interval = 1 / 30  # while running, colours go out at most this often
        self.published_step = -1  # step of the colours last handed to the ports
        self._ds_names: tuple[Any, int, tuple[str, ...]] = (None, -1, ())

    def forget(self) -> None:
        """Drop every cached layout and colour set (a new net, or node types changed)."""
        self._layouts.clear()
        self._activity.clear()

    def forget_colours(self) -> None:
        """Drop the cached colours (a value was set by hand without a step)."""
        self._activity.clear()
        for cs in self.c.clients.values():
            cs.shown_step = -1

    def colours_due_in(self) -> float:
        """Seconds until colours may go out again while running."""
        return max(0.0, self._last_activity + self.publish_interval - time.monotonic())

    # ------------------------------------------------------------------ requests
    def fit(self, cs: ClientState | None) -> None:
        """Frame the client's node space now (the *Fit* button, the world's "open net")."""
        if cs is None:
            return
        lay = self.layout(cs.nodespace)
        cs.port.frame(lay)
        cs.framed = lay.nodespace

    def redraw(self, cs: ClientState | None) -> None:
        """Draw the client's node space again (its zoom changed the level of detail)."""
        if cs is None or cs.layout is None or cs.drag is not None:
            return
        lay = self.layout(cs.nodespace)
        if lay is cs.layout:
            cs.port.show_positions(lay, lay.pos)

    # ------------------------------------------------------------------ caches
    def layout(self, ns: str) -> Layout:
        net = self.c.net
        lay = self._layouts.get(ns)
        if lay is None or lay.version != net.version:
            r = lay.r if lay is not None and lay.uids else None  # keep node size while editing
            lay = build_layout(net, ns, r)
            self._layouts[ns] = lay
            self._activity.pop(ns, None)
        return lay

    def colours(self, lay: Layout) -> Activity:
        net = self.c.net
        act = self._activity.get(lay.nodespace)
        if act is not None and act.step == net.step_count:
            return act
        with net.lock:  # one consistent step: the runner steps under this lock
            step = net.step_count
            a, g, s = net.read_values(lay.rows)
            states = script_states(net)
        script: dict[int, tuple[int, int, int]] = {}
        names: dict[int, str] = {}
        if states:
            ix = lay.index
            for uid, st in states.items():
                k = ix.get(uid)
                if k is not None:
                    script[k] = SCRIPT_STATE_COLORS.get(st, (200, 200, 200))
                    names[k] = st
        act = Activity(
            step, activation_colors(a), activation_colors(g), activation_colors(s), script, names, a
        )
        self._activity[lay.nodespace] = act
        return act

    # ------------------------------------------------------------------ publishing
    def publish(self, force_activity: bool = False) -> None:
        """Send each client what changed since it was last updated."""
        c = self.c
        net, runner = c.net, c.runner
        now = time.monotonic()
        running = runner.running
        activity_due = (
            force_activity or not running or now - self._last_activity >= self.publish_interval
        )
        if activity_due:
            c.stepped.clear()  # before reading: a step after this wakes the loop again
        step = net.step_count
        status_base = self._status_base()
        monitor_series: list[tuple[str, list[int], list[float]]] | None = None
        plot_due = not running or now - self._last_plot >= PLOT_INTERVAL
        plotted = False
        for cs in list(c.clients.values()):
            if not net.has_nodespace(cs.nodespace):
                cs.nodespace = ROOT
            lay = self.layout(cs.nodespace)
            fresh = cs.layout is not lay
            if fresh:
                self._show_layout(cs, lay)
            if cs.shown_step != step and (activity_due or fresh):
                act = self.colours(lay)
                cs.port.show_activity(lay, act)
                cs.shown_step = act.step
                self._last_activity = now
                self.published_step = act.step
            sel = (tuple(cs.selection), tuple(cs.ns_selection), cs.link, cs.link_source)
            if sel != cs.shown_sel:
                ix = lay.index
                cs.port.show_selection(
                    lay,
                    [ix[u] for u in cs.selection if u in ix],
                    [lay.ns_uids.index(u) for u in cs.ns_selection if u in lay.ns_uids],
                    lay.link_ids.index(cs.link) if cs.link in lay.link_ids else None,
                    cs.link_source,
                )
                cs.shown_sel = sel
                cs.shown_insp = None
            if not getattr(cs.port, "gui_ready", True):
                continue  # its panel is still being built: scene only for now
            status = self._status(cs, status_base)
            if status != cs.shown_status:
                cs.port.show_status(status)
                cs.shown_status = status
            if cs.shown_insp is None or fresh or not running:
                insp = self._inspector(cs)
                if insp != cs.shown_insp:
                    cs.port.show_inspector(insp)
                    cs.shown_insp = insp
            mon_key = (step, tuple(m.id for m in runner.monitors))
            if mon_key != cs.shown_monitors and (plot_due or fresh):
                plotted = True
                if monitor_series is None:
                    monitor_series = self._monitor_series()
                cs.port.show_monitors(monitor_series)
                cs.shown_monitors = mon_key
        if plotted:
            self._last_plot = now

    def _show_layout(self, cs: ClientState, lay: Layout) -> None:
        """A new layout for this client: its selection trimmed, drawn, framed if it is a
        node space the client was not looking at."""
        cs.layout = lay
        live = set(lay.uids)
        cs.selection = [u for u in cs.selection if u in live]
        cs.ns_selection = [u for u in cs.ns_selection if u in lay.ns_uids]
        if cs.link is not None and cs.link not in lay.link_ids:
            cs.link = None
        if cs.framed != lay.nodespace:  # framed first: the zoom decides what is drawn
            cs.port.frame(lay)
            cs.framed = lay.nodespace
        cs.port.show_layout(lay)
        cs.shown_step = -1
        cs.shown_sel = None
        d = cs.drag
        if d is not None and "pos" in d and len(d["pos"]) == len(lay.pos):
            moved = d["ns_idx"] and len(d["ns_pos"]) == len(lay.ns_pos)
            cs.port.show_positions(lay.with_spaces(d["ns_pos"]) if moved else lay, d["pos"])

    def _monitor_series(self) -> list[tuple[str, list[int], list[float]]]:
        runner = self.c.runner
        with runner.lock:  # the runner appends to the series under this lock
            return [(m.name, m.steps[-500:], m.values[-500:]) for m in runner.monitors]

    def _status_base(self) -> dict[str, Any]:
        c = self.c
        net, h, s = c.net, c.runner.history, c.session
        nets = sorted(p.name for p in c.nets_dir.glob("*.json")) if c.nets_dir.is_dir() else []
        return dict(
            step=net.step_count,
            running=c.runner.running,
            rate=c.rate,
            dirty=c.dirty,
            file=str(s.path.name) if s.path else "(unsaved)",
            net_name=net.name,
            can_undo=h.can_undo,
            can_redo=h.can_redo,
            can_step_back=c.runner.can_step_back > 0,
            nets=nets,
            types=sorted(net.types),
            gate_types=list(net.gate_types),
            condition=self._condition_text(),
            monitors=[(m.id, m.name) for m in c.runner.monitors],
            python_monitors=c.allow_python,
            datasources=self._datasource_names(),
            driver=s.driver,
        )

    def _datasource_names(self) -> tuple[str, ...]:
        """The net's DataSource names, looked up again only after an edit."""
        net = self.c.net
        held, version, names = self._ds_names
        if held is not net or version != net.version:
            names = tuple(net.datasource_names())
            self._ds_names = (net, net.version, names)
        return names

    def _status(self, cs: ClientState, base: dict[str, Any]) -> Status:
        net = self.c.net
        crumbs = [(u, net.nodespace(u).name) for u in net.nodespace_path(cs.nodespace)]
        src = f"{cs.link_source[0]}.{cs.link_source[1]}" if cs.link_source else ""
        return Status(
            breadcrumb=crumbs,
            activators=net.activators(cs.nodespace),
            link_source=src,
            armed=cs.place_type or "",
            **base,
        )

    def _condition_text(self) -> str:
        c = self.c.condition
        if c.kind == "none":
            return "none"
        if c.kind.startswith("monitor"):
            try:
                name = self.c.runner.monitors.get(c.monitor or -1).name
            except NodenetError:
                name = str(c.monitor)
            return f"{name} {c.kind.removeprefix('monitor ')} {c.value:g}"
        if c.kind == "at step":
            return f"at step {c.step}"
        return f"{c.node} is {c.state}"

    def _inspector(self, cs: ClientState) -> Inspector:
        net = self.c.net
        if cs.link is not None and not cs.selection:
            li = net.link_info(cs.link)
            return Inspector(
                "link",
                title=f"Link {li.source}.{li.gate} → {li.target}.{li.slot}",
                weight=li.weight,
                st=li.st,
                link=(li.source, li.gate, li.target, li.slot),
            )
        if len(cs.selection) == 1 and not cs.ns_selection:
            u = cs.selection[0]
            info = net.node(u)
            t = net.types[info.type]
            state = script_states(net).get(u)
            details = f"uid `{u}` · type `{info.type}`"
            if state:
                details += f" · script state **{state}**"
            return Inspector(
                "node",
                title=f"{info.name}",
                uid=u,
                name=info.name,
                type=info.type,
                params=json.dumps(info.params),
                gates=list(t.gates),
                slots=list(t.slots),
                gate_params={g: net.gate_params(u, g) for g in t.gates},
                details=details,
            )
        if len(cs.ns_selection) == 1 and not cs.selection:
            u = cs.ns_selection[0]
            info = net.nodespace(u)
            return Inspector("nodespace", title=f"Node space {info.name}", uid=u, name=info.name)
        if cs.selection or cs.ns_selection:
            n = len(cs.selection) + len(cs.ns_selection)
            return Inspector("nodes", title=f"{n} selected")
        return Inspector("none", title="Nothing selected")
