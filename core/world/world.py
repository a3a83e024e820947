"""The world: terrain, objects, agents, physics and plant growth, stepped in discrete ticks."""

from __future__ import annotations

import logging
import math
import threading
from collections import deque
from collections.abc import Sequence
from typing import Any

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
from .agents import GRID, LEVEL_NAMES, LOCOMOTION_NAMES, WHEELED, Agents, BodyState, Probe
from .config import WorldConfig
from .errors import WorldError
from .growth import GrowthState, PlantGrowth
from .objects import ObjectKind, Objects
from .physics import Physics
from .sensing import sense
from .terrain import Terrain

log = logging.getLogger("core.world")


def _finite(*values: float) -> bool:
    return all(
        isinstance(v, int | float | np.floating | np.integer) and math.isfinite(v) for v in values
    )


def _segment_distance(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 2) from the segment a-b."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.clip(((points - a) @ ab) / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(points))
    closest = a + t[:, None] * ab
    return np.hypot(*(points - closest).T)


class World:
    """A MicroPsi terrain world (paper §2.2).

    The world owns one seeded numpy Generator (all its randomness) and steps once per tick,
    whatever the number of agents. Agents act by requests (request, set_wheels) that the next
    step starts; results arrive later in results(agent). All public methods are thread-safe.
    """

    def __init__(
        self,
        terrain: Terrain,
        kinds: Sequence[ObjectKind],
        config: WorldConfig | None = None,
        seed: int = 0,
        name: str = "world",
    ) -> None:
        self.name = name
        self.seed = int(seed)
        self.config = config or WorldConfig()
        self.terrain = terrain
        self.objects = Objects(kinds)
        self.agents = Agents()
        self.rng = np.random.default_rng(self.seed)
        self.tick = 0
        self.physics = Physics(terrain)
        self.growth = PlantGrowth()
        self.events: deque[tuple[int, ActionResult]] = deque(maxlen=1000)
        self.lock = threading.RLock()
        self._requests: list[tuple[int, int, str]] = []  # (agent id, arrival, action)
        self._arrivals = 0
        self._seq = 0
        self._warned: set[tuple[int, str, str]] = set()
        self.next_object_id = 1
        self.next_agent_id = 1

    # ---------------------------------------------------------------- objects
    @property
    def gestalts(self) -> tuple[str, ...]:
        """Gestalt names; the Gestalt id agents sense is the index here plus one (0 = none)."""
        return self.objects.gestalts

    def add_object(
        self,
        kind: str,
        x: float,
        y: float,
        parent: int | None = None,
        amount: float | None = None,
        with_parts: bool = True,
        oid: int | None = None,
    ) -> int:
        """Add an object (and its kind's parts); x, y are relative to the parent if given."""
        with self.lock:
            code = self.objects.kind_code(kind)
            if not _finite(x, y):
                raise WorldError(f"object position must be finite numbers, got ({x}, {y})")
            prow = -1
            if parent is not None:
                if parent not in self.objects.row_of:
                    raise WorldError(f"unknown parent object {parent}")
                prow = self.objects.row_of[parent]
                ax, ay = self.objects.pos[prow] + (x, y)
            else:
                ax, ay = x, y
            if not (0 <= ax <= self.terrain.width and 0 <= ay <= self.terrain.height):
                raise WorldError(f"object position ({ax}, {ay}) is off the map")
            k = self.objects.kinds[code]
            if amount is None:
                amount = k.capacity
            if not _finite(amount) or not 0 <= amount <= max(k.capacity, 0.0):
                raise WorldError(f"amount {amount} of a {kind} must be in [0, {k.capacity}]")
            if oid is None:
                oid = self.next_object_id
            elif oid in self.objects.row_of or oid < 1:
                raise WorldError(f"object id {oid} is taken or not positive")
            if k.solid:
                ag = self.agents
                d = np.hypot(ag.pos[:, 0] - ax, ag.pos[:, 1] - ay)
                trapped = np.flatnonzero(ag.alive & (d < k.radius + self.config.agent_radius))
                if len(trapped):
                    raise WorldError(
                        f"a solid {kind} at ({ax}, {ay}) would overlap agent "
                        f"{int(ag.ids[trapped[0]])}"
                    )
            self.next_object_id = max(self.next_object_id, oid + 1)
            row = self.objects.append(oid, code, prow, (x, y), amount)
            if k.solid:
                self.physics.add_object(oid, self.objects.pos[row], k.radius)
            if with_parts:
                for part in k.parts:
                    self.add_object(part.kind, part.dx, part.dy, parent=oid)
            return oid

    def object_row(self, oid: int) -> int:
        """The table row of object ``oid`` in ``objects``; WorldError when there is none."""
        try:
            return self.objects.row_of[oid]
        except KeyError:
            raise WorldError(f"unknown object {oid}") from None

    def remove_object(self, oid: int) -> None:
        """Remove an object with all its parts."""
        with self.lock:
            rows = self.objects.subtree_rows(self.object_row(oid))
            for r in rows:
                self.physics.remove_object(int(self.objects.ids[r]))
            gone = {int(self.objects.ids[r]) for r in rows}
            self.objects.delete_rows(rows)
            for i, f in enumerate(self.agents.focus):
                if f in gone:
                    self.agents.focus[i] = -1

    def move_object(self, oid: int, x: float, y: float) -> None:
        """Move an object with its parts so that its centre is at absolute (x, y).

        Ids, kinds, amounts, table order and the parts' offsets are kept. Refused (WorldError,
        nothing changed) for unknown ids, non-finite numbers, a part off the map, or a solid
        object that would overlap a living agent.
        """
        with self.lock:
            ob = self.objects
            row = self.object_row(oid)
            if not _finite(x, y):
                raise WorldError(f"object position must be finite numbers, got ({x}, {y})")
            rows = ob.subtree_rows(row)
            delta = np.array([x, y], float) - ob.pos[row]
            new = ob.pos[rows] + delta
            size = np.array([self.terrain.width, self.terrain.height])
            off = np.flatnonzero(np.any((new < 0) | (new > size), axis=1))
            if len(off):
                what = "it" if rows[off[0]] == row else f"its part {int(ob.ids[rows[off[0]]])}"
                raise WorldError(f"moving object {oid} to ({x}, {y}) would put {what} off the map")
            solid = rows[ob.k_solid[ob.kind[rows]]]
            ag = self.agents
            for r, p in zip(solid, ob.pos[solid] + delta, strict=True):
                d = np.hypot(ag.pos[:, 0] - p[0], ag.pos[:, 1] - p[1])
                hit = np.flatnonzero(ag.alive & (d < ob.radius[r] + self.config.agent_radius))
                if len(hit):
                    k = ob.kinds[int(ob.kind[r])].name
                    raise WorldError(
                        f"a solid {k} at ({p[0]}, {p[1]}) would overlap agent {int(ag.ids[hit[0]])}"
                    )
            ob.move_rows(row, rows, delta)
            for r in solid:
                i = int(ob.ids[r])
                self.physics.remove_object(i)
                self.physics.add_object(i, ob.pos[r], float(ob.radius[r]))

    def set_object_amount(self, oid: int, amount: float) -> None:
        """Set the uses left of an object (in [0, its kind's capacity])."""
        with self.lock:
            ob = self.objects
            row = self.object_row(oid)
            k = ob.kinds[int(ob.kind[row])]
            if not _finite(amount) or not 0 <= amount <= max(k.capacity, 0.0):
                raise WorldError(f"amount {amount} of a {k.name} must be in [0, {k.capacity}]")
            ob.amount[row] = float(amount)

    def set_object_kind(self, oid: int, kind: str) -> None:
        """Turn an object into another kind in place: same id, parent and position, the new
        kind's parts (fresh ids) and full amount. Agents focused on it lose their focus.
        Refused (nothing changed) for unknown ids or kinds, or when the new kind could not
        stand there (a part off the map, a solid kind over an agent)."""
        with self.lock:
            ob = self.objects
            ob.kind_code(kind)  # unknown kinds raise
            row = self.object_row(oid)
            old = [
                (
                    int(ob.ids[r]),
                    ob.kinds[int(ob.kind[r])].name,
                    int(ob.ids[int(ob.parent[r])]) if ob.parent[r] >= 0 else None,
                    float(ob.rel[r, 0]),
                    float(ob.rel[r, 1]),
                    float(ob.amount[r]),
                )
                for r in ob.subtree_rows(row)
            ]
            focus = list(self.agents.focus)
            next_id = self.next_object_id
            _i, _k, parent, rx, ry, _a = old[0]
            self.remove_object(oid)
            try:
                self.add_object(kind, rx, ry, parent=parent, oid=oid)
            except WorldError:
                if oid in ob.row_of:
                    self.remove_object(oid)
                for i, k, par, x, y, amount in old:
                    self.add_object(k, x, y, parent=par, amount=amount, with_parts=False, oid=i)
                self.agents.focus[:] = focus
                self.next_object_id = next_id
                raise

    # ----------------------------------------------------------------- agents
    def add_agent(
        self,
        x: float | None = None,
        y: float | None = None,
        locomotion: str = "grid",
        heading: float = 0.0,
        name: str | None = None,
        aid: int | None = None,
    ) -> int:
        """Add an agent; without x, y it goes to a random free passable cell (world rng).
        Grid agents are put on the centre of their cell."""
        with self.lock:
            if locomotion not in LOCOMOTION_NAMES:
                raise WorldError(f"unknown locomotion {locomotion!r} (use 'grid' or 'wheels')")
            if not _finite(heading):
                raise WorldError(f"heading must be a finite number, got {heading}")
            mode = LOCOMOTION_NAMES[locomotion]
            if x is None or y is None:
                x, y = self.random_free_position()
            if not _finite(x, y):
                raise WorldError(f"agent position must be finite numbers, got ({x}, {y})")
            if mode == GRID:
                row, col, _ = self.terrain.cells(np.array([x, y]))
                x, y = self.terrain.cell_centre(int(row), int(col))
            problem = self._placement_problem(np.array([x, y], float))
            if problem:
                raise WorldError(f"cannot place an agent at ({x}, {y}): {problem}")
            if aid is None:
                aid = self.next_agent_id
            elif aid in self.agents.row_of or aid < 1:
                raise WorldError(f"agent id {aid} is taken or not positive")
            self.next_agent_id = max(self.next_agent_id, aid + 1)
            name = name or f"agent{aid}"
            self.agents.append(aid, name, mode, (x, y), heading, (1.0, 1.0, 1.0))
            self.physics.add_agent(
                aid, np.array([x, y]), heading, self.config.agent_radius, kinematic=mode == GRID
            )
            return aid

    def remove_agent(self, aid: int) -> None:
        with self.lock:
            row = self._row(aid)
            self.physics.remove_agent(aid)
            self.agents.delete(row)
            self.physics.reindex_rows()
            self._requests = [r for r in self._requests if r[0] != aid]

    def move_agent(self, aid: int, x: float, y: float) -> None:
        """Move a living agent to (x, y) (grid agents to the centre of that cell).

        Id, name, heading, levels, focus and table order are kept; a running action, queued
        requests, wheel commands and motion are dropped (the agent stands still). Refused
        (WorldError, nothing changed) for unknown or dead agents, non-finite numbers, points
        off the map and places where it could not stand (impassable, overlapping).
        """
        with self.lock:
            row = self._row(aid)
            if not _finite(x, y):
                raise WorldError(f"agent position must be finite numbers, got ({x}, {y})")
            ag = self.agents
            if not ag.alive[row]:
                raise WorldError(f"agent {aid} is dead and cannot be moved")
            if not (0 <= x <= self.terrain.width and 0 <= y <= self.terrain.height):
                raise WorldError(f"agent position ({x}, {y}) is off the map")
            p = np.array([x, y], float)
            if ag.mode[row] == GRID:
                r, c, _ = self.terrain.cells(p)
                p = np.array(self.terrain.cell_centre(int(r), int(c)), float)
            problem = self._placement_problem(p, aid)
            if problem:
                raise WorldError(f"cannot move agent {aid} to ({p[0]}, {p[1]}): {problem}")
            ag.pos[row] = p
            ag.pending[row] = None
            ag.probe[row] = None
            ag.dest[row] = np.nan
            ag.drive[row] = 0.0
            ag.wheels[row] = 0.0
            self._requests = [q for q in self._requests if q[0] != aid]
            self.physics.place(aid, (float(p[0]), float(p[1])))
            if ag.mode[row] == WHEELED:
                self.physics.set_drive(aid, 0.0, 0.0, True)
            else:
                self.physics.set_velocity(aid, (0.0, 0.0))

    def _placement_problem(self, p: np.ndarray, ignore: int = -1) -> str:
        """Why an agent could not stand at p ('' if it can)."""
        r = self.config.agent_radius
        t = self.terrain
        if not (r <= p[0] <= t.width - r and r <= p[1] <= t.height - r):
            return "too close to the edge of the map"
        code = int(t.codes_at(p))
        if not t.passable[code]:
            return f"terrain {t.types[code].name!r} is impassable"
        # Impassable neighbour cells must not overlap the body either.
        lo = np.floor((p - r) / t.cell_size).astype(int)
        hi = np.floor((p + r) / t.cell_size).astype(int)
        for row in range(max(lo[1], 0), min(hi[1], t.rows - 1) + 1):
            for col in range(max(lo[0], 0), min(hi[0], t.cols - 1) + 1):
                if not t.passable[t.codes[row, col]]:
                    cx = np.clip(p[0], col * t.cell_size, (col + 1) * t.cell_size)
                    cy = np.clip(p[1], row * t.cell_size, (row + 1) * t.cell_size)
                    if math.hypot(p[0] - cx, p[1] - cy) < r:
                        return f"overlaps impassable {t.types[t.codes[row, col]].name!r}"
        ob = self.objects
        if len(ob):
            solid = ob.k_solid[ob.kind]
            d = np.hypot(*(ob.pos - p).T)
            hit = np.flatnonzero(solid & (d < ob.radius + r))
            if len(hit):
                k = ob.kinds[ob.kind[hit[0]]].name
                return f"overlaps {k} {int(ob.ids[hit[0]])}"
        ag = self.agents
        others = np.flatnonzero((ag.ids != ignore) & ag.alive)
        if len(others):
            d = np.hypot(*(ag.pos[others] - p).T)
            hit = others[d < 2 * r]
            if len(hit):
                return f"overlaps agent {int(ag.ids[hit[0]])}"
        return ""

    def random_free_position(self, tries: int = 1000) -> tuple[float, float]:
        """A random cell centre where an agent can stand (draws from the world rng)."""
        with self.lock:
            cells = np.argwhere(self.terrain.passable[self.terrain.codes])
            if len(cells) == 0:
                raise WorldError("the map has no passable cell")
            for _ in range(tries):
                row, col = cells[self.rng.integers(len(cells))]
                p = self.terrain.cell_centre(int(row), int(col))
                if not self._placement_problem(np.array(p)):
                    return p
            raise WorldError(f"found no free position in {tries} tries")

    def _row(self, aid: int) -> int:
        try:
            return self.agents.row_of[aid]
        except KeyError:
            raise WorldError(f"unknown agent {aid}") from None

    def body(self, aid: int) -> BodyState:
        """A snapshot of one agent's body."""
        with self.lock:
            row = self._row(aid)
            ag = self.agents
            pending = ag.pending[row]
            return BodyState(
                id=aid,
                name=ag.names[row],
                locomotion="grid" if ag.mode[row] == GRID else "wheels",
                x=float(ag.pos[row, 0]),
                y=float(ag.pos[row, 1]),
                heading=float(ag.heading[row]),
                food=float(ag.levels[row, 0]),
                water=float(ag.levels[row, 1]),
                integrity=float(ag.levels[row, 2]),
                alive=bool(ag.alive[row]),
                damage=float(ag.damage[row]),
                pending=pending.name if pending else None,
            )

    def set_levels(self, aid: int, **levels: float) -> None:
        """Set body levels by name (food, water, integrity), e.g. to start hungry."""
        with self.lock:
            row = self._row(aid)
            for key, value in levels.items():
                if key not in LEVEL_NAMES:
                    raise WorldError(f"unknown body level {key!r} (known: {LEVEL_NAMES})")
                if not _finite(value) or not 0 < value <= 1:
                    raise WorldError(f"{key} must be in (0, 1], got {value}")
            for key, value in levels.items():
                self.agents.levels[row, LEVEL_NAMES.index(key)] = value

    # --------------------------------------------------------------- requests
    def request(self, aid: int, action: str) -> ActionResult | None:
        """Ask for a discrete action; the next step starts it. Returns a failure result at once
        for an unknown agent or action name (also logged), else None (the result comes later)."""
        with self.lock:
            if aid not in self.agents.row_of:
                return self._reject(aid, action, f"unknown agent {aid}")
            if action not in ACTIONS:
                return self._reject(aid, action, f"unknown action {action!r}")
            self._requests.append((aid, self._arrivals, action))
            self._arrivals += 1
            return None

    def _reject(self, aid: int, action: str, reason: str) -> ActionResult:
        # A net that keeps asking would flood the log: warn once per agent, name and reason.
        key = (aid, action, reason)
        level = logging.DEBUG if key in self._warned else logging.WARNING
        self._warned.add(key)
        log.log(level, "agent %s: %s failed: %s", aid, action, reason)
        res = self._result(action, FAILURE, reason, self.tick + 1)
        row = self.agents.row_of.get(aid)
        if row is not None:
            self.agents.results[row][action] = res
        self.events.append((aid, res))
        return res

    def set_wheels(self, aid: int, left: float, right: float) -> None:
        """Set a wheeled agent's wheel speeds (each clipped to [-1, 1] of the maximum speed);
        they stay until changed. Wheel speeds on a grid agent are refused with a failure
        result on wheel_left/wheel_right."""
        with self.lock:
            row = self._row(aid)
            if not _finite(left, right):
                raise WorldError(f"wheel speeds must be finite, got ({left}, {right})")
            if self.agents.mode[row] != WHEELED and (left or right):
                for name in WHEELS:
                    self._reject(aid, name, "this agent moves on the grid, not on wheels")
                return
            self.agents.wheels[row] = np.clip([left, right], -1.0, 1.0)

    def results(self, aid: int) -> dict[str, ActionResult]:
        """The latest result of each action name of an agent."""
        with self.lock:
            return dict(self.agents.results[self._row(aid)])

    def _result(self, action: str, outcome: int, reason: str, tick: int) -> ActionResult:
        self._seq += 1
        return ActionResult(action, outcome, tick, reason, self._seq)

    def _finish(self, row: int, action: str, outcome: int, reason: str = "") -> None:
        res = self._result(action, outcome, reason, self.tick)
        self.agents.results[row][action] = res
        aid = int(self.agents.ids[row])
        self.events.append((aid, res))
        if outcome == FAILURE:
            log.debug("tick %d agent %d: %s failed: %s", self.tick, aid, action, reason)

    # ------------------------------------------------------------------- step
    def step(self, n: int = 1) -> None:
        """Advance the simulation by n ticks."""
        for _ in range(n):
            with self.lock:
                self._step()

    def _step(self) -> None:
        self.tick += 1
        ag = self.agents
        requests, self._requests = sorted(self._requests), []
        for aid, _, action in requests:
            row = ag.row_of.get(aid)
            if row is not None:
                self._start(row, action)
        before = ag.pos.copy()
        self._drive_wheels()
        self.physics.step()
        self.physics.read_poses(ag.row_of, ag.pos, ag.heading)
        ag.moved = np.hypot(*(ag.pos - before).T) if len(ag) else np.zeros(0)
        self._wheel_feedback()
        for row in range(len(ag)):
            pending = ag.pending[row]
            if pending is not None:
                pending.remaining -= 1
                if pending.remaining <= 0:
                    ag.pending[row] = None
                    self._complete(row, pending)
        self._update_bodies()
        self._grow()

    def _start(self, row: int, action: str) -> None:
        ag = self.agents
        if not ag.alive[row]:
            self._finish(row, action, FAILURE, "the agent is dead")
            return
        pending = ag.pending[row]
        if pending is not None:
            if pending.name != action:  # the same request again just continues the action
                self._finish(row, action, FAILURE, f"busy with {pending.name}")
            return
        cfg = self.config
        if action in GRID_MOVES:
            self._start_move(row, action)
        elif action in ("eat", "drink"):
            target = self._use_target(row, action)
            if target == -1:
                what = "edible" if action == "eat" else "drinkable"
                self._finish(row, action, FAILURE, f"nothing {what} within reach")
                return
            ticks = cfg.eat_ticks if action == "eat" else cfg.drink_ticks
            ag.pending[row] = PendingAction(action, ticks, self.tick, target)
        elif action == "probe":
            problem = self._focus_problem(row)
            if problem:
                self._finish(row, action, FAILURE, problem)
                return
            ag.pending[row] = PendingAction(action, cfg.probe_ticks, self.tick, ag.focus[row])
        else:
            ag.pending[row] = PendingAction(action, cfg.focus_ticks, self.tick)

    def _start_move(self, row: int, action: str) -> None:
        ag, t, cfg = self.agents, self.terrain, self.config
        if ag.mode[row] != GRID:
            self._finish(row, action, FAILURE, "this agent moves on wheels, not on the grid")
            return
        direction = np.array(GRID_MOVES[action], float)
        start = ag.pos[row].copy()
        dest = start + direction * t.cell_size
        code = t.code_at(float(dest[0]), float(dest[1]))
        if code < 0:
            self._finish(row, action, FAILURE, "the edge of the world")
            return
        if not t.passable[code]:
            self._finish(row, action, FAILURE, f"impassable terrain {t.types[code].name!r}")
            return
        r = cfg.agent_radius
        ob = self.objects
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
                    self._finish(row, action, FAILURE, f"blocked by {kind} {int(ob.ids[j])}")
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
                self._finish(row, action, FAILURE, f"blocked by agent {int(ag.ids[hit.min()])}")
                return
        here = t.locomotion[t.code_at(float(start[0]), float(start[1]))]
        factor = min(here, t.locomotion[code])
        # The slower of the two cells sets the pace; the epsilon keeps 4 / 0.8 at 5 ticks.
        ticks = max(1, math.ceil(cfg.grid_move_ticks / factor - 1e-9))
        aid = int(ag.ids[row])
        heading = math.atan2(direction[1], direction[0])
        ag.heading[row] = heading
        self.physics.place(aid, (float(start[0]), float(start[1])), heading)
        v = (dest - start) / ticks
        self.physics.set_velocity(aid, (float(v[0]), float(v[1])))
        ag.pending[row] = PendingAction(
            action, ticks, self.tick, -1, (float(dest[0]), float(dest[1]))
        )
        ag.dest[row] = dest

    def _drive_wheels(self) -> None:
        ag = self.agents
        rows = np.flatnonzero((ag.mode == WHEELED) & ag.alive)
        if len(rows) == 0:
            return
        cfg, t = self.config, self.terrain
        factor = t.locomotion[t.codes_on_map(ag.pos[rows])]
        left, right = ag.wheels[rows, 0], ag.wheels[rows, 1]
        speed = 0.5 * (left + right) * cfg.max_wheel_speed * factor
        omega = (right - left) * cfg.max_wheel_speed * factor / (2.0 * cfg.agent_radius)
        new = np.column_stack([speed, omega])
        changed = (new != ag.drive[rows]).any(axis=1)
        for i in np.flatnonzero(changed):
            row = rows[i]
            self.physics.set_drive(int(ag.ids[row]), float(speed[i]), float(omega[i]), True)
        ag.drive[rows] = new

    def _wheel_feedback(self) -> None:
        ag, cfg = self.agents, self.config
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
                        name, SUCCESS if good else FAILURE, reason, self.tick
                    )

    def _complete(self, row: int, pending: PendingAction) -> None:
        name = pending.name
        if name in GRID_MOVES:
            assert pending.dest is not None
            aid = int(self.agents.ids[row])
            self.physics.set_velocity(aid, (0.0, 0.0))
            self.physics.place(aid, pending.dest)
            self.agents.pos[row] = pending.dest
            self.agents.dest[row] = np.nan
            self._finish(row, name, SUCCESS)
        elif name in ("eat", "drink"):
            self._complete_use(row, pending)
        elif name == "probe":
            problem = self._focus_problem(row)
            if problem or self.agents.focus[row] != pending.target:
                self._finish(row, name, FAILURE, problem or "focus changed")
                return
            ob = self.objects
            orow = ob.row_of[pending.target]
            parts = int(((ob.parent == orow) & ob.perceivable()).sum())
            self.agents.probe[row] = Probe(pending.target, float(ob.amount[orow]), parts)
            self._finish(row, name, SUCCESS)
        elif name in FOCUS_ACTIONS:
            self._complete_focus(row, name)

    # ----------------------------------------------------- using and focusing
    def _in_reach(self, row: int) -> np.ndarray:
        """Objects within reach; a part counts as within reach when its whole is (the agent
        can pick any nut from a bush it stands at)."""
        ob = self.objects
        if not len(ob):
            return np.zeros(0, bool)
        d = np.hypot(*(ob.pos - self.agents.pos[row]).T)
        near = d - ob.radius - self.config.agent_radius <= self.config.reach
        return near[ob.root]

    def _use_target(self, row: int, action: str) -> int:
        """Object id to eat/drink from (focused one first, else nearest), TERRAIN_TARGET for
        drinkable ground within reach, or -1."""
        ob = self.objects
        if len(ob):
            able = ob.k_edible if action == "eat" else ob.k_drinkable
            ok = able[ob.kind] & ob.perceivable() & ob.usable() & self._in_reach(row)
            rows = np.flatnonzero(ok)
            if len(rows):
                focus = ob.row_of.get(self.agents.focus[row], -1)
                if focus in rows:
                    return int(ob.ids[focus])
                d = np.hypot(*(ob.pos[rows] - self.agents.pos[row]).T)
                return int(ob.ids[rows[np.lexsort((ob.ids[rows], d))[0]]])
        if action == "drink" and self._drinkable_ground(row):
            return TERRAIN_TARGET
        return -1

    def _drinkable_ground(self, row: int) -> bool:
        t = self.terrain
        p = self.agents.pos[row]
        reach = self.config.agent_radius + self.config.reach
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
        name, ag, ob = pending.name, self.agents, self.objects
        if pending.target == TERRAIN_TARGET:
            if not self._drinkable_ground(row):
                self._finish(row, name, FAILURE, "no drinkable ground within reach any more")
                return
            ag.levels[row, 1] = min(1.0, ag.levels[row, 1] + self.config.terrain_drink_water)
            self._finish(row, name, SUCCESS)
            return
        orow = ob.row_of.get(pending.target)
        if orow is None:
            self._finish(row, name, FAILURE, f"object {pending.target} is gone")
            return
        kind = ob.kinds[ob.kind[orow]]
        if not ob.usable()[orow]:
            self._finish(row, name, FAILURE, f"{kind.name} {pending.target} is used up")
            return
        if not self._in_reach(row)[orow]:
            self._finish(row, name, FAILURE, f"{kind.name} {pending.target} is out of reach")
            return
        effect = kind.eat if name == "eat" else kind.drink
        assert effect is not None
        ag.levels[row] = np.clip(
            ag.levels[row] + (effect.food, effect.water, effect.integrity), 0.0, 1.0
        )
        if kind.capacity > 0:
            ob.amount[orow] = max(0.0, ob.amount[orow] - 1.0)
        self._finish(row, name, SUCCESS)

    def _focus_problem(self, row: int) -> str:
        ob = self.objects
        orow = ob.row_of.get(self.agents.focus[row], -1)
        if orow < 0:
            return "nothing is focused"
        if not ob.perceivable()[orow]:
            return "the focused object is gone"
        d = math.hypot(*(ob.pos[orow] - self.agents.pos[row]))
        if d > self.config.sensing_range:
            return "the focused object is out of sensing range"
        return ""

    def _complete_focus(self, row: int, name: str) -> None:
        ag, ob = self.agents, self.objects
        current = ob.row_of.get(ag.focus[row], -1)
        if len(ob):
            d = np.hypot(*(ob.pos - ag.pos[row]).T)
            visible = ob.perceivable() & (d <= self.config.sensing_range)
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
            self._finish(row, name, FAILURE, reason)
            return
        ag.focus[row] = int(ob.ids[choice])
        self._finish(row, name, SUCCESS)

    # ---------------------------------------------------------- body and growth
    def _update_bodies(self) -> None:
        ag, cfg, t, ob = self.agents, self.config, self.terrain, self.objects
        rows = np.flatnonzero(ag.alive)
        if len(rows) == 0:
            return
        pos = ag.pos[rows]
        moved = ag.moved[rows]
        damage = t.hazard[t.codes_on_map(pos)]
        if len(ob):
            hurts = ob.hurting_rows()
            hurts = hurts[ob.perceivable_rows(hurts)]
            if len(hurts):
                d = np.hypot(*(pos[:, None, :] - ob.pos[None, hurts, :]).transpose(2, 0, 1))
                touching = d <= ob.radius[hurts] + cfg.agent_radius + cfg.touch_margin
                damage = damage + touching @ ob.k_contact[ob.kind[hurts]]
        ag.damage[rows] = damage
        levels = ag.levels[rows]
        levels[:, 0] -= cfg.food_decay + cfg.move_food_cost * moved
        levels[:, 1] -= cfg.water_decay + cfg.move_water_cost * moved
        levels[:, 2] -= cfg.integrity_decay + damage
        ag.levels[rows] = np.maximum(levels, 0.0)
        for row in rows[(levels <= 0.0).any(axis=1)]:
            self._die(int(row))

    def _die(self, row: int) -> None:
        ag = self.agents
        ag.alive[row] = False
        ag.wheels[row] = 0.0
        ag.drive[row] = 0.0
        ag.dest[row] = np.nan
        pending = ag.pending[row]
        ag.pending[row] = None
        if pending is not None:
            self._finish(row, pending.name, FAILURE, "the agent died")
        aid = int(ag.ids[row])
        exhausted = [n for n, v in zip(LEVEL_NAMES, ag.levels[row], strict=True) if v <= 0]
        log.info("tick %d: agent %d died (%s exhausted)", self.tick, aid, ", ".join(exhausted))
        # A dead body leaves the physics so it no longer blocks anyone.
        self.physics.remove_agent(aid)

    def growth_state(self) -> GrowthState:
        """The input of the plant-growth component for this tick."""
        ob = self.objects
        return GrowthState(ob.amount.copy(), ob.capacity, ob.regrow)

    def _grow(self) -> None:
        if len(self.objects):
            self.objects.amount = self.growth.step(self.growth_state()).amount

    # ------------------------------------------------------------------ views
    def sense(self, aid: int, near_slots: int = 3) -> dict[str, float]:
        """DataSource values of an agent's senses and body (feedback is the adapter's job)."""
        with self.lock:
            return sense(self, self._row(aid), near_slots)

    def terrain_codes(self) -> np.ndarray:
        """2D int array of terrain codes; [row, col], row 0 = south (y = 0)."""
        return self.terrain.codes.copy()

    def objects_view(self) -> dict[str, np.ndarray]:
        """Arrays over all objects (one row each) for rendering."""
        with self.lock:
            ob = self.objects
            return {
                "id": ob.ids.copy(),
                "kind": ob.kind.copy(),
                "parent": ob.parent.copy(),
                "pos": ob.pos.copy(),
                "gestalt": ob.gestalt,
                "colour": ob.k_colour[ob.kind],
                "radius": ob.radius,
                "amount": ob.amount.copy(),
                "perceivable": ob.perceivable(),
            }

    def agents_view(self) -> dict[str, np.ndarray]:
        """Arrays over all agents: id, pos, heading, alive, locomotion (0 grid, 1 wheels),
        levels (food, water, integrity)."""
        with self.lock:
            ag = self.agents
            return {
                "id": ag.ids.copy(),
                "pos": ag.pos.copy(),
                "heading": ag.heading.copy(),
                "alive": ag.alive.copy(),
                "locomotion": ag.mode.copy(),
                "levels": ag.levels.copy(),
            }

    def paint_terrain(self, row: int, col: int, name: str) -> None:
        """Set one cell's terrain type (for an editor); refused if it would trap an agent."""
        with self.lock:
            code = self.terrain.code_of(name)
            t = self.terrain
            if not (0 <= row < t.rows and 0 <= col < t.cols):
                raise WorldError(f"cell ({row}, {col}) is off the map")
            old = int(t.codes[row, col])
            t.codes[row, col] = code
            if not t.passable[code]:
                for i in np.flatnonzero(self.agents.alive):
                    problem = self._placement_problem(self.agents.pos[i], int(self.agents.ids[i]))
                    if problem:
                        t.codes[row, col] = old
                        raise WorldError(
                            f"painting {name!r} at ({row}, {col}) would trap agent "
                            f"{int(self.agents.ids[i])}"
                        )
            if t.passable[old] != t.passable[code]:
                self.physics.set_terrain(t)

    def paint_brush(self, x: float, y: float, name: str, brush: int = 1) -> int:
        """Paint the square of side 2·brush − 1 cells centred on the cell under world point
        (x, y) (clipped at the map's edges); return the number of cells changed.

        Cells whose change would trap an agent are skipped. Refused (WorldError, nothing
        changed) for an unknown type, a point off the map, a brush that is not an integer
        >= 1, or when every cell to change was skipped.
        """
        with self.lock:
            t = self.terrain
            code = t.code_of(name)  # unknown names raise
            if not _finite(x, y):
                raise WorldError(f"paint position must be finite numbers, got ({x}, {y})")
            if not (0 <= x < t.width and 0 <= y < t.height):
                raise WorldError(f"({x}, {y}) is off the map")
            if isinstance(brush, bool) or not isinstance(brush, int | np.integer) or brush < 1:
                raise WorldError(f"brush must be an integer >= 1, got {brush!r}")
            col, row = int(x // t.cell_size), int(y // t.cell_size)
            r = int(brush) - 1
            changed, refused = 0, ""
            passable_changed = False
            for rr in range(max(0, row - r), min(t.rows, row + r + 1)):
                for cc in range(max(0, col - r), min(t.cols, col + r + 1)):
                    old = int(t.codes[rr, cc])
                    if old == code:
                        continue
                    t.codes[rr, cc] = code
                    if not t.passable[code]:
                        trapped = self._trapped_agent()
                        if trapped is not None:
                            t.codes[rr, cc] = old
                            refused = (
                                f"painting {name!r} at ({rr}, {cc}) would trap agent {trapped}"
                            )
                            continue
                    changed += 1
                    passable_changed |= bool(t.passable[old] != t.passable[code])
            if passable_changed:
                self.physics.set_terrain(t)  # once for the whole stroke
            if not changed and refused:
                raise WorldError(refused)
            return changed

    def _trapped_agent(self) -> int | None:
        """The id of a living agent that could not stand where it is, else None."""
        for i in np.flatnonzero(self.agents.alive):
            if self._placement_problem(self.agents.pos[i], int(self.agents.ids[i])):
                return int(self.agents.ids[i])
        return None

    def state_arrays(self) -> dict[str, Any]:
        """The numeric state, for comparing runs bit for bit."""
        with self.lock:
            ag, ob = self.agents, self.objects
            return {
                "tick": self.tick,
                "agent_pos": ag.pos.copy(),
                "heading": ag.heading.copy(),
                "levels": ag.levels.copy(),
                "alive": ag.alive.copy(),
                "object_amount": ob.amount.copy(),
                "object_pos": ob.pos.copy(),
                "rng": self.rng.bit_generator.state,
            }
