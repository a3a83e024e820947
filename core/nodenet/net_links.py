"""The link part of :class:`~core.nodenet.Nodenet`'s public API (create, weigh, read links)."""

from __future__ import annotations

import threading
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..validation import describe
from . import checks
from .errors import BulkError, NodenetError
from .tables import Tables
from .types import RECIPROCAL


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


class LinkMethods:
    """Links from gates to slots (mixed into :class:`~core.nodenet.Nodenet`)."""

    lock: threading.RLock
    _t: Tables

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
            t = self._t
            n = len(sources)
            if not (len(gates) == len(targets) == len(slots) == n):
                raise NodenetError("sources, gates, targets and slots must have the same length")
            w, st = _weights_and_sts(n, weights, sts)
            ends = _rows_vectorised(t, sources, gates, targets, slots)
            if ends is None:  # something is wrong: find the first bad link, one by one
                _rows_one_by_one(t, sources, gates, targets, slots)
                raise AssertionError("unreachable: the vectorised check found a bad link")
            _no_duplicates(t, *ends, sources, gates, targets, slots)
            return list(t.add_links(*ends, w, st))

    def create_links_from_arrays(
        self,
        nodes: Sequence[str],
        sources: Any,
        targets: Any,
        gate: str | Sequence[str] = "gen",
        slot: str | Sequence[str] = "gen",
        weights: Sequence[float] | np.ndarray | None = None,
        sts: Sequence[Sequence[float]] | np.ndarray | None = None,
    ) -> np.ndarray:
        """Create many links from arrays (the bulk path): link ``k`` joins gate ``gate`` (or
        ``gate[k]``) of ``nodes[sources[k]]`` to slot ``slot`` (or ``slot[k]``) of
        ``nodes[targets[k]]``. Checked like :meth:`create_links`, with the same errors, and
        nothing is created if one link is bad; returns the new link ids as an array."""
        with self.lock:
            t = self._t
            index = _lookup(t.nodes.index, list(nodes))
            if index is None:
                for u in nodes:
                    t.node(u)  # raises for the first unknown node
            assert index is not None
            rows = []
            for name, arr in (("sources", sources), ("targets", targets)):
                a = np.asarray(arr)
                if a.ndim != 1 or (a.size and a.dtype.kind not in "iu"):
                    raise NodenetError(f"{name} must be a 1-d array of node indices")
                if a.size and (a.min() < 0 or a.max() >= len(index)):
                    bad = int(np.nonzero((a < 0) | (a >= len(index)))[0][0])
                    raise NodenetError(
                        f"{name}[{bad}] = {a[bad]} is not an index of nodes (0..{len(index) - 1})"
                    )
                rows.append(index[a.astype(np.int64)])
            n = len(rows[0])
            if len(rows[1]) != n:
                raise NodenetError("sources and targets must have the same length")
            names = []
            for label, v in (("gate", gate), ("slot", slot)):
                if isinstance(v, str):
                    names.append([v] * n)
                elif len(v) != n:
                    raise NodenetError(f"{len(v)} {label} names given for {n} links")
                else:
                    names.append(list(v))
            w, st = _weights_and_sts(n, weights, sts)
            uid = t.nodes.uid
            src = _LazyUids(uid, rows[0])
            dst = _LazyUids(uid, rows[1])
            ends = _ends_of_rows(t, rows[0], names[0], rows[1], names[1])
            if ends is None:
                _rows_one_by_one(t, src, names[0], dst, names[1])
                raise AssertionError("unreachable: the vectorised check found a bad link")
            _no_duplicates(t, *ends, src, names[0], dst, names[1])
            ids = t.add_links(*ends, w, st)
            return np.arange(ids.start, ids.stop, dtype=np.int64)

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

    def delete_link(self, lid: int) -> None:
        """Delete a link."""
        self.delete_links([lid])

    def delete_links(self, lids: Iterable[int]) -> None:
        """Delete several links (all or none)."""
        with self.lock:
            self._t.delete_links(sorted({self._t.link(x) for x in lids}))

    def set_link_weight(self, lid: int, weight: float) -> None:
        """Set a link's weight."""
        self.set_link_weights([lid], [weight])

    def set_link_weights(self, lids: Sequence[int], weights: Sequence[float] | np.ndarray) -> None:
        """Set the weights of several links at once (one weight per link id)."""
        with self.lock:
            ids = np.asarray([self._t.link(x) for x in lids], np.int64)
            w = checks.floats(weights, "link weights")
            if w.shape != ids.shape:
                raise NodenetError(f"{len(w)} weights given for {len(ids)} links")
            checks.bounded(w, "link weights")
            self._t.links.write_weights(ids, w)
            self._t.version += 1

    def get_link_weights(self, lids: Sequence[int]) -> np.ndarray:
        """The weights of the links ``lids``, as a numpy array."""
        with self.lock:
            ids = np.asarray([self._t.link(x) for x in lids], np.int64)
            return self._t.links.w[ids].copy()

    def set_link_st(self, lid: int, st: Sequence[float]) -> None:
        """Set a link's spatio-temporal annotation st = (x, y, z, t)."""
        with self.lock:
            i = self._t.link(lid)
            vals = checks.floats(st, "st")
            if vals.shape != (4,):
                raise NodenetError(f"st must be four numbers (x, y, z, t), got {describe(st)}")
            checks.bounded(vals, "st")
            self._t.links.st[i] = vals
            self._t.version += 1

    def link_info(self, lid: int) -> LinkInfo:
        """A read-only description of one link (``LinkInfo``)."""
        with self.lock:
            t = self._t
            i = t.link(lid)
            lt = t.links
            g, s = int(lt.src[i]), int(lt.dst[i])
            names = t.gate_types.names
            st = lt.st[i]
            return LinkInfo(
                id=i,
                source=t.nodes.uid[int(t.gates.node[g])],
                gate=names[int(t.gates.type[g])],
                target=t.nodes.uid[int(t.slots.node[s])],
                slot=names[int(t.slots.type[s])],
                weight=float(lt.w[i]),
                st=(float(st[0]), float(st[1]), float(st[2]), float(st[3])),
            )

    def find_link(self, source: str, gate: str, target: str, slot: str) -> int | None:
        """The id of the link ``source.gate -> target.slot``, or None."""
        with self.lock:
            t = self._t
            g = t.gate_index(t.node(source), gate)
            s = t.slot_index(t.node(target), slot)
            return t.links.key.get((g << 32) | s)

    def links(self, uid: str | None = None) -> list[int]:
        """Ids of all live links, or of those touching node ``uid``, in creation order."""
        with self.lock:
            if uid is None:
                return self._t.links.live_ids().tolist()
            return self._t.links_of([self._t.node(uid)]).tolist()

    def _links_at(self, uid: str, end: str, name: str | None) -> list[LinkInfo]:
        t = self._t
        i = t.node(uid)
        if end == "slot":
            if name is not None:
                t.slot_index(i, name)  # an unknown slot is an error, not "no links"
            rows, node_of = t.links.dst, t.slots.node
        else:
            if name is not None:
                t.gate_index(i, name)  # an unknown gate is an error, not "no links"
            rows, node_of = t.links.src, t.gates.node
        out = []
        for lid in t.links_of([i]).tolist():
            if int(node_of[rows[lid]]) == i:
                info = self.link_info(lid)
                if name is None or getattr(info, end) == name:
                    out.append(info)
        return out

    def incoming_links(self, uid: str, slot: str | None = None) -> list[LinkInfo]:
        """Links ending at node ``uid`` (optionally at one slot), with their st annotations."""
        with self.lock:
            return self._links_at(uid, "slot", slot)

    def outgoing_links(self, uid: str, gate: str | None = None) -> list[LinkInfo]:
        """Links leaving node ``uid`` (optionally from one gate)."""
        with self.lock:
            return self._links_at(uid, "gate", gate)

    def link_columns(self) -> dict[str, list[Any]]:
        """Every live link as columns in creation order (the bulk form of :meth:`link_info`):
        ``id``, ``source``, ``gate``, ``target``, ``slot``, ``weight``, ``st`` (4-tuples)."""
        with self.lock:
            t = self._t
            lt = t.links
            live = lt.live_ids()
            src, dst = lt.src[live], lt.dst[live]
            uid, names = np.array(t.nodes.uid, object), np.array(t.gate_types.names, object)
            return {
                "id": live.tolist(),
                "source": uid[t.gates.node[src]].tolist(),
                "gate": names[t.gates.type[src]].tolist(),
                "target": uid[t.slots.node[dst]].tolist(),
                "slot": names[t.slots.type[dst]].tolist(),
                "weight": lt.w[live].tolist(),
                "st": list(map(tuple, lt.st[live].tolist())),
            }

    @property
    def link_count(self) -> int:
        """The number of live links."""
        return self._t.links.live

    def weight_matrix(self) -> sp.csr_matrix:
        """The link weights as a sparse matrix, slots × gates (the matrix of eq. 3; a copy)."""
        with self.lock:
            t = self._t
            lt = t.links
            live = lt.live_ids()
            return sp.csr_matrix(
                (lt.w[live], (lt.dst[live], lt.src[live])), shape=(t.slots.n, t.gates.n)
            )


