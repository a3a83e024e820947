"""The single controller: one thread applies every edit, in order, and publishes what changed.

viser runs callbacks concurrently in a thread pool, so UI callbacks only ``post`` requests
here. The net itself belongs to core: a ``core.nodenet.runtime.Runner`` steps it (``run``
steps in the runner's own thread, so stepping speed does not depend on drawing), records
its monitors, keeps step-back snapshots and stop conditions, and applies every edit as a
``core.nodenet.commands`` command (undo/redo is core's model-level history). The
controller keeps per-client view state (node space, selection, pending link) and pushes
changes to each client's ``ClientPort``. It does not import viser, so tests drive it with
a fake port.
"""

from __future__ import annotations

import json
import threading
import time
import traceback
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from app.dispatch import RequestQueue
from core.nodenet import RECIPROCAL, ROOT, Nodenet, NodenetError
from core.nodenet import commands as cmd
from core.nodenet.persist import MonitorModel, save_net
from core.nodenet.runtime import AtStep, MonitorCrosses, NodeInState, Runner

from .forms import (
    ConditionForm,
    ExpressionForm,
    FileNameForm,
    FormError,
    GateParamsForm,
    LinkForm,
    NameForm,
    RateForm,
    StepsForm,
    parse_params,
    validate,
)
from .session import Session, activations, open_session, script_state_of, script_states
from .view import (
    SCRIPT_STATE_COLORS,
    Layout,
    activation_colors,
    build_layout,
    hit_test,
    in_rect,
    project,
)

NODESPACE_TYPE = "node space"
REFUSED = (FormError, NodenetError)
# Step N runs in the runner's thread beyond this many steps, so the editor stays responsive.
SYNC_STEPS = 500
STEP_BACK_HISTORY = 200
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


@dataclass
class ClientState:
    id: int
    port: ClientPort
    nodespace: str = ROOT
    selection: list[str] = field(default_factory=list)
    ns_selection: list[str] = field(default_factory=list)
    link: int | None = None
    link_source: tuple[str, str] | None = None
    place_type: str | None = None
    reciprocal: bool = True
    drag: dict[str, Any] | None = None
    layout: Layout | None = None
    shown_step: int = -1
    shown_sel: Any = None
    shown_status: Status | None = None
    shown_insp: Inspector | None = None
    shown_monitors: Any = None


