"""What the world view's controller sends: frames to the shared scene, panels to each browser.

The simulation never waits for the view: ``WorldPublisher.publish`` samples the latest state,
at most ``max_fps`` frames per second while running, and the panels (inspector, agents table)
at most every ``panel_interval`` seconds.
"""

from __future__ import annotations

import html
import time
import traceback
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from core.world import WorldError

from .model import EXTRA_BARS
from .nets import NONE
from .view import (
    agent_frame,
    detailed,
    minimap_image,
    object_groups,
    selected_bar_scale,
    terrain_texture,
    to_scene,
)

if TYPE_CHECKING:
    from .controller import ClientState, WorldController

MIN_AGENT_PX = 5.0  # agents are never drawn smaller than this radius on screen
MIN_OBJECT_PX = 3.0  # nor objects


def _count(n: int, what: str) -> str:
    """``1 agent``, ``2 agents``, ``0 agents``."""
    return f"{n} {what}{'' if n == 1 else 's'}"


MODULATOR_LABELS = {
    "activation": "activation",
    "resolution": "resolution",
    "selection_threshold": "selection threshold",
    "securing": "securing level",
}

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
            f"{_count(self.agents, 'agent')} · {_count(self.objects, 'object')} · "
            f"{html.escape(self.file)}</p>"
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


