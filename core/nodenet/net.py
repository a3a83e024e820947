"""The node net: the public description of a net over the engine's four parts (docs/engine.md).

:class:`Nodenet` checks every argument and describes the net (node spaces, nodes, gates, links,
activators, world I/O); the data lives in the structure tables (``tables.py``, ``links.py``),
the plan is compiled from them by kind (``plan.py``), the stepper runs it (``stepper.py``) and
the dynamic state is a typed :class:`~core.nodenet.state.NetState` (``state.py``).
"""

from __future__ import annotations

import copy
import threading
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks
from .batch import BatchStepper
from .errors import BulkError, NodenetError
from .net_links import LinkInfo, LinkMethods
from .net_values import ValueMethods
from .registry import SHIPPED, NodeTypeRegistry
from .state import NetState, apply, capture
from .stepper import Stepper
from .tables import ROOT, Tables, check_dtype
from .types import NodeType
from .view import KernelView, NodeView

__all__ = ["ROOT", "LinkInfo", "NodeInfo", "Nodenet", "NodespaceInfo", "NodeView", "NetState"]


@dataclass(frozen=True)
class NodeInfo:
    """A read-only description of one node.

    ``params`` are the node's parameter values, the same name as ``create_node(params=...)``
    and ``set_params`` (the saved file calls them ``"parameters"``)."""

    uid: str
    type: str
    name: str
    nodespace: str
    position: tuple[float, float]
    params: dict[str, Any]

    @property
    def parameters(self) -> dict[str, Any]:
        """Deprecated: the old name of :attr:`params`."""
        warnings.warn(
            "NodeInfo.parameters is deprecated; use NodeInfo.params", DeprecationWarning, 2
        )
        return self.params


@dataclass(frozen=True)
class NodespaceInfo:
    """A read-only description of one node space."""

    uid: str
    name: str
    parent: str | None
    position: tuple[float, float]


