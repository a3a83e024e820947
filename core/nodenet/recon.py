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

from .errors import NodenetError
from .types import GateDefaults, NodeType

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
    """Edge arrays of the recon sub-graph, in positions of ``idx`` (rebuilt on edits)."""

    n: int
    idx: np.ndarray
    sub_slot: np.ndarray
    gen_slot: np.ndarray
    ret_slot: np.ndarray
    g0: np.ndarray
    por_pred: np.ndarray  # predecessor -> successor edges, conjunction partners excluded
    por_succ: np.ndarray
    sur_child: np.ndarray  # child -> parent edges with the sur-link weight
    sur_parent: np.ndarray
    sur_w: np.ndarray
    sur_pos_w: np.ndarray
    child_sur_gate: np.ndarray
    comp: np.ndarray  # por-connected component ("unit") of each node
    n_comp: int
    cond_gate: np.ndarray  # condition/action links: source gate, target, weight
    cond_dst: np.ndarray
    cond_w: np.ndarray
    n_cond: np.ndarray
    has_children: np.ndarray
    has_cond: np.ndarray
    theta: np.ndarray
    wait: np.ndarray


class ReconKernel:
    """The vectorised node function of the ``recon`` type (one instance per net)."""

    def __init__(self) -> None:
        self.state = np.zeros(0, np.int8)
        self.timer = np.zeros(0, np.int32)
        self.ac = np.zeros(0)
        self._version = -1
        self._s: _Structure | None = None

    # ------------------------------------------------------------ per-node state arrays
    def _ensure(self, n: int) -> None:
        if n <= len(self.state):
            return
        cap = max(n, 2 * len(self.state), 64)
        for attr in ("state", "timer", "ac"):
            old = getattr(self, attr)
            new = np.zeros(cap, old.dtype)
            new[: len(old)] = old
            setattr(self, attr, new)

    def snapshot(self, net: Any) -> dict[str, np.ndarray]:
        return {"state": self.state.copy(), "timer": self.timer.copy(), "ac": self.ac.copy()}

    def restore(self, net: Any, snap: dict[str, np.ndarray]) -> None:
        for attr in ("state", "timer", "ac"):
            setattr(self, attr, np.array(snap[attr], copy=True))

    def reset(self, net: Any) -> None:
        self.state[:] = INACTIVE
        self.timer[:] = 0
        self.ac[:] = 0.0

    def states_of(self, indices: np.ndarray) -> np.ndarray:
        """State codes of node indices (nodes never stepped are inactive)."""
        out = np.zeros(len(indices), np.int8)
        ok = indices < len(self.state)
        out[ok] = self.state[indices[ok]]
        return out

    # ------------------------------------------------------------ structure
    def _rebuild(self, net: Any, idx: np.ndarray) -> _Structure:
        s = _Structure()
        n = len(idx)
        s.n, s.idx = n, idx.copy()
        s0 = net._n_s0[idx].astype(np.int64)
        s.g0 = net._n_g0[idx].astype(np.int64)
        s.sub_slot, s.gen_slot, s.ret_slot = s0 + _SUB, s0 + _GEN, s0 + _RET
        local = np.full(net._n_counter, -1, np.int64)
        local[idx] = np.arange(n)
        live = np.nonzero(net._l_alive[: net._nl])[0]
        src_g, dst_s = net._l_src[live], net._l_dst[live]
        w = net._l_w[live]
        src = local[net._g_node[src_g]]
        dst = local[net._s_node[dst_s]]
        gt, st = net._g_type[src_g], net._s_type[dst_s]
        code = net._gt_code
        both = (src >= 0) & (dst >= 0)
        # por edges: pred.por -> succ.por; a mutual pair is a conjunction (fig. 7c)
        m = both & (gt == code["por"]) & (st == code["por"])
        pred, succ = src[m], dst[m]
        keys = pred * n + succ
        partner = np.isin(succ * n + pred, keys)
        s.por_pred, s.por_succ = pred[~partner], succ[~partner]
        # sur edges: child.sur -> parent.sur, carrying the weight ω of fig. 7a
        m = both & (gt == code["sur"]) & (st == code["sur"])
        s.sur_child, s.sur_parent, s.sur_w = src[m], dst[m], w[m]
        s.sur_pos_w = np.maximum(s.sur_w, 0.0)
        s.child_sur_gate = s.g0[s.sur_child] + _SUR
        s.has_children = np.bincount(s.sur_parent, minlength=n) > 0
        # conditions and actions: links into the gen slot from nodes of other types
        m = (dst >= 0) & (src < 0) & (st == code["gen"])
        s.cond_gate, s.cond_dst, s.cond_w = src_g[m].astype(np.int64), dst[m], w[m]
        s.n_cond = np.bincount(s.cond_dst, minlength=n)
        s.has_cond = s.n_cond > 0
        if pred.size:
            g = coo_matrix((np.ones(pred.size), (pred, succ)), shape=(n, n))
            s.n_comp, s.comp = connected_components(g, directed=True, connection="weak")
        else:
            s.n_comp, s.comp = n, np.arange(n)
        params = net._n_params
        s.theta = np.array([float(params[i].get("threshold", 0.0)) for i in idx.tolist()])
        s.wait = np.array([int(params[i].get("wait", DEFAULT_WAIT)) for i in idx.tolist()])
        return s

    # ------------------------------------------------------------ the step
    def compute(self, net: Any, idx: np.ndarray, s_in: np.ndarray, g_in: np.ndarray) -> None:
        s = self._s
        if s is None or net.version != self._version or not np.array_equal(s.idx, idx):
            s = self._s = self._rebuild(net, idx)
            self._version = net.version
        self._ensure(net._n_counter)
        n = s.n
        r = s_in[s.sub_slot]
        ar = np.clip(r, 0.0, 1.0)
        cond = s_in[s.gen_slot]
        ret = s_in[s.ret_slot]
        prev = self.state[idx]
        timer = self.timer[idx]
        ac = self.ac[idx]
        g_out = net._g_out

        # predecessors that are not confirmed (partners in a por-clique do not gate)
        if s.por_pred.size:
            unconf = np.bincount(s.por_succ, weights=prev[s.por_pred] != CONFIRMED, minlength=n)
        else:
            unconf = np.zeros(n)
        # children: weighted confirmations, and the most that could still be confirmed
        if s.sur_child.size:
            out = g_out[s.child_sur_gate]
            child = prev[s.sur_child]
            dead = np.bincount(s.comp, weights=prev == FAILED, minlength=s.n_comp) > 0
            reporting = out > 0.0
            engaged = (child != INACTIVE) & (child != FAILED) & ~dead[s.comp[s.sur_child]]
            got = np.where(reporting, s.sur_w * out, 0.0)
            conf = np.bincount(s.sur_parent, weights=got, minlength=n)
            possible = got + np.where(engaged & ~reporting, s.sur_pos_w, 0.0)
            pot = np.bincount(s.sur_parent, weights=possible, minlength=n)
        else:
            conf = pot = np.zeros(n)

        # conditions/actions, one per link: true if it delivers > 0, failed if < 0
        if s.cond_dst.size:
            v = s.cond_w * g_out[s.cond_gate]
            n_true = np.bincount(s.cond_dst, weights=v > 0.0, minlength=n)
            n_false = np.bincount(s.cond_dst, weights=v < 0.0, minlength=n)
            cond_ok = n_true == s.n_cond
            cond_bad = n_false > 0
        else:
            cond_ok = np.ones(n, bool)
            cond_bad = np.zeros(n, bool)

        new = prev.copy()
        on = r > 0.0
        new[~on] = INACTIVE
        new[on & (prev == INACTIVE)] = REQUESTED
        new[on & (prev == REQUESTED) & (unconf == 0)] = REQUESTING
        started = on & (prev == REQUESTING)
        new[started] = WAITING
        timer[started] = 0
        wait = on & (prev == WAITING)
        if np.any(wait):
            th = s.theta
            kids_ok = ~s.has_children | (conf > th)
            confirm = wait & kids_ok & cond_ok
            # the timeout counts the steps spent waiting on conditions/actions only
            pending = wait & kids_ok & ~cond_ok
            timer += pending
            fail = (
                wait
                & ~confirm
                & ((s.has_children & (pot <= th)) | cond_bad | (pending & (timer >= s.wait)))
            )
            # a_c: the children's weighted confirmation, or the mean condition value
            mean = cond / np.maximum(s.n_cond, 1)
            evidence = np.minimum(
                np.where(s.has_children, conf, np.inf), np.where(s.has_cond, mean, np.inf)
            )
            ac = np.where(confirm, np.clip(evidence, 0.0, ar), ac)
            new[confirm] = CONFIRMED
            new[fail] = FAILED
        off = new == INACTIVE
        timer[off] = 0
        ac[off] = 0.0
        self.state[idx] = new
        self.timer[idx] = timer
        self.ac[idx] = ac

        # gate inputs: request down (sub, and gen to actuators), confirm up or sideways
        asking = (new == REQUESTING) | (new == WAITING)
        confirmed = new == CONFIRMED
        failed = new == FAILED
        a_c = np.minimum(ac, ar)
        g0 = s.g0
        req_out = np.where(asking, ar, 0.0)
        g_in[g0 + _SUB] = req_out
        g_in[g0 + _GEN] = req_out
        g_in[g0 + _POR] = np.where(confirmed, a_c, 0.0)
        g_in[g0 + _SUR] = np.where(confirmed & (ret <= 0.0), a_c, np.where(failed, -1.0, 0.0))
        # ret: "a successor of mine is unconfirmed". A confirmed node passes on the signal of
        # its (non-partner) successors, so a chain reports only once its last element is
        # confirmed; partners' signals are not passed on, or a clique would hold itself.
        unsettled = (new >= REQUESTED) & ~confirmed
        if s.por_pred.size:
            later = g_out[s.g0[s.por_succ] + _RET] > 0.0
            unsettled |= confirmed & (np.bincount(s.por_pred, weights=later, minlength=n) > 0)
        g_in[g0 + _RET] = unsettled.astype(float)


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
    """Register the ``recon`` type in ``net`` (called for every new net)."""
    if TYPE_NAME not in net.types:
        net.register_type(recon_type())


