"""Request/confirm nodes (paper §3.3): distributed script execution, vectorised.

Each ``recon`` node has a request activation a_r (its ``sub`` slot, clipped to [0, 1]) and a
confirm activation a_c (0 <= a_c <= a_r, or -1 for failure) and one of the states inactive,
requested, requesting, waiting, confirmed, failed. Link conventions (all made in pairs):

* parent.sub -> child.sub (request) and child.sur -> parent.sur (confirm / fail);
* pred.por -> succ.por (confirmation passed on) and succ.ret -> pred.ret ("I am unconfirmed");
* sensor.gen -> option.gen (condition), option.gen -> actuator.gen and
  actuator.gen -> option.gen (action and its success/failure report).

The exact transition rules, and the gaps of the paper they fill, are in docs/scripts.md. All
nodes of the type are updated together with numpy; the only per-node Python runs when the net's
structure changes (to rebuild the edge arrays).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..validation import describe
from .errors import NodenetError
from .types import GateDefaults, NodeType
from .view import KernelView

TYPE_NAME = "recon"
STATES: tuple[str, ...] = ("inactive", "requested", "requesting", "waiting", "confirmed", "failed")
INACTIVE, REQUESTED, REQUESTING, WAITING, CONFIRMED, FAILED = range(6)
STATE_CODE: dict[str, int] = {s: i for i, s in enumerate(STATES)}

SLOTS: tuple[str, ...] = ("gen", "por", "ret", "sub", "sur")
GATES: tuple[str, ...] = ("gen", "por", "ret", "sub", "sur")
_GEN, _POR, _RET, _SUB, _SUR = range(5)

DEFAULT_WAIT = 10
# Gates pass negative values: -1 on sur is how a failure is reported.
_GATE = GateDefaults(fact="identity")


class _Structure:
    """Per-node arrays (positions of ``idx``) and edge lists grouped CSR-style by the node
    that reads them, rebuilt only when the net's structure changes."""

    n: int
    idx: np.ndarray
    sub_slot: np.ndarray
    gen_slot: np.ndarray
    ret_slot: np.ndarray
    g0: np.ndarray
    # incoming por edges of each successor (conjunction partners excluded): pred node index
    pin_ptr: np.ndarray
    pin_pred: np.ndarray
    # outgoing por edges of each predecessor (partners excluded): successor's ret gate
    pout_ptr: np.ndarray
    pout_ret: np.ndarray
    # incoming sur edges of each parent: child node index, child's sur gate, ω, max(ω, 0)
    sin_ptr: np.ndarray
    sin_child: np.ndarray
    sin_gate: np.ndarray
    sin_w: np.ndarray
    sin_pw: np.ndarray
    sin_comp: np.ndarray
    # incoming condition/action links (gen slot, from other node types): gate and weight
    cin_ptr: np.ndarray
    cin_gate: np.ndarray
    cin_w: np.ndarray
    n_cond: np.ndarray
    pin_own: np.ndarray  # the owner (successor / pred / parent / target) of each sorted edge
    pout_own: np.ndarray
    sin_own: np.ndarray
    cin_own: np.ndarray
    i_stride: slice | None  # the node indices as a slice, if contiguous
    s_stride: slice | None  # slots/gates of the nodes as strided slices, if evenly spaced
    g_stride: slice | None
    comp: np.ndarray  # por-connected component ("unit") of each node
    n_comp: int
    has_children: np.ndarray
    has_cond: np.ndarray
    theta: np.ndarray
    wait: np.ndarray


def _csr(owner: np.ndarray, n: int, *cols: np.ndarray) -> tuple[np.ndarray, ...]:
    """Group edge columns by ``owner`` (0..n-1): returns (indptr, *sorted columns)."""
    order = np.argsort(owner, kind="stable")
    ptr = np.zeros(n + 1, np.int64)
    np.cumsum(np.bincount(owner, minlength=n), out=ptr[1:])
    return (ptr, owner[order], *(c[order] for c in cols))


