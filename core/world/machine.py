"""The action state machine: requests wait for the next tick, start, run for some ticks and end
in a result (success or failure) that agents read later (docs/world.md, Actions)."""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING

import numpy as np

from .actions import (
    ACTIONS,
    FAILURE,
    FOCUS_ACTIONS,
    GRID_MOVES,
    SUCCESS,
    TERRAIN_TARGET,
    WHEELS,
    ActionResult,
    PendingAction,
)
from .agents import GRID, WHEELED, Probe

if TYPE_CHECKING:
    from .world import World

log = logging.getLogger("core.world")


def _segment_distance(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 2) from the segment a-b."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.clip(((points - a) @ ab) / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(points))
    closest = a + t[:, None] * ab
    return np.hypot(*(points - closest).T)


class ActionMachine:
    """Queues requests, starts and completes discrete actions, drives wheels and keeps every
    agent's latest results. It works on its world's tables; the world calls ``begin_tick``
    before physics and ``end_tick`` after it, under the world's lock."""

    def __init__(self, world: World) -> None:
        self.w = world
        self.requests: list[tuple[int, int, str]] = []  # (agent id, arrival, action)
        self.arrivals = 0
        self.seq = 0  # world-wide sequence number of results
        self._warned: set[tuple[int, str, str]] = set()

    # --------------------------------------------------------------- requests
    def request(self, aid: int, action: str) -> ActionResult | None:
        """Queue a discrete action for the next tick; an unknown agent or action fails at once."""
        if aid not in self.w.agents.row_of:
            return self.reject(aid, action, f"unknown agent {aid}")
        if action not in ACTIONS:
            return self.reject(aid, action, f"unknown action {action!r}")
        self.requests.append((aid, self.arrivals, action))
        self.arrivals += 1
        return None

    def drop(self, aid: int) -> None:
        """Forget the queued requests of an agent (it was moved or removed)."""
        self.requests = [r for r in self.requests if r[0] != aid]

    def reject(self, aid: int, action: str, reason: str) -> ActionResult:
        # A net that keeps asking would flood the log: warn once per agent, name and reason.
        key = (aid, action, reason)
        level = logging.DEBUG if key in self._warned else logging.WARNING
        self._warned.add(key)
        log.log(level, "agent %s: %s failed: %s", aid, action, reason)
        res = self._result(action, FAILURE, reason, self.w.tick + 1)
        row = self.w.agents.row_of.get(aid)
        if row is not None:
            self.w.agents.results[row][action] = res
        self.w.events.append((aid, res))
        return res

    def _result(self, action: str, outcome: int, reason: str, tick: int) -> ActionResult:
        self.seq += 1
        return ActionResult(action, outcome, tick, reason, self.seq)

    def finish(self, row: int, action: str, outcome: int, reason: str = "") -> None:
        """End an action of the agent at ``row`` with a result."""
        w = self.w
        res = self._result(action, outcome, reason, w.tick)
        w.agents.results[row][action] = res
        aid = int(w.agents.ids[row])
        w.events.append((aid, res))
        if outcome == FAILURE:
            log.debug("tick %d agent %d: %s failed: %s", w.tick, aid, action, reason)

    # ------------------------------------------------------------------- tick
    def begin_tick(self) -> None:
        """Start the queued requests (sorted by agent id, so call order does not matter) and
        turn wheel speeds into drive commands."""
        ag = self.w.agents
        requests, self.requests = sorted(self.requests), []
        for aid, _, action in requests:
            row = ag.row_of.get(aid)
            if row is not None:
                self._start(row, action)
        self._drive_wheels()

    def end_tick(self) -> None:
        """After physics: wheel feedback, and every running action one tick further."""
        ag = self.w.agents
        self._wheel_feedback()
        for row in range(len(ag)):
            pending = ag.pending[row]
            if pending is not None:
                pending.remaining -= 1
                if pending.remaining <= 0:
                    ag.pending[row] = None
                    self._complete(row, pending)

    def _start(self, row: int, action: str) -> None:
        w = self.w
        ag = w.agents
        if not ag.alive[row]:
            self.finish(row, action, FAILURE, "the agent is dead")
            return
        pending = ag.pending[row]
        if pending is not None:
            if pending.name != action:  # the same request again just continues the action
                self.finish(row, action, FAILURE, f"busy with {pending.name}")
            return
        cfg = w.config
        if action in GRID_MOVES:
            self._start_move(row, action)
        elif action in ("eat", "drink"):
            target = self._use_target(row, action)
            if target == -1:
                what = "edible" if action == "eat" else "drinkable"
                self.finish(row, action, FAILURE, f"nothing {what} within reach")
                return
            ticks = cfg.eat_ticks if action == "eat" else cfg.drink_ticks
            ag.pending[row] = PendingAction(action, ticks, w.tick, target)
        elif action == "probe":
            problem = self._focus_problem(row)
            if problem:
                self.finish(row, action, FAILURE, problem)
                return
            ag.pending[row] = PendingAction(action, cfg.probe_ticks, w.tick, ag.focus[row])
        else:
            ag.pending[row] = PendingAction(action, cfg.focus_ticks, w.tick)

    def _start_move(self, row: int, action: str) -> None:
        w = self.w
        ag, t, cfg = w.agents, w.terrain, w.config
        if ag.mode[row] != GRID:
            self.finish(row, action, FAILURE, "this agent moves on wheels, not on the grid")
            return
        direction = np.array(GRID_MOVES[action], float)
        start = ag.pos[row].copy()
        dest = start + direction * t.cell_size
        code = t.code_at(float(dest[0]), float(dest[1]))
        if code < 0:
            self.finish(row, action, FAILURE, "the edge of the world")
            return
        if not t.passable[code]:
            self.finish(row, action, FAILURE, f"impassable terrain {t.types[code].name!r}")
            return
        r = cfg.agent_radius
        ob = w.objects
        mid = 0.5 * (start + dest)
        reach = 0.5 * t.cell_size + r  # prefilter: anything touching the path is this close
        solid = ob.solid_rows()
        if len(solid):
            near = solid[np.abs(ob.pos[solid] - mid).max(axis=1) < reach + ob.radius[solid]]
            if len(near):
                d = _segment_distance(start, dest, ob.pos[near])
                hit = near[d < ob.radius[near] + r]
                if len(hit):
                    j = hit[np.argmin(np.hypot(*(ob.pos[hit] - start).T))]
                    kind = ob.kinds[ob.kind[j]].name
                    self.finish(row, action, FAILURE, f"blocked by {kind} {int(ob.ids[j])}")
                    return
        # Other agents block where they stand and where a grid move takes them.
        spots = np.concatenate([ag.pos, ag.dest])
        owners = np.concatenate([np.arange(len(ag)), np.arange(len(ag))])
        ok = np.concatenate([ag.alive, ag.alive]) & (owners != row)
        ok &= ~np.isnan(spots[:, 0])
        ok[ok] = np.abs(spots[ok] - mid).max(axis=1) < reach + r
        if ok.any():
            d = _segment_distance(start, dest, spots[ok])
            hit = owners[ok][d < 2 * r]
            if len(hit):
                self.finish(row, action, FAILURE, f"blocked by agent {int(ag.ids[hit.min()])}")
                return
        here = t.locomotion[t.code_at(float(start[0]), float(start[1]))]
        factor = min(here, t.locomotion[code])
        # The slower of the two cells sets the pace; the epsilon keeps 4 / 0.8 at 5 ticks.
        ticks = max(1, math.ceil(cfg.grid_move_ticks / factor - 1e-9))
        aid = int(ag.ids[row])
        heading = math.atan2(direction[1], direction[0])
        ag.heading[row] = heading
        w.physics.place(aid, (float(start[0]), float(start[1])), heading)
        v = (dest - start) / ticks
        w.physics.set_velocity(aid, (float(v[0]), float(v[1])))
        ag.pending[row] = PendingAction(action, ticks, w.tick, -1, (float(dest[0]), float(dest[1])))
        ag.dest[row] = dest

    def _drive_wheels(self) -> None:
        w = self.w
        ag = w.agents
        rows = np.flatnonzero((ag.mode == WHEELED) & ag.alive)
        if len(rows) == 0:
            return
        cfg, t = w.config, w.terrain
        factor = t.locomotion[t.codes_on_map(ag.pos[rows])]
        left, right = ag.wheels[rows, 0], ag.wheels[rows, 1]
        speed = 0.5 * (left + right) * cfg.max_wheel_speed * factor
        omega = (right - left) * cfg.max_wheel_speed * factor / (2.0 * cfg.agent_radius)
        new = np.column_stack([speed, omega])
        changed = (new != ag.drive[rows]).any(axis=1)
        for i in np.flatnonzero(changed):
            row = rows[i]
            w.physics.set_drive(int(ag.ids[row]), float(speed[i]), float(omega[i]), True)
        ag.drive[rows] = new

    def _wheel_feedback(self) -> None:
        ag, cfg = self.w.agents, self.w.config
        rows = np.flatnonzero((ag.mode == WHEELED) & ag.alive & (ag.wheels != 0).any(axis=1))
        if len(rows) == 0:
            return
        expected = np.abs(ag.drive[rows, 0])
        moved = ag.moved[rows]
        ok = (expected == 0) | (moved >= cfg.blocked_fraction * expected - 1e-12)
        turning = ag.wheels[rows] != 0
        for row, good, (left, right), e, m in zip(
            rows.tolist(),
            ok.tolist(),
            turning.tolist(),
            expected.tolist(),
            moved.tolist(),
            strict=True,
        ):
            reason = "" if good else f"blocked: moved {m:.3g} of {e:.3g}"
            results = ag.results[row]
            # Not in the event log: wheels report every tick and would drown everything else.
            for name, on in ((WHEELS[0], left), (WHEELS[1], right)):
                if on:
                    results[name] = self._result(
                        name, SUCCESS if good else FAILURE, reason, self.w.tick
                    )

    def _complete(self, row: int, pending: PendingAction) -> None:
        w = self.w
        name = pending.name
        if name in GRID_MOVES:
            assert pending.dest is not None
            aid = int(w.agents.ids[row])
            w.physics.set_velocity(aid, (0.0, 0.0))
            w.physics.place(aid, pending.dest)
            w.agents.pos[row] = pending.dest
            w.agents.dest[row] = np.nan
            self.finish(row, name, SUCCESS)
        elif name in ("eat", "drink"):
            self._complete_use(row, pending)
        elif name == "probe":
            problem = self._focus_problem(row)
            if problem or w.agents.focus[row] != pending.target:
                self.finish(row, name, FAILURE, problem or "focus changed")
                return
            ob = w.objects
            orow = ob.row_of[pending.target]
            parts = int(((ob.parent == orow) & ob.perceivable()).sum())
            w.agents.probe[row] = Probe(pending.target, float(ob.amount[orow]), parts)
            self.finish(row, name, SUCCESS)
        elif name in FOCUS_ACTIONS:
            self._complete_focus(row, name)

    # ----------------------------------------------------- using and focusing
    def _in_reach(self, row: int) -> np.ndarray:
        """Objects within reach; a part counts as within reach when its whole is (the agent
        can pick any nut from a bush it stands at)."""
        w = self.w
        ob = w.objects
        if not len(ob):
            return np.zeros(0, bool)
        d = np.hypot(*(ob.pos - w.agents.pos[row]).T)
        near = d - ob.radius - w.config.agent_radius <= w.config.reach
        return near[ob.root]

    def _use_target(self, row: int, action: str) -> int:
        """Object id to eat/drink from (focused one first, else nearest), TERRAIN_TARGET for
        drinkable ground within reach, or -1."""
        w = self.w
        ob = w.objects
        if len(ob):
            able = ob.k_edible if action == "eat" else ob.k_drinkable
            ok = able[ob.kind] & ob.perceivable() & ob.usable() & self._in_reach(row)
            rows = np.flatnonzero(ok)
            if len(rows):
                focus = ob.row_of.get(w.agents.focus[row], -1)
                if focus in rows:
                    return int(ob.ids[focus])
                d = np.hypot(*(ob.pos[rows] - w.agents.pos[row]).T)
                return int(ob.ids[rows[np.lexsort((ob.ids[rows], d))[0]]])
        if action == "drink" and self._drinkable_ground(row):
            return TERRAIN_TARGET
        return -1

    def _drinkable_ground(self, row: int) -> bool:
        w = self.w
        t = w.terrain
        p = w.agents.pos[row]
        reach = w.config.agent_radius + w.config.reach
        lo = np.floor((p - reach) / t.cell_size).astype(int)
        hi = np.floor((p + reach) / t.cell_size).astype(int)
        for r in range(max(lo[1], 0), min(hi[1], t.rows - 1) + 1):
            for c in range(max(lo[0], 0), min(hi[0], t.cols - 1) + 1):
                if t.drinkable[t.codes[r, c]]:
                    cx = np.clip(p[0], c * t.cell_size, (c + 1) * t.cell_size)
                    cy = np.clip(p[1], r * t.cell_size, (r + 1) * t.cell_size)
                    if math.hypot(p[0] - cx, p[1] - cy) <= reach:
                        return True
        return False

    def _complete_use(self, row: int, pending: PendingAction) -> None:
        w = self.w
        name, ag, ob = pending.name, w.agents, w.objects
        if pending.target == TERRAIN_TARGET:
            if not self._drinkable_ground(row):
                self.finish(row, name, FAILURE, "no drinkable ground within reach any more")
                return
            ag.levels[row, 1] = min(1.0, ag.levels[row, 1] + w.config.terrain_drink_water)
            self.finish(row, name, SUCCESS)
            return
        orow = ob.row_of.get(pending.target)
        if orow is None:
            self.finish(row, name, FAILURE, f"object {pending.target} is gone")
            return
        kind = ob.kinds[ob.kind[orow]]
        if not ob.usable()[orow]:
            self.finish(row, name, FAILURE, f"{kind.name} {pending.target} is used up")
            return
        if not self._in_reach(row)[orow]:
            self.finish(row, name, FAILURE, f"{kind.name} {pending.target} is out of reach")
            return
        effect = kind.eat if name == "eat" else kind.drink
        assert effect is not None
        ag.levels[row] = np.clip(
            ag.levels[row] + (effect.food, effect.water, effect.integrity), 0.0, 1.0
        )
        if kind.capacity > 0:
            ob.amount[orow] = max(0.0, ob.amount[orow] - 1.0)
        self.finish(row, name, SUCCESS)

    def _focus_problem(self, row: int) -> str:
        w = self.w
        ob = w.objects
        orow = ob.row_of.get(w.agents.focus[row], -1)
        if orow < 0:
            return "nothing is focused"
        if not ob.perceivable()[orow]:
            return "the focused object is gone"
        d = math.hypot(*(ob.pos[orow] - w.agents.pos[row]))
        if d > w.config.sensing_range:
            return "the focused object is out of sensing range"
        return ""

    def _complete_focus(self, row: int, name: str) -> None:
        w = self.w
        ag, ob = w.agents, w.objects
        current = ob.row_of.get(ag.focus[row], -1)
        if len(ob):
            d = np.hypot(*(ob.pos - ag.pos[row]).T)
            visible = ob.perceivable() & (d <= w.config.sensing_range)
        else:
            d = np.zeros(0)
            visible = np.zeros(0, bool)

        def ordered(mask: np.ndarray) -> np.ndarray:
            rows = np.flatnonzero(mask)
            return rows[np.lexsort((ob.ids[rows], d[rows]))]

        choice = -1
        if name == "focus":
            roots = ordered(visible & (ob.parent < 0))
            choice = int(roots[0]) if len(roots) else -1
            reason = "nothing within sensing range"
        elif name == "focus_next":
            parent = ob.parent[current] if current >= 0 else -1
            siblings = ordered(visible & (ob.parent == parent))
            if len(siblings):
                where = np.flatnonzero(siblings == current)
                choice = int(
                    siblings[(where[0] + 1) % len(siblings)] if len(where) else siblings[0]
                )
            reason = "nothing within sensing range"
        elif name == "focus_part":
            if current < 0:
                reason = "nothing is focused"
            else:
                parts = np.flatnonzero(visible & (ob.parent == current))
                choice = int(parts[0]) if len(parts) else -1  # parts in creation order
                reason = "the focused object has no perceivable parts"
        else:  # focus_parent
            if current < 0:
                reason = "nothing is focused"
            else:
                choice = int(ob.parent[current])
                reason = "the focused object is not part of another"
        if choice < 0:
            self.finish(row, name, FAILURE, reason)
            return
        ag.focus[row] = int(ob.ids[choice])
        self.finish(row, name, SUCCESS)
