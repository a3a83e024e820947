"""The compiled step: one net's (or a batch's) step as a short list of bound numpy calls.

A :class:`Program` is made from the plans of one or more nets (``Part``) laid side by side in
one set of arrays: for one net those are its own tables' arrays, for a batch
(``core/nodenet/batch.py``) a block-diagonal layout whose blocks are the nets' arrays. Making it
does everything that does not change from step to step (docs/engine.md "The compiled step"):

* **index groups**: which gates copy which slot, which read a DataSource, which belong to
  kernels; gates are grouped by their *class* (activation function, and the common case
  "threshold with θ = 0 and minimum <= 0" on its own), as slices where a class is contiguous;
* **slot space**: when every gate reading a slot has the same class and bounds (concepts: nine
  gates, one slot), the activation function runs once per slot and one sparse product spreads
  the results onto the gates with their gain (act · amp) as weights;
* **gains** act · amp per gate, fixed when no activator node has an incoming link;
* **the reduced weight matrix**: links leaving a gate whose gain is fixed at 0 (an activator set
  to 0 silences a link type) carry 0 and are left out of the product; an output written from
  outside a step (``Tables.out_rev``) makes the next step use the full matrix.

Each step then runs the bound calls. Every gate's value is computed by the same formula
whatever the layout, so a net stepped in a batch gives bit-for-bit what it gives alone.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from ..validation import MAX_MAGNITUDE
from .plan import Plan
from .tables import FACT_THRESHOLD, Tables

if TYPE_CHECKING:
    from .stepper import Stepper

_UM = np._core.umath if hasattr(np, "_core") else np.core.umath  # type: ignore[attr-defined]
CLIP = _UM.clip  # the clip ufunc itself: np.clip's Python wrapper costs more than the work
FAST = -1  # gate class: threshold with θ = 0 and minimum <= 0, i.e. clip(x, 0, maximum)
Op = Callable[[], Any]


@dataclass
class Part:
    """One net's place in a program: its tables, plan and stepper, the object its native modules
    receive, and where its rows start in the program's arrays."""

    t: Tables
    plan: Plan
    stepper: Stepper
    net: Any = None
    g: int = 0  # first gate row
    s: int = 0  # first slot row
    ds: int = 0  # first DataSource entry
    dt: int = 0  # first DataTarget entry
    act: int = 0  # first entry of the flat activator table


@dataclass
class Arrays:
    """The arrays a program reads and writes (views of the nets' own arrays, or a batch's)."""

    g_in: np.ndarray
    g_out: np.ndarray
    s_in: np.ndarray
    ds: np.ndarray
    dt: np.ndarray
    act: np.ndarray  # activator values, flat
    fixed: np.ndarray  # activators set through the API, flat


def own_arrays(t: Tables, plan: Plan) -> Arrays:
    """The arrays of one net, for a program of that net alone."""
    return Arrays(
        g_in=t.gates.inp[: plan.n_gates],
        g_out=t.gates.out[: plan.n_gates],
        s_in=t.slots.inp[: plan.n_slots],
        ds=t.io.ds_vals,
        dt=t.io.dt_vals,
        act=t.act.value.reshape(-1),
        fixed=t.act.fixed.reshape(-1),
    )


def gate_classes(t: Tables, n: int) -> np.ndarray:
    """The class of each of the first ``n`` gates: its f_act code, or FAST."""
    g = t.gates
    cls = g.fact[:n].astype(np.int8)
    cls[(cls == FACT_THRESHOLD) & (g.theta[:n] == 0.0) & (g.minimum[:n] <= 0.0)] = FAST
    return cls


def segments(idx: np.ndarray, max_runs: int = 4) -> list[slice | np.ndarray]:
    """``idx`` (sorted rows) as a few slices when it is made of a few runs, else itself."""
    if not idx.size:
        return []
    breaks = np.nonzero(np.diff(idx) != 1)[0]
    if len(breaks) >= max_runs:
        return [idx]
    starts = np.concatenate(([0], breaks + 1))
    ends = np.concatenate((breaks + 1, [idx.size]))
    return [slice(int(idx[a]), int(idx[b - 1]) + 1) for a, b in zip(starts, ends, strict=True)]