def _stride(first: np.ndarray, width: int) -> slice | None:
    """``first`` (one index per node) as a slice if the nodes are evenly packed."""
    n = first.size
    if n and np.array_equal(first, first[0] + width * np.arange(n)):
        return slice(int(first[0]), int(first[0]) + width * n, width)
    return None


def _edges(
    ptr: np.ndarray, own_all: np.ndarray, rows: np.ndarray, n: int
) -> tuple[np.ndarray | slice, np.ndarray, int, np.ndarray | None]:
    """The edges of ``rows`` as (edge selector, bin of each edge, number of bins, rows to take
    from the bins). With many rows, summing over all edges beats gathering theirs."""
    if rows.size * 4 > n:
        return slice(None), own_all, n, rows
    own, e = _gather(ptr, rows)
    return e, own, rows.size, None


def _rowsum(own: np.ndarray, w: np.ndarray, nb: int, take: np.ndarray | None) -> np.ndarray:
    out = np.bincount(own, weights=w, minlength=nb)
    return out if take is None else out[take]


def _gather(ptr: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges of ``rows``: (position of the row in ``rows``, edge index), vectorised."""
    starts = ptr[rows]
    lens = ptr[rows + 1] - starts
    total = int(lens.sum())
    if total == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    own = np.repeat(np.arange(rows.size), lens)
    base = np.repeat(starts - (np.cumsum(lens) - lens), lens)
    return own, base + np.arange(total)


class ReconKernel:
    """The vectorised node function of the ``recon`` type (one instance per net).

    It reads the structure only through its :class:`KernelView` (bound when the type is
    registered) and writes only the gate inputs the stepper hands to :meth:`compute`.
    """

    def __init__(self) -> None:
        self.view: KernelView | None = None
        self.state = np.zeros(0, np.int8)
        self.timer = np.zeros(0, np.int32)
        self.ac = np.zeros(0)
        # requested, but a predecessor is not requested (or cut off itself): the node can never
        # start, so its parent does not wait for it (a chain behind a blocked element)
        self.cut = np.zeros(0, bool)
        self._version = -1
        self._idx: np.ndarray | None = None
        self._s: _Structure | None = None

    # ------------------------------------------------------------ per-node state arrays
    def _ensure(self, n: int) -> None:
        if n <= len(self.state):
            return
        cap = max(n, 2 * len(self.state), 64)
        for attr in ("state", "timer", "ac", "cut"):
            old = getattr(self, attr)
            new = np.zeros(cap, old.dtype)
            new[: len(old)] = old
            setattr(self, attr, new)

    def bind(self, view: KernelView) -> None:
        """Attach the kernel to one net's arrays (its state is that net's)."""
        if self.view is not None and self.view is not view:
            raise NodenetError(
                f"this {TYPE_NAME} kernel already belongs to another net; register a fresh "
                "recon_type() in each net"
            )
        self.view = view

    def _bound(self) -> KernelView:
        if self.view is None:
            raise NodenetError(f"the {TYPE_NAME} kernel is not bound to a net")
        return self.view

    def snapshot(self) -> dict[str, np.ndarray]:
        """Copies of the kernel's per-node arrays (state, timer, confirm activation, cut)."""
        return {
            "state": self.state.copy(),
            "timer": self.timer.copy(),
            "ac": self.ac.copy(),
            "cut": self.cut.copy(),
        }

    def restore(self, snap: dict[str, np.ndarray]) -> None:
        """Set the kernel's per-node arrays from a ``snapshot``."""
        for attr in ("state", "timer", "ac", "cut"):
            setattr(self, attr, np.array(snap[attr], copy=True))

    def reset(self) -> None:
        """Every recon node back to inactive."""
        self.state[:] = INACTIVE
        self.timer[:] = 0
        self.ac[:] = 0.0
        self.cut[:] = False

    # ------------------------------------------------------------ saved form
    def save_nodes(self, rows: np.ndarray) -> list[dict[str, Any] | None]:
        """The per-node state of ``rows`` as JSON (None for a node at rest), for net files."""
        out: list[dict[str, Any] | None] = []
        n = len(self.state)
        for i in rows.tolist():
            if i >= n or (
                self.state[i] == INACTIVE
                and not self.timer[i]
                and not self.ac[i]
                and not self.cut[i]
            ):
                out.append(None)
                continue
            out.append(
                {
                    "state": STATES[int(self.state[i])],
                    "timer": int(self.timer[i]),
                    "ac": float(self.ac[i]),
                    "cut": bool(self.cut[i]),
                }
            )
        return out

    def load_nodes(self, rows: np.ndarray, states: list[dict[str, Any]]) -> None:
        """Put saved per-node states (:meth:`save_nodes`) back; checked first, all or nothing."""
        checked = []
        for st in states:
            if not isinstance(st, dict) or set(st) != {"state", "timer", "ac", "cut"}:
                raise NodenetError(
                    f"a {TYPE_NAME} node state has the keys state, timer, ac, cut; got {describe(st)}"
                )
            if st["state"] not in STATE_CODE:
                raise NodenetError(
                    f"unknown {TYPE_NAME} state {st['state']!r}; known: {', '.join(STATES)}"
                )
            timer, ac, cut = st["timer"], st["ac"], st["cut"]
            if isinstance(timer, bool) or not isinstance(timer, int) or timer < 0:
                raise NodenetError(f"timer must be a whole number >= 0, got {describe(timer)}")
            if isinstance(ac, bool) or not isinstance(ac, (int, float)) or not -1 <= ac <= 1:
                raise NodenetError(f"ac must be a number in [-1, 1], got {describe(ac)}")
            if not isinstance(cut, bool):
                raise NodenetError(f"cut must be true or false, got {describe(cut)}")
            checked.append((STATE_CODE[st["state"]], timer, float(ac), cut))
        if rows.size:
            self._ensure(int(rows.max()) + 1)
        for i, (code, timer, ac, cut) in zip(rows.tolist(), checked, strict=True):
            self.state[i], self.timer[i], self.ac[i], self.cut[i] = code, timer, ac, cut

    def states_of(self, indices: np.ndarray) -> np.ndarray:
        """State codes of node indices (nodes never stepped are inactive)."""
        out = np.zeros(len(indices), np.int8)
        ok = indices < len(self.state)
        out[ok] = self.state[indices[ok]]
        return out

    # ------------------------------------------------------------ structure
    def _rebuild(self, view: KernelView, idx: np.ndarray) -> _Structure:
        s = _Structure()
        n = len(idx)
        s.n, s.idx = n, idx.copy()
        s0 = view.first_slot(idx)
        g0 = s.g0 = view.first_gate(idx)
        s.sub_slot, s.gen_slot, s.ret_slot = s0 + _SUB, s0 + _GEN, s0 + _RET
        s.i_stride = _stride(idx.astype(np.int64), 1)
        s.s_stride = _stride(s0, len(SLOTS))
        s.g_stride = _stride(g0, len(GATES))
        local = np.full(view.node_rows, -1, np.int64)
        local[idx] = np.arange(n)
        links = view.links()
        src_g, dst_s, w = links.src, links.dst, links.w
        src = local[view.gate_node()[src_g]]
        dst = local[view.slot_node()[dst_s]]
        gt, st = view.gate_type()[src_g], view.slot_type()[dst_s]
        code = {g: view.gate_code(g) for g in ("gen", "por", "sur")}
        both = (src >= 0) & (dst >= 0)
        # por edges pred.por -> succ.por; a mutual pair is a conjunction (fig. 7c)
        m = both & (gt == code["por"]) & (st == code["por"])
        pred, succ = src[m], dst[m]
        partner = np.isin(succ * n + pred, pred * n + succ)
        p1, s1 = pred[~partner], succ[~partner]
        s.pin_ptr, s.pin_own, s.pin_pred = _csr(s1, n, idx[p1])
        s.pout_ptr, s.pout_own, s.pout_ret = _csr(p1, n, g0[s1] + _RET)
        if pred.size:
            g = coo_matrix((np.ones(pred.size), (pred, succ)), shape=(n, n))
            s.n_comp, s.comp = connected_components(g, directed=True, connection="weak")
        else:
            s.n_comp, s.comp = n, np.arange(n)
        # sur edges child.sur -> parent.sur, carrying the weight ω of fig. 7a
        m = both & (gt == code["sur"]) & (st == code["sur"])
        child, parent, sw = src[m], dst[m], w[m]
        s.sin_ptr, s.sin_own, s.sin_child, s.sin_gate, s.sin_w, s.sin_comp = _csr(
            parent, n, idx[child], g0[child] + _SUR, sw, s.comp[child]
        )
        s.sin_pw = np.maximum(s.sin_w, 0.0)
        s.has_children = np.diff(s.sin_ptr) > 0
        # conditions and actions: links into the gen slot from nodes of other types
        m = (dst >= 0) & (src < 0) & (st == code["gen"])
        s.cin_ptr, s.cin_own, s.cin_gate, s.cin_w = _csr(dst[m], n, src_g[m], w[m])
        s.n_cond = np.diff(s.cin_ptr)
        s.has_cond = s.n_cond > 0
        params = view.params(idx)
        s.theta = np.array([float(p.get("threshold", 0.0)) for p in params])
        # wait < 1 would fail at once; treat it as 1 (the builders reject it up front)
        s.wait = np.array([max(1, int(p.get("wait", DEFAULT_WAIT))) for p in params])
        return s

    # ------------------------------------------------------------ the step
    def compute(
        self, idx: np.ndarray, s_in: np.ndarray, g_in: np.ndarray, g_out: np.ndarray
    ) -> None:
        """One step of every recon node ``idx``: read ``s_in``/``g_out``, write ``g_in``."""
        view = self._bound()
        s = self._s
        version = view.version
        # the engine passes the same idx array until it rebuilds its plan
        if s is None or version != self._version or idx is not self._idx:
            if s is None or version != self._version or not np.array_equal(s.idx, idx):
                s = self._s = self._rebuild(view, idx)
            self._version = version
            self._idx = idx
        self._ensure(view.node_rows)
        state = self.state
        ss = s.s_stride
        r_all = s_in[ss.start + _SUB : ss.stop : ss.step] if ss else s_in[s.sub_slot]
        prev_all = state[s.i_stride] if s.i_stride else state[idx]
        # Only requested or not-yet-reset nodes can change; the others keep zero gate inputs
        # (they were written as zeros when the node became inactive).
        A = np.flatnonzero((r_all > 0.0) | (prev_all != INACTIVE))
        if not A.size:
            return
        full = A.size == s.n  # every node busy: strided slices instead of gathers/scatters
        gidx = idx[A]
        r, prev = r_all[A], prev_all[A]
        ar = np.minimum(np.maximum(r, 0.0), 1.0)
        timer, ac = self.timer[gidx], self.ac[gidx]
        on = r > 0.0
        new = np.where(on, prev, INACTIVE).astype(np.int8)
        new[on & (prev == INACTIVE)] = REQUESTED
        # requested -> requesting once no (non-partner) por-predecessor is unconfirmed
        asked = on & (prev == REQUESTED)
        if asked.any():
            pos = np.flatnonzero(asked)
            e, own, nb, take = _edges(s.pin_ptr, s.pin_own, A[pos], s.n)
            pred = s.pin_pred[e]
            pst = state[pred]
            bad = _rowsum(own, pst != CONFIRMED, nb, take)
            new[pos[bad == 0]] = REQUESTING
            cut = _rowsum(own, (pst == INACTIVE) | self.cut[pred], nb, take) > 0
        else:
            pos, cut = None, None
        started = on & (prev == REQUESTING)
        new[started] = WAITING
        timer[started] = 0
        waiting = on & (prev == WAITING)
        if waiting.any():
            self._evaluate(s, A, np.flatnonzero(waiting), prev, new, timer, ac, ar, s_in, g_out)
        off = new == INACTIVE
        timer[off] = 0
        ac[off] = 0.0
        state[gidx] = new
        self.cut[gidx] = False
        if pos is not None:
            self.cut[gidx[pos]] = cut & (new[pos] == REQUESTED)
        self.timer[gidx] = timer
        self.ac[gidx] = ac

        # gate inputs: request down (sub, and gen to actuators), confirm up or sideways
        asking = (new == REQUESTING) | (new == WAITING)
        confirmed = new == CONFIRMED
        a_c = np.minimum(ac, ar)
        gs = s.g_stride if full else None
        g0 = None if gs else s.g0[A]

        def put(k: int, values: np.ndarray) -> None:
            if gs:
                g_in[gs.start + k : gs.stop : gs.step] = values
            else:
                g_in[g0 + k] = values

        req_out = ar * asking
        put(_SUB, req_out)
        put(_GEN, req_out)
        put(_POR, a_c * confirmed)
        if full and ss:
            ret = s_in[ss.start + _RET : ss.stop : ss.step]
        else:
            ret = s_in[s.ret_slot[A]]
        sur = np.where(confirmed & (ret <= 0.0), a_c, 0.0)
        sur[new == FAILED] = -1.0
        put(_SUR, sur)
        # ret: "a successor of mine is unconfirmed". A confirmed node passes on the signal of
        # its (non-partner) successors, so a chain reports only once its last element is
        # confirmed; partners' signals are not passed on, or a clique would hold itself.
        # A cut-off node (behind a blocked predecessor) can never start, so it does not hold
        # back its other predecessors either: their chain ends before it, as in the formal
        # rules (a converging chain whose other head is inhibited).
        unsettled = (new >= REQUESTED) & ~confirmed & ~self.cut[gidx]
        if confirmed.any():
            pos = np.flatnonzero(confirmed)
            e, own, nb, take = _edges(s.pout_ptr, s.pout_own, A[pos], s.n)
            later = _rowsum(own, g_out[s.pout_ret[e]] > 0.0, nb, take)
            unsettled[pos] |= later > 0
        put(_RET, unsettled)

    def _evaluate(
        self,
        s: _Structure,
        A: np.ndarray,
        pos: np.ndarray,
        prev: np.ndarray,
        new: np.ndarray,
        timer: np.ndarray,
        ac: np.ndarray,
        ar: np.ndarray,
        s_in: np.ndarray,
        g_out: np.ndarray,
    ) -> None:
        """Decide the waiting nodes at ``pos`` (positions in ``A``): confirm, fail or wait."""
        rows = A[pos]
        m = rows.size
        th = s.theta[rows]
        kids = s.has_children[rows]
        # children: weighted confirmations, and the most that could still be confirmed
        e, own, nb, take = _edges(s.sin_ptr, s.sin_own, rows, s.n)
        if s.sin_gate.size:
            out = g_out[s.sin_gate[e]]
            child = self.state[s.sin_child[e]]
            engaged = (child != INACTIVE) & (child != FAILED) & ~self.cut[s.sin_child[e]]
            failed = A[prev == FAILED]
            if failed.size:  # a unit (chain, clique) with a failed member cannot finish
                dead = np.zeros(s.n_comp, bool)
                dead[s.comp[failed]] = True
                engaged &= ~dead[s.sin_comp[e]]
            reporting = out > 0.0
            got = np.where(reporting, s.sin_w[e] * out, 0.0)
            conf = _rowsum(own, got, nb, take)
            maybe = np.where(engaged & ~reporting, s.sin_pw[e], 0.0)
            pot = conf + _rowsum(own, maybe, nb, take)
        else:
            conf = pot = np.zeros(m)
        # conditions/actions, one per link: true if it delivers > 0, failed if < 0
        n_cond = s.n_cond[rows]
        e, own, nb, take = _edges(s.cin_ptr, s.cin_own, rows, s.n)
        if s.cin_gate.size:
            v = s.cin_w[e] * g_out[s.cin_gate[e]]
            cond_ok = _rowsum(own, v > 0.0, nb, take) == n_cond
            cond_bad = _rowsum(own, v < 0.0, nb, take) > 0
        else:
            cond_ok = np.ones(m, bool)
            cond_bad = np.zeros(m, bool)
        kids_ok = ~kids | (conf > th)
        confirm = kids_ok & cond_ok
        # the timeout counts the steps spent waiting on conditions/actions only
        pending = kids_ok & ~cond_ok
        t = timer[pos] + pending
        timer[pos] = t
        fail = ~confirm & ((kids & (pot <= th)) | cond_bad | (pending & (t >= s.wait[rows])))
        # a_c: the children's weighted confirmation, or the mean condition value
        mean = s_in[s.gen_slot[rows]] / np.maximum(n_cond, 1)
        evidence = np.minimum(np.where(kids, conf, np.inf), np.where(n_cond > 0, mean, np.inf))
        ac[pos] = np.where(confirm, np.minimum(np.maximum(evidence, 0.0), ar[pos]), ac[pos])
        nw = new[pos]
        nw[confirm] = CONFIRMED
        nw[fail] = FAILED
        new[pos] = nw


