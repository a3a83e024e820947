"""The world view's single controller thread: every world edit and every tick, in order.

viser runs callbacks concurrently in a thread pool, so UI callbacks only ``post`` requests
here. The controller owns the WorldSession, keeps per-client tool state (tool, palette,
selection, follow) and pushes frames to a shared ``SceneView`` and to each ``ClientPort``.
It does not import viser, so tests drive it with fakes.
"""

from __future__ import annotations

import html
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from app.dispatch import RequestQueue
from core.world import WorldError, WorldFileError

from . import forms
from .forms import FormError, validate
from .model import NETS_SUFFIX, WorldSession
from .nets import NONE
from .view import (
    AgentFrame,
    ObjectGroup,
    agent_frame,
    hit_test,
    minimap_image,
    object_groups,
    terrain_image,
    to_scene,
)

REFUSED = (FormError, WorldError, WorldFileError, ValueError)
MODULATOR_LABELS = {
    "activation": "activation",
    "resolution": "resolution",
    "selection_threshold": "selection threshold",
    "securing": "securing level",
}
TOOLS = ("select", "paint", "object", "agent")

try:  # request/confirm script states (recon nodes and script-module options)
    from core.nodenet.scripts import script_states as _script_states
except ImportError:  # pragma: no cover - depends on what core provides
    _script_states = None


@dataclass
class Status:
    tick: int
    running: bool
    rate: float
    achieved: float  # ticks per second over the last second of running
    agents: int
    objects: int
    file: str

    def html(self) -> str:
        """The status line as HTML: it changes 4 times per second while running, and viser
        runs markdown through a full parser on every change but sets raw HTML directly."""
        state = "running" if self.running else "paused"
        return (
            f"<p style='margin:0;padding:0 10px;font-size:0.875rem'><b>World clock: tick {self.tick}</b> · {state} at"
            f" {self.rate:g}/s (achieved {self.achieved:.1f}/s)<br>"
            f"{self.agents} agents · {self.objects} objects · {html.escape(self.file)}</p>"
        )


@dataclass
class Inspector:
    """What the selection panel shows."""

    kind: str  # "none" | "agent" | "object"
    id: int | None = None
    title: str = "Nothing selected"
    text: str = ""
    values: dict[str, float] = field(default_factory=dict)  # object form / agent levels
    bars: dict[str, float] = field(default_factory=dict)  # demands, urges, modulators in [0, 1]
    net: str = ""
    object_kind: str = ""  # the selected object's kind (editable)


class SceneView(Protocol):
    """The shared scene: what every browser sees of the world."""

    def show_terrain(self, image: np.ndarray, width: float, height: float) -> None: ...
    def show_objects(self, groups: list[ObjectGroup]) -> None: ...
    def show_agents(self, frame: AgentFrame) -> None: ...


class ClientPort(Protocol):
    """One browser's view state and panels."""

    def show_status(self, status: Status) -> None: ...
    def show_inspector(self, insp: Inspector) -> None: ...
    def show_agents_table(self, text: str) -> None: ...
    def show_selection(self, pos: np.ndarray | None, radius: float, label: str = "") -> None: ...
    def show_choices(self, worlds: list[str], nets: list[str], kinds: list[str]) -> None: ...
    def look_at(self, x: float, y: float, height: float | None) -> None: ...
    def show_minimap(self, image: np.ndarray | None) -> None: ...
    def notify(self, title: str, body: str, color: str = "blue") -> None: ...


@dataclass
class ClientState:
    id: int
    port: ClientPort
    tool: str = "select"
    terrain: str = ""
    brush: int = 1
    kind: str = ""
    net: str = NONE
    locomotion: str = "grid"
    selection: tuple[str, int] | None = None
    follow: bool = False
    drag: tuple[str, int] | None = None  # ("object" | "agent", id) being dragged
    minimap: bool = False
    shown_minimap: tuple[int, int] | None = None  # (tick, objects version) last drawn
    minimap_at: float = 0.0
    shown_insp: Inspector | None = None
    shown_table: str = ""
    shown_sel: Any = None
    shown_choices: Any = None