class WorldPublisher:
    """The scene's frames and each client's panels, sent only when something changed."""

    def __init__(self, controller: WorldController) -> None:
        self.c = controller
        self.last_frame = 0.0
        self._last_panels = 0.0
        self._shown_terrain = -1
        self._shown_objects: tuple[int, bytes] | None = None
        self._shown_tick = -1
        self.dirty = True  # a request changed something: draw even while paused

    def forget(self) -> None:
        """Redraw terrain and objects at the next frame (a new world)."""
        self._shown_terrain = -1
        self._shown_objects = None

    def agent_inspector(self, aid: int) -> Inspector:
        s = self.c.session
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

    def bar_lines(self, aid: int) -> list[str]:
        """The selected agent's scene bars, top to bottom as drawn (a motivated agent's urges
        and modulators, then the demands), each as "name value"."""
        s, w = self.c.session, self.c.session.world
        row = w.agents.row_of[aid]
        levels = w.agents_view()["levels"][row]
        lines = []
        extra = s.motivation_bars(np.array([aid]))
        if extra is not None and np.isfinite(extra[0]).all():
            for name, v in zip(EXTRA_BARS, extra[0], strict=True):
                label = MODULATOR_LABELS.get(name, f"urge {name}")
                lines.append(f"{label} {v:.2f}")
        for name, lv in zip(("food", "water", "integrity"), levels, strict=True):
            lines.append(f"{name} demand {1 - lv:.2f}")
        return lines

    def zoom(self, cs: ClientState | None, wpp: float) -> None:
        """A browser showing the World tab zoomed to ``wpp`` world units per pixel: agents
        and objects keep a minimum size on screen, and the level of detail follows the zoom
        (the scene is shared by every browser, so the last zoom reported sets both)."""
        scene = self.c.scene
        if scene is None or not np.isfinite(wpp) or wpp <= 0:
            return
        old = getattr(scene, "min_size", 0.0)
        was = getattr(scene, "detail", True)
        detail = detailed(wpp, was)
        if old > 0 and abs(np.log2(wpp / old)) < 0.2 and detail == was:
            return  # less than ~15 % change: nothing to redraw
        scene.min_size = float(wpp)
        scene.detail = detail
        self.dirty = True
        self._shown_objects = None

    def min_radii(self) -> tuple[float, float]:
        """The smallest agent and object radii drawn at the current zoom (world units)."""
        wpp = float(getattr(self.c.scene, "min_size", 0.0) or 0.0)
        return MIN_AGENT_PX * wpp, MIN_OBJECT_PX * wpp

    def bar_scale(self) -> float:
        """The selected agents' bar enlargement at the current zoom (view.selected_bar_scale)."""
        scene = self.c.scene
        return selected_bar_scale(
            float(getattr(scene, "min_size", 0.0) or 0.0), getattr(scene, "detail", True)
        )

    def _inspector(self, cs: ClientState) -> Inspector:
        if cs.selection is None:
            return Inspector("none")
        kind, i = cs.selection
        try:
            if kind == "agent":
                return self.agent_inspector(i)
            info = self.c.session.object_info(i)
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
        s = self.c.session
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
        s, w = self.c.session, self.c.session.world
        now = time.monotonic()
        if self.c.running and not force and now - self.last_frame < 1.0 / self.c.max_fps:
            return
        if not self.c.running and not force and not self.dirty and w.tick == self._shown_tick:
            return
        changed = force or self.dirty or w.tick != self._shown_tick
        self.dirty = False
        self.last_frame = now
        t0 = time.perf_counter()
        if self.c.scene is not None and changed:
            if s.terrain_version != self._shown_terrain or self._shown_terrain < 0:
                self._shown_terrain = s.terrain_version
                self.c.scene.show_terrain(*terrain_texture(w))
            amounts = w.objects_view()["perceivable"]
            key = (s.objects_version, np.packbits(amounts).tobytes())
            if key != self._shown_objects:
                self._shown_objects = key
                self.c.scene.show_objects(object_groups(w))
            # Without detail only the agents selected in some browser have bars (enlarged).
            self.c.scene.selected_agents = frozenset(
                cs.selection[1]
                for cs in self.c.clients.values()
                if cs.selection is not None and cs.selection[0] == "agent"
            )
            frame = agent_frame(w, s.motivation_bars(w.agents.ids), self.bar_scale())
            self.c.scene.show_agents(frame)
            self._shown_tick = frame.tick
            self.c.frame_log.append((frame.tick, time.time()))
            self.c.frame_cost.append(time.perf_counter() - t0)
        panels_due = force or not self.c.running or now - self._last_panels >= self.c.panel_interval
        if panels_due:
            self._last_panels = now
        status = Status(
            w.tick,
            self.c.running,
            self.c.rate,
            self.c.achieved_rate(),
            len(w.agents.ids),
            len(w.objects.ids),
            str(s.path.name) if s.path else "(not saved)",
        )
        table = self.agents_table() if panels_due else ""
        for cs in list(self.c.clients.values()):
            try:
                self._publish_client(cs, status, table, panels_due)
            except Exception:  # noqa: BLE001 - one broken browser must not stop the others
                traceback.print_exc()

    def _publish_client(self, cs: ClientState, status: Status, table: str, due: bool) -> None:
        w = self.c.session.world
        choices = (self.c.world_names(), self.c.net_names(), [k.name for k in w.objects.kinds])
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
            key = (w.tick, self.c.session.objects_version + self.c.session.terrain_version)
            if key != cs.shown_minimap and now - cs.minimap_at >= self.c.minimap_interval:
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
                r_min = self.min_radii()[0]
                sel, radius = to_scene(p, 0.06)[0], max(w.config.agent_radius, r_min) * 1.6
                a = self.c.session.nets.get(i)
                label = f"{w.agents.names[row]} · {a.name if a else NONE}"
                label += "".join(f"\n{t}" for t in self.bar_lines(i))
                if cs.follow:
                    cs.port.look_at(float(p[0]), float(p[1]), 14.0)
            elif kind == "object" and i in w.objects.row_of:
                r = w.objects.row_of[i]
                r_obj = max(float(w.objects.radius[r]), self.min_radii()[1])
                sel, radius = to_scene(w.objects.pos[r], 0.06)[0], r_obj + 0.2
                label = f"{w.objects.kinds[int(w.objects.kind[r])].name} {i}"
        key = None if sel is None else (tuple(np.round(sel, 3)), round(radius, 3), label)
        if key != cs.shown_sel:
            cs.shown_sel = key
            cs.port.show_selection(sel, radius, label)
