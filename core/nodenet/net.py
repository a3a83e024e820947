"""The node net: structure, state in numpy arrays, and the vectorised step (docs/semantics.md)."""

from __future__ import annotations

import copy
import math
import threading
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import NodenetError
from .types import (
    ACTIVATION_FUNCTIONS,
    FACT_CODE,
    RECIPROCAL,
    STANDARD_GATE_TYPES,
    GateDefaults,
    NodeType,
    standard_types,
)

try:  # scipy's C++ kernel without the Python-level overhead of ``csr_matrix @ x``.
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover - exercised only on scipy builds without the module
    _csr_matvec = None

import scipy.sparse as sp

ROOT = "root"
_FACT_THRESHOLD = FACT_CODE["threshold"]


def _finite(value: Any, what: str) -> float:
    """Return ``value`` as a float, or raise naming ``what`` if it is not a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise NodenetError(f"{what} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise NodenetError(f"{what} must be finite, got {value!r}")
    return v


def _floats(values: Any, what: str) -> np.ndarray:
    """``values`` as a float array, or raise naming ``what`` and the values (e.g. a string)."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise NodenetError(f"{what} must be numbers, got {values!r}") from None


@dataclass(frozen=True)
class LinkInfo:
    """A link from a gate to a slot, with weight ω and annotation st = (x, y, z, t) (eq. 7)."""

    id: int
    source: str
    gate: str
    target: str
    slot: str
    weight: float
    st: tuple[float, float, float, float]


@dataclass(frozen=True)
class NodeInfo:
    """A read-only description of one node."""

    uid: str
    type: str
    name: str
    nodespace: str
    position: tuple[float, float]
    parameters: dict[str, Any]


@dataclass(frozen=True)
class NodespaceInfo:
    """A read-only description of one node space."""

    uid: str
    name: str
    parent: str | None
    position: tuple[float, float]


class NodeView:
    """What a native module's node function sees of its own node during a step."""

    __slots__ = ("net", "_i")

    def __init__(self, net: Nodenet, index: int) -> None:
        self.net = net
        self._i = index

    @property
    def uid(self) -> str:
        return self.net._n_uid[self._i]

    @property
    def name(self) -> str:
        return self.net._n_name[self._i]

    @property
    def params(self) -> dict[str, Any]:
        return self.net._n_params[self._i]

    @property
    def state(self) -> dict[str, Any]:
        """Free-form per-node state (saved with the net; keep it JSON-serialisable)."""
        return self.net._n_state[self._i]

    @property
    def nodespace(self) -> str:
        return self.net._ns_uid[int(self.net._n_ns[self._i])]

    def slot(self, name: str) -> float:
        return float(self.net._s_in[self.net._slot_index(self._i, name)])

    def gate(self, name: str) -> float:
        """The gate's output from the previous step."""
        return float(self.net._g_out[self.net._gate_index(self._i, name)])

    def set_gate(self, name: str, value: float) -> None:
        """Set the gate's input; θ, f_act, min/max, amp and the activator still apply."""
        v = _finite(value, f"gate {name!r} of node {self.uid}")
        self.net._g_in[self.net._gate_index(self._i, name)] = v


class _Plan:
    """Index arrays derived from the structure, rebuilt only when the structure changes."""

    n_gates: int
    n_slots: int
    copy_g: np.ndarray
    copy_s: np.ndarray
    copy_all: bool
    sens_g: np.ndarray
    sens_ds: np.ndarray
    actfb_g: np.ndarray
    actfb_ds: np.ndarray
    act_s: np.ndarray
    act_dt: np.ndarray
    activ_s: np.ndarray
    activ_flat: np.ndarray
    g_actidx: np.ndarray
    use_activators: bool
    fact_groups: list[tuple[int, np.ndarray | None]]
    natives: list[int]
    kernels: list[tuple[Any, np.ndarray]]
    assoc: list[int]
    repeat_counts: np.ndarray | None  # copy gates as np.repeat of the slots, when possible


