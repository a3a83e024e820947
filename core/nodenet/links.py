"""The link table and the sparse weight matrix the stepper multiplies (docs/engine.md).

Links are rows: source gate, target slot, weight ω, annotation st = (x, y, z, t), alive. The
step needs them as a CSR matrix (slots × gates). Rebuilding that matrix on every edit would make
editing a big net slow, so new links wait in a *pending* list that the step adds with
``np.add.at`` until there are enough of them (or enough holes left by deleted links) to make a
rebuild worth it.
"""

from __future__ import annotations

import weakref
from typing import Any

import numpy as np


def grow(arr: np.ndarray, cap: int) -> np.ndarray:
    """A copy of ``arr`` with room for ``cap`` rows (new rows are zero)."""
    new = np.zeros((cap,) + arr.shape[1:], arr.dtype)
    new[: len(arr)] = arr
    return new


CSR = tuple[int, int, np.ndarray, np.ndarray, np.ndarray]  # rows, cols, indptr, indices, data


class Rows:
    """Arrays of one kind of entity, one row each, grown together by doubling."""

    ARRAYS: tuple[str, ...] = ()  # the names of the row arrays
    MIN_CAP = 256
    n = 0  # rows in use, dead ones included
    cap = 0

    def reserve(self, k: int) -> None:
        """Room for ``k`` more rows."""
        need = self.n + k
        if need > self.cap:
            self.cap = max(need, 2 * self.cap, self.MIN_CAP)
            for attr in self.ARRAYS:
                setattr(self, attr, grow(getattr(self, attr), self.cap))


