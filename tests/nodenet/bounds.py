"""How far one step of the engine may be from the float64 reference (docs/semantics.md
"Number type"), in either number type.

The differential test starts every step from the reference's values (rounded to float32 in a
float32 net) and compares after it. A value then differs by rounding only, and rounding is
relative to the **terms** a value is computed from, not to the value: a slot that sums 1.5e6 +
1.5e6 - 3e6 + 10.5 is 10.5, but float32 has steps of 0.125 at 1.5e6 (and float64 adds the terms
in another order than the reference). So every value gets a magnitude M, the size of what it was
computed from, and may differ by ``tol · (1 + M)``:

* a slot: |in| + Σ|ω·out| over its links;
* a gate input x: |x| plus the magnitudes of the slots it is computed from;
* a gate output act · amp · clip(f(x, θ)): f has slope ≤ 1 except at a jump, so
  |out| + |amp| · (|act| · (1 + M(x)) + (1 + M(act) + |act|) · max(|min|, |max|));
* an activator fed by a node, a DataTarget: the magnitudes of the slots they sum;
* a learned weight: |ω| + rate · ((1 + M(a)) · co + |a| · (s · (1 + M(t)) + t · (1 + M(s)))),
  co = s · t, for each associator that learns it.

Where the definition jumps (threshold, step and absolute at θ; an associator's a > 0; the
scaler's failure at in(aux) > 1.5), a value within its bound of the jump may fall on either
side, so the values that depend on it in this step are not compared (``None``). A built-in
node's input made of terms exact in both types (``reference.exact``) is the same number in both,
so its ties with θ are compared.
"""

from __future__ import annotations

from .reference import Reference, exact

JUMPS = ("threshold", "step", "absolute")  # activation functions with a jump at θ
SCALER_LIMIT = 1.5  # tests/nodenet/helpers.py: the scaler fails when in(aux) > 1.5


class Bounds:
    """Allowed |engine − reference| of every value after one step of ``ref`` from equal state."""

    def __init__(self, ref: Reference, tol: float) -> None:
        self.ref = ref
        self.tol = tol
        self.gate_mag: dict[tuple[str, str], float] = {}
        self.unsure_gates: set[tuple[str, str]] = set()
        self.natives_unsure = False
        # the associators in creation order: every learned weight's bound looks at them
        self._assocs = [(u, n) for u, n in ref.nodes.items() if n.type == "associator"]
        for uid in ref.nodes:
            self._gates(uid)

    def _slot_m(self, uid: str, slot: str) -> float:
        node = self.ref.nodes[uid]
        return abs(node.slots.get(slot, 0.0)) + self.ref.slot_mag.get(uid, {}).get(slot, 0.0)

    def _input_m(self, uid: str, gate: str) -> float:
        """Magnitude of the gate input x of ``uid.gate`` in the last step."""
        node = self.ref.nodes[uid]
        x = abs(self.ref.gate_x.get(uid, {}).get(gate, 0.0))
        if node.type in ("register", "concept"):
            return x + self._slot_m(uid, "gen")
        if node.type == "scaler":  # out = k·in(gen); gen = previous out + in(aux)
            k = abs(float(node.params.get("k", 0.5)))
            slots = sum(self._slot_m(uid, s) for s in node.slots)
            return x + (1.0 + k) * slots + abs(node.gates["out"]["out"])
        if node.type == "clock":  # 1 - previous gen + in(gen)
            return x + 1.0 + abs(node.gates["gen"]["out"]) + self._slot_m(uid, "gen")
        return x  # sensors and actuators read a DataSource, exact in both types

    def _exact_input(self, uid: str, x: float) -> bool:
        """The gate input is the same number in both types (a tie with θ is a real tie and is
        compared): a built-in type's slot of exact terms, or a DataSource value exact in both.
        A native module's input is never taken as exact."""
        node = self.ref.nodes[uid]
        if node.type in ("register", "concept"):
            return self.ref.slot_exact.get(uid, {}).get("gen", False)
        return node.type in ("sensor", "actuator") and exact(x)

    def _gates(self, uid: str) -> None:
        ref, tol = self.ref, self.tol
        rnode = ref.nodes[uid]
        if rnode.type == "scaler":
            aux = rnode.slots.get("aux", 0.0)
            if abs(aux - SCALER_LIMIT) <= tol * (1.0 + self._slot_m(uid, "aux")):
                self.natives_unsure = True  # it may fail in one type and not in the other
                self.unsure_gates.update((uid, g) for g in rnode.gates)
        for g, gp in rnode.gates.items():
            mx = self._input_m(uid, g)
            x = ref.gate_x.get(uid, {}).get(g)
            if x is not None and gp["fact"] in JUMPS and not self._exact_input(uid, x):
                xv = abs(x) if gp["fact"] == "absolute" else x
                if abs(xv - float(gp["theta"])) <= tol * (1.0 + mx):
                    self.unsure_gates.add((uid, g))
            key = (rnode.ns, g)
            act = abs(ref.activator_values.get(key, 1.0))
            act_m = ref.act_mag.get(key, 0.0)
            clip = max(abs(float(gp["minimum"])), abs(float(gp["maximum"])))
            amp = abs(float(gp["amp"]))
            m = abs(gp["out"]) + amp * (act * (1.0 + mx) + (1.0 + act_m + act) * clip)
            self.gate_mag[(uid, g)] = m

    # ------------------------------------------------------------------ allowed differences
    def slot(self, uid: str, slot: str) -> float:
        return self.tol * (1.0 + self._slot_m(uid, slot))

    def gate(self, uid: str, gate: str) -> float | None:
        """None: the gate's input is within rounding of a jump."""
        if (uid, gate) in self.unsure_gates:
            return None
        return self.tol * (1.0 + self.gate_mag[(uid, gate)])

    def activator(self, ns: str, gate_type: str, value: float) -> float:
        return self.tol * (1.0 + abs(value) + self.ref.act_mag.get((ns, gate_type), 0.0))

    def datatarget(self, ns: str, name: str, value: float) -> float:
        ref = self.ref
        m = abs(value)
        for uid, node in ref.nodes.items():
            if node.type == "actuator" and node.params.get("datatarget") == name:
                if ref.io_owner(node.ns) == ns:
                    m += self._slot_m(uid, "gen")
        return self.tol * (1.0 + m)

    def weight(self, lid: int) -> float | None:
        """None: an associator's decision to learn, or a gate it reads, is at a jump."""
        ref, tol = self.ref, self.tol
        lk = ref.links[lid]
        src, dst = ref.nodes[lk.source], ref.nodes[lk.target]
        m = abs(lk.weight)
        for auid, assoc in self._assocs:
            if src.ns != assoc.ns or dst.ns != assoc.ns:
                continue
            a = assoc.slots["gen"]
            a_m = self._slot_m(auid, "gen")
            if abs(a) <= tol * (1.0 + a_m):
                return None
            if a < 0.0:
                continue
            if (lk.source, lk.gate) in self.unsure_gates:
                return None
            s = max(src.gates[lk.gate]["out"], 0.0)
            s_m = self.gate_mag.get((lk.source, lk.gate), 0.0)
            if "gen" in dst.gates:
                if (lk.target, "gen") in self.unsure_gates:
                    return None
                t = max(dst.gates["gen"]["out"], 0.0)
                t_m = self.gate_mag.get((lk.target, "gen"), 0.0)
            else:
                t, t_m = 0.0, 0.0
            rate = float(assoc.params["rate"])
            m += rate * ((1.0 + a_m) * s * t + abs(a) * (s * (1.0 + t_m) + t * (1.0 + s_m)))
        return tol * (1.0 + m)