def kernel_of(net: Any) -> ReconKernel:
    t = net.types.get(TYPE_NAME)
    if t is None:
        raise NodenetError("this net has no recon node type")
    return t.kernel


def recon_state(net: Any, uid: str) -> str:
    """The request/confirm state of one recon node after the last step."""
    with net.lock:
        i = net._node(uid)
        if net._n_type[i] != TYPE_NAME:
            raise NodenetError(f"node {uid} is a {net._n_type[i]}, not a {TYPE_NAME} node")
        return STATES[int(kernel_of(net).states_of(np.array([i]))[0])]


def recon_states(net: Any) -> dict[str, str]:
    """The states of all recon nodes, computed in one vectorised read."""
    with net.lock:
        alive = np.nonzero(net._n_alive[: net._n_counter])[0]
        types = net._n_type
        idx = np.array([i for i in alive.tolist() if types[i] == TYPE_NAME], np.int64)
        if not idx.size:
            return {}
        codes = kernel_of(net).states_of(idx)
        uids = net._n_uid
        return {uids[i]: STATES[c] for i, c in zip(idx.tolist(), codes.tolist(), strict=True)}


def check_params(threshold: float, wait: int) -> None:
    """Raise unless the parameters are usable (wait counts steps, at least one)."""
    if not np.isfinite(threshold):
        raise NodenetError(f"threshold must be finite, got {threshold!r}")
    if isinstance(wait, bool) or not isinstance(wait, int) or wait < 1:
        raise NodenetError(f"wait must be a whole number of steps >= 1, got {wait!r}")
