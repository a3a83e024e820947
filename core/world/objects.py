"""World objects: kinds (what a thing is like) and the object table (where things are)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .errors import WorldError
from .terrain import NAME_RE

# Regrowth adds up fractions of a use; this much short of a whole use still counts as one.
WHOLE = 1.0 - 1e-9


@dataclass(frozen=True)
class Effect:
    """Change of the body's food, water and integrity levels when an object is used."""

    food: float = 0.0
    water: float = 0.0
    integrity: float = 0.0


@dataclass(frozen=True)
class Part:
    """A sub-object template: kind name and position relative to the parent's centre."""

    kind: str
    dx: float
    dy: float


@dataclass(frozen=True)
class ObjectKind:
    """What agents perceive of a thing (gestalt, extent, colour, weight) and what it does.

    capacity: uses held when full (0 = not a resource: never used up); regrow: uses regained per
    tick; eat/drink: effect of one use (None = cannot be eaten/drunk); contact_damage: integrity
    lost per tick while an agent touches it; solid: blocks movement; parts: sub-objects created
    with it (a bush with nuts); light: intensity of the light it emits (0 = none), sensed as
    intensity / (d + 1)² at an agent's light sensors.
    """

    name: str
    gestalt: str
    radius: float
    colour: tuple[float, float, float] = (0.5, 0.5, 0.5)
    weight: float = 1.0
    solid: bool = False
    capacity: float = 0.0
    regrow: float = 0.0
    eat: Effect | None = None
    drink: Effect | None = None
    contact_damage: float = 0.0
    parts: tuple[Part, ...] = field(default_factory=tuple)
    light: float = 0.0


def check_kinds(kinds: Sequence[ObjectKind]) -> None:
    """Raise WorldError unless kinds have valid, unique names, sane numbers and known parts."""
    names = [k.name for k in kinds]
    for i, k in enumerate(kinds):
        where = f"object kind {i} ({k.name!r})"
        if not NAME_RE.match(k.name):
            raise WorldError(f"{where}: bad name (use [a-z][a-z0-9_]*)")
        if names.count(k.name) > 1:
            raise WorldError(f"{where}: duplicate name")
        if not NAME_RE.match(k.gestalt):
            raise WorldError(f"{where}: bad gestalt {k.gestalt!r} (use [a-z][a-z0-9_]*)")
        numbers = [k.radius, k.weight, k.capacity, k.regrow, k.contact_damage, k.light, *k.colour]
        if not all(np.isfinite(v) for v in numbers):
            raise WorldError(f"{where}: numbers must be finite")
        if (
            k.radius <= 0
            or k.weight < 0
            or k.capacity < 0
            or k.regrow < 0
            or k.contact_damage < 0
            or k.light < 0
        ):
            raise WorldError(f"{where}: radius must be > 0; weight, capacity, regrow, light >= 0")
        for part in k.parts:
            if part.kind not in names:
                raise WorldError(f"{where}: part kind {part.kind!r} is not defined")
    # Part templates must not contain themselves, or creating an object would never end.
    by_name = {k.name: k for k in kinds}

    def visit(name: str, stack: tuple[str, ...]) -> None:
        if name in stack:
            raise WorldError(f"object kind {name!r} contains itself via {' > '.join(stack)}")
        for part in by_name[name].parts:
            visit(part.kind, (*stack, name))

    for k in kinds:
        visit(k.name, ())