class Controller(RequestQueue):
    """Applies requests from all clients one at a time; the runner steps the net."""

    thread_name = "editor-controller"
    refused = REFUSED

    def __init__(
        self,
        session: Session,
        nets_dir: Path,
        make_net: Callable[[], Nodenet] | None = None,
        setup_net: Callable[[Nodenet], None] | None = None,
        session_hook: Callable[[Session], None] | None = None,
        allow_python: bool = False,
    ) -> None:
        self._session_hook = session_hook
        self.nets_dir = Path(nets_dir)
        self._make_net = make_net or Nodenet
        self._setup_net = setup_net
        self.clients: dict[int, ClientState] = {}
        self.rate = 20.0
        self.condition: ConditionForm = ConditionForm(kind="none")
        self._init_queue()
        self._layouts: dict[str, Layout] = {}
        self._activity: dict[str, Activity] = {}
        self._last_activity = 0.0
        self._last_plot = 0.0
        self.publish_interval = 1 / 30  # while running, colours go out at most this often
        # Called with the step number after every step, in the runner's thread (benchmark).
        self.step_hooks: list[Callable[[int], None]] = []
        self.published_step = -1  # step of the colours last handed to the ports
        self._stepped = threading.Event()  # steps happened that are not published yet
        self._watching_run = False  # a run is going on whose end must be reported
        self._kept_monitors: list[MonitorModel] = []  # from the file, not evaluated here
        self._saved_rev = 0
        if session_hook is not None:
            session_hook(session)  # environment driver and native types, before installing
        self.runner = Runner(session.net, history=STEP_BACK_HISTORY, allow_python=allow_python)
        self.runner.add_step_hook(self._after_step)
        self.session = session
        self._install(session)

    @property
    def net(self) -> Nodenet:
        return self.runner.net

    @property
    def allow_python(self) -> bool:
        return self.runner.monitors.allow_python

    @property
    def running(self) -> bool:
        return self.runner.running

    @property
    def dirty(self) -> bool:
        return self.runner.history.revision != self._saved_rev

    def set_allow_python(self, allow: bool) -> None:
        """Enable custom (Python) monitors or not; call before the controller starts.

        The runner is rebuilt with the flag (core fixes it at construction) and the file's
        monitors are installed again, so custom monitors refused before now load.
        """
        if allow == self.allow_python:
            return
        self.runner.pause()
        self.runner = Runner(self.net, history=STEP_BACK_HISTORY, allow_python=allow)
        self.runner.add_step_hook(self._after_step)
        self._install(self.session)

    # ------------------------------------------------------------------ threading
    def stop(self) -> None:
        self.runner.pause()
        super().stop()

    def _after_step(self, net: Nodenet) -> None:
        """Runner step hook (runner thread, net lock held): environment, then wake publishing."""
        drive = self.session.before_step
        if drive is not None:
            drive(net)  # writes the DataSources the next step reads
        for hook in self.step_hooks:
            hook(net.step_count)
        if not self._stepped.is_set():
            self._stepped.set()
            self.wake()

    def _loop(self) -> None:
        try:
            self._layout(ROOT)  # ready before the first browser connects
        except Exception:  # noqa: BLE001 - drawing must not keep the controller from starting
            traceback.print_exc()
        while not self._stop.is_set():
            timeout = 0.5
            if self._stepped.is_set():  # colours are waiting: come back when they are due
                due = self._last_activity + self.publish_interval
                timeout = max(0.0, due - time.monotonic())
            self._drain(timeout)
            self._check_run_end()
            self.publish()

    def _check_run_end(self) -> None:
        """Tell everyone why a background run ended by itself (condition met, error)."""
        if not self._watching_run or self.runner.running:
            return
        self._watching_run = False
        self._report_stop()

    def _report_stop(self) -> None:
        reason = self.runner.stop_reason
        if not reason or reason.startswith("ran "):
            return
        err = reason.startswith("error")
        for cs in self.clients.values():
            cs.port.notify(
                "Run stopped" if err else "Condition met",
                f"{reason} (step {self.net.step_count})",
                "red" if err else "green",
            )

    # ------------------------------------------------------------------ publishing
    def _layout(self, ns: str) -> Layout:
        net = self.net
        lay = self._layouts.get(ns)
        if lay is None or lay.version != net.version:
            r = lay.r if lay is not None and lay.uids else None  # keep node size while editing
            lay = build_layout(net, ns, r)
            self._layouts[ns] = lay
            self._activity.pop(ns, None)
        return lay

    def _colours(self, lay: Layout) -> Activity:
        net = self.net
        act = self._activity.get(lay.nodespace)
        if act is not None and act.step == net.step_count:
            return act
        with net.lock:  # one consistent step: the runner steps under this lock
            step = net.step_count
            a, g, s = activations(net, lay.uids)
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
            step, activation_colors(a), activation_colors(g), activation_colors(s), script, names
        )
        self._activity[lay.nodespace] = act
        return act

    def publish(self, force_activity: bool = False) -> None:
        """Send each client what changed since it was last updated."""
        net = self.net
        now = time.monotonic()
        running = self.runner.running
        activity_due = (
            force_activity or not running or now - self._last_activity >= self.publish_interval
        )
        if activity_due:
            self._stepped.clear()  # before reading: a step after this wakes the loop again
        step = net.step_count
        status_base = self._status_base()
        monitor_series: list[tuple[str, list[int], list[float]]] | None = None
        plot_due = not running or now - self._last_plot >= PLOT_INTERVAL
        plotted = False
        for cs in list(self.clients.values()):
            if not net.has_nodespace(cs.nodespace):
                cs.nodespace = ROOT
            lay = self._layout(cs.nodespace)
            fresh = cs.layout is not lay
            if fresh:
                cs.layout = lay
                live = set(lay.uids)
                cs.selection = [u for u in cs.selection if u in live]
                cs.ns_selection = [u for u in cs.ns_selection if u in lay.ns_uids]
                if cs.link is not None and cs.link not in lay.link_ids:
                    cs.link = None
                cs.port.show_layout(lay)
                cs.shown_step = -1
                cs.shown_sel = None
                d = cs.drag
                if d is not None and "pos" in d and len(d["pos"]) == len(lay.pos):
                    moved = d["ns_idx"] and len(d["ns_pos"]) == len(lay.ns_pos)
                    cs.port.show_positions(lay.with_spaces(d["ns_pos"]) if moved else lay, d["pos"])
            if cs.shown_step != step and (activity_due or fresh):
                act = self._colours(lay)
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
            mon_key = (step, tuple(m.id for m in self.runner.monitors))
            if mon_key != cs.shown_monitors and (plot_due or fresh):
                plotted = True
                if monitor_series is None:
                    monitor_series = self._monitor_series()
                cs.port.show_monitors(monitor_series)
                cs.shown_monitors = mon_key
        if plotted:
            self._last_plot = now

    def _monitor_series(self) -> list[tuple[str, list[int], list[float]]]:
        with self.runner.lock:  # the runner appends to the series under this lock
            return [(m.name, m.steps[-500:], m.values[-500:]) for m in self.runner.monitors]

    def _status_base(self) -> dict[str, Any]:
        net, h = self.net, self.runner.history
        s = self.session
        nets = (
            sorted(p.name for p in self.nets_dir.glob("*.json")) if self.nets_dir.is_dir() else []
        )
        return dict(
            step=net.step_count,
            running=self.runner.running,
            rate=self.rate,
            dirty=self.dirty,
            file=str(s.path.name) if s.path else "(unsaved)",
            net_name=net.name,
            can_undo=h.can_undo,
            can_redo=h.can_redo,
            can_step_back=self.runner.can_step_back > 0,
            nets=nets,
            types=sorted(net.types),
            gate_types=list(net.gate_types),
            condition=self._condition_text(),
            monitors=[(m.id, m.name) for m in self.runner.monitors],
            python_monitors=self.allow_python,
        )

    def _status(self, cs: ClientState, base: dict[str, Any]) -> Status:
        net = self.net
        crumbs = [(u, net.nodespace(u).name) for u in net.nodespace_path(cs.nodespace)]
        src = f"{cs.link_source[0]}.{cs.link_source[1]}" if cs.link_source else ""
        return Status(
            breadcrumb=crumbs,
            activators=net.activators(cs.nodespace),
            link_source=src,
            **base,
        )

    def _condition_text(self) -> str:
        c = self.condition
        if c.kind == "none":
            return "none"
        if c.kind.startswith("monitor"):
            try:
                name = self.runner.monitors.get(c.monitor or -1).name
            except NodenetError:
                name = str(c.monitor)
            return f"{name} {c.kind.removeprefix('monitor ')} {c.value:g}"
        if c.kind == "at step":
            return f"at step {c.step}"
        return f"{c.node} is {c.state}"

    def _inspector(self, cs: ClientState) -> Inspector:
        net = self.net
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
                params=json.dumps(info.parameters),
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

    def do_call_kw(self, cs: ClientState | None, fn: Callable[[ClientState | None], Any]) -> Any:
        """Run a bound request that takes keyword arguments (built by the UI)."""
        return fn(cs)

    # ------------------------------------------------------------------ clients
    def do_connect(self, _cs: ClientState | None, client_id: int, port: ClientPort) -> None:
        self.clients[client_id] = ClientState(client_id, port)

    def do_disconnect(self, cs: ClientState | None) -> None:
        if cs is not None:
            self.clients.pop(cs.id, None)

    # ------------------------------------------------------------------ stepping (core Runner)
    def _prime(self) -> None:
        """Let the environment write the DataSources the next step reads."""
        drive = self.session.before_step
        if drive is not None:
            with self.runner.lock:
                drive(self.net)

    def do_step(self, cs: ClientState | None, n: Any = 1) -> int:
        steps = validate(StepsForm, n=n).n
        self.runner.pause()
        self._watching_run = False
        if steps > SYNC_STEPS:  # long: let the runner do it in its thread, as fast as it can
            self.runner.run(None, max_steps=steps)
            self._watching_run = True
            return 0
        done = self.runner.step(steps)
        self._report_stop()
        return done

    def do_run(self, cs: ClientState | None, rate: Any = None) -> None:
        if rate is not None:
            self.rate = validate(RateForm, rate=rate).rate
        self.runner.run(self.rate)
        self._watching_run = True

    def do_pause(self, cs: ClientState | None) -> None:
        self._watching_run = False
        self.runner.pause()

    def do_set_rate(self, cs: ClientState | None, rate: Any) -> None:
        self.rate = validate(RateForm, rate=rate).rate
        if self.runner.running and self.runner.rate is not None:
            self.runner.run(self.rate)  # a running runner only takes the new rate

    def do_step_back(self, cs: ClientState | None, n: Any = 1) -> int:
        steps = validate(StepsForm, n=n).n
        self.do_pause(cs)
        done = self.runner.step_back(steps)
        if not done:
            raise FormError("no earlier step is stored")
        self._prime()
        return done

    def do_reset(self, cs: ClientState | None) -> None:
        self.do_pause(cs)
        with self.runner.lock:
            self.net.reset()
            self.runner.monitors.clear_values()
            # Step back after a reset must not return to the steps before it.
            self.runner.clear_step_history()
        self._prime()

    def do_set_condition(self, cs: ClientState | None, **kw: Any) -> None:
        cond = validate(ConditionForm, **kw)
        r = self.runner
        if cond.kind.startswith("monitor"):
            try:
                r.monitors.get(cond.monitor or -1)
            except NodenetError:
                raise FormError(f"unknown monitor {cond.monitor}") from None
        if cond.kind == "node in state" and not self.net.has_node(cond.node or ""):
            raise FormError(f"unknown node {cond.node!r}")
        new: Any = None
        if cond.kind.startswith("monitor"):
            assert cond.monitor is not None and cond.value is not None
            new = MonitorCrosses(cond.monitor, cond.value, cond.direction)
        elif cond.kind == "node in state":
            assert cond.node is not None and cond.state is not None
            new = NodeInState(cond.node, cond.state, script_state_of)
        elif cond.kind == "at step":
            assert cond.step is not None
            new = AtStep(cond.step)
        with r.lock:  # the runner checks conditions under this lock
            r.clear_conditions()
            if new is not None:
                r.add_condition(new)
        self.condition = cond

    # ------------------------------------------------------------------ editing (core commands)
    def _edit(self, command: cmd.Command) -> Any:
        """Apply one core command through the runner: one undo step, shared by every client."""
        return self.runner.edit(command)

    def do_set_place(self, cs: ClientState, type_name: str | None) -> None:
        if type_name in (None, "", "(select)"):
            cs.place_type = None
            return
        if type_name != NODESPACE_TYPE and type_name not in self.net.types:
            raise FormError(f"unknown node type {type_name!r}")
        cs.place_type = type_name
        cs.link_source = None

    def do_set_reciprocal(self, cs: ClientState, on: bool) -> None:
        cs.reciprocal = bool(on)

    def do_create(
        self, cs: ClientState, type_name: str, x: float, y: float, name: str | None = None
    ) -> str:
        pos = (float(x), float(y))
        if type_name == NODESPACE_TYPE:
            uid = self._edit(cmd.CreateNodespace(cs.nodespace, name, pos))
            cs.selection, cs.ns_selection = [], [uid]
        else:
            uid = self._edit(cmd.CreateNode(type_name, cs.nodespace, name, pos))
            cs.selection, cs.ns_selection = [uid], []
        cs.link = None
        return uid

    def do_click(self, cs: ClientState, x: float, y: float, modifier: str | None = None) -> str:
        """A click on the canvas at world (x, y); returns what was hit (for tests)."""
        lay = self._layout(cs.nodespace)
        hit = hit_test(lay, (x, y))
        add = modifier == "shift"
        if cs.place_type is not None and hit.kind == "none":
            t = cs.place_type
            cs.place_type = None  # one node per choice: a stray click creates nothing
            self.do_create(cs, t, x, y)
            return "create"
        if hit.kind == "gate" and not add:
            assert hit.uid is not None and hit.port is not None
            cs.link_source = (hit.uid, hit.port)
            cs.selection, cs.ns_selection, cs.link = [hit.uid], [], None
            return "gate"
        if cs.link_source is not None and hit.kind in ("node", "slot"):
            assert hit.uid is not None
            self._link_to(cs, hit.uid, hit.port)
            return "link"
        if hit.kind in ("node", "gate", "slot"):
            assert hit.uid is not None
            self._select(cs, hit.uid, add, space=False)
        elif hit.kind == "portal":  # a placeholder for the node space a link leads to
            assert hit.uid is not None
            self.do_enter(cs, hit.uid)
        elif hit.kind == "nodespace":
            assert hit.uid is not None
            self._select(cs, hit.uid, add, space=True)
        elif hit.kind == "link":
            cs.selection, cs.ns_selection, cs.link = [], [], hit.link
        elif not add:
            cs.selection, cs.ns_selection, cs.link = [], [], None
            cs.link_source = None
        return hit.kind

    def _select(self, cs: ClientState, uid: str, add: bool, space: bool) -> None:
        lst = cs.ns_selection if space else cs.selection
        if add:
            if uid in lst:
                lst.remove(uid)
            else:
                lst.append(uid)
        else:
            cs.selection, cs.ns_selection = ([], [uid]) if space else ([uid], [])
        cs.link = None

    def _link_to(self, cs: ClientState, target: str, slot: str | None) -> None:
        net = self.net
        assert cs.link_source is not None
        src, gate = cs.link_source
        t = net.node_type(target)
        if slot is None:
            if not t.slots:
                raise FormError(f"{target} ({t.name}) has no slots to link to")
            slot = "gen" if "gen" in t.slots else t.slots[0]
        back = RECIPROCAL.get(gate)
        pair = cs.reciprocal and back is not None
        if pair and (back not in t.gates or "gen" not in net.node_type(src).slots):
            raise FormError(
                f"cannot create the reciprocal {back} link: {target} has no {back} gate"
            )
        self._edit(cmd.create_link(src, gate, target, slot, 1.0, reciprocal=pair))
        cs.link_source = None

    def do_link(
        self,
        cs: ClientState | None,
        src: str,
        gate: str,
        dst: str,
        slot: str,
        weight: Any = 1.0,
        reciprocal: bool = False,
    ) -> None:
        w = validate(LinkForm, weight=weight, st=(0, 0, 0, 0)).weight
        pair = bool(reciprocal) and gate in RECIPROCAL
        self._edit(cmd.create_link(src, gate, dst, slot, w, reciprocal=pair))

    def do_cancel(self, cs: ClientState) -> None:
        cs.link_source = None
        cs.place_type = None

    def do_rect_select(
        self,
        cs: ClientState,
        camera: dict[str, Any],
        lo: tuple[float, float],
        hi: tuple[float, float],
        add: bool = False,
    ) -> int:
        lay = self._layout(cs.nodespace)
        args = (camera["wxyz"], camera["position"], camera["fov"], camera["aspect"])
        nodes = [lay.uids[i] for i in np.nonzero(in_rect(project(lay.pos, *args), lo, hi))[0]]
        spaces = [
            lay.ns_uids[i] for i in np.nonzero(in_rect(project(lay.ns_pos, *args), lo, hi))[0]
        ]
        if add:
            cs.selection += [u for u in nodes if u not in cs.selection]
            cs.ns_selection += [u for u in spaces if u not in cs.ns_selection]
        else:
            cs.selection, cs.ns_selection = nodes, spaces
        cs.link = None
        return len(nodes) + len(spaces)

    def do_select(self, cs: ClientState, uids: list[str], spaces: list[str] | None = None) -> None:
        net = self.net
        for u in uids:
            if not net.has_node(u):
                raise FormError(f"unknown node {u!r}")
        cs.selection, cs.ns_selection, cs.link = list(uids), list(spaces or []), None

    def do_select_link(self, cs: ClientState, lid: int) -> None:
        self.net.link_info(lid)
        cs.selection, cs.ns_selection, cs.link = [], [], lid

    def do_drag(
        self,
        cs: ClientState,
        phase: str,
        uid: str | None,
        x: float,
        y: float,
        kind: str = "node",
    ) -> None:
        """Drag the grabbed node or node space (``kind``) and the rest of the selection
        (nodes and node spaces) with it; one undo step at the end."""
        lay = self._layout(cs.nodespace)
        if phase == "start":
            grabbed = lay.ns_uids if kind == "nodespace" else lay.uids
            if uid is None or uid not in grabbed:
                cs.drag = None
                return
            if kind == "nodespace" and uid not in cs.ns_selection:
                cs.selection, cs.ns_selection, cs.link = [], [uid], None
            elif kind != "nodespace" and uid not in cs.selection:
                cs.selection, cs.ns_selection, cs.link = [uid], [], None
            ix = lay.index
            cs.drag = {
                "grab": np.array([x, y]),
                "idx": [ix[u] for u in cs.selection if u in ix],
                "ns_idx": [lay.ns_uids.index(u) for u in cs.ns_selection if u in lay.ns_uids],
                "pos": lay.pos.copy(),
                "ns_pos": lay.ns_pos.copy(),
            }
            return
        if cs.drag is None:
            return
        d = cs.drag
        delta = np.array([x, y]) - d["grab"]
        pos, ns_pos = lay.pos.copy(), lay.ns_pos.copy()
        pos[d["idx"]] += delta
        ns_pos[d["ns_idx"]] += delta
        d["pos"], d["ns_pos"] = pos, ns_pos
        if phase == "update":
            cs.port.show_positions(lay.with_spaces(ns_pos) if d["ns_idx"] else lay, pos)
            return
        cs.drag = None  # phase "end"
        if not np.any(delta) or not (d["idx"] or d["ns_idx"]):
            cs.port.show_positions(lay, lay.pos)
            return
        parts: list[cmd.Command] = []
        if d["idx"]:
            parts.append(
                cmd.MoveNodes(
                    [lay.uids[i] for i in d["idx"]],
                    [(float(pos[i, 0]), float(pos[i, 1])) for i in d["idx"]],
                )
            )
        if d["ns_idx"]:
            parts.append(
                cmd.MoveNodespaces(
                    [lay.ns_uids[i] for i in d["ns_idx"]],
                    [(float(ns_pos[i, 0]), float(ns_pos[i, 1])) for i in d["ns_idx"]],
                )
            )
        self._edit(parts[0] if len(parts) == 1 else cmd.Batch(parts, label="move"))

    def do_move(
        self, cs: ClientState | None, uids: list[str], positions: list[tuple[float, float]]
    ) -> None:
        new = [(float(p[0]), float(p[1])) for p in positions]
        self._edit(cmd.MoveNodes(list(uids), new))

    def do_delete(self, cs: ClientState) -> int:
        parts: list[cmd.Command] = []
        if cs.link is not None and not cs.selection and not cs.ns_selection:
            parts.append(cmd.DeleteLinks([cs.link]))
        if cs.selection:
            parts.append(cmd.DeleteNodes(list(cs.selection)))
        # selected spaces are children of the client's space, so they never hold selected nodes
        parts.extend(cmd.DeleteNodespace(u) for u in cs.ns_selection)
        if not parts:
            raise FormError("nothing selected to delete")
        n = len(cs.selection) + len(cs.ns_selection) + (1 if cs.link is not None else 0)
        self._edit(parts[0] if len(parts) == 1 else cmd.Batch(parts, label="delete"))
        cs.selection, cs.ns_selection, cs.link = [], [], None
        return n

    def do_undo(self, cs: ClientState | None) -> str:
        label = self.runner.undo()
        if label is None:
            raise FormError("nothing to undo")
        if cs is not None:
            cs.port.notify("Undone", label, "gray")
        return label

    def do_redo(self, cs: ClientState | None) -> str:
        label = self.runner.redo()
        if label is None:
            raise FormError("nothing to redo")
        if cs is not None:
            cs.port.notify("Redone", label, "gray")
        return label

    def _one_node(self, cs: ClientState) -> str:
        if len(cs.selection) != 1:
            raise FormError("select exactly one node")
        return cs.selection[0]

    def do_rename(self, cs: ClientState, name: Any) -> None:
        checked = validate(NameForm, name=name).name
        if len(cs.ns_selection) == 1 and not cs.selection:
            self._edit(cmd.RenameNodespace(cs.ns_selection[0], checked))
        else:
            self._edit(cmd.RenameNode(self._one_node(cs), checked))

    def do_set_params(self, cs: ClientState, text: str) -> None:
        uid = self._one_node(cs)
        t = self.net.node_type(uid)
        params = parse_params(text, dict(t.parameters))
        if params:
            self._edit(cmd.SetParams(uid, params))

    def do_set_gate(self, cs: ClientState, gate: str, **values: Any) -> None:
        uid = self._one_node(cs)
        if gate not in self.net.node_type(uid).gates:
            raise FormError(f"{uid} has no gate {gate!r}")
        form = validate(GateParamsForm, **values)
        self._edit(cmd.SetGateParams(uid, gate, form.model_dump()))

    def do_set_link(self, cs: ClientState, weight: Any, st: Any) -> None:
        if cs.link is None:
            raise FormError("select a link first")
        form = validate(LinkForm, weight=weight, st=st)
        li = self.net.link_info(cs.link)
        self._edit(
            cmd.Batch(
                [cmd.SetLinkWeight(cs.link, form.weight), cmd.SetLinkSt(cs.link, form.st)],
                label="set link",
            )
        )
        cs.link = self.net.find_link(li.source, li.gate, li.target, li.slot)

    def do_set_activator(self, cs: ClientState, gate_type: str, value: Any) -> None:
        if gate_type not in self.net.gate_types:
            raise FormError(f"unknown gate type {gate_type!r}")
        v = validate(LinkForm, weight=value, st=(0, 0, 0, 0)).weight
        self._edit(cmd.SetActivator(cs.nodespace, gate_type, v))

    # ------------------------------------------------------------------ node spaces
    def do_enter(self, cs: ClientState, uid: str | None = None) -> None:
        if uid is None:
            if len(cs.ns_selection) != 1:
                raise FormError("select one node space to enter")
            uid = cs.ns_selection[0]
        if not self.net.has_nodespace(uid):
            raise FormError(f"unknown node space {uid!r}")
        cs.nodespace = uid
        cs.selection, cs.ns_selection, cs.link, cs.link_source = [], [], None, None

    def do_leave(self, cs: ClientState) -> None:
        info = self.net.nodespace(cs.nodespace)
        if info.parent is None:
            raise FormError("already at the root node space")
        prev = cs.nodespace
        self.do_enter(cs, info.parent)
        cs.ns_selection = [prev]

    # ------------------------------------------------------------------ monitors (core Monitors)
    def do_add_monitor(self, cs: ClientState, kind: str, port: str | None = None) -> int:
        net, mons = self.net, self.runner.monitors
        with self.runner.lock:  # the runner records monitors under this lock
            if kind == "link":
                if cs.link is None:
                    raise FormError("select a link first")
                li = net.link_info(cs.link)
                name = f"{net.node(li.source).name}.{li.gate}->{net.node(li.target).name}.{li.slot}"
                return mons.add_link(net, cs.link, name=name)
            uid = self._one_node(cs)
            if not port:
                raise FormError(f"choose a {kind}")
            name = f"{net.node(uid).name}.{port}"
            if kind == "gate":
                return mons.add_gate(net, uid, port, name=name)
            if kind == "slot":
                return mons.add_slot(net, uid, port, name=name)
        raise FormError(f"unknown monitor kind {kind!r}")

    def do_add_custom_monitor(self, cs: ClientState | None, expression: Any, name: Any = "") -> int:
        """A Python expression over ``net``; core refuses it unless the server is on loopback."""
        if not self.allow_python:
            raise FormError(
                "custom (Python) monitors are only available when the editor is bound to "
                "loopback (127.0.0.1)"
            )
        form = validate(ExpressionForm, expression=expression, name=name)
        with self.runner.lock:
            return self.runner.monitors.add_custom(self.net, form.expression, form.name)

    def do_remove_monitor(self, cs: ClientState | None, mid: int) -> None:
        with self.runner.lock:
            self.runner.monitors.remove(mid)
            if self.condition.kind.startswith("monitor") and self.condition.monitor == mid:
                self.runner.clear_conditions()  # a crossing of a removed monitor cannot happen
                self.condition = ConditionForm(kind="none")

    def do_export_csv(self, cs: ClientState | None) -> str:
        with self.runner.lock:
            text = self.runner.monitors.csv_text()
        if cs is not None:
            cs.port.download("monitors.csv", text.encode())
        return text

    # ------------------------------------------------------------------ files
    def _install(self, session: Session) -> None:
        """Give the runner ``session``'s net and install the monitors from its file."""
        r = self.runner
        if r.net is not session.net:
            r.replace_net(session.net)  # pauses; clears undo, step-back, monitors, conditions
        self.condition = ConditionForm(kind="none")
        self._kept_monitors = []
        refused: list[str] = []
        with r.lock:
            for m in session.monitors:
                try:
                    r.monitors.add(session.net, m)
                except NodenetError as exc:
                    # kept as written so that saving does not drop it (e.g. a custom monitor
                    # opened on a server that is not on loopback)
                    self._kept_monitors.append(m)
                    refused.append(f"{m.name or m.kind}: {exc}")
        self._saved_rev = r.history.revision
        self._prime()
        for cs in self.clients.values():
            for text in refused:
                cs.port.notify("Monitor not loaded", text, "orange")

    def _replace_session(self, session: Session) -> None:
        self._watching_run = False
        if self._session_hook is not None:
            self._session_hook(session)
        self.session = session
        self._install(session)
        self._layouts.clear()
        self._activity.clear()
        for cs in self.clients.values():
            cs.nodespace = ROOT
            cs.selection, cs.ns_selection, cs.link, cs.link_source = [], [], None, None
            cs.layout = None

    def show_net(self, net: Nodenet, path: Path | None = None) -> Future[Any]:
        """Show ``net`` (e.g. an agent's live net) instead of the current one; thread-safe."""
        return self.post(None, "call_kw", lambda _cs: self._replace_session(Session(net, path)))

    def do_new(self, cs: ClientState | None) -> None:
        net = self._make_net()
        if self._setup_net is not None:
            self._setup_net(net)
        self._replace_session(Session(net))

    def do_open(self, cs: ClientState | None, name: str) -> None:
        fname = validate(FileNameForm, name=name).name + ".json"
        path = self.nets_dir / fname
        if not path.is_file():
            raise FormError(f"no net file {fname} in {self.nets_dir}")
        self._replace_session(open_session(path, self._setup_net))

    def _save(self, path: Path) -> str:
        with self.runner.lock:  # a consistent net while it may be running
            models = [*self.runner.monitors.models(), *self._kept_monitors]
            save_net(self.net, path, models)
            self._saved_rev = self.runner.history.revision
        self.session.path = Path(path)
        return str(path)

    def do_save(self, cs: ClientState | None) -> str:
        if self.session.path is None:
            raise FormError("this net has no file yet: use Save as")
        return self._save(self.session.path)

    def do_save_as(self, cs: ClientState | None, name: str) -> str:
        fname = validate(FileNameForm, name=name).name + ".json"
        self.nets_dir.mkdir(parents=True, exist_ok=True)
        return self._save(self.nets_dir / fname)

    def do_native_reloaded(self, cs: ClientState | None, body: str, color: str) -> None:
        self._layouts.clear()  # gates/slots of a type may have changed
        self.do_notify_all(cs, "Native modules", body, color)

    def do_notify_all(
        self, cs: ClientState | None, title: str, body: str, color: str = "blue"
    ) -> None:
        for c in self.clients.values():
            c.port.notify(title, body, color)