class LinkTable(Rows):
    """Links as arrays, the CSR matrix built from them, and the links not yet in it."""

    ARRAYS = ("src", "dst", "w", "st", "alive", "pos")
    MIN_CAP = 1024

    def __init__(self) -> None:
        self.n = 0  # rows in use, dead ones included
        self.cap = 0
        self.src = np.zeros(0, np.int32)  # source gate row
        self.dst = np.zeros(0, np.int32)  # target slot row
        self.w = np.zeros(0)
        self.st = np.zeros((0, 4))
        self.alive = np.zeros(0, bool)
        self.pos = np.zeros(0, np.int64)  # position in the CSR data, -1 if pending
        self._key: dict[int, int] | None = {}  # (gate << 32 | slot) -> id; None: not built
        self._sorted: np.ndarray | None = None  # the live links' keys, sorted, when built
        self.live = 0
        # links created since the last CSR build, as arrays for the step
        self.pending: list[int] = []
        self.pend_ids = np.zeros(0, np.int64)
        self.pend_src = np.zeros(0, np.int32)
        self.pend_dst = np.zeros(0, np.int32)
        self.pend_dirty = False
        self.csr: CSR | None = None
        self.csr_public: Any = None  # the same arrays as a scipy matrix, made on first use
        self.csr_dirty = True
        self.csr_holes = 0  # entries of deleted links still in the CSR data (as zeros)
        # copies of weights a compiled step multiplies (a float32 or reduced CSR, a batch's
        # block-diagonal matrix, pending weights): owner -> (array, link id -> entry or -1)
        self.mirrors: weakref.WeakKeyDictionary[Any, list[tuple[np.ndarray, np.ndarray]]] = (
            weakref.WeakKeyDictionary()
        )

    @property
    def key(self) -> dict[int, int]:
        """(gate row << 32 | slot row) -> link id of every live link (at most one per pair);
        built on first use after a bulk edit."""
        if self._key is None:
            live = self.live_ids()
            keys = (self.src[live].astype(np.int64) << 32) | self.dst[live]
            self._key = dict(zip(keys.tolist(), live.tolist(), strict=True))
        return self._key

    def keys_taken(self, keys: np.ndarray) -> np.ndarray:
        """Which of ``keys`` (gate << 32 | slot) a live link already joins."""
        if not self.live:
            return np.zeros(len(keys), bool)
        if self._key is not None and len(keys) <= 4096:
            k = self._key
            return np.fromiter((x in k for x in keys.tolist()), bool, len(keys))
        if self._sorted is None:
            live = self.live_ids()
            self._sorted = np.sort((self.src[live].astype(np.int64) << 32) | self.dst[live])
        have = self._sorted
        pos = np.minimum(np.searchsorted(have, keys), have.size - 1)
        return have[pos] == keys

    def live_ids(self) -> np.ndarray:
        """Ids of the live links, in creation order."""
        return np.nonzero(self.alive[: self.n])[0]

    def add(self, src_g: np.ndarray, dst_s: np.ndarray, w: np.ndarray, st: np.ndarray) -> range:
        """Append links (checked by the caller); returns their ids."""
        n = len(src_g)
        self.reserve(n)
        l0 = self.n
        ids = range(l0, l0 + n)
        sl = slice(l0, l0 + n)
        self.src[sl] = src_g
        self.dst[sl] = dst_s
        self.w[sl] = w
        self.st[sl] = st
        self.alive[sl] = True
        self.pos[sl] = -1
        self.n += n
        if self._sorted is not None:  # merge (timsort: a sorted run and a new chunk)
            new = (np.asarray(src_g, np.int64) << 32) | np.asarray(dst_s, np.int64)
            self._sorted = np.sort(np.concatenate((self._sorted, new)), kind="stable")
        if self._key is not None:
            if n <= 4096:
                keys = (np.asarray(src_g, np.int64) << 32) | np.asarray(dst_s, np.int64)
                self._key.update(zip(keys.tolist(), ids, strict=True))
            else:  # a bulk add: cheaper to build the lookup again when it is needed
                self._key = None
        self.live += n
        if self.csr_dirty or len(self.pending) + n > max(256, self.live // 8):
            self.csr_dirty = True  # the next step builds the matrix of every link anyway
        else:
            self.pending.extend(ids)
        self.pend_dirty = True
        return ids

    def delete(self, ids: np.ndarray) -> None:
        self.alive[ids] = False
        pos = self.pos[ids]
        in_csr = pos >= 0
        if self.csr is not None and np.any(in_csr):
            self.csr[4][pos[in_csr]] = 0.0
            self.csr_holes += int(np.count_nonzero(in_csr))
        pend = set(ids[~in_csr].tolist())
        if pend:
            self.pending = [x for x in self.pending if x not in pend]
            self.pend_dirty = True
        self._sorted = None
        if self._key is not None:
            keys = (self.src[ids].astype(np.int64) << 32) | self.dst[ids]
            for key in keys.tolist():
                del self._key[key]
        self.live -= len(ids)
        if self.csr_holes > max(256, self.live // 4):
            self.csr_dirty = True

    def write_weights(self, ids: np.ndarray, w: np.ndarray) -> None:
        """Set weights in the table, in the CSR data (pending links have no entry yet) and in
        every mirror of them."""
        self.w[ids] = w
        if self.csr is not None:
            pos = self.pos[ids]
            m = pos >= 0
            self.csr[4][pos[m]] = w[m]
        for pairs in list(self.mirrors.values()):
            for arr, where in pairs:
                ok = ids < len(where)
                j = where[ids[ok]]
                m = j >= 0
                arr[j[m]] = np.asarray(w)[ok][m]

    def mirror(self, owner: Any, pairs: list[tuple[np.ndarray, np.ndarray]]) -> None:
        """Keep ``arr[where[id]] == w[id]`` for every link id with ``where[id] >= 0``, for each
        ``(arr, where)`` of ``pairs`` (until ``owner`` is gone or registers others)."""
        if pairs:
            self.mirrors[owner] = pairs
        else:
            self.mirrors.pop(owner, None)

    def build_csr(self, rows: int, cols: int) -> None:
        """The CSR matrix (``rows`` slots × ``cols`` gates) of every live link."""
        live = self.live_ids()
        order = np.argsort(self.dst[live], kind="stable")
        live = live[order]
        counts = np.bincount(self.dst[live], minlength=rows)
        indptr = np.zeros(rows + 1, np.int32)
        np.cumsum(counts, out=indptr[1:])
        indices = self.src[live].astype(np.int32)
        data = self.w[live].copy()
        self.pos[: self.n] = -1
        self.pos[live] = np.arange(len(live))
        self.csr = (rows, cols, indptr, indices, data)
        self.csr_public = None
        self.csr_holes = 0
        self.pending = []
        self.pend_dirty = True
        self.csr_dirty = False

    def public_matrix(self) -> Any:
        """The CSR arrays as a ``scipy.sparse.csr_matrix``; kept while it shares the weight
        array (so weight edits show in it), else made anew on every call."""
        m = self.csr_public
        if m is None:
            import scipy.sparse as sp

            assert self.csr is not None
            rows, cols, indptr, indices, data = self.csr
            m = sp.csr_matrix((data, indices, indptr), shape=(rows, cols), copy=False)
            if np.shares_memory(m.data, data):
                self.csr_public = m
        return m

    def refresh_pending(self) -> None:
        """The pending links as arrays (after the pending list changed)."""
        ids = np.asarray(self.pending, np.int64)
        self.pend_ids = ids
        self.pend_src = self.src[ids]
        self.pend_dst = self.dst[ids]
        self.pend_dirty = False
