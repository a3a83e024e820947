"""The dynamic state of a net as one typed value: what a snapshot, step-back, a save and a Ray
transfer carry (docs/engine.md).

:class:`NetState` is everything a step changes; the structure (nodes, links, parameters) is not
part of it. It is a frozen dataclass of numpy arrays and plain data, so it pickles (Ray) and
copies cheaply, and it reads like the mapping snapshots used to be (``state["g_out"]``).
"""

from __future__ import annotations

import copy
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .errors import NodenetError
from .tables import Tables


@dataclass(frozen=True, eq=False)
class NetState(Mapping[str, Any]):
    """One net's dynamic state after ``step`` steps.

    Arrays are indexed by gate, slot and link row of the net they came from; ``ds``/``dt``
    by (owning node-space row, name). ``l_w`` is None when nothing in the net can change a
    weight during a step (no associators, native modules or kernels). ``kernels`` holds each
    kernel type's own state (``kernel.snapshot()``).
    """

    step: int
    g_in: np.ndarray
    g_out: np.ndarray
    s_in: np.ndarray
    l_w: np.ndarray | None
    act_value: np.ndarray
    ds: dict[tuple[int, str], float]
    dt: dict[tuple[int, str], float]
    states: list[dict[str, Any]]
    rng: dict[str, Any]
    kernels: dict[str, Any]

    # identity, not the Mapping's element-wise comparison (arrays have no single truth value)
    __eq__ = object.__eq__
    __hash__ = object.__hash__

    # the mapping view (snapshots were plain dicts; ``{**state, ...}`` still works)
    def __getitem__(self, key: str) -> Any:
        if key not in _FIELDS:
            raise KeyError(key)
        return getattr(self, key)

    def __iter__(self) -> Iterator[str]:
        return iter(_FIELDS)

    def __len__(self) -> int:
        return len(_FIELDS)

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any]) -> NetState:
        """A state from a mapping with the same keys (checked: names the first bad key)."""
        if isinstance(m, NetState):
            return m
        missing = [k for k in _FIELDS if k not in m and k != "kernels"]
        if missing:
            raise NodenetError(f"not a snapshot of this net: missing {', '.join(missing)}")

        def arr(key: str, ndim: int) -> np.ndarray:
            a = np.asarray(m[key], dtype=float)
            if a.ndim != ndim:
                raise NodenetError(
                    f"not a snapshot of this net: {key} must have {ndim} dimension(s), "
                    f"got shape {a.shape}"
                )
            return a

        try:
            return cls(
                step=int(m["step"]),
                g_in=arr("g_in", 1),
                g_out=arr("g_out", 1),
                s_in=arr("s_in", 1),
                l_w=None if m["l_w"] is None else arr("l_w", 1),
                act_value=arr("act_value", 2),
                ds=dict(m["ds"]),
                dt=dict(m["dt"]),
                states=list(m["states"]),
                rng=dict(m["rng"]),
                kernels=dict(m.get("kernels", {})),
            )
        except (TypeError, ValueError) as exc:
            raise NodenetError(f"not a snapshot of this net: {exc!r}") from None


_FIELDS: tuple[str, ...] = tuple(f.name for f in fields(NetState))


def capture(
    tables: Tables, step: int, rng: np.random.Generator, weights_may_change: bool
) -> NetState:
    """The state of ``tables`` now (copies: later steps do not change it)."""
    g, s, lt, io = tables.gates, tables.slots, tables.links, tables.io
    return NetState(
        step=step,
        g_in=g.inp[: g.n].copy(),
        g_out=g.out[: g.n].copy(),
        s_in=s.inp[: s.n].copy(),
        # weights are dynamic state only where associators, native modules or kernels run
        l_w=lt.w[: lt.n].copy() if weights_may_change else None,
        act_value=tables.act.value.copy(),
        ds={k: float(io.ds_vals[v]) for k, v in io.ds_keys.items()},
        dt={k: float(io.dt_vals[v]) for k, v in io.dt_keys.items()},
        states=copy.deepcopy(tables.nodes.state),
        rng=copy.deepcopy(rng.bit_generator.state),
        kernels={
            name: t.kernel.snapshot()
            for name, t in tables.types.items()
            if t.kind == "kernel" and hasattr(t.kernel, "snapshot")
        },
    )


def apply(tables: Tables, state: NetState, rng: np.random.Generator) -> None:
    """Write ``state`` into ``tables`` (rows created since get zeros; dead rows stay dead).

    Raises whatever a state of another net provokes; the caller restores its backup then.
    """
    g, s, lt, io = tables.gates, tables.slots, tables.links, tables.io
    for arr, src, n in (
        (g.inp, state.g_in, g.n),
        (g.out, state.g_out, g.n),
        (s.inp, state.s_in, s.n),
    ):
        k = min(len(src), n)
        arr[:n] = 0.0
        arr[:k] = src[:k]
    dead = g.amp[: g.n] == 0.0
    g.out[: g.n][dead] = 0.0
    if state.l_w is not None:
        k = min(len(state.l_w), lt.n)
        ids = np.nonzero(lt.alive[:k])[0]
        lt.write_weights(ids, np.asarray(state.l_w)[ids])
    a = state.act_value
    value = tables.act.value
    r, c = min(a.shape[0], value.shape[0]), min(a.shape[1], value.shape[1])
    value[:r, :c] = a[:r, :c]
    io.ds_vals[:] = 0.0
    for key, v in state.ds.items():
        k_io = io.ds_index(*key)
        io.ds_vals[k_io] = v
    io.dt_vals[:] = 0.0
    for key, v in state.dt.items():
        k_io = io.dt_index(*key)
        io.dt_vals[k_io] = v
    node_states = tables.nodes.state
    for i in range(len(node_states)):
        node_states[i] = copy.deepcopy(state.states[i]) if i < len(state.states) else {}
    rng.bit_generator.state = copy.deepcopy(state.rng)
    for name, ks in state.kernels.items():
        t = tables.types.get(name)
        if t is not None and hasattr(t.kernel, "restore"):
            t.kernel.restore(ks)