class Nodenet:
    """A MicroPsi node net: net entities with slots and gates, links, node spaces, activators.

    All state lives in numpy arrays indexed by gate, slot, link and node; a step is one sparse
    matrix-vector product plus vectorised node functions (docs/semantics.md). Public methods
    validate every argument before changing anything and raise :class:`NodenetError`.
    """

    def __init__(self, seed: int = 0, name: str = "net") -> None:
        self.lock = threading.RLock()
        self.name = name
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.step_count = 0
        self.version = 0  # bumped on every structural change
        self.types: dict[str, NodeType] = standard_types()
        self._gt_names: list[str] = list(STANDARD_GATE_TYPES)
        self._gt_code: dict[str, int] = {g: i for i, g in enumerate(self._gt_names)}
        # node spaces
        self._ns_uid: list[str] = [ROOT]
        self._ns_name: list[str] = [ROOT]
        self._ns_parent: list[int] = [-1]
        self._ns_pos: list[tuple[float, float]] = [(0.0, 0.0)]
        self._ns_alive: list[bool] = [True]
        self._ns_io: list[bool] = [True]  # owns DataSource/DataTarget tables (eq. 8)
        self._ns_index: dict[str, int] = {ROOT: 0}
        self._ns_counter = 0
        self._act_fixed = np.ones((8, 16))  # activators set by API, per (node space, gate type)
        self._act_value = np.ones((8, 16))  # effective activators of the last step
        # nodes
        self._n_uid: list[str] = []
        self._n_name: list[str] = []
        self._n_type: list[str] = []
        self._n_params: list[dict[str, Any]] = []
        self._n_state: list[dict[str, Any]] = []
        self._n_links: list[set[int]] = []
        self._n_index: dict[str, int] = {}
        self._n_counter = 0
        self._uid_counter = 0
        self._n_cap = 0
        self._n_ns = np.zeros(0, np.int32)
        self._n_pos = np.zeros((0, 2))
        self._n_alive = np.zeros(0, bool)
        self._n_g0 = np.zeros(0, np.int32)
        self._n_s0 = np.zeros(0, np.int32)
        # gates and slots
        self._ng = 0
        self._g_cap = 0
        self._g_node = np.zeros(0, np.int32)
        self._g_type = np.zeros(0, np.int32)
        self._g_theta = np.zeros(0)
        self._g_min = np.zeros(0)
        self._g_max = np.zeros(0)
        self._g_amp = np.zeros(0)
        self._g_fact = np.zeros(0, np.int8)
        self._g_in = np.zeros(0)
        self._g_out = np.zeros(0)
        self._g_alpha = np.zeros(0)
        self._g_mask = np.zeros(0, bool)
        self._nsl = 0
        self._s_cap = 0
        self._s_node = np.zeros(0, np.int32)
        self._s_type = np.zeros(0, np.int32)
        self._s_in = np.zeros(0)
        # links
        self._nl = 0
        self._l_cap = 0
        self._l_src = np.zeros(0, np.int32)
        self._l_dst = np.zeros(0, np.int32)
        self._l_w = np.zeros(0)
        self._l_st = np.zeros((0, 4))
        self._l_alive = np.zeros(0, bool)
        self._l_pos = np.zeros(0, np.int64)  # position in the CSR data, -1 if pending
        self._link_key: dict[int, int] = {}
        self._n_live_links = 0
        self._pending: list[int] = []
        self._pend_src = np.zeros(0, np.int32)
        self._pend_dst = np.zeros(0, np.int32)
        self._pend_ids = np.zeros(0, np.int64)
        self._pend_dirty = False
        self._csr_dirty = True
        self._csr_holes = 0
        self._csr: tuple[int, int, np.ndarray, np.ndarray, np.ndarray] | None = None
        # world I/O
        self._ds_keys: dict[tuple[int, str], int] = {}
        self._ds_vals = np.zeros(0)
        self._dt_keys: dict[tuple[int, str], int] = {}
        self._dt_vals = np.zeros(0)
        self._plan: _Plan | None = None
        self._plan_dirty = True
        self._params_dirty = True
        self._fast_threshold = False  # all gates threshold with θ = 0 and minimum <= 0
        self._uniform_max: float | None = None
        self._gain: np.ndarray | None = None  # act · amp per gate, None when all ones
        self._gain_table: int | None = None  # the activator revision the gain was built for
        self._gain_noact = False
        self._act_key: tuple[list[float], int] | None = None
        self._act_rev = 0
        self._act_fixed_rev = 0
        self.native_errors: list[str] = []
        from .recon import install as _install_recon  # request/confirm type (issue 4)

        _install_recon(self)

    # ------------------------------------------------------------------ types
    def register_type(self, ntype: NodeType, replace: bool = False) -> None:
        """Register a node type (native module or vectorised kernel) with this net."""
        with self.lock:
            if not replace and ntype.name in self.types:
                raise NodenetError(f"node type {ntype.name!r} already exists")
            if ntype.kind not in ("native", "kernel", "copy"):
                raise NodenetError(f"node type {ntype.name!r}: kind {ntype.kind!r} not allowed")
            old = self.types.get(ntype.name)
            if old is not None and (old.slots != ntype.slots or old.gates != ntype.gates):
                in_use = any(t == ntype.name for t in self._live_types())
                if in_use:
                    raise NodenetError(
                        f"node type {ntype.name!r}: slots/gates changed while nodes of it exist"
                    )
            for g in ntype.gates:
                self._gate_type_code(g, create=True)
            for s in ntype.slots:
                self._gate_type_code(s, create=True)
            self.types[ntype.name] = ntype
            self._plan_dirty = True

    def _live_types(self) -> Iterable[str]:
        return (self._n_type[i] for i in np.nonzero(self._n_alive[: self._n_counter])[0])

    def _gate_type_code(self, name: str, create: bool = False) -> int:
        code = self._gt_code.get(name)
        if code is None:
            if not create:
                raise NodenetError(f"unknown gate type {name!r}")
            code = len(self._gt_names)
            self._gt_names.append(name)
            self._gt_code[name] = code
            if code >= self._act_fixed.shape[1]:
                self._grow_act(self._act_fixed.shape[0], 2 * self._act_fixed.shape[1])
            self._plan_dirty = True
        return code

    @property
    def gate_types(self) -> tuple[str, ...]:
        """All gate-type names known to this net (the nine standard ones first)."""
        return tuple(self._gt_names)

    # ------------------------------------------------------------------ growth
    def _grow_act(self, rows: int, cols: int) -> None:
        for attr in ("_act_fixed", "_act_value"):
            old = getattr(self, attr)
            new = np.ones((rows, cols))
            new[: old.shape[0], : old.shape[1]] = old
            setattr(self, attr, new)

    @staticmethod
    def _grow(arr: np.ndarray, cap: int) -> np.ndarray:
        new = np.zeros((cap,) + arr.shape[1:], arr.dtype)
        new[: len(arr)] = arr
        return new

    def _reserve_nodes(self, n: int) -> None:
        need = self._n_counter + n
        if need <= self._n_cap:
            return
        cap = max(need, 2 * self._n_cap, 64)
        for attr in ("_n_ns", "_n_pos", "_n_alive", "_n_g0", "_n_s0"):
            setattr(self, attr, self._grow(getattr(self, attr), cap))
        self._n_cap = cap

    def _reserve_gates(self, n: int) -> None:
        need = self._ng + n
        if need <= self._g_cap:
            return
        cap = max(need, 2 * self._g_cap, 256)
        for attr in (
            "_g_node",
            "_g_type",
            "_g_theta",
            "_g_min",
            "_g_max",
            "_g_amp",
            "_g_fact",
            "_g_in",
            "_g_out",
            "_g_alpha",
            "_g_mask",
        ):
            setattr(self, attr, self._grow(getattr(self, attr), cap))
        self._g_cap = cap

    def _reserve_slots(self, n: int) -> None:
        need = self._nsl + n
        if need <= self._s_cap:
            return
        cap = max(need, 2 * self._s_cap, 256)
        for attr in ("_s_node", "_s_type", "_s_in"):
            setattr(self, attr, self._grow(getattr(self, attr), cap))
        self._s_cap = cap

    def _reserve_links(self, n: int) -> None:
        need = self._nl + n
        if need <= self._l_cap:
            return
        cap = max(need, 2 * self._l_cap, 1024)
        for attr in ("_l_src", "_l_dst", "_l_w", "_l_st", "_l_alive", "_l_pos"):
            setattr(self, attr, self._grow(getattr(self, attr), cap))
        self._l_cap = cap

    # ------------------------------------------------------------------ lookups
    def _node(self, uid: str) -> int:
        i = self._n_index.get(uid) if isinstance(uid, str) else None
        if i is None:
            raise NodenetError(f"unknown node {uid!r}")
        return i

    def _ns(self, uid: str | None) -> int:
        if uid is None:
            return 0
        i = self._ns_index.get(uid) if isinstance(uid, str) else None
        if i is None:
            raise NodenetError(f"unknown node space {uid!r}")
        return i

    def _gate_index(self, i: int, gate: str) -> int:
        gates = self.types[self._n_type[i]].gates
        try:
            return int(self._n_g0[i]) + gates.index(gate)
        except ValueError:
            raise NodenetError(
                f"node {self._n_uid[i]} ({self._n_type[i]}) has no gate {gate!r}; "
                f"gates: {', '.join(gates) or 'none'}"
            ) from None

    def _slot_index(self, i: int, slot: str) -> int:
        slots = self.types[self._n_type[i]].slots
        try:
            return int(self._n_s0[i]) + slots.index(slot)
        except ValueError:
            raise NodenetError(
                f"node {self._n_uid[i]} ({self._n_type[i]}) has no slot {slot!r}; "
                f"slots: {', '.join(slots) or 'none'}"
            ) from None

    def _ntype(self, name: str) -> NodeType:
        t = self.types.get(name) if isinstance(name, str) else None
        if t is None:
            raise NodenetError(
                f"unknown node type {name!r}; known: {', '.join(sorted(self.types))}"
            )
        return t

    # ------------------------------------------------------------------ node spaces
    @property
    def root(self) -> str:
        return ROOT

    def create_nodespace(
        self,
        parent: str | None = ROOT,
        name: str | None = None,
        position: Sequence[float] = (0.0, 0.0),
        uid: str | None = None,
        own_io: bool = False,
    ) -> str:
        """Create a node space inside ``parent``; returns its uid.

        With ``own_io`` the node space has its own DataSources and DataTargets (eq. 8);
        otherwise its sensors and actuators use those of the nearest ancestor that has them.
        """
        with self.lock:
            p = self._ns(parent)
            pos = self._position(position)
            if name is not None and not isinstance(name, str):
                raise NodenetError(f"node space name must be a string, got {name!r}")
            if uid is not None:
                self._check_new_uid(uid)
            else:
                uid = self._fresh_uid("s")
            idx = len(self._ns_uid)
            self._ns_uid.append(uid)
            self._ns_name.append(name if name is not None else uid)
            self._ns_parent.append(p)
            self._ns_pos.append(pos)
            self._ns_alive.append(True)
            self._ns_io.append(bool(own_io))
            self._ns_index[uid] = idx
            if idx >= self._act_fixed.shape[0]:
                self._grow_act(2 * self._act_fixed.shape[0], self._act_fixed.shape[1])
            self._act_fixed[idx] = 1.0
            self._act_value[idx] = 1.0
            self._structure_changed()
            return uid

    def _fresh_uid(self, prefix: str) -> str:
        while True:
            if prefix == "s":
                self._ns_counter += 1
                uid = f"s{self._ns_counter}"
            else:
                self._uid_counter += 1
                uid = f"n{self._uid_counter}"
            if uid not in self._n_index and uid not in self._ns_index:
                return uid

    def _check_new_uid(self, uid: str) -> None:
        if not isinstance(uid, str) or not uid:
            raise NodenetError(f"uid must be a non-empty string, got {uid!r}")
        if uid in self._n_index or uid in self._ns_index:
            raise NodenetError(f"uid {uid!r} is already in use")

    def delete_nodespace(self, uid: str) -> None:
        """Delete a node space with every node and node space inside it, and their links."""
        with self.lock:
            i = self._ns(uid)
            if i == 0:
                raise NodenetError("the root node space cannot be deleted")
            doomed = self._ns_subtree(i)
            doomed_set = set(doomed)
            nodes = [
                self._n_uid[k]
                for k in np.nonzero(self._n_alive[: self._n_counter])[0]
                if int(self._n_ns[k]) in doomed_set
            ]
            self.delete_nodes(nodes)
            for k in doomed:
                self._ns_alive[k] = False
                del self._ns_index[self._ns_uid[k]]
            self._structure_changed()

    def _ns_subtree(self, i: int) -> list[int]:
        out = [i]
        for k in range(len(self._ns_uid)):
            if self._ns_alive[k] and k != i:
                p = self._ns_parent[k]
                while p != -1:
                    if p == i:
                        out.append(k)
                        break
                    p = self._ns_parent[p]
        return out

    def nodespaces(self, parent: str | None = None) -> list[str]:
        """All node-space uids (including root), or the direct children of ``parent``."""
        with self.lock:
            if parent is None:
                return [u for k, u in enumerate(self._ns_uid) if self._ns_alive[k]]
            p = self._ns(parent)
            return [
                u
                for k, u in enumerate(self._ns_uid)
                if self._ns_alive[k] and self._ns_parent[k] == p
            ]

    def nodespace(self, uid: str) -> NodespaceInfo:
        with self.lock:
            i = self._ns(uid)
            p = self._ns_parent[i]
            return NodespaceInfo(
                uid=uid,
                name=self._ns_name[i],
                parent=self._ns_uid[p] if p >= 0 else None,
                position=self._ns_pos[i],
            )

    def nodespace_path(self, uid: str) -> list[str]:
        """Uids from root down to ``uid`` (for breadcrumbs)."""
        with self.lock:
            i = self._ns(uid)
            path = []
            while i != -1:
                path.append(self._ns_uid[i])
                i = self._ns_parent[i]
            return path[::-1]

    def rename_nodespace(self, uid: str, name: str) -> None:
        with self.lock:
            i = self._ns(uid)
            if not isinstance(name, str):
                raise NodenetError(f"node space name must be a string, got {name!r}")
            self._ns_name[i] = name
            self.version += 1

    def move_nodespace(self, uid: str, position: Sequence[float]) -> None:
        with self.lock:
            i = self._ns(uid)
            self._ns_pos[i] = self._position(position)
            self.version += 1

    def nodespace_owns_io(self, uid: str) -> bool:
        with self.lock:
            return self._ns_io[self._ns(uid)]

    def _io_owner(self, ns: int) -> int:
        while not self._ns_io[ns]:
            ns = self._ns_parent[ns]
        return ns

    # ------------------------------------------------------------------ nodes
    @staticmethod
    def _position(position: Sequence[float]) -> tuple[float, float]:
        try:
            vals = list(position)
        except TypeError:
            raise NodenetError(f"position must be a pair of numbers, got {position!r}") from None
        if len(vals) not in (2, 3):
            raise NodenetError(f"position must have 2 coordinates, got {position!r}")
        return (_finite(vals[0], "position x"), _finite(vals[1], "position y"))

    def _check_params(self, t: NodeType, params: Mapping[str, Any] | None) -> dict[str, Any]:
        out = dict(copy.deepcopy(dict(t.parameters)))
        if params is None:
            return out
        if not isinstance(params, Mapping):
            raise NodenetError(f"parameters must be a mapping, got {params!r}")
        for k, v in params.items():
            if k not in t.parameters:
                raise NodenetError(
                    f"node type {t.name!r} has no parameter {k!r}; "
                    f"parameters: {', '.join(t.parameters) or 'none'}"
                )
            default = t.parameters[k]
            if isinstance(default, bool):
                if not isinstance(v, bool):
                    raise NodenetError(f"parameter {k!r} must be true or false, got {v!r}")
            elif isinstance(default, (int, float)):
                v = _finite(v, f"parameter {k!r}")
                if isinstance(default, int) and not float(v).is_integer():
                    raise NodenetError(f"parameter {k!r} must be a whole number, got {v!r}")
                v = int(v) if isinstance(default, int) else v
            elif isinstance(default, str):
                if not isinstance(v, str):
                    raise NodenetError(f"parameter {k!r} must be a string, got {v!r}")
            out[k] = v
        if t.kind == "activator" and out["gate_type"] not in self._gt_code:
            raise NodenetError(f"activator gate_type {out['gate_type']!r} is not a gate type")
        return out

    def create_node(
        self,
        type: str,
        nodespace: str | None = ROOT,
        name: str | None = None,
        position: Sequence[float] = (0.0, 0.0),
        params: Mapping[str, Any] | None = None,
        uid: str | None = None,
    ) -> str:
        """Create a node of ``type`` in ``nodespace``; returns its uid."""
        with self.lock:
            t = self._ntype(type)
            ns = self._ns(nodespace)
            pos = self._position(position)
            pars = self._check_params(t, params)
            if name is not None and not isinstance(name, str):
                raise NodenetError(f"node name must be a string, got {name!r}")
            if uid is not None:
                self._check_new_uid(uid)
            return self._add_nodes(t, ns, [name], [pos], [pars], [uid])[0]

    def create_nodes(
        self,
        type: str,
        nodespace: str | None = ROOT,
        count: int = 1,
        names: Sequence[str] | None = None,
        positions: np.ndarray | Sequence[Sequence[float]] | None = None,
    ) -> list[str]:
        """Create ``count`` nodes of one type at once (the fast path for building big nets)."""
        with self.lock:
            t = self._ntype(type)
            ns = self._ns(nodespace)
            if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 0:
                raise NodenetError(f"count must be a non-negative integer, got {count!r}")
            count = int(count)
            if names is not None and len(names) != count:
                raise NodenetError(f"{len(names)} names given for {count} nodes")
            if names is not None and not all(isinstance(x, str) for x in names):
                raise NodenetError("node names must be strings")
            if positions is None:
                pos = np.zeros((count, 2))
            else:
                pos = _floats(positions, "positions")
                if pos.shape != (count, 2):
                    raise NodenetError(f"positions must have shape ({count}, 2), got {pos.shape}")
                if not np.all(np.isfinite(pos)):
                    raise NodenetError(f"positions must be finite, got {positions!r}")
            pars = self._check_params(t, None)
            return self._add_nodes(
                t,
                ns,
                list(names) if names is not None else [None] * count,
                pos,
                [dict(pars) for _ in range(count)] if pars else [{} for _ in range(count)],
                [None] * count,
            )

    def _add_nodes(
        self,
        t: NodeType,
        ns: int,
        names: Sequence[str | None],
        positions: Any,
        params: Sequence[dict[str, Any]],
        uids: Sequence[str | None],
    ) -> list[str]:
        count = len(names)
        ng, nsl = len(t.gates), len(t.slots)
        self._reserve_nodes(count)
        self._reserve_gates(count * ng)
        self._reserve_slots(count * nsl)
        i0, g0, s0 = self._n_counter, self._ng, self._nsl
        out: list[str] = []
        for k in range(count):
            uid = uids[k] or self._fresh_uid("n")
            self._n_uid.append(uid)
            self._n_index[uid] = i0 + k
            self._n_counter += 1
            self._n_name.append(names[k] if names[k] is not None else uid)
            out.append(uid)
        self._n_type.extend([t.name] * count)
        self._n_params.extend(params)
        self._n_state.extend({} for _ in range(count))
        self._n_links.extend(set() for _ in range(count))
        sl = slice(i0, i0 + count)
        self._n_ns[sl] = ns
        self._n_pos[sl] = np.asarray(positions, dtype=float).reshape(count, 2)
        self._n_alive[sl] = True
        self._n_g0[sl] = g0 + ng * np.arange(count)
        self._n_s0[sl] = s0 + nsl * np.arange(count)
        if ng:
            gs = slice(g0, g0 + count * ng)
            self._g_node[gs] = np.repeat(np.arange(i0, i0 + count), ng)
            codes = np.array([self._gate_type_code(g, create=True) for g in t.gates], np.int32)
            self._g_type[gs] = np.tile(codes, count)
            for attr, key in (
                ("_g_theta", "theta"),
                ("_g_min", "minimum"),
                ("_g_max", "maximum"),
                ("_g_amp", "amp"),
            ):
                vals = np.array([getattr(t.defaults_for(g), key) for g in t.gates])
                getattr(self, attr)[gs] = np.tile(vals, count)
            facts = np.array([FACT_CODE[t.defaults_for(g).fact] for g in t.gates], np.int8)
            self._g_fact[gs] = np.tile(facts, count)
            self._g_in[gs] = 0.0
            self._g_out[gs] = 0.0
            self._ng += count * ng
        if nsl:
            ss = slice(s0, s0 + count * nsl)
            self._s_node[ss] = np.repeat(np.arange(i0, i0 + count), nsl)
            codes = np.array([self._gate_type_code(s, create=True) for s in t.slots], np.int32)
            self._s_type[ss] = np.tile(codes, count)
            self._s_in[ss] = 0.0
            self._nsl += count * nsl
        self._structure_changed()
        return out

    def delete_node(self, uid: str) -> None:
        """Delete a node and all its links."""
        self.delete_nodes([uid])

    def delete_nodes(self, uids: Iterable[str]) -> None:
        with self.lock:
            idx = list(dict.fromkeys(self._node(u) for u in uids))
            links = set()
            for i in idx:
                links |= self._n_links[i]
            self._delete_link_ids(sorted(links))
            for i in idx:
                t = self.types[self._n_type[i]]
                g0, s0 = int(self._n_g0[i]), int(self._n_s0[i])
                gs = slice(g0, g0 + len(t.gates))
                self._g_amp[gs] = 0.0
                self._g_theta[gs] = 0.0
                self._g_min[gs] = -1.0
                self._g_max[gs] = 1.0
                self._g_fact[gs] = _FACT_THRESHOLD
                self._g_in[gs] = 0.0
                self._g_out[gs] = 0.0
                self._s_in[s0 : s0 + len(t.slots)] = 0.0
                self._n_alive[i] = False
                del self._n_index[self._n_uid[i]]
            self._structure_changed()

    def _structure_changed(self) -> None:
        self._plan_dirty = True
        self._params_dirty = True
        self.version += 1

    def rename_node(self, uid: str, name: str) -> None:
        with self.lock:
            i = self._node(uid)
            if not isinstance(name, str):
                raise NodenetError(f"node name must be a string, got {name!r}")
            self._n_name[i] = name
            self.version += 1

    def move_node(self, uid: str, position: Sequence[float]) -> None:
        with self.lock:
            i = self._node(uid)
            self._n_pos[i] = self._position(position)
            self.version += 1

    def move_nodes(self, uids: Sequence[str], positions: Any) -> None:
        with self.lock:
            idx = [self._node(u) for u in uids]
            pos = _floats(positions, "positions")
            if pos.shape != (len(idx), 2) or not np.all(np.isfinite(pos)):
                raise NodenetError(
                    f"positions must be {len(idx)} finite (x, y) pairs, got {positions!r}"
                )
            self._n_pos[idx] = pos
            self.version += 1

    def move_node_to(self, uid: str, nodespace: str) -> None:
        """Put a node into another node space (its links stay)."""
        with self.lock:
            i = self._node(uid)
            self._n_ns[i] = self._ns(nodespace)
            self._structure_changed()

    def set_params(self, uid: str, params: Mapping[str, Any]) -> None:
        """Change some parameters of a node (validated against its type)."""
        with self.lock:
            i = self._node(uid)
            t = self.types[self._n_type[i]]
            merged = dict(self._n_params[i])
            merged.update(self._check_given(t, params))
            self._n_params[i] = merged
            self._structure_changed()

    def _check_given(self, t: NodeType, params: Mapping[str, Any]) -> dict[str, Any]:
        full = self._check_params(t, params)
        return {k: full[k] for k in params}

    def set_state(self, uid: str, state: Mapping[str, Any]) -> None:
        with self.lock:
            i = self._node(uid)
            self._n_state[i] = copy.deepcopy(dict(state))

    def nodes(self, nodespace: str | None = None, type: str | None = None) -> list[str]:
        """Uids of all live nodes, optionally of one node space and/or type."""
        with self.lock:
            alive = np.nonzero(self._n_alive[: self._n_counter])[0]
            if nodespace is not None:
                ns = self._ns(nodespace)
                alive = alive[self._n_ns[alive] == ns]
            if type is not None:
                self._ntype(type)
                return [self._n_uid[i] for i in alive if self._n_type[i] == type]
            return [self._n_uid[i] for i in alive]

    def has_node(self, uid: str) -> bool:
        return uid in self._n_index

    def has_nodespace(self, uid: str) -> bool:
        return uid in self._ns_index

    def node(self, uid: str) -> NodeInfo:
        with self.lock:
            i = self._node(uid)
            return NodeInfo(
                uid=uid,
                type=self._n_type[i],
                name=self._n_name[i],
                nodespace=self._ns_uid[int(self._n_ns[i])],
                position=(float(self._n_pos[i, 0]), float(self._n_pos[i, 1])),
                parameters=copy.deepcopy(self._n_params[i]),
            )

    def node_state(self, uid: str) -> dict[str, Any]:
        with self.lock:
            return copy.deepcopy(self._n_state[self._node(uid)])

    def node_type(self, uid: str) -> NodeType:
        with self.lock:
            return self.types[self._n_type[self._node(uid)]]

    def find_nodes(self, name: str, nodespace: str | None = None) -> list[str]:
        """Uids of the live nodes called ``name``."""
        with self.lock:
            return [u for u in self.nodes(nodespace) if self._n_name[self._n_index[u]] == name]

    # ------------------------------------------------------------------ gates and slots
    def gate(self, uid: str, gate: str = "gen") -> float:
        """The gate's output after the last step."""
        with self.lock:
            return float(self._g_out[self._gate_index(self._node(uid), gate)])

    def slot(self, uid: str, slot: str = "gen") -> float:
        """The slot's summed input of the last step."""
        with self.lock:
            return float(self._s_in[self._slot_index(self._node(uid), slot)])

    def gates(self, uid: str) -> dict[str, float]:
        with self.lock:
            i = self._node(uid)
            t = self.types[self._n_type[i]]
            g0 = int(self._n_g0[i])
            return {g: float(self._g_out[g0 + k]) for k, g in enumerate(t.gates)}

    def slots(self, uid: str) -> dict[str, float]:
        with self.lock:
            i = self._node(uid)
            t = self.types[self._n_type[i]]
            s0 = int(self._n_s0[i])
            return {s: float(self._s_in[s0 + k]) for k, s in enumerate(t.slots)}

    def activation(self, uid: str) -> float:
        """A node's activation: its gen gate if it has one, else its first gate or slot."""
        with self.lock:
            i = self._node(uid)
            t = self.types[self._n_type[i]]
            if "gen" in t.gates:
                return float(self._g_out[self._gate_index(i, "gen")])
            if t.gates:
                return float(self._g_out[int(self._n_g0[i])])
            if t.slots:
                return float(self._s_in[int(self._n_s0[i])])
            return 0.0

    def gate_params(self, uid: str, gate: str = "gen") -> dict[str, Any]:
        with self.lock:
            g = self._gate_index(self._node(uid), gate)
            return {
                "theta": float(self._g_theta[g]),
                "minimum": float(self._g_min[g]),
                "maximum": float(self._g_max[g]),
                "amp": float(self._g_amp[g]),
                "fact": ACTIVATION_FUNCTIONS[int(self._g_fact[g])],
            }

    def set_gate_params(self, uid: str, gate: str = "gen", **params: Any) -> None:
        """Set θ (``theta``), ``minimum``, ``maximum``, ``amp`` and/or ``fact`` of one gate."""
        with self.lock:
            g = self._gate_index(self._node(uid), gate)
            new = self.gate_params(uid, gate)
            for k, v in params.items():
                if k == "fact":
                    if not isinstance(v, str) or v not in FACT_CODE:
                        raise NodenetError(
                            f"unknown activation function {v!r}; "
                            f"known: {', '.join(ACTIVATION_FUNCTIONS)}"
                        )
                    new[k] = v
                elif k in ("theta", "minimum", "maximum", "amp"):
                    new[k] = _finite(v, f"gate parameter {k!r} of {uid}.{gate}")
                else:
                    raise NodenetError(
                        f"unknown gate parameter {k!r}; known: theta, minimum, maximum, amp, fact"
                    )
            if new["minimum"] > new["maximum"]:
                raise NodenetError(
                    f"gate {uid}.{gate}: minimum {new['minimum']} is above maximum {new['maximum']}"
                )
            self._g_theta[g] = new["theta"]
            self._g_min[g] = new["minimum"]
            self._g_max[g] = new["maximum"]
            self._g_amp[g] = new["amp"]
            code = FACT_CODE[new["fact"]]
            if code != self._g_fact[g]:
                self._g_fact[g] = code
                self._plan_dirty = True
            self._params_dirty = True
            self.version += 1

    def gate_defaults(self, uid: str, gate: str) -> GateDefaults:
        with self.lock:
            i = self._node(uid)
            self._gate_index(i, gate)
            return self.types[self._n_type[i]].defaults_for(gate)

    # ------------------------------------------------------------------ links
    def create_link(
        self,
        source: str,
        gate: str,
        target: str,
        slot: str,
        weight: float = 1.0,
        st: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    ) -> int:
        """Link ``source.gate`` to ``target.slot``; returns the link id.

        At most one link joins a gate to a slot: linking them again raises.
        """
        return self.create_links([source], [gate], [target], [slot], [weight], [st])[0]

    def create_links(
        self,
        sources: Sequence[str],
        gates: Sequence[str],
        targets: Sequence[str],
        slots: Sequence[str],
        weights: Sequence[float] | np.ndarray | None = None,
        sts: Sequence[Sequence[float]] | np.ndarray | None = None,
    ) -> list[int]:
        """Create many links at once (all validated first; none created if one is bad)."""
        with self.lock:
            n = len(sources)
            if not (len(gates) == len(targets) == len(slots) == n):
                raise NodenetError("sources, gates, targets and slots must have the same length")
            w = np.ones(n) if weights is None else _floats(weights, "link weights")
            if w.shape != (n,):
                raise NodenetError(f"weights must have length {n}")
            if not np.all(np.isfinite(w)):
                bad = int(np.nonzero(~np.isfinite(w))[0][0])
                raise NodenetError(f"link weight must be finite, got {w[bad]!r} (link {bad})")
            st = np.zeros((n, 4)) if sts is None else _floats(sts, "st annotations")
            if st.shape != (n, 4):
                raise NodenetError(f"st annotations must be (x, y, z, t) quadruples, got {sts!r}")
            if not np.all(np.isfinite(st)):
                raise NodenetError(f"st annotations must be finite, got {sts!r}")
            src_g = np.empty(n, np.int64)
            dst_s = np.empty(n, np.int64)
            cache: dict[tuple[str, str, bool], int] = {}
            for k in range(n):
                key = (sources[k], gates[k], True)
                v = cache.get(key)
                if v is None:
                    v = self._gate_index(self._node(sources[k]), gates[k])
                    cache[key] = v
                src_g[k] = v
                key = (targets[k], slots[k], False)
                v = cache.get(key)
                if v is None:
                    v = self._slot_index(self._node(targets[k]), slots[k])
                    cache[key] = v
                dst_s[k] = v
            keys = (src_g << 32) | dst_s
            lk = self._link_key
            seen: set[int] = set()
            for k, key in enumerate(keys.tolist()):
                if key in lk or key in seen:
                    raise NodenetError(
                        f"a link {sources[k]}.{gates[k]} -> {targets[k]}.{slots[k]} already exists"
                    )
                seen.add(key)
            self._reserve_links(n)
            l0 = self._nl
            ids = list(range(l0, l0 + n))
            sl = slice(l0, l0 + n)
            self._l_src[sl] = src_g
            self._l_dst[sl] = dst_s
            self._l_w[sl] = w
            self._l_st[sl] = st
            self._l_alive[sl] = True
            self._l_pos[sl] = -1
            self._nl += n
            lk.update(zip(keys.tolist(), ids, strict=True))
            gn = self._g_node[src_g].tolist()
            sn = self._s_node[dst_s].tolist()
            nl = self._n_links
            for k, lid in enumerate(ids):
                nl[gn[k]].add(lid)
                nl[sn[k]].add(lid)
            self._n_live_links += n
            self._pending.extend(ids)
            self._pend_dirty = True
            if len(self._pending) > max(256, self._n_live_links // 8):
                self._csr_dirty = True
            self.version += 1
            return ids

    def link_with_reciprocal(
        self, source: str, target: str, link_type: str, weight: float = 1.0, **kw: Any
    ) -> tuple[int, int]:
        """Create a link and its reciprocal: por/ret, sub/sur, cat/exp, sym/ref (paper §3.1).

        ``source.link_type -> target.gen`` and ``target.reciprocal -> source.gen``.
        """
        if link_type not in RECIPROCAL:
            raise NodenetError(
                f"link type {link_type!r} has no reciprocal; use one of {', '.join(RECIPROCAL)}"
            )
        back = RECIPROCAL[link_type]
        rweight = kw.pop("reciprocal_weight", weight)
        st = kw.pop("st", (0.0, 0.0, 0.0, 0.0))
        src_slot = kw.pop("source_slot", "gen")
        dst_slot = kw.pop("target_slot", "gen")
        if kw:
            raise NodenetError(f"unknown arguments: {', '.join(kw)}")
        ids = self.create_links(
            [source, target],
            [link_type, back],
            [target, source],
            [dst_slot, src_slot],
            [weight, rweight],
            [st, st],
        )
        return ids[0], ids[1]

    def _link(self, lid: int) -> int:
        if (
            isinstance(lid, bool)
            or not isinstance(lid, (int, np.integer))
            or not (0 <= lid < self._nl)
            or not self._l_alive[lid]
        ):
            raise NodenetError(f"unknown link {lid!r}")
        return int(lid)

    def delete_link(self, lid: int) -> None:
        self.delete_links([lid])

    def delete_links(self, lids: Iterable[int]) -> None:
        with self.lock:
            ids = sorted({self._link(x) for x in lids})
            self._delete_link_ids(ids)

    def _delete_link_ids(self, ids: Sequence[int]) -> None:
        if not ids:
            return
        arr = np.asarray(ids, np.int64)
        self._l_alive[arr] = False
        pos = self._l_pos[arr]
        in_csr = pos >= 0
        if self._csr is not None and np.any(in_csr):
            self._csr[4][pos[in_csr]] = 0.0
            self._csr_holes += int(np.count_nonzero(in_csr))
        pend = set(arr[~in_csr].tolist())
        if pend:
            self._pending = [x for x in self._pending if x not in pend]
            self._pend_dirty = True
        src, dst = self._l_src[arr], self._l_dst[arr]
        for lid, key, gn, sn in zip(
            ids,
            ((src.astype(np.int64) << 32) | dst).tolist(),
            self._g_node[src].tolist(),
            self._s_node[dst].tolist(),
            strict=True,
        ):
            del self._link_key[key]
            self._n_links[gn].discard(lid)
            self._n_links[sn].discard(lid)
        self._n_live_links -= len(ids)
        if self._csr_holes > max(256, self._n_live_links // 4):
            self._csr_dirty = True
        self.version += 1

    def set_link_weight(self, lid: int, weight: float) -> None:
        self.set_link_weights([lid], [weight])

    def set_link_weights(self, lids: Sequence[int], weights: Sequence[float] | np.ndarray) -> None:
        with self.lock:
            ids = np.asarray([self._link(x) for x in lids], np.int64)
            w = _floats(weights, "link weights")
            if w.shape != ids.shape:
                raise NodenetError(f"{len(w)} weights given for {len(ids)} links")
            if not np.all(np.isfinite(w)):
                raise NodenetError(f"link weights must be finite, got {w[~np.isfinite(w)][0]!r}")
            self._write_weights(ids, w)
            self.version += 1

    def _write_weights(self, ids: np.ndarray, w: np.ndarray) -> None:
        self._l_w[ids] = w
        if self._csr is not None:
            pos = self._l_pos[ids]
            m = pos >= 0
            self._csr[4][pos[m]] = w[m]

    def get_link_weights(self, lids: Sequence[int]) -> np.ndarray:
        with self.lock:
            ids = np.asarray([self._link(x) for x in lids], np.int64)
            return self._l_w[ids].copy()

    def set_link_st(self, lid: int, st: Sequence[float]) -> None:
        with self.lock:
            i = self._link(lid)
            vals = _floats(st, "st")
            if vals.shape != (4,) or not np.all(np.isfinite(vals)):
                raise NodenetError(f"st must be four finite numbers (x, y, z, t), got {st!r}")
            self._l_st[i] = vals
            self.version += 1

    def link_info(self, lid: int) -> LinkInfo:
        with self.lock:
            i = self._link(lid)
            g, s = int(self._l_src[i]), int(self._l_dst[i])
            gi, si = int(self._g_node[g]), int(self._s_node[s])
            st = self._l_st[i]
            return LinkInfo(
                id=i,
                source=self._n_uid[gi],
                gate=self._gt_names[int(self._g_type[g])],
                target=self._n_uid[si],
                slot=self._gt_names[int(self._s_type[s])],
                weight=float(self._l_w[i]),
                st=(float(st[0]), float(st[1]), float(st[2]), float(st[3])),
            )

    def find_link(self, source: str, gate: str, target: str, slot: str) -> int | None:
        """The id of the link ``source.gate -> target.slot``, or None."""
        with self.lock:
            g = self._gate_index(self._node(source), gate)
            s = self._slot_index(self._node(target), slot)
            return self._link_key.get((g << 32) | s)

    def links(self, uid: str | None = None) -> list[int]:
        """Ids of all live links, or of those touching node ``uid``, in creation order."""
        with self.lock:
            if uid is None:
                return np.nonzero(self._l_alive[: self._nl])[0].tolist()
            return sorted(self._n_links[self._node(uid)])

    def incoming_links(self, uid: str, slot: str | None = None) -> list[LinkInfo]:
        """Links ending at node ``uid`` (optionally at one slot), with their st annotations."""
        with self.lock:
            i = self._node(uid)
            if slot is not None:
                self._slot_index(i, slot)  # an unknown slot is an error, not "no links"
            out = []
            for lid in sorted(self._n_links[i]):
                if int(self._s_node[self._l_dst[lid]]) == i:
                    info = self.link_info(lid)
                    if slot is None or info.slot == slot:
                        out.append(info)
            return out

    def outgoing_links(self, uid: str, gate: str | None = None) -> list[LinkInfo]:
        """Links leaving node ``uid`` (optionally from one gate)."""
        with self.lock:
            i = self._node(uid)
            if gate is not None:
                self._gate_index(i, gate)  # an unknown gate is an error, not "no links"
            out = []
            for lid in sorted(self._n_links[i]):
                if int(self._g_node[self._l_src[lid]]) == i:
                    info = self.link_info(lid)
                    if gate is None or info.gate == gate:
                        out.append(info)
            return out

    @property
    def link_count(self) -> int:
        return self._n_live_links

    @property
    def node_count(self) -> int:
        return len(self._n_index)

    # ------------------------------------------------------------------ activators
    def set_activator(self, nodespace: str | None, gate_type: str, value: float) -> None:
        """Set the activator of ``gate_type`` in a node space (activator nodes override it)."""
        with self.lock:
            ns = self._ns(nodespace)
            code = self._gate_type_code(gate_type)
            v = _finite(value, f"activator {gate_type!r}")
            self._act_fixed[ns, code] = v
            self._act_value[ns, code] = v
            self._act_fixed_rev += 1
            self._plan_dirty = True
            self.version += 1

    def activator(self, nodespace: str | None, gate_type: str) -> float:
        """The activator value of ``gate_type`` used in the last step."""
        with self.lock:
            return float(self._act_value[self._ns(nodespace), self._gate_type_code(gate_type)])

    def activators(self, nodespace: str | None) -> dict[str, float]:
        """The set (non-default) activators of a node space, by gate type."""
        with self.lock:
            ns = self._ns(nodespace)
            return {
                g: float(self._act_fixed[ns, c])
                for g, c in self._gt_code.items()
                if self._act_fixed[ns, c] != 1.0
            }

    def clear_activator(self, nodespace: str | None, gate_type: str) -> None:
        """Back to the default: the gate type propagates (factor 1)."""
        self.set_activator(nodespace, gate_type, 1.0)

    # ------------------------------------------------------------------ world I/O
    def datasource_names(self) -> list[str]:
        """Names read by sensors and by actuators' feedback, sorted."""
        with self.lock:
            names = set()
            for i in np.nonzero(self._n_alive[: self._n_counter])[0]:
                t = self.types[self._n_type[i]]
                if t.kind == "sensor" and self._n_params[i]["datasource"]:
                    names.add(self._n_params[i]["datasource"])
                elif t.kind == "actuator":
                    n = self._n_params[i]["datasource"] or self._n_params[i]["datatarget"]
                    if n:
                        names.add(n)
            return sorted(names)

    def datatarget_names(self) -> list[str]:
        with self.lock:
            return sorted(
                {
                    self._n_params[i]["datatarget"]
                    for i in np.nonzero(self._n_alive[: self._n_counter])[0]
                    if self.types[self._n_type[i]].kind == "actuator"
                    and self._n_params[i]["datatarget"]
                }
            )

    def _ds_index(self, owner: int, name: str) -> int:
        key = (owner, name)
        k = self._ds_keys.get(key)
        if k is None:
            k = len(self._ds_keys)
            self._ds_keys[key] = k
            if k >= len(self._ds_vals):
                self._ds_vals = self._grow(self._ds_vals, max(16, 2 * len(self._ds_vals)))
        return k

    def _dt_index(self, owner: int, name: str) -> int:
        key = (owner, name)
        k = self._dt_keys.get(key)
        if k is None:
            k = len(self._dt_keys)
            self._dt_keys[key] = k
            if k >= len(self._dt_vals):
                self._dt_vals = self._grow(self._dt_vals, max(16, 2 * len(self._dt_vals)))
        return k

    def set_datasources(self, values: Mapping[str, float], nodespace: str | None = ROOT) -> None:
        """Write DataSource values for the next step (of ``nodespace``'s I/O tables)."""
        with self.lock:
            ns = self._ns(nodespace)
            if not self._ns_io[ns]:
                raise NodenetError(f"node space {nodespace!r} has no DataSources of its own")
            checked = []
            for name, v in values.items():
                # "" means "no DataSource" (such sensors read 0), so it cannot be written
                if not isinstance(name, str) or not name:
                    raise NodenetError(f"DataSource names must be non-empty strings, got {name!r}")
                checked.append((name, _finite(v, f"DataSource {name!r}")))
            for name, v in checked:
                k_io = self._ds_index(ns, name)
                self._ds_vals[k_io] = v

    def datasource(self, name: str, nodespace: str | None = ROOT) -> float:
        with self.lock:
            k = self._ds_keys.get((self._ns(nodespace), name))
            return 0.0 if k is None else float(self._ds_vals[k])

    def datatargets(self, nodespace: str | None = ROOT) -> dict[str, float]:
        """What actuators wrote in the last step, summed per DataTarget name."""
        with self.lock:
            ns = self._ns(nodespace)
            return {
                name: float(self._dt_vals[k])
                for (owner, name), k in self._dt_keys.items()
                if owner == ns and name
            }

    # ------------------------------------------------------------------ the step
    def _build_plan(self) -> None:
        p = _Plan()
        p.n_gates, p.n_slots = self._ng, self._nsl
        alive = np.nonzero(self._n_alive[: self._n_counter])[0]
        copy_g: list[np.ndarray] = []
        copy_s: list[np.ndarray] = []
        sens_g, sens_ds, actfb_g, actfb_ds, act_s, act_dt = [], [], [], [], [], []
        activ_s, activ_flat, natives, assoc = [], [], [], []
        kern: dict[str, list[int]] = {}
        T = self._act_fixed.shape[1]
        by_type: dict[str, list[int]] = {}
        for i in alive.tolist():
            by_type.setdefault(self._n_type[i], []).append(i)
        for tname, idx_list in by_type.items():
            t = self.types[tname]
            idx = np.asarray(idx_list, np.int64)
            if t.kind == "copy":
                for k, g in enumerate(t.gates):
                    copy_g.append(self._n_g0[idx] + k)
                    copy_s.append(self._n_s0[idx] + t.slots.index(t.gate_source[g]))
            elif t.kind == "sensor":
                for i in idx_list:
                    name = self._n_params[i]["datasource"]
                    owner = self._io_owner(int(self._n_ns[i]))
                    sens_g.append(int(self._n_g0[i]))
                    sens_ds.append(self._ds_index(owner, name) if name else -1)
            elif t.kind == "actuator":
                for i in idx_list:
                    owner = self._io_owner(int(self._n_ns[i]))
                    dt = self._n_params[i]["datatarget"]
                    fb = self._n_params[i]["datasource"] or dt
                    actfb_g.append(int(self._n_g0[i]))
                    actfb_ds.append(self._ds_index(owner, fb) if fb else -1)
                    act_s.append(int(self._n_s0[i]))
                    act_dt.append(self._dt_index(owner, dt) if dt else -1)
            elif t.kind == "activator":
                for i in idx_list:
                    code = self._gt_code[self._n_params[i]["gate_type"]]
                    activ_s.append(int(self._n_s0[i]))
                    activ_flat.append(int(self._n_ns[i]) * T + code)
            elif t.kind == "associator":
                assoc.extend(idx_list)
            elif t.kind == "native":
                natives.extend(idx_list)
            elif t.kind == "kernel":
                kern[tname] = idx_list
        p.copy_g = np.concatenate(copy_g).astype(np.int64) if copy_g else np.zeros(0, np.int64)
        p.copy_s = np.concatenate(copy_s).astype(np.int64) if copy_s else np.zeros(0, np.int64)
        order = np.argsort(p.copy_g, kind="stable")
        p.copy_g, p.copy_s = p.copy_g[order], p.copy_s[order]
        p.copy_all = bool(
            p.copy_g.size == p.n_gates and np.array_equal(p.copy_g, np.arange(p.n_gates))
        )
        p.repeat_counts = None
        if p.copy_all and p.copy_s.size and bool(np.all(np.diff(p.copy_s) >= 0)):
            p.repeat_counts = np.bincount(p.copy_s, minlength=p.n_slots)

        def arr(x: list[int]) -> np.ndarray:
            return np.asarray(x, np.int64)

        # A sensor without a DataSource reads a constant 0 (slot -1 maps to a zero entry).
        self._ds_index(0, "")
        zero_ds = self._ds_keys[(0, "")]
        self._ds_vals[zero_ds] = 0.0
        p.sens_g, p.sens_ds = arr(sens_g), arr([zero_ds if k < 0 else k for k in sens_ds])
        p.actfb_g, p.actfb_ds = arr(actfb_g), arr([zero_ds if k < 0 else k for k in actfb_ds])
        drop_dt = self._dt_index(0, "")
        p.act_s, p.act_dt = arr(act_s), arr([drop_dt if k < 0 else k for k in act_dt])
        p.activ_s, p.activ_flat = arr(activ_s), arr(activ_flat)
        g_ns = self._n_ns[self._g_node[: p.n_gates]].astype(np.int64)
        p.g_actidx = g_ns * T + self._g_type[: p.n_gates]
        p.use_activators = bool(p.activ_s.size) or bool(np.any(self._act_fixed != 1.0))
        if not p.use_activators:  # the step skips the table; keep activator() truthful
            np.copyto(self._act_value, self._act_fixed)
        facts = self._g_fact[: p.n_gates]
        codes = np.unique(facts) if p.n_gates else np.zeros(0, np.int8)
        if len(codes) <= 1:
            p.fact_groups = [(int(codes[0]) if len(codes) else _FACT_THRESHOLD, None)]
        else:
            p.fact_groups = [(int(c), np.nonzero(facts == c)[0]) for c in codes]
        p.natives = natives
        p.kernels = [(self.types[n].kernel, arr(ix)) for n, ix in kern.items()]
        p.assoc = assoc
        self._plan = p
        self._plan_dirty = False
        self._act_key = None
        if p.n_gates > self._csr_cols() or p.n_slots > self._csr_rows():
            pass  # new gates/slots only get links through the pending list until the rebuild

    def _csr_rows(self) -> int:
        return self._csr[0] if self._csr is not None else 0

    def _csr_cols(self) -> int:
        return self._csr[1] if self._csr is not None else 0

    def _build_csr(self) -> None:
        live = np.nonzero(self._l_alive[: self._nl])[0]
        dst = self._l_dst[live]
        order = np.argsort(dst, kind="stable")
        live = live[order]
        rows, cols = self._nsl, self._ng
        counts = np.bincount(self._l_dst[live], minlength=rows)
        indptr = np.zeros(rows + 1, np.int32)
        np.cumsum(counts, out=indptr[1:])
        indices = self._l_src[live].astype(np.int32)
        data = self._l_w[live].copy()
        self._l_pos[: self._nl] = -1
        self._l_pos[live] = np.arange(len(live))
        self._csr = (rows, cols, indptr, indices, data)
        self._csr_holes = 0
        self._pending = []
        self._pend_dirty = True
        self._csr_dirty = False

    def step(self, n: int = 1) -> None:
        """Advance the net by ``n`` steps (docs/semantics.md gives the exact order)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise NodenetError(f"number of steps must be a non-negative integer, got {n!r}")
        with self.lock:
            for _ in range(int(n)):
                self._step_once()

    def _step_once(self) -> None:
        if self._plan_dirty:
            self._build_plan()
        if self._csr_dirty:
            self._build_csr()
        if self._pend_dirty:
            ids = np.asarray(self._pending, np.int64)
            self._pend_ids = ids
            self._pend_src = self._l_src[ids]
            self._pend_dst = self._l_dst[ids]
            self._pend_dirty = False
        p = self._plan
        assert p is not None
        ng, nsl = p.n_gates, p.n_slots
        g_in = self._g_in[:ng]
        s_in = self._s_in[:nsl]
        # 1. propagation: in = Σ ω·out over the previous step's gate outputs
        s_in.fill(0.0)
        csr = self._csr
        if csr is not None and csr[3].size:
            rows, cols, indptr, indices, data = csr
            if _csr_matvec is not None:
                _csr_matvec(rows, cols, indptr, indices, data, self._g_out[:cols], s_in[:rows])
            else:  # pragma: no cover
                m = sp.csr_matrix((data, indices, indptr), shape=(rows, cols))
                s_in[:rows] += m @ self._g_out[:cols]
        if self._pend_ids.size:
            np.add.at(
                s_in,
                self._pend_dst,
                self._l_w[self._pend_ids] * self._g_out[self._pend_src],
            )
        # 2. gate inputs of the built-in node types
        if p.repeat_counts is not None:
            x = None  # the gate function spreads the slots over the gates (np.repeat)
        else:
            x = g_in
            if p.copy_all:
                np.take(s_in, p.copy_s, out=g_in)
            elif p.copy_g.size:
                g_in[p.copy_g] = s_in[p.copy_s]
            if p.sens_g.size:
                g_in[p.sens_g] = self._ds_vals[p.sens_ds]
            if p.actfb_g.size:
                g_in[p.actfb_g] = self._ds_vals[p.actfb_ds]
        # 3. activators (activator nodes act in the same step they receive input)
        table = None
        if p.use_activators:
            table = self._act_value
            # rebuild the table only when an activator node's input changed (cheap list compare)
            key = (s_in[p.activ_s].tolist(), self._act_fixed_rev)
            if key != self._act_key:
                np.copyto(table, self._act_fixed)
                if p.activ_s.size:
                    table.reshape(-1)[p.activ_flat] = s_in[p.activ_s]
                self._act_key = key
                self._act_rev += 1
        # 4. vectorised kernels, then native modules (the only per-node Python)
        for kernel, idx in p.kernels:
            kernel.compute(self, idx, s_in, g_in)
        if p.natives:
            self._run_natives(p.natives, s_in)
        # 5. the gate function: out = act · amp · clip(f_act(in, θ), min, max)
        self._gate_function(p, ng, x, table)
        # 6. actuators write their DataTargets; associators adjust weights
        # every DataTarget is rewritten each step: with no actuator left its sum is 0
        self._dt_vals.fill(0.0)
        if p.act_s.size:
            np.add.at(self._dt_vals, p.act_dt, s_in[p.act_s])
        if p.assoc:
            self._run_associators(p.assoc, s_in)
        self.step_count += 1

    def _analyse_params(self, ng: int) -> None:
        """Find the common parameter case, which has a much cheaper gate function."""
        facts = self._g_fact[:ng]
        self._fast_threshold = bool(
            ng
            and np.all(facts == _FACT_THRESHOLD)
            and np.all(self._g_theta[:ng] == 0.0)
            and np.all(self._g_min[:ng] <= 0.0)
        )
        mx = self._g_max[:ng]
        self._uniform_max = float(mx[0]) if ng and np.all(mx == mx[0]) else None
        self._gain_table = None
        self._gain = None
        self._gain_noact = False
        self._act_key = None
        self._params_dirty = False

    def _current_gain(self, p: _Plan, ng: int, table: np.ndarray | None) -> np.ndarray | None:
        """act · amp per gate, recomputed only when an activator or an amp changed."""
        if table is None:
            if not self._gain_noact:
                amp = self._g_amp[:ng]
                self._gain = None if bool(np.all(amp == 1.0)) else amp.copy()
                self._gain_noact = True
                self._gain_table = None
            return self._gain
        if self._gain_table != self._act_rev:
            self._gain = self._g_amp[:ng] * table.reshape(-1)[p.g_actidx]
            self._gain_table = self._act_rev
            self._gain_noact = False
        return self._gain

    def _gate_function(
        self, p: _Plan, ng: int, x: np.ndarray | None, table: np.ndarray | None
    ) -> None:
        if self._params_dirty:
            self._analyse_params(ng)
        g_out = self._g_out[:ng]
        top = self._uniform_max if self._uniform_max is not None else self._g_max[:ng]
        if x is None:
            assert p.repeat_counts is not None
            s_in = self._s_in[: p.n_slots]
            if self._fast_threshold and self._uniform_max is not None:
                # every gate of a node has the same α: clip once per slot, then spread
                y = np.maximum(s_in, 0.0)
                np.minimum(y, top, out=y)
                rep = np.repeat(y, p.repeat_counts)
                gain = self._current_gain(p, ng, table)
                if gain is None:
                    g_out[:] = rep
                else:
                    np.multiply(rep, gain, out=g_out)
                return
            x = np.repeat(s_in, p.repeat_counts)
        if self._fast_threshold:
            # threshold-identity with θ = 0 is max(x, 0); with minimum <= 0 the floor is moot
            if ng > 20000:
                np.clip(x, 0.0, top, out=g_out)
            else:  # np.clip's Python wrapper costs more than two ufunc calls on small nets
                np.maximum(x, 0.0, out=g_out)
                np.minimum(g_out, top, out=g_out)
        else:
            alpha = self._g_alpha[:ng]
            theta = self._g_theta[:ng]
            for code, idx in p.fact_groups:
                if idx is None:
                    _apply_fact(code, x, theta, alpha, self._g_mask[:ng])
                else:
                    a = np.empty(idx.size)
                    _apply_fact(code, x[idx], theta[idx], a, np.empty(idx.size, bool))
                    alpha[idx] = a
            np.maximum(alpha, self._g_min[:ng], out=alpha)
            np.minimum(alpha, top, out=g_out)
        gain = self._current_gain(p, ng, table)
        if gain is not None:
            np.multiply(g_out, gain, out=g_out)

    def _run_natives(self, natives: list[int], s_in: np.ndarray) -> None:
        for i in natives:
            if not self._n_alive[i]:
                continue
            t = self.types[self._n_type[i]]
            g0, s0 = int(self._n_g0[i]), int(self._n_s0[i])
            self._g_in[g0 : g0 + len(t.gates)] = 0.0
            if not t.always_run and not np.any(s_in[s0 : s0 + len(t.slots)]):
                continue
            assert t.function is not None
            try:
                t.function(NodeView(self, i), self)
            except Exception as exc:  # a broken module must not stop the net
                self._g_in[g0 : g0 + len(t.gates)] = 0.0
                msg = f"step {self.step_count}: node {self._n_uid[i]} ({t.name}): {exc!r}"
                self.native_errors.append(msg)
                del self.native_errors[:-100]

    def _run_associators(self, assoc: list[int], s_in: np.ndarray) -> None:
        live = np.nonzero(self._l_alive[: self._nl])[0]
        if not live.size:
            return
        src_g = self._l_src[live]
        dst_node = self._s_node[self._l_dst[live]]
        src_node = self._g_node[src_g]
        ns_src, ns_dst = self._n_ns[src_node], self._n_ns[dst_node]
        gen_out = self._node_gen_out(dst_node)
        for i in assoc:
            a = float(s_in[int(self._n_s0[i])])
            if a <= 0.0:
                continue
            ns = self._n_ns[i]
            m = (ns_src == ns) & (ns_dst == ns)
            if not np.any(m):
                continue
            ids = live[m]
            pars = self._n_params[i]
            co = np.maximum(self._g_out[src_g[m]], 0.0) * np.maximum(gen_out[m], 0.0)
            w = self._l_w[ids]
            grown = np.minimum(w + pars["rate"] * a * co, pars["max_weight"])
            new = np.where(co > 0.0, np.maximum(w, grown), w)
            self._write_weights(ids, new)

    def _node_gen_out(self, nodes: np.ndarray) -> np.ndarray:
        """Activation of each node: the output of its gen gate (0 if it has none)."""
        # Map each node to its gen gate by gate type: it need not be the node's first gate
        # (native types order their gates freely).
        ng = self._ng
        is_gen = self._g_type[:ng] == self._gt_code["gen"]
        gen_gate = np.full(self._n_counter, -1, np.int64)
        gen_gate[self._g_node[:ng][is_gen]] = np.nonzero(is_gen)[0]
        gi = gen_gate[nodes]
        out = np.zeros(len(nodes))
        ok = gi >= 0
        out[ok] = self._g_out[gi[ok]]
        return out

    # ------------------------------------------------------------------ state
    def snapshot(self) -> dict[str, Any]:
        """The complete dynamic state (activations, node states, weights, rng, step)."""
        with self.lock:
            return {
                "step": self.step_count,
                "g_in": self._g_in[: self._ng].copy(),
                "g_out": self._g_out[: self._ng].copy(),
                "s_in": self._s_in[: self._nsl].copy(),
                # weights are dynamic state only where associators or native modules run
                "l_w": self._l_w[: self._nl].copy() if self._weights_may_change() else None,
                "act_value": self._act_value.copy(),
                "ds": {k: float(self._ds_vals[v]) for k, v in self._ds_keys.items()},
                "dt": {k: float(self._dt_vals[v]) for k, v in self._dt_keys.items()},
                "states": copy.deepcopy(self._n_state),
                "rng": copy.deepcopy(self.rng.bit_generator.state),
                "kernels": {
                    name: t.kernel.snapshot(self)
                    for name, t in self.types.items()
                    if t.kind == "kernel" and hasattr(t.kernel, "snapshot")
                },
            }

    def _weights_may_change(self) -> bool:
        if self._plan_dirty or self._plan is None:
            self._build_plan()
        return bool(self._plan.assoc or self._plan.natives or self._plan.kernels)

    def restore(self, snap: Mapping[str, Any]) -> None:
        """Restore a snapshot. Entities created since keep zero state; deleted ones stay deleted."""
        with self.lock:
            backup = self.snapshot()
            io_keys = (dict(self._ds_keys), dict(self._dt_keys))
            try:
                self.step_count = int(snap["step"])
                for attr, key, n in (
                    ("_g_in", "g_in", self._ng),
                    ("_g_out", "g_out", self._ng),
                    ("_s_in", "s_in", self._nsl),
                ):
                    arr = getattr(self, attr)
                    src = snap[key]
                    k = min(len(src), n)
                    arr[:n] = 0.0
                    arr[:k] = src[:k]
                dead_g = self._g_amp[: self._ng] == 0.0
                self._g_out[: self._ng][dead_g] = 0.0
                w = snap["l_w"]
                if w is not None:
                    k = min(len(w), self._nl)
                    ids = np.nonzero(self._l_alive[:k])[0]
                    self._write_weights(ids, np.asarray(w)[ids])
                self._act_key = None  # the activator table no longer matches its cache key
                self._act_rev += 1
                a = snap["act_value"]
                r, c = (
                    min(a.shape[0], self._act_value.shape[0]),
                    min(a.shape[1], self._act_value.shape[1]),
                )
                self._act_value[:r, :c] = a[:r, :c]
                self._ds_vals[:] = 0.0
                for key, v in snap["ds"].items():
                    k_io = self._ds_index(*key)
                    self._ds_vals[k_io] = v
                self._dt_vals[:] = 0.0
                for key, v in snap["dt"].items():
                    k_io = self._dt_index(*key)
                    self._dt_vals[k_io] = v
                states = snap["states"]
                for i in range(len(self._n_state)):
                    self._n_state[i] = copy.deepcopy(states[i]) if i < len(states) else {}
                self.rng.bit_generator.state = copy.deepcopy(snap["rng"])
                for name, ks in snap.get("kernels", {}).items():
                    t = self.types.get(name)
                    if t is not None and hasattr(t.kernel, "restore"):
                        t.kernel.restore(self, ks)
            except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
                # undo whatever part of the bad snapshot was already applied
                self._ds_keys, self._dt_keys = io_keys
                self.restore(backup)
                raise NodenetError(f"not a snapshot of this net: {exc!r}") from None

    def reset(self) -> None:
        """Zero every activation and node state and restart the step counter (weights kept)."""
        with self.lock:
            self._g_in[:] = 0.0
            self._g_out[:] = 0.0
            self._s_in[:] = 0.0
            self._dt_vals[:] = 0.0
            self._act_value[:] = self._act_fixed
            self._act_key = None
            self._act_rev += 1
            self._n_state = [{} for _ in self._n_state]
            self.rng = np.random.default_rng(self.seed)
            for t in self.types.values():
                if t.kind == "kernel" and hasattr(t.kernel, "reset"):
                    t.kernel.reset(self)
            self.step_count = 0

    def set_gate_output(self, uid: str, gate: str, value: float) -> None:
        """Set a gate's current output directly (it is recomputed by the next step)."""
        with self.lock:
            g = self._gate_index(self._node(uid), gate)
            self._g_out[g] = _finite(value, f"gate {uid}.{gate}")


def _apply_fact(
    code: int, x: np.ndarray, theta: np.ndarray, out: np.ndarray, mask: np.ndarray
) -> None:
    """Vectorised f_act(in, θ) into ``out`` (definitions in types.f_act_scalar)."""
    if code == 0:  # threshold
        np.greater_equal(x, theta, out=mask)
        np.multiply(x, mask, out=out)
    elif code == 1:  # sigmoid, as 0.5·(1 + tanh(z/2)) so large |z| cannot overflow
        np.subtract(x, theta, out=out)
        out *= 0.5
        np.tanh(out, out=out)
        out += 1.0
        out *= 0.5
    elif code == 2:
        np.subtract(x, theta, out=out)
        np.tanh(out, out=out)
    elif code == 3:
        np.subtract(x, theta, out=out)
        np.maximum(out, 0.0, out=out)
    elif code == 4:
        np.abs(x, out=out)
        np.greater_equal(out, theta, out=mask)
        out *= mask
    elif code == 5:
        np.greater_equal(x, theta, out=mask)
        out[:] = mask
    else:
        out[:] = x