class _LazyUids:
    """The uids of node rows, looked up only where an error message needs one."""

    def __init__(self, uids: list[str], rows: np.ndarray) -> None:
        self.uids, self.rows = uids, rows

    def __len__(self) -> int:
        return len(self.rows)

    def __getitem__(self, k: int) -> str:
        return self.uids[int(self.rows[k])]


def _weights_and_sts(n: int, weights: Any, sts: Any) -> tuple[np.ndarray, np.ndarray]:
    """The checked weights (default 1) and st annotations (default 0) of ``n`` links."""
    w = np.ones(n) if weights is None else checks.floats(weights, "link weights")
    if w.shape != (n,):
        raise NodenetError(f"weights must have length {n}")
    checks.bounded(w, "link weights")
    st = np.zeros((n, 4)) if sts is None else checks.floats(sts, "st annotations")
    if st.shape != (n, 4):
        raise NodenetError(f"st annotations must be (x, y, z, t) quadruples, got {describe(sts)}")
    checks.bounded(st, "st annotations")
    return w, st


def _no_duplicates(
    t: Tables,
    src_g: np.ndarray,
    dst_s: np.ndarray,
    sources: Any,
    gates: Any,
    targets: Any,
    slots: Any,
) -> None:
    """At most one link per (gate, slot): names the first new link that repeats one."""
    n = len(src_g)
    keys = (src_g << 32) | dst_s
    bad = np.nonzero(t.links.keys_taken(keys))[0]
    first = int(bad[0]) if bad.size else n
    if n > 1:
        sk = np.sort(keys)
        if np.any(sk[1:] == sk[:-1]):  # a repeat: which link repeats an earlier one first
            order = np.argsort(keys, kind="stable")
            again = order[1:][keys[order][1:] == keys[order][:-1]]
            first = min(first, int(again.min()))
    if first < n:
        k = first
        raise BulkError(
            f"a link {sources[k]}.{gates[k]} -> {targets[k]}.{slots[k]} already exists",
            k,
            "duplicate",
        )