def fact_ops(
    code: int,
    x: np.ndarray,
    theta: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    out: np.ndarray,
) -> list[Op]:
    """Bound calls computing ``out = clip(f_act(x, θ), lo, hi)`` (types.f_act_scalar defines
    f_act; FAST is clip(x, 0, hi)). Sigmoid is 0.5·(1 + tanh(z/2)), which cannot overflow."""
    if code == FAST:
        return [partial(CLIP, x, np.zeros((), out.dtype), hi, out)]
    mask = np.zeros(out.shape, bool)
    ops: list[Op]
    if code == 0:  # threshold
        ops = [partial(np.greater_equal, x, theta, mask), partial(np.multiply, x, mask, out)]
    elif code == 1:  # sigmoid
        half, one = np.array(0.5, out.dtype), np.array(1.0, out.dtype)
        ops = [
            partial(np.subtract, x, theta, out),
            partial(np.multiply, out, half, out),
            partial(np.tanh, out, out),
            partial(np.add, out, one, out),
            partial(np.multiply, out, half, out),
        ]
    elif code == 2:  # tanh
        ops = [partial(np.subtract, x, theta, out), partial(np.tanh, out, out)]
    elif code == 3:  # relu
        zero = np.zeros((), out.dtype)
        ops = [partial(np.subtract, x, theta, out), partial(np.maximum, out, zero, out=out)]
    elif code == 4:  # absolute
        ops = [
            partial(np.absolute, x, out),
            partial(np.greater_equal, out, theta, mask),
            partial(np.multiply, out, mask, out),
        ]
    elif code == 5:  # step
        ops = [partial(np.greater_equal, x, theta, mask), partial(np.copyto, out, mask)]
    else:  # identity
        return [partial(CLIP, x, lo, hi, out)]
    ops.append(partial(CLIP, out, lo, hi, out))
    return ops


def class_ops(
    rows: np.ndarray,
    cls: np.ndarray,
    x: np.ndarray,
    theta: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    out: np.ndarray,
    gain: np.ndarray | None = None,
) -> list[Op]:
    """Bound calls computing ``out[r] = clip(f_act(x[r], θ[r]), lo[r], hi[r])`` (times
    ``gain[r]`` when given) for the rows ``rows``, class by class (``cls[r]``): a contiguous
    group works on views, a scattered one gathers, computes and scatters back."""
    ops: list[Op] = []
    if not rows.size:
        return ops
    for code in np.unique(cls[rows]).tolist():
        members = rows[cls[rows] == code]
        for seg in segments(members):
            if isinstance(seg, slice):
                o = out[seg]
                ops += fact_ops(code, x[seg], theta[seg], lo[seg], hi[seg], o)
                if gain is not None:
                    ops.append(partial(np.multiply, o, gain[seg], o))
                continue
            xs = np.empty(seg.size, x.dtype)
            os_ = np.empty(seg.size, out.dtype)
            ops.append(partial(np.take, x, seg, None, xs))
            ops += fact_ops(code, xs, theta[seg], lo[seg], hi[seg], os_)
            if gain is not None:
                ops.append(partial(np.multiply, os_, gain[seg].copy(), os_))
            ops.append(partial(np.put, out, seg, os_))
    return ops


def _cat(arrays: Sequence[np.ndarray], dtype: Any = np.int64) -> np.ndarray:
    return np.concatenate(arrays).astype(dtype) if arrays else np.zeros(0, dtype)