RECON_PARAMETERS: dict[str, Any] = {"threshold": 0.0, "wait": DEFAULT_WAIT}


def recon_type() -> NodeType:
    """A fresh ``recon`` node type with its own kernel (state arrays belong to one net)."""
    return NodeType(
        name=TYPE_NAME,
        slots=SLOTS,
        gates=GATES,
        kind="kernel",
        parameters=dict(RECON_PARAMETERS),
        gate_defaults={g: _GATE for g in GATES},
        kernel=ReconKernel(),
        doc=(
            "Request/confirm node (paper §3.3): requested through sub, asks its sub-linked "
            "children once no por-predecessor is unconfirmed, confirms to its successor or, "
            "at the end of a chain, to its parent; fails on failure of its children, "
            "conditions or actions. Parameters: threshold θ (confirm when Σω·a_c > θ), "
            "wait (steps to wait for conditions/actions)."
        ),
    )


def install(net: Any) -> None:
    """Register the ``recon`` type in ``net`` if it lacks it (every net made from the shipped
    registry has it; kept for callers of the old API)."""
    if TYPE_NAME not in net.types:
        net.register_type(recon_type())


def kernel_of(net: Any) -> ReconKernel:
    """The recon kernel bound to ``net``; NodenetError when the net has no recon type."""
    t = net.types.get(TYPE_NAME)
    if t is None:
        raise NodenetError("this net has no recon node type")
    return t.kernel


def recon_state(net: Any, uid: str) -> str:
    """The request/confirm state of one recon node after the last step."""
    with net.lock:
        kind = net.node_type(uid).name
        if kind != TYPE_NAME:
            raise NodenetError(f"node {uid} is a {kind}, not a {TYPE_NAME} node")
        k = kernel_of(net)
        return STATES[int(k.states_of(np.array([k._bound().row(uid)]))[0])]


def recon_states(net: Any) -> dict[str, str]:
    """The states of all recon nodes, computed in one vectorised read."""
    with net.lock:
        k = kernel_of(net)
        view = k._bound()
        if k._s is not None and k._version == view.version:
            idx = k._s.idx  # the recon nodes of the current structure
        else:
            idx = view.nodes
        if not idx.size:
            return {}
        codes = k.states_of(idx)
        return {u: STATES[c] for u, c in zip(view.uids(idx), codes.tolist(), strict=True)}
