"""Many nets at once: K independent nets stepped as one block-diagonal program (docs/engine.md
"Many nets at once").

A :class:`BatchStepper` lays the dynamic arrays of its nets (gate inputs and outputs, slot
inputs, DataSources, DataTargets, activators) side by side in one set of arrays and gives each
net views of its block, so the net reads and writes what the batch computes and nothing is
copied per step. One :class:`~core.nodenet.program.Program` then steps every net of a group in
one sparse product and one pass of the gate function: the weight matrix is block-diagonal, the
index groups are the nets' own shifted by their blocks' offsets, and every value is computed
by the formula it gets when its net steps alone, so the results are bit-for-bit the same.

Nets are grouped by what decides their formulas (number type; gate function in slot or gate
space; activators fixed or fed by links); each group is one program. Nets with native modules
are stepped alone, one after another (a native module is Python per node that may change its
net's structure in the middle of a step); :attr:`BatchStepper.alone` names them and why.
"""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .errors import NodenetError
from .program import Arrays, Part, Program

if TYPE_CHECKING:
    from .net import Nodenet


def unsupported(net: Nodenet) -> str | None:
    """Why ``net`` cannot be stepped in a batch, or None."""
    plan = net._stepper.current_plan()
    if plan.natives:
        t = net._t
        names = sorted({t.nodes.type[i] for i in plan.natives})
        return f"native modules ({', '.join(names)}) run Python per node and may change the net"
    return None


class BatchStepper:
    """Steps K independent nets (same or different structure) as block-diagonal programs.

    ``step(n)`` advances every net by ``n`` steps with the same results as ``net.step(n)`` on
    each; nets that cannot be batched (:func:`unsupported`) are stepped alone and listed in
    :attr:`alone` (index -> reason). A net may be in one batch at a time: a batch that meets a
    net another batch took rebuilds itself, which costs time but never changes a result.
    """

    def __init__(self, nets: Sequence[Nodenet]) -> None:
        nets = list(nets)
        if len({id(n) for n in nets}) != len(nets):
            raise NodenetError("a net appears twice in the batch")
        self.nets = nets
        self.alone: dict[int, str] = {}
        self.programs: list[Program] = []
        self._batched: list[Nodenet] = []
        self._singles: list[Nodenet] = []
        self._revs: list[int] | None = None

    @property
    def groups(self) -> list[list[int]]:
        """The indices of the nets each program steps (after the first step)."""
        index = {id(n): k for k, n in enumerate(self.nets)}
        return [[index[id(p.net)] for p in prog.parts] for prog in self.programs]

    def step(self, n: int = 1) -> None:
        """Advance every net by ``n`` steps."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise NodenetError(f"number of steps must be a non-negative integer, got {n!r}")
        with contextlib.ExitStack() as stack:
            for net in self.nets:
                stack.enter_context(net.lock)
            for _ in range(int(n)):
                self._step()

    def _step(self) -> None:
        revs = [net._t.rev for net in self.nets]
        if revs != self._revs:
            self._build()
        for prog in self.programs:
            prog.run()
        for net in self._batched:
            net.step_count += 1
        for net in self._singles:
            net._stepper.steps(net, 1)

    # ------------------------------------------------------------------ building
    def _build(self) -> None:
        self.alone = {}
        groups: dict[tuple, list[Nodenet]] = {}
        for k, net in enumerate(self.nets):
            reason = unsupported(net)
            if reason is not None:
                self.alone[k] = reason
                continue
            own = net._stepper.current_program()
            key = (own.dtype.name, own.mode, own.dynamic_act)
            groups.setdefault(key, []).append(net)
        self.programs, self._batched = [], []
        self._singles = [self.nets[k] for k in sorted(self.alone)]
        for (_, mode, _), members in groups.items():
            if len(members) == 1:
                self._singles.append(members[0])
                continue
            self.programs.append(self._program(members, mode))
            self._batched += members
        self._revs = [net._t.rev for net in self.nets]

    def _program(self, members: list[Nodenet], mode: str) -> Program:
        """Lay the members' dynamic arrays side by side, give each its block as views, and
        compile one program over them."""
        plans = [net._stepper.prepare() for net in members]
        ts = [net._t for net in members]
        dt = ts[0].dtype
        g_in = np.concatenate([t.gates.inp[: p.n_gates] for t, p in zip(ts, plans, strict=True)])
        g_out = np.concatenate([t.gates.out[: p.n_gates] for t, p in zip(ts, plans, strict=True)])
        s_in = np.concatenate([t.slots.inp[: p.n_slots] for t, p in zip(ts, plans, strict=True)])
        ds = np.concatenate([t.io.ds_vals for t in ts])
        dts = np.concatenate([t.io.dt_vals for t in ts])
        act = np.concatenate([t.act.value.reshape(-1) for t in ts])
        fixed = np.concatenate([t.act.fixed.reshape(-1) for t in ts])
        parts = []
        g = s = d = e = a = 0
        for net, t, p in zip(members, ts, plans, strict=True):
            ng, nsl = p.n_gates, p.n_slots
            nd, ne, na = t.io.ds_vals.size, t.io.dt_vals.size, t.act.value.size
            gates, slots = t.gates, t.slots
            # the net's rows end where its block ends: creating rows makes it copy its arrays
            # (and so leave the batch, which notices by the net's rev)
            gates.n = gates.cap = ng
            slots.n = slots.cap = nsl
            gates.inp, gates.out = g_in[g : g + ng], g_out[g : g + ng]
            for attr in ("node", "type", "theta", "minimum", "maximum", "amp", "fact"):
                setattr(gates, attr, getattr(gates, attr)[:ng])
            slots.inp = s_in[s : s + nsl]
            slots.node, slots.type = slots.node[:nsl], slots.type[:nsl]
            t.io.ds_vals, t.io.dt_vals = ds[d : d + nd], dts[e : e + ne]
            t.act.value = act[a : a + na].reshape(t.act.value.shape)
            t.touch()  # the net's own compiled step (if any) used the old arrays
            parts.append(
                Part(t=t, plan=p, stepper=net._stepper, net=net, g=g, s=s, ds=d, dt=e, act=a)
            )
            g, s, d, e, a = g + ng, s + nsl, d + nd, e + ne, a + na
        arrays = Arrays(g_in=g_in, g_out=g_out, s_in=s_in, ds=ds, dt=dts, act=act, fixed=fixed)
        assert g_in.dtype == dt
        return Program(parts, arrays, members[0]._stepper.matvec, mode)
