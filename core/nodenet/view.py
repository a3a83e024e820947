"""What node functions see: a native module's node (:class:`NodeView`) and a vectorised kernel's
arrays (:class:`KernelView`). Neither exposes the tables themselves (docs/engine.md)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from .checks import finite

if TYPE_CHECKING:
    from .net import Nodenet
    from .tables import Tables


class NodeView:
    """What a native module's node function sees of its own node during a step."""

    __slots__ = ("net", "_t", "_i")

    def __init__(self, net: Nodenet, tables: Tables, index: int) -> None:
        self.net = net
        self._t = tables
        self._i = index

    @property
    def uid(self) -> str:
        """The node's uid."""
        return self._t.nodes.uid[self._i]

    @property
    def name(self) -> str:
        """The node's name."""
        return self._t.nodes.name[self._i]

    @property
    def params(self) -> dict[str, Any]:
        """The node's parameter values (read them, do not change them)."""
        return self._t.nodes.params[self._i]

    @property
    def state(self) -> dict[str, Any]:
        """Free-form per-node state (saved with the net; keep it JSON-serialisable)."""
        return self._t.nodes.state[self._i]

    @property
    def nodespace(self) -> str:
        """The uid of the node's node space."""
        return self._t.spaces.uid[int(self._t.nodes.ns[self._i])]

    def slot(self, name: str) -> float:
        """The slot's input in this step."""
        return float(self._t.slots.inp[self._t.slot_index(self._i, name)])

    def gate(self, name: str) -> float:
        """The gate's output from the previous step."""
        return float(self._t.gates.out[self._t.gate_index(self._i, name)])

    def set_gate(self, name: str, value: float) -> None:
        """Set the gate's input; θ, f_act, min/max, amp and the activator still apply."""
        v = finite(value, f"gate {name!r} of node {self.uid}", bounded=False)
        self._t.gates.inp[self._t.gate_index(self._i, name)] = v


class LinkArrays(NamedTuple):
    """The live links as arrays: id, source gate row, target slot row, weight."""

    ids: np.ndarray
    src: np.ndarray
    dst: np.ndarray
    w: np.ndarray


def _readonly(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


class KernelView:
    """The arrays a vectorised kernel (``NodeType(kind="kernel")``) may read, bound to one net.

    The engine binds one view to the kernel when its type is registered. The stepper calls
    ``compute(nodes, s_in, g_in, g_out)`` with the rows of the type's nodes and this step's
    arrays; a kernel writes only ``g_in`` (the gate inputs of its own nodes). What it reads of
    the structure comes from here, as read-only arrays indexed by node, gate or slot row.
    ``version`` changes whenever the structure or a link weight changed, so a kernel may cache
    what it derives from the links until then.
    """

    __slots__ = ("type_name", "_t")

    def __init__(self, tables: Tables, type_name: str) -> None:
        self.type_name = type_name
        self._t = tables

    @property
    def version(self) -> int:
        """The net's structure version (changes with every structural edit)."""
        return self._t.version

    @property
    def nodes(self) -> np.ndarray:
        """Rows of the live nodes of this type, in creation order."""
        t = self._t.nodes
        live = t.live()
        name = self.type_name
        return np.array([i for i in live.tolist() if t.type[i] == name], np.int64)

    @property
    def node_rows(self) -> int:
        """Rows in use in the node table (an upper bound of every node row)."""
        return self._t.nodes.n

    @property
    def g_out(self) -> np.ndarray:
        """Gate outputs of the previous step (read-only)."""
        g = self._t.gates
        return _readonly(g.out[: g.n])

    def first_gate(self, rows: np.ndarray) -> np.ndarray:
        """The row of the first gate of each node at ``rows``."""
        return self._t.nodes.g0[rows].astype(np.int64)

    def first_slot(self, rows: np.ndarray) -> np.ndarray:
        """The row of the first slot of each node at ``rows``."""
        return self._t.nodes.s0[rows].astype(np.int64)

    def gate_node(self) -> np.ndarray:
        """The node row of every gate (read-only)."""
        g = self._t.gates
        return _readonly(g.node[: g.n])

    def slot_node(self) -> np.ndarray:
        """The node row of every slot (read-only)."""
        s = self._t.slots
        return _readonly(s.node[: s.n])

    def gate_type(self) -> np.ndarray:
        """The gate-type code of every gate (read-only; see ``gate_code``)."""
        g = self._t.gates
        return _readonly(g.type[: g.n])

    def slot_type(self) -> np.ndarray:
        """The gate-type code of every slot (read-only; see ``gate_code``)."""
        s = self._t.slots
        return _readonly(s.type[: s.n])

    def gate_code(self, name: str) -> int:
        """The code of a gate (or slot) type name, as stored in ``gate_type``/``slot_type``."""
        return self._t.gate_type_code(name)

    def links(self) -> LinkArrays:
        """Every live link (copies)."""
        lt = self._t.links
        live = lt.live_ids()
        return LinkArrays(live, lt.src[live].astype(np.int64), lt.dst[live], lt.w[live])

    def params(self, rows: np.ndarray) -> list[dict[str, Any]]:
        """Parameters of the nodes at ``rows`` (read them, do not change them)."""
        p = self._t.nodes.params
        return [p[i] for i in rows.tolist()]

    def row(self, uid: str) -> int:
        """The row of node ``uid``; raises NodenetError for an unknown uid."""
        return self._t.node(uid)

    def uids(self, rows: np.ndarray) -> list[str]:
        """The uids of the nodes at ``rows``."""
        u = self._t.nodes.uid
        return [u[i] for i in rows.tolist()]

    def type_of(self, row: int) -> str:
        """The type name of the node at ``row``."""
        return self._t.nodes.type[row]