class Nodenet(ValueMethods, LinkMethods):
    """A MicroPsi node net: net entities with slots and gates, links, node spaces, activators.

    All state lives in numpy arrays indexed by gate, slot, link and node; a step is one sparse
    matrix-vector product plus vectorised node functions (docs/semantics.md). Public methods
    validate every argument before changing anything and raise :class:`NodenetError`. A net
    starts with every node type of ``registry`` (default: every type the project ships).
    ``dtype`` is the number type of its activations (``float64`` or ``float32``).
    """

    def __init__(
        self,
        seed: int = 0,
        name: str = "net",
        registry: NodeTypeRegistry | None = None,
        dtype: str = "float64",
    ) -> None:
        self.lock = threading.RLock()
        self.name = name
        self.seed = int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.step_count = 0
        self.native_errors: list[str] = []
        self.types: dict[str, NodeType] = {}
        self._t = Tables(self.types, check_dtype(dtype))
        self._stepper = Stepper(self._t)
        for t in (registry or SHIPPED).types().values():
            self._add_type(t)

    @property
    def dtype(self) -> str:
        """The number type of activations: ``float64`` (default) or ``float32`` (docs/semantics.md
        "Number type"); parameters, weights and DataSources are float64 in both."""
        return self._t.dtype.name

    @property
    def version(self) -> int:
        """Bumped on every structural change (and on edits of names, positions, weights)."""
        return self._t.version

    @version.setter
    def version(self, value: int) -> None:
        self._t.version = int(value)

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
                if any(t == ntype.name for t in self._t.live_types()):
                    raise NodenetError(
                        f"node type {ntype.name!r}: slots/gates changed while nodes of it exist"
                    )
            self._add_type(ntype)

    def _add_type(self, ntype: NodeType) -> None:
        kernel = ntype.kernel
        if ntype.kind == "kernel" and hasattr(kernel, "bind"):
            kernel.bind(KernelView(self._t, ntype.name))
        for g in (*ntype.gates, *ntype.slots):
            self._t.gate_type_code(g, create=True)
        self.types[ntype.name] = ntype
        self._t.plan_rev += 1

    @property
    def gate_types(self) -> tuple[str, ...]:
        """All gate-type names known to this net (the nine standard ones first)."""
        return tuple(self._t.gate_types.names)

    # ------------------------------------------------------------------ node spaces
    @property
    def root(self) -> str:
        """The uid of the root node space (``"root"``)."""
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
            t = self._t
            p = t.space(parent)
            pos = checks.position(position)
            checks.name(name, "node space name")
            if uid is not None:
                t.check_new_uid(uid)
            else:
                uid = t.fresh_uid("s")
            t.add_space(p, name, pos, uid, bool(own_io))
            return uid

    def delete_nodespace(self, uid: str) -> None:
        """Delete a node space with every node and node space inside it, and their links."""
        with self.lock:
            t = self._t
            i = t.space(uid)
            if i == 0:
                raise NodenetError("the root node space cannot be deleted")
            doomed = t.subtree(i)
            inside = set(doomed)
            nodes = t.nodes
            self.delete_nodes([nodes.uid[k] for k in nodes.live() if int(nodes.ns[k]) in inside])
            t.kill_spaces(doomed)

    def nodespaces(self, parent: str | None = None) -> list[str]:
        """All node-space uids (including root), or the direct children of ``parent``."""
        with self.lock:
            sp_ = self._t.spaces
            if parent is None:
                return [u for k, u in enumerate(sp_.uid) if sp_.alive[k]]
            p = self._t.space(parent)
            return [u for k, u in enumerate(sp_.uid) if sp_.alive[k] and sp_.parent[k] == p]

    def nodespace(self, uid: str) -> NodespaceInfo:
        """A read-only description of one node space."""
        with self.lock:
            sp_ = self._t.spaces
            i = self._t.space(uid)
            p = sp_.parent[i]
            return NodespaceInfo(
                uid=uid,
                name=sp_.name[i],
                parent=sp_.uid[p] if p >= 0 else None,
                position=sp_.pos[i],
            )

    def nodespace_path(self, uid: str) -> list[str]:
        """Uids from root down to ``uid`` (for breadcrumbs)."""
        with self.lock:
            sp_ = self._t.spaces
            i = self._t.space(uid)
            path = []
            while i != -1:
                path.append(sp_.uid[i])
                i = sp_.parent[i]
            return path[::-1]

    def rename_nodespace(self, uid: str, name: str) -> None:
        """Rename a node space."""
        with self.lock:
            i = self._t.space(uid)
            self._t.spaces.name[i] = checks.text(name, "node space name")
            self._t.version += 1

    def move_nodespace(self, uid: str, position: Sequence[float]) -> None:
        """Move a node space's square in its parent's view."""
        with self.lock:
            i = self._t.space(uid)
            self._t.spaces.pos[i] = checks.position(position)
            self._t.version += 1

    def nodespace_owns_io(self, uid: str) -> bool:
        """Whether the node space has its own DataSources and DataTargets (eq. 8)."""
        with self.lock:
            return self._t.spaces.io[self._t.space(uid)]

    def has_nodespace(self, uid: str) -> bool:
        """Whether the net has a node space with this uid."""
        return uid in self._t.spaces.index

    # ------------------------------------------------------------------ nodes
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
            t = self._t
            nt = t.ntype(type)
            ns = t.space(nodespace)
            pos = checks.position(position)
            pars = nt.check_params(params, t.gate_types.code)
            checks.name(name, "node name")
            if uid is not None:
                t.check_new_uid(uid)
            return t.add_nodes(nt, ns, [name], [pos], [pars], [uid])[0]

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
            t = self._t
            nt = t.ntype(type)
            ns = t.space(nodespace)
            count = checks.count(count, "count")
            if names is not None and len(names) != count:
                raise NodenetError(f"{len(names)} names given for {count} nodes")
            if names is not None and not all(isinstance(x, str) for x in names):
                raise NodenetError("node names must be strings")
            if positions is None:
                pos = np.zeros((count, 2))
            else:
                pos = checks.floats(positions, "positions")
                if pos.shape != (count, 2):
                    raise NodenetError(f"positions must have shape ({count}, 2), got {pos.shape}")
                checks.bounded(pos, "positions")
            pars = nt.check_params(None, t.gate_types.code)
            return t.add_nodes(
                nt,
                ns,
                list(names) if names is not None else [None] * count,
                pos,
                [dict(pars) for _ in range(count)] if pars else [{} for _ in range(count)],
                [None] * count,
            )

    def create_nodes_from(
        self,
        type: str,
        nodespace: str | None,
        names: Sequence[str | None],
        positions: Sequence[Sequence[float]],
        params: Sequence[Mapping[str, Any] | None],
        uids: Sequence[str | None],
    ) -> list[str]:
        """Create nodes of one type, each with its own name, position, parameters and uid
        (the bulk path of the loaders). Each is checked as :meth:`create_node` checks one,
        with the same errors (a ``BulkError`` whose ``index`` is the bad entry); none is
        created if one is bad."""
        with self.lock:
            t = self._t
            nt = t.ntype(type)
            ns = t.space(nodespace)
            count = len(names)
            if not (len(positions) == len(params) == len(uids) == count):
                raise NodenetError("names, positions, params and uids must have the same length")
            codes = t.gate_types.code
            seen: set[str] = set()
            pos, pars = [], []
            empty: dict[str, Any] | None = None
            for k in range(count):
                try:
                    pos.append(checks.position(positions[k]))
                    p = params[k]
                    if not p:  # the defaults, checked once
                        if empty is None:
                            empty = nt.check_params(None, codes)
                        pars.append(dict(empty))
                    else:
                        pars.append(nt.check_params(p, codes))
                    checks.name(names[k], "node name")
                    u = uids[k]
                    if u is not None:
                        t.check_new_uid(u)
                        if u in seen:
                            raise NodenetError(f"uid {u!r} is already in use")
                        seen.add(u)
                except NodenetError as exc:
                    raise BulkError(str(exc), k, "node") from None
            return t.add_nodes(nt, ns, list(names), pos, pars, list(uids))

    def delete_node(self, uid: str) -> None:
        """Delete a node and all its links."""
        self.delete_nodes([uid])

    def delete_nodes(self, uids: Iterable[str]) -> None:
        """Delete several nodes with their links (all or none)."""
        with self.lock:
            self._t.delete_nodes(list(dict.fromkeys(self._t.node(u) for u in uids)))

    def rename_node(self, uid: str, name: str) -> None:
        """Rename a node."""
        with self.lock:
            i = self._t.node(uid)
            self._t.nodes.name[i] = checks.text(name, "node name")
            self._t.version += 1

    def move_node(self, uid: str, position: Sequence[float]) -> None:
        """Move a node to ``position`` in its node space's view."""
        with self.lock:
            i = self._t.node(uid)
            self._t.nodes.pos[i] = checks.position(position)
            self._t.version += 1

    def move_nodes(self, uids: Sequence[str], positions: Any) -> None:
        """Move several nodes at once (``positions``: one (x, y) per uid)."""
        with self.lock:
            idx = [self._t.node(u) for u in uids]
            pos = checks.floats(positions, "positions")
            if pos.shape != (len(idx), 2):
                raise NodenetError(f"positions must be {len(idx)} (x, y) pairs, got {pos.shape}")
            checks.bounded(pos, "positions")
            self._t.nodes.pos[idx] = pos
            self._t.version += 1

    def move_node_to(self, uid: str, nodespace: str) -> None:
        """Put a node into another node space (its links stay)."""
        with self.lock:
            i = self._t.node(uid)
            self._t.nodes.ns[i] = self._t.space(nodespace)
            self._t.structure_changed()

    def set_params(self, uid: str, params: Mapping[str, Any]) -> None:
        """Change some parameters of a node (validated against its type)."""
        with self.lock:
            t = self._t
            i = t.node(uid)
            nt = t.types[t.nodes.type[i]]
            full = nt.check_params(params, t.gate_types.code)
            merged = dict(t.nodes.params[i])
            merged.update({k: full[k] for k in params})
            t.nodes.params[i] = merged
            t.structure_changed()

    def set_state(self, uid: str, state: Mapping[str, Any]) -> None:
        """Replace a node's state: JSON values only (what can be saved and read back equal)."""
        with self.lock:
            i = self._t.node(uid)
            checked = checks.state(state, f"state of node {uid}")
            self._t.nodes.state[i] = copy.deepcopy(checked)

    def nodes(self, nodespace: str | None = None, type: str | None = None) -> list[str]:
        """Uids of all live nodes, optionally of one node space and/or type."""
        with self.lock:
            t = self._t
            nodes = t.nodes
            alive = nodes.live()
            if nodespace is not None:
                alive = alive[nodes.ns[alive] == t.space(nodespace)]
            if type is not None:
                t.ntype(type)
                return [nodes.uid[i] for i in alive if nodes.type[i] == type]
            return [nodes.uid[i] for i in alive]

    def has_node(self, uid: str) -> bool:
        """Whether the net has a live node with this uid."""
        return uid in self._t.nodes.index

    def node(self, uid: str) -> NodeInfo:
        """A read-only description of one node (``NodeInfo``: type, name, node space, position,
        params)."""
        with self.lock:
            t = self._t
            i = t.node(uid)
            nodes = t.nodes
            return NodeInfo(
                uid=uid,
                type=nodes.type[i],
                name=nodes.name[i],
                nodespace=t.spaces.uid[int(nodes.ns[i])],
                position=(float(nodes.pos[i, 0]), float(nodes.pos[i, 1])),
                params=copy.deepcopy(nodes.params[i]),
            )

    def node_state(self, uid: str) -> dict[str, Any]:
        """A copy of the node's free-form state (JSON values)."""
        with self.lock:
            return copy.deepcopy(self._t.nodes.state[self._t.node(uid)])

    def node_type(self, uid: str) -> NodeType:
        """The node's type."""
        with self.lock:
            return self.types[self._t.nodes.type[self._t.node(uid)]]

    def uid_counters(self) -> tuple[int, int]:
        """How far fresh uids have counted (nodes n1, n2, ...; node spaces s1, s2, ...). A
        net saved with its state keeps them, so a loaded net names the nodes it creates as
        the original would have, even after deletions left gaps."""
        with self.lock:
            return int(self._t.nodes.uid_counter), int(self._t.spaces.counter)

    def set_uid_counters(self, nodes: int, spaces: int) -> None:
        """Set the counters the next generated node and node space uids come from (loaders use it)."""
        with self.lock:
            for v in (nodes, spaces):
                if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                    raise NodenetError(f"uid counters must be whole numbers >= 0, got {v!r}")
            self._t.nodes.uid_counter, self._t.spaces.counter = nodes, spaces

    def find_nodes(self, name: str, nodespace: str | None = None) -> list[str]:
        """Uids of the live nodes called ``name``."""
        with self.lock:
            nodes = self._t.nodes
            return [u for u in self.nodes(nodespace) if nodes.name[nodes.index[u]] == name]

    @property
    def node_count(self) -> int:
        """The number of live nodes."""
        return len(self._t.nodes.index)

    # ------------------------------------------------------------------ stepping and state
    def step(self, n: int = 1) -> None:
        """Advance the net by ``n`` steps (docs/semantics.md gives the exact order)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise NodenetError(f"number of steps must be a non-negative integer, got {n!r}")
        with self.lock:
            self._stepper.steps(self, int(n))

    @classmethod
    def batch(cls, nets: Sequence[Nodenet]) -> BatchStepper:
        """A stepper that steps ``nets`` together with the results of stepping each alone
        (``core.nodenet.batch.BatchStepper``; docs/engine.md "Many nets at once")."""
        return BatchStepper(nets)

    def snapshot(self) -> NetState:
        """The complete dynamic state (activations, node states, weights, rng, step)."""
        with self.lock:
            plan = self._stepper.current_plan()
            return capture(self._t, self.step_count, self.rng, plan.weights_may_change)

    def restore(self, snap: Mapping[str, Any]) -> None:
        """Restore a snapshot. Entities created since keep zero state; deleted ones stay deleted."""
        with self.lock:
            state = NetState.from_mapping(snap)
            backup = self.snapshot()
            io = self._t.io
            io_keys = (dict(io.ds_keys), dict(io.dt_keys))
            try:
                self.step_count = state.step
                self._stepper.forget_activators()
                apply(self._t, state, self.rng)
            except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
                # undo whatever part of the bad snapshot was already applied
                io.ds_keys, io.dt_keys = io_keys
                self.restore(backup)
                raise NodenetError(f"not a snapshot of this net: {exc!r}") from None

    def kernel_states(self) -> dict[str, dict[str, dict[str, Any]]]:
        """Per kernel type, the saved form of each node's kernel state (``kernel.save_nodes``;
        nodes at rest are left out). With the gate outputs, slot inputs, DataSources, node
        states and the generator this is what a net file's ``state`` carries."""
        with self.lock:
            out: dict[str, dict[str, dict[str, Any]]] = {}
            for name, nt in self.types.items():
                if nt.kind != "kernel" or not hasattr(nt.kernel, "save_nodes"):
                    continue
                uids = self.nodes(type=name)
                rows = np.array([self._t.node(u) for u in uids], np.int64)
                saved = nt.kernel.save_nodes(rows)
                per = {u: v for u, v in zip(uids, saved, strict=True) if v is not None}
                if per:
                    out[name] = per
            return out

    def set_kernel_states(self, states: Mapping[str, Mapping[str, Mapping[str, Any]]]) -> None:
        """Put saved kernel node states (:meth:`kernel_states`) back; every node and type is
        checked before any state changes."""
        with self.lock:
            t = self._t
            todo = []
            for name, per in states.items():
                nt = t.ntype(name)
                if nt.kind != "kernel" or not hasattr(nt.kernel, "load_nodes"):
                    raise NodenetError(f"node type {name!r} keeps no kernel state")
                rows = []
                for uid in per:
                    i = t.node(uid)
                    if t.nodes.type[i] != name:
                        raise NodenetError(f"node {uid} is a {t.nodes.type[i]}, not a {name} node")
                    rows.append(i)
                todo.append((nt.kernel, np.array(rows, np.int64), [dict(v) for v in per.values()]))
            for kernel, rows, values in todo:
                kernel.load_nodes(rows, values)

    def reset(self) -> None:
        """Zero every activation and node state and restart the step counter (weights kept)."""
        with self.lock:
            t = self._t
            t.gates.inp[:] = 0.0
            t.gates.out[:] = 0.0
            t.slots.inp[:] = 0.0
            t.io.dt_vals[:] = 0.0
            t.act.value[:] = t.act.fixed
            self._stepper.forget_activators()
            t.nodes.state = [{} for _ in t.nodes.state]
            self.rng = np.random.default_rng(self.seed)
            for nt in self.types.values():
                if nt.kind == "kernel" and hasattr(nt.kernel, "reset"):
                    nt.kernel.reset()
            self.step_count = 0
