"""The stepper: runs the plan on the tables, one step at a time (docs/semantics.md).

A step is one sparse matrix-vector product (propagation), the gate inputs of the built-in kinds,
the activator table, the kernels and native modules, the gate function, the actuators and the
associators. Everything but native modules is vectorised and compiled into a short list of
bound numpy calls (``program.py``), rebuilt only when the structure or the parameters changed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .plan import Plan, build_plan
from .program import Part, Program, own_arrays
from .tables import Tables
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


class Stepper:
    """Steps one net: keeps its plan and its compiled step (``program.Program``), rebuilt only
    when something they depend on changed (``Tables.rev``)."""

    def __init__(self, tables: Tables) -> None:
        self.t = tables
        self.plan: Plan | None = None
        self.matvec = CSR_MATVEC
        self.program: Program | None = None
        self._rev = -1  # the Tables.rev the program was made for

    # ------------------------------------------------------------------ caches
    def current_plan(self) -> Plan:
        """The plan of the current structure (rebuilt if the structure changed)."""
        p = self.plan
        if p is None or p.rev != self.t.plan_rev:
            p = self.plan = build_plan(self.t)
        return p

    def prepare(self) -> Plan:
        """What a step needs before it runs: the plan, the CSR matrix and the pending links."""
        t = self.t
        links = t.links
        if links.csr_dirty:
            links.build_csr(t.slots.n, t.gates.n)
            t.touch()
        if links.pend_dirty:
            links.refresh_pending()
            t.touch()
        return self.current_plan()

    def current_program(self) -> Program:
        """The compiled step of the current structure and parameters."""
        prog = self.program
        if prog is None or self._rev != self.t.rev:
            p = self.prepare()
            prog = self.program = Program(
                [Part(self.t, p, self)], own_arrays(self.t, p), self.matvec
            )
            self._rev = self.t.rev
        return prog

    def forget_activators(self) -> None:
        """Outputs or the activator table were overwritten (restore, reset): the next step
        recomputes everything it may have kept."""
        self.t.out_rev += 1
        self.t.act.rev += 1

    # ------------------------------------------------------------------ the step
    def step(self, net: Nodenet) -> None:
        """One step (docs/semantics.md gives the exact order); ``net`` is what native
        modules receive."""
        prog = self.program
        if prog is None or self._rev != self.t.rev:
            prog = self.current_program()
            prog.parts[0].net = net
        prog.run()

    def steps(self, net: Nodenet, n: int) -> None:
        """``n`` steps, counted in ``net.step_count`` one by one (native modules read it)."""
        t = self.t
        for _ in range(n):
            prog = self.program
            if prog is None or self._rev != t.rev:
                prog = self.current_program()
                prog.parts[0].net = net
            prog.run()
            net.step_count += 1

    def run_natives(self, net: Nodenet, natives: list[int]) -> None:
        """Native modules, one by one in creation order (the only per-node Python)."""
        t = self.t
        nodes = t.nodes
        s_in = t.slots.inp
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

    def run_associators(self, assoc: list[int]) -> None:
        """Associators adjust the weights of co-active links (docs/semantics.md)."""
        t = self.t
        s_in = t.slots.inp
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
