"""The structure tables of a node net: node spaces, nodes, gates, slots, links (docs/engine.md).

Every entity is a row number. Nodes, gates, slots and links live in numpy arrays grown by
doubling; node spaces in short lists. Rows of deleted entities stay (marked dead), so row numbers
never move and the plan, the stepper and the kernels can keep them. Only engine modules use
these tables; the rest of the project goes through :class:`core.nodenet.Nodenet`.

:class:`Tables` joins the entity tables and does the edits that touch several of them; it checks
ids (unknown uid, gate or slot raise :class:`NodenetError`), not values (``net.py`` does that).
Changes are announced through counters the readers compare: ``version`` (anything a reader may
cache), ``plan_rev`` (the plan must be rebuilt), ``params_rev`` (gate parameters), ``rev`` (moved
on by both and by every other change the compiled step depends on: links, DataSource tables) and
``out_rev`` (a gate output or the activator table was written from outside a step).

The dynamic values (gate inputs and outputs, slot inputs) have the net's ``dtype`` (float64 or
float32, docs/semantics.md "Number type"); parameters, weights and DataSources stay float64.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from ..validation import describe
from .errors import NodenetError
from .links import LinkTable, Rows, grow
from .types import FACT_CODE, STANDARD_GATE_TYPES, NodeType

ROOT = "root"
FACT_THRESHOLD = FACT_CODE["threshold"]


class GateTypes:
    """Gate-type names and their codes (the nine standard ones first; slots share the codes)."""

    def __init__(self) -> None:
        self.names: list[str] = list(STANDARD_GATE_TYPES)
        self.code: dict[str, int] = {g: i for i, g in enumerate(self.names)}


class SpaceTable:
    """Node spaces: uid, name, parent row, position, alive, owns DataSources/DataTargets."""

    def __init__(self) -> None:
        self.uid: list[str] = [ROOT]
        self.name: list[str] = [ROOT]
        self.parent: list[int] = [-1]
        self.pos: list[tuple[float, float]] = [(0.0, 0.0)]
        self.alive: list[bool] = [True]
        self.io: list[bool] = [True]  # owns DataSource/DataTarget tables (eq. 8)
        self.index: dict[str, int] = {ROOT: 0}
        self.counter = 0  # for fresh uids s1, s2, ...


class NodeTable(Rows):
    """Nodes: per-node lists (uid, name, type, parameters, state) and arrays (node space,
    position, alive, first gate ``g0``, first slot ``s0``, type code ``tcode``)."""

    ARRAYS = ("ns", "pos", "alive", "g0", "s0", "tcode")
    MIN_CAP = 64

    def __init__(self) -> None:
        self.uid: list[str] = []
        self.name: list[str] = []
        self.type: list[str] = []
        self.params: list[dict[str, Any]] = []
        self.state: list[dict[str, Any]] = []
        self.index: dict[str, int] = {}
        self.n = 0  # rows in use, dead ones included
        self.uid_counter = 0  # for fresh uids n1, n2, ...
        self.cap = 0
        self.ns = np.zeros(0, np.int32)
        self.pos = np.zeros((0, 2))
        self.alive = np.zeros(0, bool)
        self.g0 = np.zeros(0, np.int32)
        self.s0 = np.zeros(0, np.int32)
        self.tcode = np.zeros(0, np.int32)  # Tables.type_code of the node's type

    def live(self) -> np.ndarray:
        """Rows of the live nodes, in creation order."""
        return np.nonzero(self.alive[: self.n])[0]


class GateTable(Rows):
    """Gates: node, gate type, parameters (θ, min, max, amp, f_act code), input and output (in
    the net's dtype)."""

    ARRAYS = ("node", "type", "theta", "minimum", "maximum", "amp", "fact", "inp", "out")

    def __init__(self, dtype: np.dtype) -> None:
        self.n = 0
        self.cap = 0
        self.node = np.zeros(0, np.int32)
        self.type = np.zeros(0, np.int32)
        self.theta = np.zeros(0)
        self.minimum = np.zeros(0)
        self.maximum = np.zeros(0)
        self.amp = np.zeros(0)
        self.fact = np.zeros(0, np.int8)
        self.inp = np.zeros(0, dtype)
        self.out = np.zeros(0, dtype)


class SlotTable(Rows):
    """Slots: node, slot type and the summed input of the last step."""

    ARRAYS = ("node", "type", "inp")

    def __init__(self, dtype: np.dtype) -> None:
        self.n = 0
        self.cap = 0
        self.node = np.zeros(0, np.int32)
        self.type = np.zeros(0, np.int32)
        self.inp = np.zeros(0, dtype)


class ActivatorTable:
    """Activators per (node space, gate type): the ones set through the API (``fixed``) and the
    effective ones of the last step (``value``); ``rev`` counts changes of ``value``."""

    def __init__(self) -> None:
        self.fixed = np.ones((8, 16))
        self.value = np.ones((8, 16))
        self.rev = 0
        self.fixed_rev = 0

    def grow(self, rows: int, cols: int) -> None:
        for attr in ("fixed", "value"):
            old = getattr(self, attr)
            new = np.ones((rows, cols))
            new[: old.shape[0], : old.shape[1]] = old
            setattr(self, attr, new)


class IOTable:
    """DataSource and DataTarget values, one entry per (owning node space row, name)."""

    def __init__(self) -> None:
        self.ds_keys: dict[tuple[int, str], int] = {}
        self.ds_vals = np.zeros(0)
        self.dt_keys: dict[tuple[int, str], int] = {}
        self.dt_vals = np.zeros(0)
        self.on_grow: Any = None  # called when an array was replaced by a larger one

    def _entry(self, kind: str, owner: int, name: str) -> int:
        keys: dict[tuple[int, str], int] = getattr(self, kind + "_keys")
        k = keys.get((owner, name))
        if k is None:
            k = keys[(owner, name)] = len(keys)
            vals = getattr(self, kind + "_vals")
            if k >= len(vals):
                setattr(self, kind + "_vals", grow(vals, max(16, 2 * len(vals))))
                if self.on_grow is not None:
                    self.on_grow()
        return k

    def ds_index(self, owner: int, name: str) -> int:
        """The entry of DataSource ``name`` of node space row ``owner`` (made if new)."""
        return self._entry("ds", owner, name)

    def dt_index(self, owner: int, name: str) -> int:
        """The entry of DataTarget ``name`` of node space row ``owner`` (made if new)."""
        return self._entry("dt", owner, name)


DTYPES = ("float64", "float32")


def check_dtype(dtype: Any) -> np.dtype:
    """The number type of a net's dynamic values: float64 (default) or float32."""
    try:
        name = dtype if isinstance(dtype, str) else np.dtype(dtype).name
    except TypeError:
        name = None
    if name not in DTYPES:
        raise NodenetError(f"dtype must be one of {', '.join(DTYPES)}, got {dtype!r}")
    return np.dtype(name)


class Tables:
    """All structure tables of one net, and the edits that touch several of them."""

    def __init__(self, types: dict[str, NodeType], dtype: Any = "float64") -> None:
        self.types = types  # the net's node types by name (shared with the net)
        self.dtype = np.dtype(dtype)
        self.gate_types = GateTypes()
        self.spaces = SpaceTable()
        self.nodes = NodeTable()
        self.gates = GateTable(self.dtype)
        self.slots = SlotTable(self.dtype)
        self.links = LinkTable()
        self.io = IOTable()
        self.io.on_grow = self.touch
        self.act = ActivatorTable()
        self.version = 0  # bumped on every structural change (Nodenet.version)
        self._plan_rev = 0
        self._params_rev = 0
        # moves on with every change a compiled step depends on (structure, parameters, links,
        # the DataSource/DataTarget arrays); weights and values are not among them
        self.rev = 0
        self.out_rev = 0  # bumped when gate outputs or activators are written from outside a step
        self.type_code: dict[str, int] = {}  # node-type name -> code in NodeTable.tcode
        self._adj: tuple[np.ndarray, np.ndarray] | None = None  # node -> link ids, when built

    # ------------------------------------------------------------------ change counters
    @property
    def plan_rev(self) -> int:
        """Bumped whenever the compiled plan is out of date."""
        return self._plan_rev

    @plan_rev.setter
    def plan_rev(self, value: int) -> None:
        self._plan_rev = value
        self.rev += 1

    @property
    def params_rev(self) -> int:
        """Bumped whenever gate parameters changed."""
        return self._params_rev

    @params_rev.setter
    def params_rev(self, value: int) -> None:
        self._params_rev = value
        self.rev += 1

    def touch(self) -> None:
        """Something a compiled step depends on changed (links, the CSR matrix)."""
        self.rev += 1

    def structure_changed(self) -> None:
        self._plan_rev += 1
        self._params_rev += 1
        self.rev += 1
        self.version += 1

    # ------------------------------------------------------------------ lookups
    def node(self, uid: str) -> int:
        i = self.nodes.index.get(uid) if isinstance(uid, str) else None
        if i is None:
            raise NodenetError(f"unknown node {uid!r}")
        return i

    def space(self, uid: str | None) -> int:
        if uid is None:
            return 0
        i = self.spaces.index.get(uid) if isinstance(uid, str) else None
        if i is None:
            raise NodenetError(f"unknown node space {uid!r}")
        return i

    def ntype(self, name: str) -> NodeType:
        t = self.types.get(name) if isinstance(name, str) else None
        if t is None:
            raise NodenetError(
                f"unknown node type {name!r}; known: {', '.join(sorted(self.types))}"
            )
        return t

    def _row(self, i: int, name: str, end: str) -> int:
        nodes = self.nodes
        names = getattr(self.types[nodes.type[i]], end + "s")
        first = nodes.g0 if end == "gate" else nodes.s0
        try:
            return int(first[i]) + names.index(name)
        except ValueError:
            raise NodenetError(
                f"node {nodes.uid[i]} ({nodes.type[i]}) has no {end} {name!r}; "
                f"{end}s: {', '.join(names) or 'none'}"
            ) from None

    def gate_index(self, i: int, gate: str) -> int:
        """The row of gate ``gate`` of node row ``i``."""
        return self._row(i, gate, "gate")

    def slot_index(self, i: int, slot: str) -> int:
        """The row of slot ``slot`` of node row ``i``."""
        return self._row(i, slot, "slot")

    def gate_type_code(self, name: str, create: bool = False) -> int:
        gt = self.gate_types
        code = gt.code.get(name)
        if code is None:
            if not create:
                raise NodenetError(f"unknown gate type {name!r}")
            code = len(gt.names)
            gt.names.append(name)
            gt.code[name] = code
            if code >= self.act.fixed.shape[1]:
                self.act.grow(self.act.fixed.shape[0], 2 * self.act.fixed.shape[1])
            self.plan_rev += 1
        return code

    def link(self, lid: int) -> int:
        links = self.links
        if (
            isinstance(lid, bool)
            or not isinstance(lid, (int, np.integer))
            or not (0 <= lid < links.n)
            or not links.alive[lid]
        ):
            raise NodenetError(f"unknown link {lid!r}")
        return int(lid)

    def io_owner(self, ns: int) -> int:
        """The node space whose DataSources/DataTargets node space ``ns`` uses (eq. 8)."""
        spaces = self.spaces
        while not spaces.io[ns]:
            ns = spaces.parent[ns]
        return ns

    def live_types(self) -> Iterable[str]:
        nodes = self.nodes
        return (nodes.type[i] for i in nodes.live())

    # ------------------------------------------------------------------ uids
    def fresh_uid(self, prefix: str) -> str:
        while True:
            if prefix == "s":
                self.spaces.counter += 1
                uid = f"s{self.spaces.counter}"
            else:
                self.nodes.uid_counter += 1
                uid = f"n{self.nodes.uid_counter}"
            if uid not in self.nodes.index and uid not in self.spaces.index:
                return uid

    def _fresh_uids(self, count: int) -> list[str] | None:
        """``count`` fresh node uids n<k+1>..n<k+count> at once, or None if one is taken."""
        c = self.nodes.uid_counter
        cand = [f"n{k}" for k in range(c + 1, c + count + 1)]
        if not self.nodes.index.keys().isdisjoint(cand) or not self.spaces.index.keys().isdisjoint(
            cand
        ):
            return None
        self.nodes.uid_counter = c + count
        return cand

    def check_new_uid(self, uid: Any) -> None:
        if not isinstance(uid, str) or not uid:
            raise NodenetError(f"uid must be a non-empty string, got {describe(uid)}")
        if uid in self.nodes.index or uid in self.spaces.index:
            raise NodenetError(f"uid {uid!r} is already in use")

    # ------------------------------------------------------------------ node spaces
    def add_space(
        self, parent: int, name: str | None, pos: tuple[float, float], uid: str, own_io: bool
    ) -> None:
        spaces = self.spaces
        idx = len(spaces.uid)
        spaces.uid.append(uid)
        spaces.name.append(name if name is not None else uid)
        spaces.parent.append(parent)
        spaces.pos.append(pos)
        spaces.alive.append(True)
        spaces.io.append(own_io)
        spaces.index[uid] = idx
        act = self.act
        if idx >= act.fixed.shape[0]:
            act.grow(2 * act.fixed.shape[0], act.fixed.shape[1])
        act.fixed[idx] = 1.0
        act.value[idx] = 1.0
        self.structure_changed()

    def subtree(self, i: int) -> list[int]:
        """Row ``i`` and the rows of every live node space inside it."""
        spaces = self.spaces
        out = [i]
        for k in range(len(spaces.uid)):
            if spaces.alive[k] and k != i:
                p = spaces.parent[k]
                while p != -1:
                    if p == i:
                        out.append(k)
                        break
                    p = spaces.parent[p]
        return out

    def kill_spaces(self, rows: Sequence[int]) -> None:
        spaces = self.spaces
        for k in rows:
            spaces.alive[k] = False
            del spaces.index[spaces.uid[k]]
        self.structure_changed()

    # ------------------------------------------------------------------ nodes
    def add_nodes(
        self,
        t: NodeType,
        ns: int,
        names: Sequence[str | None],
        positions: Any,
        params: Sequence[dict[str, Any]],
        uids: Sequence[str | None],
    ) -> list[str]:
        """Append ``len(names)`` nodes of type ``t`` with their gates and slots (checked)."""
        nodes, gates, slots = self.nodes, self.gates, self.slots
        count = len(names)
        ng, nsl = len(t.gates), len(t.slots)
        nodes.reserve(count)
        gates.reserve(count * ng)
        slots.reserve(count * nsl)
        i0, g0, s0 = nodes.n, gates.n, slots.n
        out = self._fresh_uids(count) if not any(uids) else None
        if out is None:  # given uids (or fresh ones that collide): one by one
            out = [u or self.fresh_uid("n") for u in uids]
        nodes.uid.extend(out)
        nodes.index.update(zip(out, range(i0, i0 + count), strict=True))
        nodes.n += count
        if any(x is not None for x in names):
            nodes.name.extend(out[k] if x is None else x for k, x in enumerate(names))
        else:
            nodes.name.extend(out)
        nodes.type.extend([t.name] * count)
        nodes.params.extend(params)
        nodes.state.extend({} for _ in range(count))
        sl = slice(i0, i0 + count)
        nodes.tcode[sl] = self.type_code.setdefault(t.name, len(self.type_code))
        nodes.ns[sl] = ns
        nodes.pos[sl] = np.asarray(positions, dtype=float).reshape(count, 2)
        nodes.alive[sl] = True
        nodes.g0[sl] = g0 + ng * np.arange(count)
        nodes.s0[sl] = s0 + nsl * np.arange(count)
        if ng:
            gs = slice(g0, g0 + count * ng)
            gates.node[gs] = np.repeat(np.arange(i0, i0 + count), ng)
            codes = np.array([self.gate_type_code(g, create=True) for g in t.gates], np.int32)
            gates.type[gs] = np.tile(codes, count)
            for attr in ("theta", "minimum", "maximum", "amp"):
                vals = np.array([getattr(t.defaults_for(g), attr) for g in t.gates])
                getattr(gates, attr)[gs] = np.tile(vals, count)
            facts = np.array([FACT_CODE[t.defaults_for(g).fact] for g in t.gates], np.int8)
            gates.fact[gs] = np.tile(facts, count)
            gates.inp[gs] = 0.0
            gates.out[gs] = 0.0
            gates.n += count * ng
        if nsl:
            ss = slice(s0, s0 + count * nsl)
            slots.node[ss] = np.repeat(np.arange(i0, i0 + count), nsl)
            codes = np.array([self.gate_type_code(s, create=True) for s in t.slots], np.int32)
            slots.type[ss] = np.tile(codes, count)
            slots.inp[ss] = 0.0
            slots.n += count * nsl
        self.structure_changed()
        return out

    def delete_nodes(self, rows: Sequence[int]) -> None:
        """Delete nodes (rows checked) with all their links; their gates go quiet."""
        nodes, gates = self.nodes, self.gates
        self.delete_links(self.links_of(rows).tolist())
        for i in rows:
            t = self.types[nodes.type[i]]
            g0, s0 = int(nodes.g0[i]), int(nodes.s0[i])
            gs = slice(g0, g0 + len(t.gates))
            # amp 0 marks a dead gate: restore() keeps its output at 0
            gates.amp[gs] = 0.0
            gates.theta[gs] = 0.0
            gates.minimum[gs] = -1.0
            gates.maximum[gs] = 1.0
            gates.fact[gs] = FACT_THRESHOLD
            gates.inp[gs] = 0.0
            gates.out[gs] = 0.0
            self.slots.inp[s0 : s0 + len(t.slots)] = 0.0
            nodes.alive[i] = False
            del nodes.index[nodes.uid[i]]
        self.structure_changed()

    # ------------------------------------------------------------------ links
    def add_links(
        self, src_g: np.ndarray, dst_s: np.ndarray, w: np.ndarray, st: np.ndarray
    ) -> range:
        """Append links between gate and slot rows (checked, and not yet linked)."""
        ids = self.links.add(src_g, dst_s, w, st)
        self._adj = None
        self.version += 1
        self.rev += 1
        return ids

    def delete_links(self, ids: Sequence[int]) -> None:
        """Delete links (ids checked and distinct)."""
        if not ids:
            return
        self.links.delete(np.asarray(ids, np.int64))
        self._adj = None
        self.version += 1
        self.rev += 1

    def links_of(self, rows: Sequence[int]) -> np.ndarray:
        """The ids of the live links touching the nodes at ``rows``, sorted (a lookup built
        from the link arrays on first use after links changed)."""
        if self._adj is None:
            lt = self.links
            live = lt.live_ids()
            owner = np.concatenate(
                (self.gates.node[lt.src[live]], self.slots.node[lt.dst[live]])
            ).astype(np.int64)
            lid = np.concatenate((live, live))
            order = np.argsort(owner, kind="stable")
            ptr = np.zeros(self.nodes.n + 1, np.int64)
            np.cumsum(np.bincount(owner, minlength=self.nodes.n), out=ptr[1:])
            self._adj = (ptr, lid[order])
        ptr, ids = self._adj
        parts = [ids[ptr[i] : ptr[i + 1]] for i in rows if i < len(ptr) - 1]
        return np.unique(np.concatenate(parts)) if parts else np.zeros(0, np.int64)

    def gate_offsets(self, end: str) -> np.ndarray:
        """(type code, gate-type code) -> position of that gate (or slot) in the type, -1 if
        the type has none: the vectorised form of ``gate_index`` / ``slot_index``."""
        codes = self.gate_types.code
        table = np.full((max(len(self.type_code), 1), len(codes)), -1, np.int64)
        for name, tc in self.type_code.items():
            nt = self.types.get(name)
            if nt is None:
                continue
            for k, g in enumerate(nt.gates if end == "gate" else nt.slots):
                table[tc, codes[g]] = k
        return table

    def link_key(self, gate: int, slot: int) -> int:
        return (gate << 32) | slot