def _lookup(table: dict[Any, int], keys: Sequence[Any]) -> np.ndarray | None:
    """``table[k]`` for every key as an array, or None if a key is missing or unhashable."""
    try:
        found = list(map(table.get, keys))
    except TypeError:  # an unhashable key
        return None
    if None in found:
        return None
    return np.array(found, np.int64) if found else np.zeros(0, np.int64)


def _rows_vectorised(
    t: Tables,
    sources: Sequence[str],
    gates: Sequence[str],
    targets: Sequence[str],
    slots: Sequence[str],
) -> tuple[np.ndarray, np.ndarray] | None:
    """The gate and slot rows of many links at once, or None if any end is unknown."""
    src = _lookup(t.nodes.index, sources)
    dst = _lookup(t.nodes.index, targets)
    if src is None or dst is None:
        return None
    return _ends_of_rows(t, src, gates, dst, slots)


def _ends_of_rows(
    t: Tables, src: np.ndarray, gates: Sequence[str], dst: np.ndarray, slots: Sequence[str]
) -> tuple[np.ndarray, np.ndarray] | None:
    """The gate rows of ``gates`` of the nodes ``src`` and the slot rows of ``slots`` of the
    nodes ``dst``, or None if a node lacks one."""
    nodes = t.nodes
    out = []
    for rows, names, end in ((src, gates, "gate"), (dst, slots, "slot")):
        if (
            len(set(names[:64])) == 1
            and isinstance(names[0], str)
            and names.count(names[0]) == len(names)
        ):
            c = t.gate_types.code.get(names[0])
            code = None if c is None else np.full(len(names), c, np.int64)
        else:
            code = _lookup(t.gate_types.code, names)
        if code is None:
            return None
        off = t.gate_offsets(end)[nodes.tcode[rows], code]
        if np.any(off < 0):
            return None
        first = nodes.g0 if end == "gate" else nodes.s0
        out.append(first[rows].astype(np.int64) + off)
    return out[0], out[1]


def _rows_one_by_one(
    t: Tables,
    sources: Sequence[str],
    gates: Sequence[str],
    targets: Sequence[str],
    slots: Sequence[str],
) -> None:
    """Check link ends in order; raises the error of the first bad one (a BulkError whose
    ``index`` is the link's position)."""
    for k in range(len(sources)):
        try:
            t.gate_index(t.node(sources[k]), gates[k])
            t.slot_index(t.node(targets[k]), slots[k])
        except NodenetError as exc:
            raise BulkError(str(exc), k, "end") from None