class Objects:
    """The object table, one row per object (struct of numpy arrays).

    parent holds the row of the parent object (-1 for roots); rel is the position relative to
    the parent (absolute for roots) and pos the absolute position. Parents come before children.
    """

    def __init__(self, kinds: Sequence[ObjectKind]) -> None:
        check_kinds(kinds)
        self.kinds: tuple[ObjectKind, ...] = tuple(kinds)
        self.kind_index = {k.name: i for i, k in enumerate(kinds)}
        gestalts: list[str] = []
        for k in kinds:
            if k.gestalt not in gestalts:
                gestalts.append(k.gestalt)
        self.gestalts: tuple[str, ...] = tuple(gestalts)
        # Per-kind lookup tables, indexed by kind code.
        self.k_gestalt = np.array([gestalts.index(k.gestalt) + 1 for k in kinds], np.int32)
        self.k_radius = np.array([k.radius for k in kinds])
        self.k_colour = np.array([k.colour for k in kinds]).reshape(len(kinds), 3)
        self.k_weight = np.array([k.weight for k in kinds])
        self.k_solid = np.array([k.solid for k in kinds], bool)
        self.k_capacity = np.array([k.capacity for k in kinds])
        self.k_regrow = np.array([k.regrow for k in kinds])
        self.k_contact = np.array([k.contact_damage for k in kinds])
        self.k_edible = np.array([k.eat is not None for k in kinds], bool)
        self.k_drinkable = np.array([k.drink is not None for k in kinds], bool)
        self.k_light = np.array([k.light for k in kinds], float)
        self.ids = np.zeros(0, np.int64)
        self.kind = np.zeros(0, np.int32)
        self.parent = np.zeros(0, np.int32)
        self.rel = np.zeros((0, 2))
        self.pos = np.zeros((0, 2))
        self.amount = np.zeros(0)
        self.root = np.zeros(0, np.int32)  # row of each object's top-level ancestor
        self.row_of: dict[int, int] = {}
        self._cache: dict[str, np.ndarray] = {}

    def __len__(self) -> int:
        return len(self.ids)

    def kind_code(self, name: str) -> int:
        try:
            return self.kind_index[name]
        except KeyError:
            known = ", ".join(self.kind_index)
            raise WorldError(f"unknown object kind {name!r} (known: {known})") from None

    def append(
        self, oid: int, kind: int, parent_row: int, rel: tuple[float, float], amount: float
    ) -> int:
        """Add one row (caller validated everything); return its row."""
        self._cache.clear()
        base = self.pos[parent_row] if parent_row >= 0 else np.zeros(2)
        self.ids = np.append(self.ids, oid)
        self.kind = np.append(self.kind, np.int32(kind))
        self.parent = np.append(self.parent, np.int32(parent_row))
        self.rel = np.vstack([self.rel, np.asarray(rel, float)[None]])
        self.pos = np.vstack([self.pos, (base + np.asarray(rel, float))[None]])
        self.amount = np.append(self.amount, float(amount))
        row = len(self.ids) - 1
        self.root = np.append(self.root, np.int32(row if parent_row < 0 else self.root[parent_row]))
        self.row_of[oid] = row
        return len(self.ids) - 1

    def subtree_rows(self, row: int) -> np.ndarray:
        """Rows of the object at row and all its descendants."""
        mask = np.zeros(len(self), bool)
        mask[row] = True
        # Parents precede children, so one forward pass marks every descendant.
        for r in range(row + 1, len(self)):
            if self.parent[r] >= 0 and mask[self.parent[r]]:
                mask[r] = True
        return np.flatnonzero(mask)

    def move_rows(self, row: int, rows: np.ndarray, delta: np.ndarray) -> None:
        """Shift the object at ``row`` and its descendants ``rows`` by ``delta`` (caller
        validated): only the moved object's own relative position changes."""
        self._cache.clear()  # the k-d tree holds the old positions
        self.pos[rows] += delta
        self.rel[row] += delta

    def delete_rows(self, rows: np.ndarray) -> None:
        self._cache.clear()
        keep = np.ones(len(self), bool)
        keep[rows] = False
        new_row = np.cumsum(keep) - 1
        parent = self.parent[keep]
        self.parent = np.where(parent >= 0, new_row[np.maximum(parent, 0)], -1).astype(np.int32)
        self.ids = self.ids[keep]
        self.kind = self.kind[keep]
        self.rel = self.rel[keep]
        self.pos = self.pos[keep]
        self.amount = self.amount[keep]
        self.root = np.arange(len(self.ids), dtype=np.int32)
        for r in range(len(self.ids)):
            if self.parent[r] >= 0:
                self.root[r] = self.root[self.parent[r]]
        self.row_of = {int(oid): i for i, oid in enumerate(self.ids)}

    # Per-object views of kind properties, cached until the table changes.
    def _column(self, name: str, table: np.ndarray) -> np.ndarray:
        col = self._cache.get(name)
        if col is None:
            col = table[self.kind]
            col.flags.writeable = False
            self._cache[name] = col
        return col

    @property
    def radius(self) -> np.ndarray:
        return self._column("radius", self.k_radius)

    @property
    def gestalt(self) -> np.ndarray:
        return self._column("gestalt", self.k_gestalt)

    @property
    def capacity(self) -> np.ndarray:
        return self._column("capacity", self.k_capacity)

    @property
    def regrow(self) -> np.ndarray:
        return self._column("regrow", self.k_regrow)

    def kind_features(self) -> np.ndarray:
        """Per-kind rows of (gestalt id, extent, red, green, blue, weight) as agents sense them."""
        table = self._cache.get("kind_features")
        if table is None:
            table = np.column_stack(
                [self.k_gestalt, 2.0 * self.k_radius, self.k_colour, self.k_weight]
            ).astype(float)
            self._cache["kind_features"] = table
        return table

    def within(self, point: np.ndarray, radius: float) -> np.ndarray:
        """Rows of objects whose centre is within radius of point (a cached k-d tree: objects
        do not move, so the tree lives until the table changes)."""
        tree = self._cache.get("tree")
        if tree is None:
            tree = cKDTree(self.pos)
            self._cache["tree"] = tree
        return np.asarray(tree.query_ball_point(point, radius), dtype=np.int64)

    def solid_rows(self) -> np.ndarray:
        """Rows of solid objects (cached)."""
        rows = self._cache.get("solid_rows")
        if rows is None:
            rows = np.flatnonzero(self.k_solid[self.kind])
            self._cache["solid_rows"] = rows
        return rows

    def hurting_rows(self) -> np.ndarray:
        """Rows of objects with contact damage (cached)."""
        rows = self._cache.get("hurting_rows")
        if rows is None:
            rows = np.flatnonzero(self.k_contact[self.kind] > 0)
            self._cache["hurting_rows"] = rows
        return rows

    def light_rows(self) -> np.ndarray:
        """Rows of perceivable objects that emit light (the emitters are cached; amounts, and
        with them a part's perceivability, change every tick)."""
        rows = self._cache.get("light_rows")
        if rows is None:
            rows = np.flatnonzero(self.k_light[self.kind] > 0)
            self._cache["light_rows"] = rows
        return rows[self.perceivable_rows(rows)] if len(rows) else rows

    def usable(self) -> np.ndarray:
        """Not a resource, or at least one use left."""
        return (self.capacity == 0) | (self.amount >= WHOLE)

    def perceivable_rows(self, rows: np.ndarray) -> np.ndarray:
        """perceivable() for some rows only."""
        cap = self.k_capacity[self.kind[rows]]
        return (self.parent[rows] < 0) | (cap == 0) | (self.amount[rows] >= WHOLE)

    def perceivable(self) -> np.ndarray:
        """Roots are always perceivable; a part only while it is not used up (a nut not eaten)."""
        cap = self.capacity
        return (self.parent < 0) | (cap == 0) | (self.amount >= WHOLE)
