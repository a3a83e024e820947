"""The plan: index arrays compiled from the structure tables, one builder per node kind.

Like Nengo's ``Builder.register``, every node kind (``NodeType.kind``) has a builder that turns
the rows of its nodes into the index arrays the stepper uses (which gates copy which slot, which
sensor reads which DataSource, which kernel gets which nodes, ...). A plan is rebuilt only when
``Tables.plan_rev`` moved on, never during a run of steps that do not change the structure.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .tables import Tables
from .types import NodeType


@dataclass
class Plan:
    """Index arrays derived from the structure (docs/semantics.md, "One step, in order")."""

    rev: int
    n_gates: int
    n_slots: int
    copy_g: np.ndarray
    copy_s: np.ndarray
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
    natives: list[int]
    kernels: list[tuple[Any, np.ndarray]]
    assoc: list[int]

    @property
    def weights_may_change(self) -> bool:
        """Associators, native modules and kernels may change link weights during a step."""
        return bool(self.assoc or self.natives or self.kernels)


@dataclass
class _Parts:
    """What the kind builders collect, before it becomes a :class:`Plan`."""

    copy_g: list[np.ndarray] = field(default_factory=list)
    copy_s: list[np.ndarray] = field(default_factory=list)
    sens_g: list[int] = field(default_factory=list)
    sens_ds: list[int] = field(default_factory=list)
    actfb_g: list[int] = field(default_factory=list)
    actfb_ds: list[int] = field(default_factory=list)
    act_s: list[int] = field(default_factory=list)
    act_dt: list[int] = field(default_factory=list)
    activ_s: list[int] = field(default_factory=list)
    activ_flat: list[int] = field(default_factory=list)
    natives: list[int] = field(default_factory=list)
    kernels: list[tuple[Any, np.ndarray]] = field(default_factory=list)
    assoc: list[int] = field(default_factory=list)


KindBuilder = Callable[[Tables, NodeType, list[int], _Parts], None]
BUILDERS: dict[str, KindBuilder] = {}


def builds(kind: str) -> Callable[[KindBuilder], KindBuilder]:
    """Register the plan builder of one node kind."""

    def wrap(fn: KindBuilder) -> KindBuilder:
        BUILDERS[kind] = fn
        return fn

    return wrap


@builds("copy")
def _copy(tables: Tables, t: NodeType, rows: list[int], parts: _Parts) -> None:
    idx = np.asarray(rows, np.int64)
    g0, s0 = tables.nodes.g0[idx], tables.nodes.s0[idx]
    for k, g in enumerate(t.gates):
        parts.copy_g.append(g0 + k)
        parts.copy_s.append(s0 + t.slots.index(t.gate_source[g]))


@builds("sensor")
def _sensor(tables: Tables, t: NodeType, rows: list[int], parts: _Parts) -> None:
    nodes = tables.nodes
    for i in rows:
        name = nodes.params[i]["datasource"]
        owner = tables.io_owner(int(nodes.ns[i]))
        parts.sens_g.append(int(nodes.g0[i]))
        parts.sens_ds.append(tables.io.ds_index(owner, name) if name else -1)


@builds("actuator")
def _actuator(tables: Tables, t: NodeType, rows: list[int], parts: _Parts) -> None:
    nodes, io = tables.nodes, tables.io
    for i in rows:
        owner = tables.io_owner(int(nodes.ns[i]))
        dt = nodes.params[i]["datatarget"]
        fb = nodes.params[i]["datasource"] or dt
        parts.actfb_g.append(int(nodes.g0[i]))
        parts.actfb_ds.append(io.ds_index(owner, fb) if fb else -1)
        parts.act_s.append(int(nodes.s0[i]))
        parts.act_dt.append(io.dt_index(owner, dt) if dt else -1)


@builds("activator")
def _activator(tables: Tables, t: NodeType, rows: list[int], parts: _Parts) -> None:
    nodes = tables.nodes
    cols = tables.act.fixed.shape[1]
    for i in rows:
        code = tables.gate_types.code[nodes.params[i]["gate_type"]]
        parts.activ_s.append(int(nodes.s0[i]))
        parts.activ_flat.append(int(nodes.ns[i]) * cols + code)


@builds("associator")
def _associator(tables: Tables, t: NodeType, rows: list[int], parts: _Parts) -> None:
    parts.assoc.extend(rows)


@builds("native")
def _native(tables: Tables, t: NodeType, rows: list[int], parts: _Parts) -> None:
    parts.natives.extend(rows)


@builds("kernel")
def _kernel(tables: Tables, t: NodeType, rows: list[int], parts: _Parts) -> None:
    parts.kernels.append((t.kernel, np.asarray(rows, np.int64)))


def _arr(x: list[int]) -> np.ndarray:
    return np.asarray(x, np.int64)


def build_plan(tables: Tables) -> Plan:
    """Compile the plan of the current structure (node types in order of first appearance)."""
    nodes, gates, io, act = tables.nodes, tables.gates, tables.io, tables.act
    n_gates, n_slots = gates.n, tables.slots.n
    by_type: dict[str, list[int]] = {}
    for i in nodes.live().tolist():
        by_type.setdefault(nodes.type[i], []).append(i)
    parts = _Parts()
    for tname, rows in by_type.items():
        t = tables.types[tname]
        BUILDERS[t.kind](tables, t, rows, parts)

    copy_g = np.concatenate(parts.copy_g).astype(np.int64) if parts.copy_g else _arr([])
    copy_s = np.concatenate(parts.copy_s).astype(np.int64) if parts.copy_s else _arr([])
    order = np.argsort(copy_g, kind="stable")
    copy_g, copy_s = copy_g[order], copy_s[order]

    # A sensor without a DataSource reads a constant 0 (slot -1 maps to a zero entry); an
    # actuator without a DataTarget writes into an entry nobody reads.
    zero_ds = io.ds_index(0, "")
    io.ds_vals[zero_ds] = 0.0
    drop_dt = io.dt_index(0, "")
    activ_s = _arr(parts.activ_s)
    cols = act.fixed.shape[1]
    g_ns = nodes.ns[gates.node[:n_gates]].astype(np.int64)
    use_activators = bool(activ_s.size) or bool(np.any(act.fixed != 1.0))
    if not use_activators:  # the step skips the table; keep activator() truthful
        np.copyto(act.value, act.fixed)
    return Plan(
        rev=tables.plan_rev,
        n_gates=n_gates,
        n_slots=n_slots,
        copy_g=copy_g,
        copy_s=copy_s,
        sens_g=_arr(parts.sens_g),
        sens_ds=_arr([zero_ds if k < 0 else k for k in parts.sens_ds]),
        actfb_g=_arr(parts.actfb_g),
        actfb_ds=_arr([zero_ds if k < 0 else k for k in parts.actfb_ds]),
        act_s=_arr(parts.act_s),
        act_dt=_arr([drop_dt if k < 0 else k for k in parts.act_dt]),
        activ_s=activ_s,
        activ_flat=_arr(parts.activ_flat),
        g_actidx=g_ns * cols + gates.type[:n_gates],
        use_activators=use_activators,
        natives=parts.natives,
        kernels=parts.kernels,
        assoc=parts.assoc,
    )