class WorldController(RequestQueue):
    """Applies requests from all clients one at a time, and runs the world with its nets."""

    thread_name = "world-controller"
    refused = REFUSED

    def __init__(self, session: WorldSession, worlds_dir: Path) -> None:
        self.session = session
        self.worlds_dir = Path(worlds_dir)
        self.clients: dict[int, ClientState] = {}
        self.scene: SceneView | None = None
        self.running = False
        self.rate = 20.0
        self.max_fps = 20.0  # frames go out at most this often while running
        self.panel_interval = 0.25  # inspector and agent table refresh while running
        self.minimap_interval = 0.3  # the mini-map is a re-encoded PNG: a few per second
        self.tick_hooks: list[Callable[[int], None]] = []  # called after each tick
        self.frame_log: deque[tuple[int, float]] = deque(maxlen=20000)  # (tick, time.time())
        self.late_ticks = 0  # ticks that started more than one period after they were due
        self.frames_deferred = 0  # frames put off because a tick was due (sim first)
        self.tick_cost: deque[float] = deque(maxlen=2000)  # seconds per tick (CPU of the loop)
        self.frame_cost: deque[float] = deque(maxlen=2000)  # seconds to build and send a frame
        self._init_queue()
        self._next_tick_at = 0.0
        self._last_frame = 0.0
        self._last_panels = 0.0
        self._shown_terrain = -1
        self._shown_objects: tuple[int, bytes] | None = None
        self._shown_tick = -1
        self._tick_times: deque[float] = deque(maxlen=400)
        self._dirty = True

    # ------------------------------------------------------------------ threading
    def _loop(self) -> None:
        while not self._stop.is_set():
            timeout = max(0.0, self._next_tick_at - time.monotonic()) if self.running else 0.5
            self._drain(timeout)
            now = time.monotonic()
            if self.running and now >= self._next_tick_at:
                period = 1.0 / self.rate
                if now - self._next_tick_at > period:
                    self.late_ticks += 1
                    self._next_tick_at = now  # do not try to catch up in a burst
                self._next_tick_at += period
                self._tick(1)
            # The view samples the latest state; the simulation never waits for it. While
            # the next tick is already due, a frame is drawn only if the last one is older
            # than 4 frame periods, so the view slows down first when the CPU is short.
            now = time.monotonic()
            since = now - self._last_frame
            if self.running and now >= self._next_tick_at and since < 4.0 / self.max_fps:
                if since >= 1.0 / self.max_fps:
                    self.frames_deferred += 1  # a frame was due: counted once per loop pass
                continue
            self.publish()

    def _after_request(self) -> None:
        self._dirty = True

    # ------------------------------------------------------------------ running
    def _tick(self, n: int) -> None:
        for _ in range(n):
            t0 = time.perf_counter()
            self.session.tick(1)
            self.tick_cost.append(time.perf_counter() - t0)
            self._tick_times.append(time.monotonic())
            for hook in list(self.tick_hooks):
                try:
                    hook(self.session.world.tick)
                except Exception:  # noqa: BLE001 - a broken hook must not stop the world
                    traceback.print_exc()

    def achieved_rate(self) -> float:
        if not self.running or len(self._tick_times) < 2:
            return 0.0
        now = time.monotonic()
        recent = [t for t in self._tick_times if now - t <= 1.0]
        if len(recent) < 2:
            return 0.0
        return (len(recent) - 1) / max(recent[-1] - recent[0], 1e-9)

    def do_run(self, cs: ClientState | None) -> None:
        if not self.running:
            self.running = True
            self._next_tick_at = time.monotonic()

    def do_pause(self, cs: ClientState | None) -> None:
        self.running = False

    def do_step(self, cs: ClientState | None, n: Any = 1) -> int:
        steps = validate(forms.StepsForm, n=n).n
        self.running = False
        self._tick(steps)
        return self.session.world.tick

    def do_set_rate(self, cs: ClientState | None, rate: Any) -> None:
        self.rate = validate(forms.RateForm, rate=rate).rate

    # ------------------------------------------------------------------ clients
    def do_connect(self, _cs: ClientState | None, client_id: int, port: ClientPort) -> None:
        cs = ClientState(client_id, port)
        w = self.session.world
        cs.terrain = w.terrain.types[0].name
        cs.kind = w.objects.kinds[0].name if w.objects.kinds else ""
        self.clients[client_id] = cs
        self._look_world(cs)

    def do_disconnect(self, cs: ClientState | None) -> None:
        if cs is not None:
            self.clients.pop(cs.id, None)

    def _look_world(self, cs: ClientState) -> None:
        t = self.session.world.terrain
        cs.port.look_at(t.width / 2, t.height / 2, None)

    def do_look_world(self, cs: ClientState | None) -> None:
        if cs is not None:
            cs.follow = False
            self._look_world(cs)

    def do_set_tool(
        self, cs: ClientState, tool: str, palette: dict[str, Any] | None = None
    ) -> None:
        """Arm a tool and its palette choice (terrain type, brush, kind, net, locomotion)."""
        palette = palette or {}
        if tool not in TOOLS:
            raise FormError(f"unknown tool {tool!r} (use {', '.join(TOOLS)})")
        w = self.session.world
        if "terrain" in palette:
            w.terrain.code_of(palette["terrain"])  # unknown names raise
            cs.terrain = palette["terrain"]
        if "brush" in palette:
            cs.brush = validate(forms.BrushForm, size=palette["brush"]).size
        if "kind" in palette:
            w.objects.kind_code(palette["kind"])
            cs.kind = palette["kind"]
        if "net" in palette or "locomotion" in palette:
            f = validate(
                forms.AgentForm,
                net=palette.get("net", cs.net),
                locomotion=palette.get("locomotion", cs.locomotion),
            )
            if f.net not in self._net_names():
                raise FormError(f"unknown net {f.net!r}")
            cs.net, cs.locomotion = f.net, f.locomotion
        cs.tool = tool

    def do_set_minimap(self, cs: ClientState, on: bool) -> None:
        cs.minimap = bool(on)
        cs.shown_minimap = None
        if not on:
            cs.port.show_minimap(None)

    def do_set_follow(self, cs: ClientState, on: bool) -> None:
        if on and (cs.selection is None or cs.selection[0] != "agent"):
            cs.follow = False
            raise FormError("select an agent to follow first")
        cs.follow = bool(on)

    # ------------------------------------------------------------------ pointer
    def do_click(self, cs: ClientState, x: float, y: float) -> str:
        """A click at world (x, y) with the client's tool; returns what it did."""
        w = self.session.world
        if cs.tool == "select":
            hit = hit_test(w, x, y)
            if hit.kind == "outside":
                return "outside"
            cs.selection = None if hit.kind == "ground" else (hit.kind, int(hit.id or 0))
            if cs.selection is None:
                cs.follow = False
            return hit.kind
        if hit_test(w, x, y).kind == "outside":
            return "outside"  # clicks beside the map belong to the editor's canvas
        if cs.tool == "paint":
            self.session.paint(x, y, cs.terrain, cs.brush)
            return "paint"
        if cs.tool == "object":
            oid = self.session.add_object(cs.kind, x, y)
            cs.selection = ("object", oid)
            return "object"
        aid = self.session.add_agent(x, y, cs.net, cs.locomotion)
        cs.selection = ("agent", aid)
        return "agent"

    def do_drag(
        self,
        cs: ClientState,
        phase: str,
        oid: int | None,
        x: float,
        y: float,
        kind: str = "object",
    ) -> None:
        """Drag with the client's tool: paint along the stroke, or move what was grabbed.

        The active tool decides, whatever the drag started on: with *Paint terrain* a drag
        that starts on an object or agent paints under it (nothing moves); only *Select /
        move* moves the grabbed object (with its parts) or agent. Other tools ignore drags.
        """
        if cs.tool == "paint":
            try:
                self.session.paint(x, y, cs.terrain, cs.brush)
            except WorldError:
                if phase == "start":
                    raise
            return
        if cs.tool != "select":
            return
        if phase == "start":
            cs.drag = None if oid is None else (kind, int(oid))
            if cs.drag is not None:
                cs.selection = cs.drag
        if cs.drag is None:
            return
        what, i = cs.drag
        try:
            if what == "agent":
                self.session.move_agent(i, x, y)
            else:
                self.session.move_object(i, x, y)
        except WorldError:
            if phase == "end":
                cs.drag = None
                raise
        if phase == "end":
            cs.drag = None

    # ------------------------------------------------------------------ edits
    def _selected(self, cs: ClientState, kind: str) -> int:
        if cs.selection is None or cs.selection[0] != kind:
            raise FormError(f"select an {kind} first")
        return cs.selection[1]

    def do_delete(self, cs: ClientState) -> str:
        if cs.selection is None:
            raise FormError("nothing selected")
        kind, i = cs.selection
        if kind == "agent":
            self.session.remove_agent(i)
        else:
            self.session.remove_object(i)
        for c in self.clients.values():
            if c.selection == (kind, i):
                c.selection, c.follow = None, False
        return f"{kind} {i}"

    def do_set_object(self, cs: ClientState, x: Any, y: Any, amount: Any) -> None:
        oid = self._selected(cs, "object")
        f = validate(forms.ObjectForm, x=x, y=y, amount=amount)
        self.session.set_object(oid, f.x, f.y, f.amount)

    def do_set_kind(self, cs: ClientState, kind: str) -> None:
        oid = self._selected(cs, "object")
        self.session.set_kind(oid, str(kind))

    def do_set_levels(self, cs: ClientState, food: Any, water: Any, integrity: Any) -> None:
        aid = self._selected(cs, "agent")
        f = validate(forms.LevelsForm, food=food, water=water, integrity=integrity)
        self.session.world.set_levels(aid, food=f.food, water=f.water, integrity=f.integrity)

    def do_set_net(self, cs: ClientState, net: str) -> None:
        aid = self._selected(cs, "agent")
        if net not in self._net_names():
            raise FormError(f"unknown net {net!r}")
        self.session.set_net(aid, net)

    def do_select(self, cs: ClientState, kind: str, i: int) -> None:
        if kind == "agent":
            self.session.world.body(i)
        elif kind == "object":
            self.session.object_info(i)
        else:
            raise FormError(f"cannot select a {kind!r}")
        cs.selection = (kind, int(i))

    def do_call(self, cs: ClientState | None, fn: Callable[[WorldController], Any]) -> Any:
        """Run ``fn(controller)`` on the controller thread (tests, the editor link)."""
        return fn(self)

    # ------------------------------------------------------------------ files
    def _world_names(self) -> list[str]:
        if not self.worlds_dir.is_dir():
            return []
        return sorted(
            p.stem for p in self.worlds_dir.glob("*.json") if not p.name.endswith(NETS_SUFFIX)
        )

    def _net_names(self) -> list[str]:
        return self.session.catalogue.names(self.session.world.objects.kinds)

    def do_save(self, cs: ClientState | None, name: str) -> str:
        fname = validate(forms.FileNameForm, name=name).name + ".json"
        path = self.session.save(self.worlds_dir / fname)
        if cs is not None:
            cs.port.notify("Saved", str(path), "green")
        return str(path)

    def do_load(self, cs: ClientState | None, name: str) -> str:
        fname = validate(forms.FileNameForm, name=name).name + ".json"
        path = self.worlds_dir / fname
        if not path.is_file():
            raise FormError(f"no world file {fname} in {self.worlds_dir}")
        self.replace_session(WorldSession.load(path, self.session.catalogue))
        if cs is not None:
            cs.port.notify("Loaded", f"{path} (tick {self.session.world.tick})", "green")
        return str(path)

    def replace_session(self, session: WorldSession) -> None:
        self.running = False
        self.session = session
        self._shown_terrain = -1
        self._shown_objects = None
        for cs in self.clients.values():
            cs.selection, cs.follow, cs.drag = None, False, None
            cs.shown_choices = None
            self._look_world(cs)

    # ------------------------------------------------------------------ publishing
    def agent_inspector(self, aid: int) -> Inspector:
        s = self.session
        b = s.world.body(aid)
        a = s.nets.get(aid)
        net_name = a.name if a is not None else NONE
        steps = s.net_steps(aid)
        lines = [
            f"{b.locomotion} agent at ({b.x:.2f}, {b.y:.2f}), heading {b.heading:.2f} rad",
            f"{'alive' if b.alive else '**dead**'} · action: {b.pending or 'none'}",
            f"net **{net_name}** · {steps} net steps",
        ]
        if a is not None and a.net is not None and _script_states is not None:
            try:
                states = _script_states(a.net)
            except Exception:  # noqa: BLE001 - a half-built net must not break drawing
                states = {}
            busy = (
                [
                    f"{a.net.node(u).name or u}: {st}"
                    for u, st in states.items()
                    if st not in ("inactive", "off")
                ]
                if states
                else []
            )
            if busy:
                lines.append("plan: " + ", ".join(busy[:6]))
        bars = {
            "food demand": 1 - b.food,
            "water demand": 1 - b.water,
            "integrity demand": 1 - b.integrity,
        }
        mot = s.motivation(aid)
        if mot is not None:
            lg = mot["log"]
            n = {k: getattr(lg, k, 0) for k in ("plans", "plans_done", "plans_aborted")}
            n.update({k: getattr(lg, k, 0) for k in ("trials", "explorations")})
            consumed = getattr(lg, "consumed", {}) or {}
            lines.append(
                f"motive **{mot['motive'] or 'none'}** · pleasure {mot['pleasure']:+.3f} · "
                f"plan: {mot['plan'] or 'none'}"
            )
            lines.append(
                f"{n['plans']} plans ({n['plans_done']} done, {n['plans_aborted']} aborted) · "
                f"{n['trials']} trials · {n['explorations']} explorations · eaten/drunk "
                + (", ".join(f"{k} {v}" for k, v in sorted(consumed.items())) or "nothing")
            )
            bars.update({f"urge {u}": v for u, v in mot["urges"].items()})
            bars.update({MODULATOR_LABELS[m]: v for m, v in mot["modulators"].items()})
        return Inspector(
            "agent",
            aid,
            f"Agent {aid} · {b.name}",
            "  \n".join(lines),
            {"food": b.food, "water": b.water, "integrity": b.integrity},
            bars,
            net_name,
        )

    def _inspector(self, cs: ClientState) -> Inspector:
        if cs.selection is None:
            return Inspector("none")
        kind, i = cs.selection
        try:
            if kind == "agent":
                return self.agent_inspector(i)
            info = self.session.object_info(i)
        except WorldError:
            cs.selection = None
            return Inspector("none")
        text = (
            f"{info['kind']} (gestalt {info['gestalt']}, radius {info['radius']:g})  \n"
            f"capacity {info['capacity']:g}"
            + ("" if info["parent"] is None else f" · part of object {info['parent']}")
        )
        return Inspector(
            "object",
            i,
            f"Object {i} · {info['kind']}",
            text,
            {"x": info["x"], "y": info["y"], "amount": info["amount"]},
            object_kind=info["kind"],
        )

    def agents_table(self, limit: int = 25) -> str:
        s = self.session
        v = s.world.agents_view()
        if not len(v["id"]):
            return "No agents: arm *Place agent* and click the map."
        rows = [
            "| agent | net | steps | food | water | integ. | motive |",
            "|---|---|---|---|---|---|---|",
        ]
        for k, aid in enumerate(v["id"][:limit]):
            a = s.nets.get(int(aid))
            name = a.name if a is not None else NONE
            d = 1 - v["levels"][k]
            dead = "" if v["alive"][k] else " †"
            motive = ""
            if a is not None and a.agent is not None:
                motive = a.agent.motivation.motive or "none"
            rows.append(
                f"| {int(aid)}{dead} | {name} | {s.net_steps(int(aid))} | {d[0]:.2f} | "
                f"{d[1]:.2f} | {d[2]:.2f} | {motive} |"
            )
        if len(v["id"]) > limit:
            rows.append(f"| … {len(v['id']) - limit} more | | | | | | |")
        return "demands (1 − level)\n\n" + "\n".join(rows)

    def publish(self, force: bool = False) -> None:
        """Send the scene and each client what changed (frames at most max_fps while running)."""
        s, w = self.session, self.session.world
        now = time.monotonic()
        if self.running and not force and now - self._last_frame < 1.0 / self.max_fps:
            return
        if not self.running and not force and not self._dirty and w.tick == self._shown_tick:
            return
        changed = force or self._dirty or w.tick != self._shown_tick
        self._dirty = False
        self._last_frame = now
        t0 = time.perf_counter()
        if self.scene is not None and changed:
            if s.terrain_version != self._shown_terrain or self._shown_terrain < 0:
                self._shown_terrain = s.terrain_version
                self.scene.show_terrain(*terrain_image(w))
            amounts = w.objects_view()["perceivable"]
            key = (s.objects_version, np.packbits(amounts).tobytes())
            if key != self._shown_objects:
                self._shown_objects = key
                self.scene.show_objects(object_groups(w))
            frame = agent_frame(w, s.motivation_bars(w.agents.ids))
            self.scene.show_agents(frame)
            self._shown_tick = frame.tick
            self.frame_log.append((frame.tick, time.time()))
            self.frame_cost.append(time.perf_counter() - t0)
        panels_due = force or not self.running or now - self._last_panels >= self.panel_interval
        if panels_due:
            self._last_panels = now
        status = Status(
            w.tick,
            self.running,
            self.rate,
            self.achieved_rate(),
            len(w.agents.ids),
            len(w.objects.ids),
            str(s.path.name) if s.path else "(not saved)",
        )
        table = self.agents_table() if panels_due else ""
        for cs in list(self.clients.values()):
            try:
                self._publish_client(cs, status, table, panels_due)
            except Exception:  # noqa: BLE001 - one broken browser must not stop the others
                traceback.print_exc()

    def _publish_client(self, cs: ClientState, status: Status, table: str, due: bool) -> None:
        w = self.session.world
        choices = (self._world_names(), self._net_names(), [k.name for k in w.objects.kinds])
        if choices != cs.shown_choices:
            cs.shown_choices = choices
            cs.port.show_choices(*choices)
        if due:
            cs.port.show_status(status)
            insp = self._inspector(cs)
            if insp != cs.shown_insp:
                cs.shown_insp = insp
                cs.port.show_inspector(insp)
            if table != cs.shown_table:
                cs.shown_table = table
                cs.port.show_agents_table(table)
        if cs.minimap:
            now = time.monotonic()
            key = (w.tick, self.session.objects_version + self.session.terrain_version)
            if key != cs.shown_minimap and now - cs.minimap_at >= self.minimap_interval:
                cs.shown_minimap, cs.minimap_at = key, now
                sel_agent = cs.selection[1] if cs.selection and cs.selection[0] == "agent" else None
                cs.port.show_minimap(minimap_image(w, sel_agent))
        sel: Any = None
        radius, label = 0.0, ""
        if cs.selection is not None:
            kind, i = cs.selection
            if kind == "agent" and i in w.agents.row_of:
                row = w.agents.row_of[i]
                p = w.agents.pos[row]
                sel, radius = to_scene(p, 0.06)[0], w.config.agent_radius * 1.6
                a = self.session.nets.get(i)
                label = f"{w.agents.names[row]} · {a.name if a else NONE}"
                if cs.follow:
                    cs.port.look_at(float(p[0]), float(p[1]), 14.0)
            elif kind == "object" and i in w.objects.row_of:
                r = w.objects.row_of[i]
                sel, radius = to_scene(w.objects.pos[r], 0.06)[0], float(w.objects.radius[r]) + 0.2
                label = f"{w.objects.kinds[int(w.objects.kind[r])].name} {i}"
        key = None if sel is None else (tuple(np.round(sel, 3)), round(radius, 3), label)
        if key != cs.shown_sel:
            cs.shown_sel = key
            cs.port.show_selection(sel, radius, label)
