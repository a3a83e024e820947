"""The link part of :class:`~core.nodenet.Nodenet`'s public API (create, weigh, read links)."""

from __future__ import annotations

import threading
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from . import checks
from .errors import NodenetError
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
            w = np.ones(n) if weights is None else checks.floats(weights, "link weights")
            if w.shape != (n,):
                raise NodenetError(f"weights must have length {n}")
            if not np.all(np.isfinite(w)):
                bad = int(np.nonzero(~np.isfinite(w))[0][0])
                raise NodenetError(f"link weight must be finite, got {w[bad]!r} (link {bad})")
            st = np.zeros((n, 4)) if sts is None else checks.floats(sts, "st annotations")
            if st.shape != (n, 4):
                raise NodenetError(f"st annotations must be (x, y, z, t) quadruples, got {sts!r}")
            if not np.all(np.isfinite(st)):
                raise NodenetError(f"st annotations must be finite, got {sts!r}")
            ends = _rows_vectorised(t, sources, gates, targets, slots)
            if ends is None:  # something is wrong: find the first bad link, one by one
                _rows_one_by_one(t, sources, gates, targets, slots)
                raise AssertionError("unreachable: the vectorised check found a bad link")
            src_g, dst_s = ends
            keys = (src_g << 32) | dst_s
            bad = np.nonzero(t.links.keys_taken(keys))[0]
            first = int(bad[0]) if bad.size else n
            if n > 1:
                order = np.argsort(keys, kind="stable")
                again = order[1:][keys[order][1:] == keys[order][:-1]]
                if again.size:
                    first = min(first, int(again.min()))
            if first < n:
                k = first
                raise NodenetError(
                    f"a link {sources[k]}.{gates[k]} -> {targets[k]}.{slots[k]} already exists"
                )
            return t.add_links(src_g, dst_s, w, st)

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
        self.delete_links([lid])

    def delete_links(self, lids: Iterable[int]) -> None:
        with self.lock:
            self._t.delete_links(sorted({self._t.link(x) for x in lids}))

    def set_link_weight(self, lid: int, weight: float) -> None:
        self.set_link_weights([lid], [weight])

    def set_link_weights(self, lids: Sequence[int], weights: Sequence[float] | np.ndarray) -> None:
        with self.lock:
            ids = np.asarray([self._t.link(x) for x in lids], np.int64)
            w = checks.floats(weights, "link weights")
            if w.shape != ids.shape:
                raise NodenetError(f"{len(w)} weights given for {len(ids)} links")
            if not np.all(np.isfinite(w)):
                raise NodenetError(f"link weights must be finite, got {w[~np.isfinite(w)][0]!r}")
            self._t.links.write_weights(ids, w)
            self._t.version += 1

    def get_link_weights(self, lids: Sequence[int]) -> np.ndarray:
        with self.lock:
            ids = np.asarray([self._t.link(x) for x in lids], np.int64)
            return self._t.links.w[ids].copy()

    def set_link_st(self, lid: int, st: Sequence[float]) -> None:
        with self.lock:
            i = self._t.link(lid)
            vals = checks.floats(st, "st")
            if vals.shape != (4,) or not np.all(np.isfinite(vals)):
                raise NodenetError(f"st must be four finite numbers (x, y, z, t), got {st!r}")
            self._t.links.st[i] = vals
            self._t.version += 1

    def link_info(self, lid: int) -> LinkInfo:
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

    @property
    def link_count(self) -> int:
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
    nodes, codes = t.nodes, t.gate_types.code
    out = []
    for uids, names, end in ((sources, gates, "gate"), (targets, slots, "slot")):
        rows = _lookup(nodes.index, uids)
        code = _lookup(codes, names)
        if rows is None or code is None:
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
    """Check link ends in order; raises the error of the first bad one."""
    for k in range(len(sources)):
        t.gate_index(t.node(sources[k]), gates[k])
        t.slot_index(t.node(targets[k]), slots[k])
