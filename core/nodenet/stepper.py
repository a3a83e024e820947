"""The stepper: runs the plan on the tables, one step at a time (docs/semantics.md).

A step is one sparse matrix-vector product (propagation), the gate inputs of the built-in kinds,
the activator table, the kernels and native modules, the gate function, the actuators and the
associators. Everything but native modules is vectorised; what can be cached between steps
(the plan, the gate gains, the activator table) is rebuilt only when its inputs changed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..validation import MAX_MAGNITUDE
from .plan import Plan, build_plan
from .tables import FACT_THRESHOLD, Tables
from .view import NodeView

if TYPE_CHECKING:
    from .net import Nodenet


def _probe_private_matvec():  # noqa: ANN202 - returns scipy's C function or None
    """scipy's C++ CSR kernel, if this scipy has it and it computes what we expect.

    Reason for the private call (measured by ``bench.engine_bench.bench_propagation``, table in
    docs/engine.md "Propagation"): ``csr_matrix @ x`` costs 2-3 µs more per call than the C
    kernel it wraps (argument checks, dispatch, a new result array to add into ``s_in``), and a
    whole step with the public product takes ~50% longer at 1k links (16 µs instead of 10.6),
    ~30% at 10k and ~6% at 100k. Small nets are the common case and the target of issue 17 (step
    overhead within 2x of the raw kernel), so the engine keeps the kernel. The public product is
    the fallback when the private module is missing or answers a probe wrongly; a test checks
    that both give the same results.
    """
    try:
        from scipy.sparse._sparsetools import csr_matvec
    except ImportError:  # pragma: no cover - depends on the scipy build
        return None
    try:
        out = np.zeros(2)
        indptr = np.array([0, 1, 2], np.int32)
        csr_matvec(2, 2, indptr, np.array([1, 0], np.int32), np.array([2.0, 3.0]), np.ones(2), out)
    except Exception:  # pragma: no cover - a scipy whose private signature changed
        return None
    return csr_matvec if out.tolist() == [2.0, 3.0] else None


CSR_MATVEC = _probe_private_matvec()


def propagate_public(matrix: Any, g_out: np.ndarray, s_in: np.ndarray) -> None:
    """``s_in[:rows] += W @ g_out`` through scipy's public API (the fallback); ``matrix`` is a
    ``scipy.sparse`` CSR matrix of ``rows`` slots × ``cols`` gates."""
    rows, cols = matrix.shape
    s_in[:rows] += matrix @ g_out[:cols]


def apply_fact(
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


class Stepper:
    """Runs one net's plan; owns the plan and the caches derived from the tables."""

    def __init__(self, tables: Tables) -> None:
        self.t = tables
        self.plan: Plan | None = None
        self.matvec = CSR_MATVEC
        self._params_rev = -1  # the Tables.params_rev the gate analysis below was made for
        self._fast_threshold = False  # all gates threshold with θ = 0 and minimum <= 0
        self._uniform_max: float | None = None
        self._gain: np.ndarray | None = None  # act · amp per gate, None when all ones
        self._gain_table: int | None = None  # the activator revision the gain was built for
        self._gain_noact = False
        self._act_key: tuple[list[float], int] | None = None

    # ------------------------------------------------------------------ caches
    def current_plan(self) -> Plan:
        """The plan of the current structure (rebuilt if the structure changed)."""
        p = self.plan
        if p is None or p.rev != self.t.plan_rev:
            p = self.plan = build_plan(self.t)
            self._act_key = None
        return p

    def forget_activators(self) -> None:
        """The activator table was overwritten (restore, reset): recompute it next step."""
        self._act_key = None
        self.t.act.rev += 1

    def _analyse_params(self, ng: int) -> None:
        """Find the common parameter case, which has a much cheaper gate function."""
        g = self.t.gates
        self._fast_threshold = bool(
            ng
            and np.all(g.fact[:ng] == FACT_THRESHOLD)
            and np.all(g.theta[:ng] == 0.0)
            and np.all(g.minimum[:ng] <= 0.0)
        )
        mx = g.maximum[:ng]
        self._uniform_max = float(mx[0]) if ng and np.all(mx == mx[0]) else None
        self._gain_table = None
        self._gain = None
        self._gain_noact = False
        self._act_key = None
        self._params_rev = self.t.params_rev

    def _current_gain(self, p: Plan, ng: int, table: np.ndarray | None) -> np.ndarray | None:
        """act · amp per gate, recomputed only when an activator or an amp changed."""
        if table is None:
            if not self._gain_noact:
                amp = self.t.gates.amp[:ng]
                self._gain = None if bool(np.all(amp == 1.0)) else amp.copy()
                self._gain_noact = True
                self._gain_table = None
            return self._gain
        rev = self.t.act.rev
        if self._gain_table != rev:
            self._gain = self.t.gates.amp[:ng] * table.reshape(-1)[p.g_actidx]
            self._gain_table = rev
            self._gain_noact = False
        return self._gain

    # ------------------------------------------------------------------ the step
    def step(self, net: Nodenet) -> None:
        """One step (docs/semantics.md gives the exact order); ``net`` is what native
        modules receive."""
        t = self.t
        p = self.plan
        if p is None or p.rev != t.plan_rev:
            p = self.current_plan()
        links = t.links
        if links.csr_dirty:
            links.build_csr(t.slots.n, t.gates.n)
        if links.pend_dirty:
            links.refresh_pending()
        gates, slots = t.gates, t.slots
        ng, nsl = p.n_gates, p.n_slots
        g_in = gates.inp[:ng]
        g_out_all = gates.out
        s_in = slots.inp[:nsl]
        # 1. propagation: in = Σ ω·out over the previous step's gate outputs
        s_in.fill(0.0)
        csr = links.csr
        if csr is not None and csr[3].size:
            rows, cols, indptr, indices, data = csr
            if self.matvec is not None:
                self.matvec(rows, cols, indptr, indices, data, g_out_all[:cols], s_in[:rows])
            else:
                propagate_public(links.public_matrix(), g_out_all, s_in)
        if links.pend_ids.size:
            np.add.at(s_in, links.pend_dst, links.w[links.pend_ids] * g_out_all[links.pend_src])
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
                g_in[p.sens_g] = t.io.ds_vals[p.sens_ds]
            if p.actfb_g.size:
                g_in[p.actfb_g] = t.io.ds_vals[p.actfb_ds]
        # 3. activators (activator nodes act in the same step they receive input)
        table = None
        if p.use_activators:
            act = t.act
            table = act.value
            # rebuild the table only when an activator node's input changed (cheap list compare)
            key = (s_in[p.activ_s].tolist(), act.fixed_rev)
            if key != self._act_key:
                np.copyto(table, act.fixed)
                if p.activ_s.size:
                    # bounded like every configured number (docs/semantics.md, Activators): an
                    # activator node fed by a gate it modulates would otherwise overflow
                    table.reshape(-1)[p.activ_flat] = np.clip(
                        s_in[p.activ_s], -MAX_MAGNITUDE, MAX_MAGNITUDE
                    )
                self._act_key = key
                act.rev += 1
        # 4. vectorised kernels, then native modules (the only per-node Python)
        if p.kernels:
            g_out_ro = g_out_all[:ng].view()
            g_out_ro.flags.writeable = False
            for kernel, idx in p.kernels:
                kernel.compute(idx, s_in, g_in, g_out_ro)
        if p.natives:
            self._run_natives(net, p.natives, s_in)
        # 5. the gate function: out = act · amp · clip(f_act(in, θ), min, max)
        self._gate_function(p, ng, x, table)
        # 6. actuators write their DataTargets; associators adjust weights
        # every DataTarget is rewritten each step: with no actuator left its sum is 0
        dt_vals = t.io.dt_vals
        dt_vals.fill(0.0)
        if p.act_s.size:
            np.add.at(dt_vals, p.act_dt, s_in[p.act_s])
        if p.assoc:
            self._run_associators(p.assoc, s_in)

    def _gate_function(
        self, p: Plan, ng: int, x: np.ndarray | None, table: np.ndarray | None
    ) -> None:
        if self._params_rev != self.t.params_rev:
            self._analyse_params(ng)
        gates = self.t.gates
        g_out = gates.out[:ng]
        top = self._uniform_max if self._uniform_max is not None else gates.maximum[:ng]
        if x is None:
            assert p.repeat_counts is not None
            s_in = self.t.slots.inp[: p.n_slots]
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
            alpha = gates.alpha[:ng]
            theta = gates.theta[:ng]
            for code, idx in p.fact_groups:
                if idx is None:
                    apply_fact(code, x, theta, alpha, gates.mask[:ng])
                else:
                    a = np.empty(idx.size)
                    apply_fact(code, x[idx], theta[idx], a, np.empty(idx.size, bool))
                    alpha[idx] = a
            np.maximum(alpha, gates.minimum[:ng], out=alpha)
            np.minimum(alpha, top, out=g_out)
        gain = self._current_gain(p, ng, table)
        if gain is not None:
            np.multiply(g_out, gain, out=g_out)

    def _run_natives(self, net: Nodenet, natives: list[int], s_in: np.ndarray) -> None:
        t = self.t
        nodes = t.nodes
        for i in natives:
            if not nodes.alive[i]:
                continue
            nt = t.types[nodes.type[i]]
            g0, s0 = int(nodes.g0[i]), int(nodes.s0[i])
            g_in = t.gates.inp  # re-read: a module may have created nodes (grown the table)
            g_in[g0 : g0 + len(nt.gates)] = 0.0
            if not nt.always_run and not np.any(s_in[s0 : s0 + len(nt.slots)]):
                continue
            assert nt.function is not None
            try:
                nt.function(NodeView(net, t, i), net)
            except Exception as exc:  # a broken module must not stop the net
                t.gates.inp[g0 : g0 + len(nt.gates)] = 0.0
                msg = f"step {net.step_count}: node {nodes.uid[i]} ({nt.name}): {exc!r}"
                net.native_errors.append(msg)
                del net.native_errors[:-100]

    def _run_associators(self, assoc: list[int], s_in: np.ndarray) -> None:
        t = self.t
        links, nodes, gates = t.links, t.nodes, t.gates
        live = links.live_ids()
        if not live.size:
            return
        src_g = links.src[live]
        dst_node = t.slots.node[links.dst[live]]
        src_node = gates.node[src_g]
        ns_src, ns_dst = nodes.ns[src_node], nodes.ns[dst_node]
        gen_out = self._node_gen_out(dst_node)
        for i in assoc:
            a = float(s_in[int(nodes.s0[i])])
            if a <= 0.0:
                continue
            ns = nodes.ns[i]
            m = (ns_src == ns) & (ns_dst == ns)
            if not np.any(m):
                continue
            ids = live[m]
            pars = nodes.params[i]
            co = np.maximum(gates.out[src_g[m]], 0.0) * np.maximum(gen_out[m], 0.0)
            w = links.w[ids]
            grown = np.minimum(w + pars["rate"] * a * co, pars["max_weight"])
            new = np.where(co > 0.0, np.maximum(w, grown), w)
            links.write_weights(ids, new)

    def _node_gen_out(self, rows: np.ndarray) -> np.ndarray:
        """Activation of each node: the output of its gen gate (0 if it has none)."""
        # Map each node to its gen gate by gate type: it need not be the node's first gate
        # (native types order their gates freely).
        t = self.t
        ng = t.gates.n
        is_gen = t.gates.type[:ng] == t.gate_types.code["gen"]
        gen_gate = np.full(t.nodes.n, -1, np.int64)
        gen_gate[t.gates.node[:ng][is_gen]] = np.nonzero(is_gen)[0]
        gi = gen_gate[rows]
        out = np.zeros(len(rows))
        ok = gi >= 0
        out[ok] = t.gates.out[gi[ok]]
        return out
