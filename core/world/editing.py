"""Editing a world: adding, moving, changing and removing objects, agents and terrain.

Every call is validated and refused with ``WorldError`` (nothing changed) for bad input; see
docs/world.md. ``World`` inherits these methods; they run under the world's lock.
"""

from __future__ import annotations

import math
import threading
from typing import TYPE_CHECKING, Any

import numpy as np

from core.validation import MAX_MAGNITUDE, describe, text_error

from .agents import GRID, LEVEL_NAMES, LOCOMOTION_NAMES, WHEELED, Agents
from .config import WorldConfig, fastest_motion
from .errors import WorldError
from .objects import Objects
from .physics import Physics
from .terrain import Terrain

if TYPE_CHECKING:
    from .machine import ActionMachine


def finite(*values: float) -> bool:
    """Whether every value is a finite int or float (numpy scalars included; not bool)."""
    try:
        return all(
            isinstance(v, int | float | np.floating | np.integer)
            and not isinstance(v, bool)
            and math.isfinite(v)
            for v in values
        )
    except OverflowError:  # an int beyond float's range
        return False


class WorldEditing:
    """The editing half of ``World`` (a mixin: the tables are the world's own)."""

    lock: threading.RLock
    config: WorldConfig
    terrain: Terrain
    objects: Objects
    agents: Agents
    physics: Physics
    substeps: int
    machine: ActionMachine
    rng: np.random.Generator
    minds: dict[int, Any]
    next_object_id: int
    next_agent_id: int

    # ---------------------------------------------------------------- objects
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
            if not finite(x, y):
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
            if not finite(amount) or not 0 <= amount <= max(k.capacity, 0.0):
                raise WorldError(f"amount {amount} of a {kind} must be in [0, {k.capacity}]")
            if oid is None:
                oid = self.next_object_id
            elif oid in self.objects.row_of or oid < 1:
                raise WorldError(f"object id {oid} is taken or not positive")
            if k.solid:
                hit = self._agent_under(np.array([ax, ay], float), k.radius)
                if hit is not None:
                    raise WorldError(f"a solid {kind} at ({ax}, {ay}) would overlap agent {hit}")
            self.next_object_id = max(self.next_object_id, oid + 1)
            row = self.objects.append(oid, code, prow, (x, y), amount)
            if k.solid:
                self.physics.add_object(oid, self.objects.pos[row], k.radius)
            if with_parts:
                for part in k.parts:
                    self.add_object(part.kind, part.dx, part.dy, parent=oid)
            return oid

    def _agent_under(self, p: np.ndarray, radius: float) -> int | None:
        """The id of a living agent that a solid disc at p would overlap, where it stands or
        where its grid move ends (so it never walks into the object), else None."""
        ag = self.agents
        reach = radius + self.config.agent_radius
        for spots in (ag.pos, ag.dest):
            with np.errstate(invalid="ignore"):
                d = np.hypot(spots[:, 0] - p[0], spots[:, 1] - p[1])
                hit = np.flatnonzero(ag.alive & (d < reach))
            if len(hit):
                return int(ag.ids[hit[0]])
        return None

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
            if not finite(x, y):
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
            for r, p in zip(solid, ob.pos[solid] + delta, strict=True):
                hit = self._agent_under(p, float(ob.radius[r]))
                if hit is not None:
                    k = ob.kinds[int(ob.kind[r])].name
                    raise WorldError(f"a solid {k} at ({p[0]}, {p[1]}) would overlap agent {hit}")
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
            if not finite(amount) or not 0 <= amount <= max(k.capacity, 0.0):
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
        slack: float = 0.0,
        snap: bool = True,
    ) -> int:
        """Add an agent; without x, y it goes to a random free passable cell (world rng).
        Grid agents are put on the centre of their cell (unless ``snap`` is false: a saved
        body, mid-move). ``slack``: how far the body may overlap others (a saved body loads
        with ``contact_slack()``). A point off the map is refused, never moved onto it."""
        with self.lock:
            if locomotion not in LOCOMOTION_NAMES:
                raise WorldError(f"unknown locomotion {locomotion!r} (use 'grid' or 'wheels')")
            if not finite(heading) or abs(heading) > MAX_MAGNITUDE:
                raise WorldError(f"heading must be a finite number, got {heading}")
            mode = LOCOMOTION_NAMES[locomotion]
            if x is None or y is None:
                x, y = self.random_free_position()
            if not finite(x, y):
                raise WorldError(f"agent position must be finite numbers, got ({x}, {y})")
            t = self.terrain
            if not (0 <= x <= t.width and 0 <= y <= t.height):
                raise WorldError(f"cannot place an agent at ({x}, {y}): it is off the map")
            at = f"({x}, {y})"
            if mode == GRID and snap:
                row, col, _ = t.cells(np.array([x, y]))
                cx, cy = t.cell_centre(int(row), int(col))
                if (cx, cy) != (x, y):
                    at += f" (the centre of its cell, ({cx}, {cy}))"
                x, y = cx, cy
            problem = self._placement_problem(np.array([x, y], float), slack=slack)
            if problem:
                raise WorldError(f"cannot place an agent at {at}: {problem}")
            if aid is None:
                aid = self.next_agent_id
            elif aid in self.agents.row_of or aid < 1:
                raise WorldError(f"agent id {aid} is taken or not positive")
            if name is not None and (not isinstance(name, str) or text_error(name)):
                raise WorldError(
                    f"an agent's name must be text that can be saved, got {describe(name)}"
                )
            self.next_agent_id = max(self.next_agent_id, aid + 1)
            name = name or f"agent{aid}"
            self.agents.append(aid, name, mode, (x, y), heading, (1.0, 1.0, 1.0))
            self.physics.add_agent(
                aid, np.array([x, y]), heading, self.config.agent_radius, kinematic=mode == GRID
            )
            return aid

    def remove_agent(self, aid: int) -> None:
        """Take an agent's body out of the world."""
        with self.lock:
            row = self._row(aid)
            self.physics.remove_agent(aid)
            self.agents.delete(row)
            self.physics.reindex_rows()
            self.machine.drop(aid)
            self.minds.pop(aid, None)

    def move_agent(self, aid: int, x: float, y: float) -> None:
        """Move a living agent to (x, y) (grid agents to the centre of that cell).

        Id, name, heading, levels, focus and table order are kept; a running action, queued
        requests, wheel commands and motion are dropped (the agent stands still). Refused
        (WorldError, nothing changed) for unknown or dead agents, non-finite numbers, points
        off the map and places where it could not stand (impassable, overlapping).
        """
        with self.lock:
            row = self._row(aid)
            if not finite(x, y):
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
            self.machine.drop(aid)
            self.physics.place(aid, (float(p[0]), float(p[1])))
            if ag.mode[row] == WHEELED:
                self.physics.set_drive(aid, 0.0, 0.0, True)
            else:
                self.physics.set_velocity(aid, (0.0, 0.0))

    def step_length(self) -> float:
        """The longest way a body moves in one physics step (at most STEP_FRACTION of its
        radius): how far it can press into a wall or an object before the contact stops it."""
        return fastest_motion(self.config, self.terrain.cell_size) / self.substeps

    def contact_slack(self) -> float:
        """How far a body already in the world may overlap what it touches: two bodies can
        meet head on, each a physics step deep (walls and objects: one step, see
        ``ground_problem``). Checks of bodies that exist (loading a saved one, painting near
        one) allow it; placing a new body allows none."""
        return 2.0 * self.step_length()

    def ground_problem(self, p: np.ndarray, slack: float = 0.0) -> str:
        """Why the ground at p could not carry an agent ('' if it can): the map's edge,
        impassable terrain under or beside the body. ``slack``: overlap allowed, at most one
        physics step (less than the radius: the centre never reaches a wall)."""
        r = self.config.agent_radius
        t = self.terrain
        slack = min(slack, self.step_length())
        edge = r - slack
        if not (edge <= p[0] <= t.width - edge and edge <= p[1] <= t.height - edge):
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
                    if math.hypot(p[0] - cx, p[1] - cy) < r - slack:
                        return f"overlaps impassable {t.types[t.codes[row, col]].name!r}"
        return ""

    def _placement_problem(self, p: np.ndarray, ignore: int = -1, slack: float = 0.0) -> str:
        """Why an agent could not stand at p ('' if it can); ``slack``: overlap allowed."""
        problem = self.ground_problem(p, slack)
        if problem:
            return problem
        r = self.config.agent_radius
        ob = self.objects
        if len(ob):
            solid = ob.k_solid[ob.kind]
            d = np.hypot(*(ob.pos - p).T)
            # an object stands still: a body presses into it one step deep at most
            hit = np.flatnonzero(solid & (d < ob.radius + r - min(slack, self.step_length())))
            if len(hit):
                k = ob.kinds[ob.kind[hit[0]]].name
                return f"overlaps {k} {int(ob.ids[hit[0]])}"
        ag = self.agents
        others = np.flatnonzero((ag.ids != ignore) & ag.alive)
        if len(others):
            d = np.hypot(*(ag.pos[others] - p).T)
            hit = others[d < 2 * r - slack]
            if len(hit):
                return f"overlaps agent {int(ag.ids[hit[0]])}"
        return ""

    def random_free_position(
        self, tries: int = 1000, rng: np.random.Generator | None = None
    ) -> tuple[float, float]:
        """A random cell centre where an agent can stand, drawn from ``rng`` (default: the
        world's generator)."""
        rng = self.rng if rng is None else rng
        with self.lock:
            cells = np.argwhere(self.terrain.passable[self.terrain.codes])
            if len(cells) == 0:
                raise WorldError("the map has no passable cell")
            for _ in range(tries):
                row, col = cells[rng.integers(len(cells))]
                p = self.terrain.cell_centre(int(row), int(col))
                if not self._placement_problem(np.array(p)):
                    return p
            raise WorldError(f"found no free position in {tries} tries")

    def _row(self, aid: int) -> int:
        try:
            return self.agents.row_of[aid]
        except KeyError:
            raise WorldError(f"unknown agent {aid}") from None

    def set_levels(self, aid: int, **levels: float) -> None:
        """Set body levels by name (food, water, integrity), e.g. to start hungry."""
        with self.lock:
            row = self._row(aid)
            for key, value in levels.items():
                if key not in LEVEL_NAMES:
                    raise WorldError(f"unknown body level {key!r} (known: {LEVEL_NAMES})")
                if not finite(value) or not 0 < value <= 1:
                    raise WorldError(f"{key} must be in (0, 1], got {value}")
            for key, value in levels.items():
                self.agents.levels[row, LEVEL_NAMES.index(key)] = value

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
                trapped = self._trapped_agent()
                if trapped is not None:
                    t.codes[row, col] = old
                    raise WorldError(
                        f"painting {name!r} at ({row}, {col}) would trap agent {trapped}"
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
            if not finite(x, y):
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
        """The id of a living agent that could not stand where it is, or where its grid move
        ends, else None."""
        ag = self.agents
        for i in np.flatnonzero(ag.alive):
            aid = int(ag.ids[i])
            if self._placement_problem(ag.pos[i], aid, self.contact_slack()):
                return aid
            if not np.isnan(ag.dest[i, 0]) and self.ground_problem(
                ag.dest[i], self.contact_slack()
            ):
                return aid
        return None
