"""The world view's single controller thread: every world edit and every tick, in order.

viser runs callbacks concurrently in a thread pool, so UI callbacks only ``post`` requests
here: a request is one of the controller's bound methods and its arguments, e.g.
``ctl.post(cid, ctl.set_tool, "paint", {"terrain": "sand"})``. The controller owns the
WorldSession, keeps per-client tool state (tool, palette, selection, follow) and runs the
clock; ``publisher`` (publishing.py) pushes frames to a shared ``SceneView`` and panels to
each ``ClientPort``. It does not import viser, so tests drive it with fakes.
"""

from __future__ import annotations

import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from app.dispatch import RequestQueue
from core.world import WorldError, WorldFileError

from . import forms
from .forms import FormError, validate
from .model import NETS_SUFFIX, WorldSession
from .nets import NONE
from .publishing import Inspector, Status, WorldPublisher
from .view import AgentFrame, ObjectGroup, hit_test

__all__ = ["TOOLS", "ClientPort", "ClientState", "Inspector", "Status", "WorldController"]

REFUSED = (FormError, WorldError, WorldFileError, ValueError)
TOOLS = ("select", "paint", "object", "agent")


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
        self._tick_times: deque[float] = deque(maxlen=400)
        self.publisher = WorldPublisher(self)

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
            since = now - self.publisher.last_frame
            if self.running and now >= self._next_tick_at and since < 4.0 / self.max_fps:
                if since >= 1.0 / self.max_fps:
                    self.frames_deferred += 1  # a frame was due: counted once per loop pass
                continue
            self.publish()

    def _after_request(self) -> None:
        self.publisher.dirty = True

    def publish(self, force: bool = False) -> None:
        """Send the scene and each client what changed (the controller thread does this)."""
        self.publisher.publish(force)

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

    def run(self, cs: ClientState | None) -> None:
        if not self.running:
            self.running = True
            self._next_tick_at = time.monotonic()

    def pause(self, cs: ClientState | None) -> None:
        self.running = False

    def step(self, cs: ClientState | None, n: Any = 1) -> int:
        steps = validate(forms.StepsForm, n=n).n
        self.running = False
        self._tick(steps)
        return self.session.world.tick

    def set_rate(self, cs: ClientState | None, rate: Any) -> None:
        self.rate = validate(forms.RateForm, rate=rate).rate

    # ------------------------------------------------------------------ clients
    def connect(self, _cs: ClientState | None, client_id: int, port: ClientPort) -> None:
        cs = ClientState(client_id, port)
        w = self.session.world
        cs.terrain = w.terrain.types[0].name
        cs.kind = w.objects.kinds[0].name if w.objects.kinds else ""
        self.clients[client_id] = cs
        self._look_world(cs)

    def disconnect(self, cs: ClientState | None) -> None:
        if cs is not None:
            self.clients.pop(cs.id, None)

    def _look_world(self, cs: ClientState) -> None:
        t = self.session.world.terrain
        cs.port.look_at(t.width / 2, t.height / 2, None)

    def look_world(self, cs: ClientState | None) -> None:
        if cs is not None:
            cs.follow = False
            self._look_world(cs)

    def set_tool(self, cs: ClientState, tool: str, palette: dict[str, Any] | None = None) -> None:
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
            if f.net not in self.net_names():
                raise FormError(f"unknown net {f.net!r}")
            cs.net, cs.locomotion = f.net, f.locomotion
        cs.tool = tool

    def set_minimap(self, cs: ClientState, on: bool) -> None:
        cs.minimap = bool(on)
        cs.shown_minimap = None
        if not on:
            cs.port.show_minimap(None)

    def set_follow(self, cs: ClientState, on: bool) -> None:
        if on and (cs.selection is None or cs.selection[0] != "agent"):
            cs.follow = False
            raise FormError("select an agent to follow first")
        cs.follow = bool(on)

    # ------------------------------------------------------------------ pointer
    def click(self, cs: ClientState, x: float, y: float) -> str:
        """A click at world (x, y) with the client's tool; returns what it did."""
        w = self.session.world
        if cs.tool == "select":
            hit = hit_test(w, x, y, *self._hit_radii())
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

    def _hit_radii(self) -> tuple[float, float, float]:
        """hit_test's slack and the smallest agent and object radii drawn at this zoom."""
        return (0.15, *self.publisher.min_radii())

    def drag(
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
            if oid is None:  # started on the terrain: on an object dot or beside a body?
                hit = hit_test(self.session.world, x, y, *self._hit_radii())
                if hit.kind in ("agent", "object"):
                    kind, oid = hit.kind, hit.id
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

    def delete(self, cs: ClientState) -> str:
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

    def set_object(self, cs: ClientState, x: Any, y: Any, amount: Any) -> None:
        oid = self._selected(cs, "object")
        f = validate(forms.ObjectForm, x=x, y=y, amount=amount)
        self.session.set_object(oid, f.x, f.y, f.amount)

    def set_kind(self, cs: ClientState, kind: str) -> None:
        oid = self._selected(cs, "object")
        self.session.set_kind(oid, str(kind))

    def set_levels(self, cs: ClientState, food: Any, water: Any, integrity: Any) -> None:
        aid = self._selected(cs, "agent")
        f = validate(forms.LevelsForm, food=food, water=water, integrity=integrity)
        self.session.world.set_levels(aid, food=f.food, water=f.water, integrity=f.integrity)

    def set_net(self, cs: ClientState, net: str) -> None:
        aid = self._selected(cs, "agent")
        if net not in self.net_names():
            raise FormError(f"unknown net {net!r}")
        self.session.set_net(aid, net)

    def select(self, cs: ClientState, kind: str, i: int) -> None:
        if kind == "agent":
            self.session.world.body(i)
        elif kind == "object":
            self.session.object_info(i)
        else:
            raise FormError(f"cannot select a {kind!r}")
        cs.selection = (kind, int(i))

    # ------------------------------------------------------------------ files
    def world_names(self) -> list[str]:
        if not self.worlds_dir.is_dir():
            return []
        return sorted(
            p.stem for p in self.worlds_dir.glob("*.json") if not p.name.endswith(NETS_SUFFIX)
        )

    def net_names(self) -> list[str]:
        return self.session.catalogue.names(self.session.world.objects.kinds)

    def save(self, cs: ClientState | None, name: str) -> str:
        fname = validate(forms.FileNameForm, name=name).name + ".json"
        path = self.session.save(self.worlds_dir / fname)
        if cs is not None:
            cs.port.notify("Saved", str(path), "green")
        return str(path)

    def load(self, cs: ClientState | None, name: str) -> str:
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
        self.publisher.forget()
        for cs in self.clients.values():
            cs.selection, cs.follow, cs.drag = None, False, None
            cs.shown_choices = None
            self._look_world(cs)

    # ------------------------------------------------------------------ publishing