class Program:
    """The compiled step of one net or of a batch of nets (see the module docstring)."""

    def __init__(
        self,
        parts: Sequence[Part],
        arrays: Arrays,
        matvec: Any,
        mode: str | None = None,
        propagation: bool = True,
    ) -> None:
        self.parts = list(parts)
        self.a = arrays
        self.matvec = matvec
        self.dtype = arrays.g_out.dtype
        self.revs = [p.t.rev for p in parts]
        self.outs_seen: list[int] | None = None  # out_revs after the last full step
        self.out_seen = -1  # the same, for a program of one net
        self.ng, self.ns = arrays.g_out.size, arrays.s_in.size
        self._index()
        self.mode = mode or self.natural_mode()
        self.pre_full: list[Op] = []
        self.pre_fast: list[Op] = []
        self.mid: list[Op] = []
        self.natives = [p for p in parts if p.plan.natives]
        self.post_full: list[Op] = []
        self.post_fast: list[Op] = []
        if propagation:
            self._propagation()
        self._inputs()
        self._activators()
        self._kernels()
        self._gate_function()
        self._outputs()
        self.finish()

    # ------------------------------------------------------------------ layout
    def _index(self) -> None:
        parts, a = self.parts, self.a
        cat = _cat

        def pcat(name: str, off: str) -> np.ndarray:
            return cat([getattr(p.plan, name) + getattr(p, off) for p in parts])

        self.copy_g = pcat("copy_g", "g")
        self.copy_s = pcat("copy_s", "s")
        self.sens_g, self.sens_ds = pcat("sens_g", "g"), pcat("sens_ds", "ds")
        self.actfb_g, self.actfb_ds = pcat("actfb_g", "g"), pcat("actfb_ds", "ds")
        self.act_s, self.act_dt = pcat("act_s", "s"), pcat("act_dt", "dt")
        self.activ_s, self.activ_flat = pcat("activ_s", "s"), pcat("activ_flat", "act")
        self.g_actidx = pcat("g_actidx", "act")
        g = [p.t.gates for p in parts]
        n = [p.plan.n_gates for p in parts]
        self.theta = cat([x.theta[:k] for x, k in zip(g, n, strict=True)], float)
        self.minimum = cat([x.minimum[:k] for x, k in zip(g, n, strict=True)], float)
        self.maximum = cat([x.maximum[:k] for x, k in zip(g, n, strict=True)], float)
        self.amp = cat([x.amp[:k] for x, k in zip(g, n, strict=True)], float)
        self.cls = cat([gate_classes(p.t, k) for p, k in zip(parts, n, strict=True)], np.int8)
        self.use_activators = any(p.plan.use_activators for p in parts)
        # gates that do not copy a slot: sensors, actuators, kernels' and native modules'
        io = [self.sens_g, self.actfb_g]
        for p in parts:
            nodes, plan = p.t.nodes, p.plan
            for r in [idx for _, idx in plan.kernels] + [np.asarray(plan.natives, np.int64)]:
                for tname in {nodes.type[i] for i in r.tolist()}:
                    sel = r[[nodes.type[i] == tname for i in r.tolist()]]
                    k = len(p.t.types[tname].gates)
                    first = nodes.g0[sel].astype(np.int64) + p.g
                    io.append((first[:, None] + np.arange(k)[None, :]).reshape(-1))
        self.io_g = np.unique(np.concatenate(io)) if io else np.zeros(0, np.int64)
        self.dynamic_act = False
        self.in_degree = np.zeros(self.ns, np.int64)
        for p in parts:
            lt = p.t.links
            if lt.csr is not None:
                rows = lt.csr[0]
                self.in_degree[p.s : p.s + rows] += np.diff(lt.csr[2])
            if lt.pend_ids.size:
                self.in_degree += np.bincount(lt.pend_dst + p.s, minlength=self.ns)[: self.ns]
        if self.activ_s.size and np.any(self.in_degree[self.activ_s] > 0):
            self.dynamic_act = True
        # activators of this step when no activator node can receive input: fixed ones, and 0
        # where an activator node is (its slot has no link, so its input is 0)
        if not self.dynamic_act:
            self._static_table()
        self.gain = (self.amp * a.act[self.g_actidx]).astype(self.dtype)

    def _static_table(self) -> None:
        a = self.a
        for p in self.parts:
            if not p.plan.use_activators:
                np.copyto(p.t.act.value, p.t.act.fixed)
        np.copyto(a.act, a.fixed)
        if self.activ_flat.size:
            a.act[self.activ_flat] = 0.0
        for p in self.parts:
            p.t.act.rev += 1

    def natural_mode(self) -> str:
        """``slot`` when every copy gate's value depends on its slot alone (the same class, θ
        and bounds for all gates of a slot that can carry a value), else ``gate``."""
        cg, cs = self.copy_g, self.copy_s
        if not cg.size:
            return "gate"
        if not self.dynamic_act:
            keep = self.gain[cg] != 0
            cg, cs = cg[keep], cs[keep]
        order = np.argsort(cs, kind="stable")
        cg, cs = cg[order], cs[order]
        same = cs[1:] == cs[:-1]
        for arr in (self.cls, self.theta, self.minimum, self.maximum):
            v = arr[cg]
            if np.any(same & (v[1:] != v[:-1])):
                return "gate"
        return "slot"

    # ------------------------------------------------------------------ 1. propagation
    def _propagation(self) -> None:
        a, dt = self.a, self.dtype
        self.pre_full.append(partial(a.s_in.fill, 0))
        self.pre_fast.append(partial(a.s_in.fill, 0))
        parts = self.parts
        # the block-diagonal CSR matrix of every part's built links (entries in their order)
        if len(parts) == 1:
            lt = parts[0].t.links
            if lt.csr is not None and lt.csr[3].size:
                rows, cols, indptr, indices, data = lt.csr
                where = lt.pos[: lt.n].copy()
                csr = (rows, cols, indptr, indices, data)
                own = data.dtype == dt
            else:
                csr, where, own = None, None, True
            wheres = [where]
        else:
            ptrs, idxs, datas, wheres = [], [], [], []
            nnz = 0
            for p in parts:
                lt = p.t.links
                nsl = p.plan.n_slots
                if lt.csr is not None and lt.csr[3].size:
                    rows, _, indptr, indices, data = lt.csr
                    ptr = np.full(nsl, indptr[-1], np.int64)
                    ptr[:rows] = indptr[:rows]
                    ptrs.append(ptr + nnz)
                    idxs.append(indices.astype(np.int64) + p.g)
                    datas.append(data)
                    where = lt.pos[: lt.n].copy()
                    where[where >= 0] += nnz
                    nnz += indices.size
                else:
                    ptrs.append(np.full(nsl, nnz, np.int64))
                    where = np.full(lt.n, -1, np.int64)
                wheres.append(where)
            if nnz:
                indptr = np.concatenate(ptrs + [np.array([nnz])]).astype(np.int32)
                csr = (self.ns, self.ng, indptr, _cat(idxs, np.int32), _cat(datas, float))
            else:
                csr = None
            own = False
        if csr is not None and not own:
            csr = (*csr[:4], csr[4].astype(dt))
        full = self._matvec_op(csr) if csr is not None else None
        fast = full
        mirrors: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in parts]
        if csr is not None and not own:
            for k, where in enumerate(wheres):
                mirrors[k].append((csr[4], where))
        # the reduced matrix: without entries leaving gates whose gain is fixed at 0
        if csr is not None and not self.dynamic_act:
            rows, cols, indptr, indices, data = csr
            keep = self.gain[indices] != 0
            dropped = indices.size - int(np.count_nonzero(keep))
            if dropped * 8 >= indices.size:
                row_of = np.repeat(np.arange(rows), np.diff(indptr))
                counts = np.bincount(row_of[keep], minlength=rows)
                rptr = np.zeros(rows + 1, np.int32)
                np.cumsum(counts, out=rptr[1:])
                rdata = data[keep].astype(dt)
                newpos = np.full(indices.size, -1, np.int64)
                newpos[keep] = np.arange(rdata.size)
                fast = self._matvec_op((rows, cols, rptr, indices[keep], rdata))
                for k, where in enumerate(wheres):
                    w = np.full(where.size, -1, np.int64)
                    m = where >= 0
                    w[m] = newpos[where[m]]
                    mirrors[k].append((rdata, w))
        if full is not None:
            self.pre_full.append(full)
            self.pre_fast.append(fast)
        # links created since the last CSR build, added one by one
        ws, src, dst, owners = [], [], [], []
        base = 0
        for k, p in enumerate(parts):
            lt = p.t.links
            if lt.pend_ids.size:
                where = np.full(lt.n, -1, np.int64)
                where[lt.pend_ids] = base + np.arange(lt.pend_ids.size)
                base += lt.pend_ids.size
                ws.append(lt.w[lt.pend_ids])
                src.append(lt.pend_src.astype(np.int64) + p.g)
                dst.append(lt.pend_dst.astype(np.int64) + p.s)
                owners.append((k, where))
        if ws:
            pend_w = np.concatenate(ws).astype(dt)
            for k, where in owners:
                mirrors[k].append((pend_w, where))
            ps, pd = _cat(src), _cat(dst)
            g_out, s_in = a.g_out, a.s_in

            def pending() -> None:
                np.add.at(s_in, pd, pend_w * g_out[ps])

            self.pre_full.append(pending)
            self.pre_fast.append(pending)
        for p, pairs in zip(parts, mirrors, strict=True):
            p.t.links.mirror(self, pairs)

    def _matvec_op(self, csr: tuple) -> Op:
        rows, cols, indptr, indices, data = csr
        a = self.a
        x, y = a.g_out[:cols], a.s_in[:rows]
        if self.matvec is not None:
            return partial(self.matvec, rows, cols, indptr, indices, data, x, y)
        import scipy.sparse as sp

        m = sp.csr_matrix((data, indices, indptr), shape=(rows, cols), copy=False)

        def public() -> None:
            y[:] += m @ x

        return public

    # ------------------------------------------------------------------ 2. gate inputs
    def _inputs(self) -> None:
        a = self.a
        ops: list[Op] = []
        if self.mode == "gate" and self.copy_g.size:
            if self.copy_g.size == self.ng and np.array_equal(self.copy_g, np.arange(self.ng)):
                ops.append(partial(np.take, a.s_in, self.copy_s, None, a.g_in))
            else:
                cg, cs, g_in, s_in = self.copy_g, self.copy_s, a.g_in, a.s_in

                def copy() -> None:
                    g_in[cg] = s_in[cs]

                ops.append(copy)
        for g, d in ((self.sens_g, self.sens_ds), (self.actfb_g, self.actfb_ds)):
            if g.size:
                ops.append(partial(_gather, a.g_in, g, a.ds, d))
        self.pre_full += ops
        self.pre_fast += ops

    # ------------------------------------------------------------------ 3. activators
    def _activators(self) -> None:
        if not self.dynamic_act:
            table = self._static_table
            self.pre_full.append(table)
            return
        a = self.a
        activ_s, activ_flat, act, fixed = self.activ_s, self.activ_flat, a.act, a.fixed
        s_in, gain, amp, idx = a.s_in, self.gain, self.amp, self.g_actidx
        state: dict[str, Any] = {"key": None}
        self.refresh: list[Op] = []  # what depends on the gains (set by the gate function)
        parts, refresh = self.parts, self.refresh

        def activators() -> None:
            vals = s_in[activ_s]
            key = vals.tolist()
            if key == state["key"]:
                return
            np.copyto(act, fixed)
            # bounded like every configured number (docs/semantics.md, Activators): an
            # activator node fed by a gate it modulates would otherwise overflow
            act[activ_flat] = np.clip(vals, -MAX_MAGNITUDE, MAX_MAGNITUDE)
            state["key"] = key
            np.multiply(amp, act[idx], out=gain, casting="unsafe")
            for op in refresh:
                op()
            for p in parts:
                p.t.act.rev += 1

        def forget() -> None:
            state["key"] = None

        self.pre_full.append(forget)
        self.pre_full.append(activators)
        self.pre_fast.append(activators)

    # ------------------------------------------------------------------ 4. kernels
    def _kernels(self) -> None:
        for p in self.parts:
            if not p.plan.kernels:
                continue
            t = p.t
            ng, nsl = p.plan.n_gates, p.plan.n_slots
            s_in, g_in = t.slots.inp[:nsl], t.gates.inp[:ng]
            g_out = t.gates.out[:ng].view()
            g_out.flags.writeable = False
            for kernel, idx in p.plan.kernels:
                self.mid.append(partial(kernel.compute, idx, s_in, g_in, g_out))

    # ------------------------------------------------------------------ 5. gate function
    def _gate_function(self) -> None:
        a = self.a
        dt = self.dtype
        theta, lo, hi = (x.astype(dt) for x in (self.theta, self.minimum, self.maximum))
        gain = self.gain
        refresh = getattr(self, "refresh", None)
        ops: list[Op] = []
        if self.mode == "gate":
            ops += class_ops(np.arange(self.ng), self.cls, a.g_in, theta, lo, hi, a.g_out)
            if self.use_activators or not np.all(gain == 1):
                ops.append(partial(np.multiply, a.g_out, gain, a.g_out))
        else:
            # slot space: α once per slot, spread onto the gates with their gain as weights
            cg, cs = self.copy_g, self.copy_s
            if not self.dynamic_act:
                keep = gain[cg] != 0
                cg, cs = cg[keep], cs[keep]
            s_theta = np.zeros(self.ns, dt)
            s_lo = np.zeros(self.ns, dt)
            s_hi = np.ones(self.ns, dt)
            s_cls = np.full(self.ns, FAST, np.int8)
            s_theta[cs], s_lo[cs], s_hi[cs], s_cls[cs] = theta[cg], lo[cg], hi[cg], self.cls[cg]
            used = np.unique(cs)
            y = np.zeros(self.ns + 1, dt)  # the last entry stays 0: gates without a value read it
            if used.size and np.all(s_cls[used] == FAST):
                used = np.arange(self.ns)  # one call over every slot beats index groups
            ops += class_ops(used, s_cls, a.s_in, s_theta, s_lo, s_hi, y[: self.ns])
            src = np.full(self.ng, self.ns, np.intp)
            src[cg] = cs
            ops.append(partial(y.take, src, None, a.g_out, "clip"))
            if self.dynamic_act or not np.all(gain[cg] == 1):
                ops.append(partial(np.multiply, a.g_out, gain, a.g_out))
            io = self.io_g
            if io.size:
                io_gain = None
                if self.use_activators or not np.all(gain[io] == 1):
                    io_gain = gain[io].copy()
                    if refresh is not None:
                        refresh.append(partial(np.take, gain, io, None, io_gain))
                ops += self._io_ops(io, theta, lo, hi, io_gain)
        # every zero output is +0: numpy's clip and maximum give -0 or +0 for a -0 input
        # depending on the array's length (one element or a vectorised run), so a gate's sign
        # of zero would depend on its neighbours, and a net in a batch would differ from the
        # net alone; adding +0 maps -0 to +0 and leaves every other value as it is
        ops.append(partial(np.add, a.g_out, np.zeros((), dt), a.g_out))
        self.post_full += ops
        self.post_fast += ops

    def _io_ops(
        self,
        io: np.ndarray,
        theta: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        gain: np.ndarray | None,
    ) -> list[Op]:
        """The gates that do not copy a slot, in gate space (gathered: they are few)."""
        a = self.a
        xs = np.empty(io.size, self.dtype)
        out = np.empty(io.size, self.dtype)
        ops: list[Op] = [partial(np.take, a.g_in, io, None, xs)]
        ops += class_ops(np.arange(io.size), self.cls[io], xs, theta[io], lo[io], hi[io], out, None)
        if gain is not None:
            ops.append(partial(np.multiply, out, gain, out))
        ops.append(partial(np.put, a.g_out, io, out))
        return ops

    # ------------------------------------------------------------------ 6.-7. outputs
    def _outputs(self) -> None:
        a = self.a
        # every DataTarget is rewritten each step (0 where no actuator writes it); without
        # actuators they stay 0 after a full step
        if a.dt.size:
            self.post_full.append(partial(a.dt.fill, 0))
            if self.act_s.size:
                self.post_fast.append(partial(a.dt.fill, 0))
        if self.act_s.size:
            dt_, act_dt, s_in, act_s = a.dt, self.act_dt, a.s_in, self.act_s

            def actuators() -> None:
                np.add.at(dt_, act_dt, s_in[act_s])

            self.post_full.append(actuators)
            self.post_fast.append(actuators)
        for p in self.parts:
            if p.plan.assoc:
                op = partial(p.stepper.run_associators, p.plan.assoc)
                self.post_full.append(op)
                self.post_fast.append(op)

    # ------------------------------------------------------------------ running
    def current(self) -> bool:
        """Still the program of its nets' structure."""
        return [p.t.rev for p in self.parts] == self.revs

    def finish(self) -> None:
        """Join the bound calls into the lists ``run`` goes through."""
        self.full = self.pre_full + self.mid
        self.fast = self.pre_fast + self.mid
        if not self.natives:
            self.full += self.post_full
            self.fast += self.post_fast
        self.t0 = self.parts[0].t
        self.single = len(self.parts) == 1 and not self.natives

    def run(self) -> None:
        """One step of every part (the callers count the steps)."""
        if self.single:
            t = self.t0
            if t.out_rev == self.out_seen:
                for op in self.fast:
                    op()
            else:
                for op in self.full:
                    op()
                self.out_seen = t.out_rev
            return
        parts = self.parts
        outs = [p.t.out_rev for p in parts]
        full = outs != self.outs_seen
        for op in self.full if full else self.fast:
            op()
        if self.natives:
            post = self.post_full if full else self.post_fast
            for p in self.natives:
                p.stepper.run_natives(p.net, p.plan.natives)
            if not self.current():
                # a native module changed the structure: finish this step on the arrays it
                # left, with the old plan (the next step builds the new one)
                p = parts[0]
                post = Program(
                    parts, own_arrays(p.t, p.plan), self.matvec, self.mode, propagation=False
                ).post_full
                full = True
            for op in post:
                op()
        if full:
            self.outs_seen = [p.t.out_rev for p in parts]


def _gather(dst: np.ndarray, rows: np.ndarray, src: np.ndarray, idx: np.ndarray) -> None:
    dst[rows] = src[idx]


def _ramp(counts: np.ndarray) -> np.ndarray:
    """0, 1, ..., c-1 for each count c, concatenated."""
    if not counts.size:
        return np.zeros(0, np.int64)
    total = int(counts.sum())
    starts = np.repeat(np.cumsum(counts) - counts, counts)
    return np.arange(total) - starts
