"""The value part of :class:`~core.nodenet.Nodenet`'s public API: gate and slot values and
parameters, activators, and the DataSources/DataTargets the world reads and writes."""

from __future__ import annotations

import threading
from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from ..validation import describe
from . import checks
from .errors import NodenetError
from .tables import ROOT, Tables
from .types import ACTIVATION_FUNCTIONS, FACT_CODE, GateDefaults, NodeType


class ValueRows(NamedTuple):
    """Where the values of some nodes live (``Nodenet.value_rows``): for each node the gate
    row of its activation (or -1) and the slot row used when it has no gate (or -1), then
    every gate row and slot row of the nodes in order (the type's gate and slot order)."""

    act_gate: np.ndarray
    act_slot: np.ndarray
    gates: np.ndarray
    slots: np.ndarray


class ValueMethods:
    """Gate and slot values, activators and world I/O (mixed into
    :class:`~core.nodenet.Nodenet`)."""

    lock: threading.RLock
    types: dict[str, NodeType]
    _t: Tables

    # ------------------------------------------------------------------ gates and slots
    def _gate(self, uid: str, gate: str) -> int:
        return self._t.gate_index(self._t.node(uid), gate)

    def gate(self, uid: str, gate: str = "gen") -> float:
        """The gate's output after the last step."""
        with self.lock:
            return float(self._t.gates.out[self._gate(uid, gate)])

    def slot(self, uid: str, slot: str = "gen") -> float:
        """The slot's summed input of the last step."""
        with self.lock:
            return float(self._t.slots.inp[self._t.slot_index(self._t.node(uid), slot)])

    def _values(self, uid: str, end: str) -> dict[str, float]:
        t = self._t
        i = t.node(uid)
        first = int((t.nodes.g0 if end == "gates" else t.nodes.s0)[i])
        values = t.gates.out if end == "gates" else t.slots.inp
        names = getattr(t.types[t.nodes.type[i]], end)
        return {n: float(values[first + k]) for k, n in enumerate(names)}

    def gates(self, uid: str) -> dict[str, float]:
        """Every gate's output after the last step, in the type's gate order."""
        with self.lock:
            return self._values(uid, "gates")

    def slots(self, uid: str) -> dict[str, float]:
        """Every slot's summed input of the last step, in the type's slot order."""
        with self.lock:
            return self._values(uid, "slots")

    def activation(self, uid: str) -> float:
        """A node's activation: its gen gate if it has one, else its first gate or slot."""
        with self.lock:
            t = self._t
            i = t.node(uid)
            nt = t.types[t.nodes.type[i]]
            if "gen" in nt.gates:
                return float(t.gates.out[t.gate_index(i, "gen")])
            if nt.gates:
                return float(t.gates.out[int(t.nodes.g0[i])])
            if nt.slots:
                return float(t.slots.inp[int(t.nodes.s0[i])])
            return 0.0

    def value_rows(self, uids: list[str]) -> ValueRows:
        """The rows of ``uids``' activations, gates and slots, for ``read_values``. Rows never
        move, so they stay valid while these nodes live (a front end computes them when it
        lays out a node space and reads values every step as three array lookups)."""
        with self.lock:
            t = self._t
            ag, asl, gates, slots = [], [], [], []
            for u in uids:
                i = t.node(u)
                nt = t.types[t.nodes.type[i]]
                g0, s0 = int(t.nodes.g0[i]), int(t.nodes.s0[i])
                gates.extend(range(g0, g0 + len(nt.gates)))
                slots.extend(range(s0, s0 + len(nt.slots)))
                if nt.gates:
                    ag.append(g0 + nt.gates.index("gen") if "gen" in nt.gates else g0)
                    asl.append(-1)
                else:
                    ag.append(-1)
                    asl.append(s0 if nt.slots else -1)
            i64 = np.int64
            return ValueRows(
                np.asarray(ag, i64),
                np.asarray(asl, i64),
                np.asarray(gates, i64),
                np.asarray(slots, i64),
            )

    def read_values(self, rows: ValueRows) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Activations, gate outputs and slot inputs at ``rows`` after the last step (the
        values ``activation``, ``gates`` and ``slots`` give one node at a time)."""
        with self.lock:
            g, s = self._t.gates.out, self._t.slots.inp
            act = np.zeros(len(rows.act_gate))
            m = rows.act_gate >= 0
            act[m] = g[rows.act_gate[m]]
            m = rows.act_slot >= 0
            act[m] = s[rows.act_slot[m]]
            return act, g[rows.gates].astype(float), s[rows.slots].astype(float)

    def gate_params(self, uid: str, gate: str = "gen") -> dict[str, Any]:
        """The gate's parameters (theta, minimum, maximum, amp, fact) as a dict."""
        with self.lock:
            g = self._gate(uid, gate)
            gt = self._t.gates
            return {
                "theta": float(gt.theta[g]),
                "minimum": float(gt.minimum[g]),
                "maximum": float(gt.maximum[g]),
                "amp": float(gt.amp[g]),
                "fact": ACTIVATION_FUNCTIONS[int(gt.fact[g])],
            }

    def set_gate_params(self, uid: str, gate: str = "gen", **params: Any) -> None:
        """Set θ (``theta``), ``minimum``, ``maximum``, ``amp`` and/or ``fact`` of one gate."""
        with self.lock:
            g = self._gate(uid, gate)
            new = self.gate_params(uid, gate)
            for k, v in params.items():
                if k == "fact":
                    if not isinstance(v, str) or v not in FACT_CODE:
                        raise NodenetError(
                            f"unknown activation function {v!r}; "
                            f"known: {', '.join(ACTIVATION_FUNCTIONS)}"
                        )
                    new[k] = v
                elif k in ("theta", "minimum", "maximum", "amp"):
                    new[k] = checks.finite(v, f"gate parameter {k!r} of {uid}.{gate}")
                else:
                    raise NodenetError(
                        f"unknown gate parameter {k!r}; known: theta, minimum, maximum, amp, fact"
                    )
            if new["minimum"] > new["maximum"]:
                raise NodenetError(
                    f"gate {uid}.{gate}: minimum {new['minimum']} is above maximum {new['maximum']}"
                )
            t = self._t
            gt = t.gates
            gt.theta[g] = new["theta"]
            gt.minimum[g] = new["minimum"]
            gt.maximum[g] = new["maximum"]
            gt.amp[g] = new["amp"]
            code = FACT_CODE[new["fact"]]
            if code != gt.fact[g]:
                gt.fact[g] = code
                t.plan_rev += 1
            t.params_rev += 1
            t.version += 1

    def gate_defaults(self, uid: str, gate: str) -> GateDefaults:
        """The gate parameters a new node of this node's type starts with."""
        with self.lock:
            i = self._t.node(uid)
            self._t.gate_index(i, gate)
            return self.types[self._t.nodes.type[i]].defaults_for(gate)

    def set_gate_output(self, uid: str, gate: str, value: float) -> None:
        """Set a gate's current output directly (it is recomputed by the next step)."""
        with self.lock:
            g = self._gate(uid, gate)
            self._t.gates.out[g] = checks.finite(value, f"gate {uid}.{gate}", bounded=False)
            self._t.out_rev += 1  # the next step must not assume any output is still 0

    def set_slot_input(self, uid: str, slot: str, value: float) -> None:
        """Set a slot's current input directly (it is recomputed by the next step); loading a
        saved state uses this."""
        with self.lock:
            s = self._t.slot_index(self._t.node(uid), slot)
            self._t.slots.inp[s] = checks.finite(value, f"slot {uid}.{slot}", bounded=False)

    # ------------------------------------------------------------------ activators
    def set_activator(self, nodespace: str | None, gate_type: str, value: float) -> None:
        """Set the activator of ``gate_type`` in a node space (activator nodes override it)."""
        with self.lock:
            t = self._t
            ns = t.space(nodespace)
            code = t.gate_type_code(gate_type)
            v = checks.finite(value, f"activator {gate_type!r}")
            t.act.fixed[ns, code] = v
            t.act.value[ns, code] = v
            t.act.fixed_rev += 1
            t.plan_rev += 1
            t.version += 1

    def activator(self, nodespace: str | None, gate_type: str) -> float:
        """The activator value of ``gate_type`` used in the last step."""
        with self.lock:
            t = self._t
            return float(t.act.value[t.space(nodespace), t.gate_type_code(gate_type)])

    def activators(self, nodespace: str | None) -> dict[str, float]:
        """The set (non-default) activators of a node space, by gate type."""
        with self.lock:
            t = self._t
            row = t.act.fixed[t.space(nodespace)]
            return {g: float(row[c]) for g, c in t.gate_types.code.items() if row[c] != 1.0}

    def clear_activator(self, nodespace: str | None, gate_type: str) -> None:
        """Back to the default: the gate type propagates (factor 1)."""
        self.set_activator(nodespace, gate_type, 1.0)

    # ------------------------------------------------------------------ world I/O
    def datasource_names(self) -> list[str]:
        """Names read by sensors and by actuators' feedback, sorted."""
        with self.lock:
            nodes = self._t.nodes
            names = set()
            for i in nodes.live():
                kind = self.types[nodes.type[i]].kind
                p = nodes.params[i]
                if kind == "sensor" and p["datasource"]:
                    names.add(p["datasource"])
                elif kind == "actuator" and (p["datasource"] or p["datatarget"]):
                    names.add(p["datasource"] or p["datatarget"])
            return sorted(names)

    def datatarget_names(self) -> list[str]:
        """The names of every DataTarget an actuator of the net writes."""
        with self.lock:
            nodes = self._t.nodes
            return sorted(
                {
                    nodes.params[i]["datatarget"]
                    for i in nodes.live()
                    if self.types[nodes.type[i]].kind == "actuator"
                    and nodes.params[i]["datatarget"]
                }
            )

    def set_datasources(self, values: Mapping[str, float], nodespace: str | None = ROOT) -> None:
        """Write DataSource values for the next step (of ``nodespace``'s I/O tables)."""
        with self.lock:
            t = self._t
            ns = t.space(nodespace)
            if not t.spaces.io[ns]:
                raise NodenetError(f"node space {nodespace!r} has no DataSources of its own")
            checked = []
            for name, v in values.items():
                # "" means "no DataSource" (such sensors read 0), so it cannot be written
                if not isinstance(name, str) or not name:
                    raise NodenetError(
                        f"DataSource names must be non-empty strings, got {describe(name)}"
                    )
                checked.append((name, checks.finite(v, f"DataSource {name!r}")))
            io = t.io
            for name, v in checked:
                k = io.ds_index(ns, name)
                io.ds_vals[k] = v

    def datasource(self, name: str, nodespace: str | None = ROOT) -> float:
        """The current value of a DataSource (of ``nodespace``'s DataSources)."""
        with self.lock:
            io = self._t.io
            k = io.ds_keys.get((self._t.space(nodespace), name))
            return 0.0 if k is None else float(io.ds_vals[k])

    def datasources(self) -> dict[str, dict[str, float]]:
        """Every non-zero DataSource value, by owning node space and name."""
        with self.lock:
            t = self._t
            out: dict[str, dict[str, float]] = {}
            for (ns, name), k in sorted(t.io.ds_keys.items()):
                v = float(t.io.ds_vals[k])
                if name and v != 0.0 and t.spaces.alive[ns]:
                    out.setdefault(t.spaces.uid[ns], {})[name] = v
            return out

    def datatargets(self, nodespace: str | None = ROOT) -> dict[str, float]:
        """What actuators wrote in the last step, summed per DataTarget name."""
        with self.lock:
            io = self._t.io
            ns = self._t.space(nodespace)
            return {
                name: float(io.dt_vals[k])
                for (owner, name), k in io.dt_keys.items()
                if owner == ns and name
            }
