"""A reference stepper for node nets, written from docs/semantics.md with plain Python loops.

It copies a :class:`Nodenet`'s structure and state through the public API, then steps its own
copy. Edits are mirrored with the ``add_*`` / ``delete_*`` / ``set_*`` methods, so the reference
keeps its own structure and never re-reads the engine's state after the initial copy. Used only
by tests; clarity over speed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from core.nodenet import Nodenet, NodeType

STANDARD_TYPES = ("register", "concept", "sensor", "actuator", "activator", "associator")
NINE_GATES = ("gen", "por", "ret", "sub", "sur", "cat", "exp", "sym", "ref")

# Slots and gates of the standard types (paper §2.1), independent of core/nodenet/types.py.
STANDARD_SHAPE: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "register": (("gen",), ("gen",)),
    "concept": (("gen",), NINE_GATES),
    "sensor": ((), ("gen",)),
    "actuator": (("gen",), ("gen",)),
    "activator": (("gen",), ()),
    "associator": (("gen",), ()),
}
STANDARD_PARAMS: dict[str, dict[str, Any]] = {
    "register": {},
    "concept": {},
    "sensor": {"datasource": ""},
    "actuator": {"datatarget": "", "datasource": ""},
    "activator": {"gate_type": "gen"},
    "associator": {"rate": 0.1, "max_weight": 1.0},
}


def f_act(name: str, x: float, theta: float) -> float:
    """α = f_act(in, θ), literally as tabulated in docs/semantics.md."""
    if name == "threshold":
        return x if x >= theta else 0.0
    if name == "sigmoid":
        z = x - theta
        # 1/(1+e^-z), written so that e^-z cannot overflow for very negative z
        return 1.0 / (1.0 + math.exp(-z)) if z >= 0 else math.exp(z) / (1.0 + math.exp(z))
    if name == "tanh":
        return math.tanh(x - theta)
    if name == "relu":
        return max(0.0, x - theta)
    if name == "absolute":
        return abs(x) if abs(x) >= theta else 0.0
    if name == "step":
        return 1.0 if x >= theta else 0.0
    if name == "identity":
        return x
    raise KeyError(name)


def exact(v: float) -> bool:
    """A multiple of 2⁻¹⁶ below 2⁷: a sum of such terms whose magnitudes add up to less than
    2⁷ is exact in float32 and float64, in any order (24 bits of mantissa suffice)."""
    return abs(v) < 128.0 and (v * 65536.0).is_integer()


def default_gate(type_name: str, gate: str, ntype: NodeType | None = None) -> dict[str, Any]:
    """The default gate parameters of the table in docs/semantics.md."""
    if type_name in STANDARD_TYPES:
        theta = -1.0 if type_name in ("sensor", "actuator") else 0.0
        return {"theta": theta, "minimum": -1.0, "maximum": 1.0, "amp": 1.0, "fact": "threshold"}
    assert ntype is not None
    return ntype.defaults_for(gate).as_dict()


@dataclass
class RNode:
    """One node of the reference copy."""

    uid: str
    type: str
    ns: str
    params: dict[str, Any]
    slots: dict[str, float]
    gates: dict[str, dict[str, Any]]  # gate -> {theta, minimum, maximum, amp, fact, out}


@dataclass
class RLink:
    """One link: source gate -> target slot, weight and st."""

    source: str
    gate: str
    target: str
    slot: str
    weight: float
    st: tuple[float, float, float, float]


@dataclass
class RNodespace:
    parent: str | None
    own_io: bool


class RNodeView:
    """The reference's stand-in for the engine's NodeView (what a native function sees)."""

    def __init__(self, ref: Reference, node: RNode, gate_in: dict[str, float]) -> None:
        self._ref, self._node, self._gate_in = ref, node, gate_in

    @property
    def uid(self) -> str:
        return self._node.uid

    @property
    def params(self) -> dict[str, Any]:
        return self._node.params

    @property
    def nodespace(self) -> str:
        return self._node.ns

    def slot(self, name: str) -> float:
        return self._node.slots[name]

    def gate(self, name: str) -> float:
        return self._node.gates[name]["out"]  # still the previous step's output

    def set_gate(self, name: str, value: float) -> None:
        if name not in self._node.gates:
            raise KeyError(name)
        if not math.isfinite(value):
            raise ValueError(f"gate {name!r} must be finite")
        self._gate_in[name] = float(value)


@dataclass
class Reference:
    """A plain-Python copy of a node net that steps by docs/semantics.md."""

    nodespaces: dict[str, RNodespace] = field(default_factory=dict)
    nodes: dict[str, RNode] = field(default_factory=dict)  # in creation order
    links: dict[int, RLink] = field(default_factory=dict)
    fixed_activators: dict[tuple[str, str], float] = field(default_factory=dict)
    activator_values: dict[tuple[str, str], float] = field(default_factory=dict)
    datasources: dict[tuple[str, str], float] = field(default_factory=dict)
    datatargets: dict[tuple[str, str], float] = field(default_factory=dict)
    native_types: dict[str, NodeType] = field(default_factory=dict)
    native_errors: list[str] = field(default_factory=list)
    step_count: int = 0
    # Bookkeeping of the last step for the differential test's error bounds (tests/nodenet/bounds.py):
    # per slot the sum of |ω·out| of its terms, per activator fed by a node that node's sum, and
    # every gate's input x before the gate function.
    slot_mag: dict[str, dict[str, float]] = field(default_factory=dict)
    act_mag: dict[tuple[str, str], float] = field(default_factory=dict)
    gate_x: dict[str, dict[str, float]] = field(default_factory=dict)
    slot_exact: dict[str, dict[str, bool]] = field(default_factory=dict)  # see ``exact``

    # ------------------------------------------------------------------ copying
    @classmethod
    def from_net(cls, net: Nodenet) -> Reference:
        """Copy structure and state of ``net`` through its public API.

        DataSource values are copied for the names in use (``datasource_names``): the API does
        not list other names, so mirror ``set_datasources`` calls for names used only later.
        """
        ref = cls(step_count=net.step_count)
        ref.native_types = {n: t for n, t in net.types.items() if t.kind == "native"}
        for ns in net.nodespaces():
            info = net.nodespace(ns)
            ref.nodespaces[ns] = RNodespace(info.parent, net.nodespace_owns_io(ns))
            for gt, v in net.activators(ns).items():
                ref.fixed_activators[(ns, gt)] = v
        for uid in net.nodes():
            info = net.node(uid)
            t = net.node_type(uid)
            gates = {}
            for g in t.gates:
                gates[g] = dict(net.gate_params(uid, g), out=net.gate(uid, g))
            slots = {s: net.slot(uid, s) for s in t.slots}
            ref.nodes[uid] = RNode(uid, info.type, info.nodespace, info.params, slots, gates)
        for lid in net.links():
            li = net.link_info(lid)
            ref.links[lid] = RLink(li.source, li.gate, li.target, li.slot, li.weight, li.st)
        for ns, rns in ref.nodespaces.items():
            if rns.own_io:
                for name in net.datasource_names():
                    ref.datasources[(ns, name)] = net.datasource(name, ns)
                for name, v in net.datatargets(ns).items():
                    ref.datatargets[(ns, name)] = v
        return ref

    # ------------------------------------------------------------------ mirrored edits
    def add_nodespace(self, uid: str, parent: str, own_io: bool) -> None:
        self.nodespaces[uid] = RNodespace(parent, own_io)

    def delete_nodespace(self, uid: str) -> None:
        doomed = {uid}
        changed = True
        while changed:  # collect the whole subtree
            changed = False
            for k, rns in self.nodespaces.items():
                if rns.parent in doomed and k not in doomed:
                    doomed.add(k)
                    changed = True
        for n in [n.uid for n in self.nodes.values() if n.ns in doomed]:
            self.delete_node(n)
        for k in doomed:
            del self.nodespaces[k]
        for key in [k for k in self.fixed_activators if k[0] in doomed]:
            del self.fixed_activators[key]

    def add_node(
        self, uid: str, type_name: str, ns: str, params: Mapping[str, Any] | None = None
    ) -> None:
        if type_name in STANDARD_TYPES:
            slots, gates = STANDARD_SHAPE[type_name]
            pars = dict(STANDARD_PARAMS[type_name])
            ntype = None
        else:
            ntype = self.native_types[type_name]
            slots, gates = ntype.slots, ntype.gates
            pars = dict(ntype.parameters)
        pars.update(params or {})
        gate_state = {g: dict(default_gate(type_name, g, ntype), out=0.0) for g in gates}
        self.nodes[uid] = RNode(uid, type_name, ns, pars, {s: 0.0 for s in slots}, gate_state)

    def delete_node(self, uid: str) -> None:
        for lid in [k for k, lk in self.links.items() if uid in (lk.source, lk.target)]:
            del self.links[lid]
        del self.nodes[uid]

    def add_link(
        self,
        lid: int,
        source: str,
        gate: str,
        target: str,
        slot: str,
        weight: float,
        st: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    ) -> None:
        self.links[lid] = RLink(source, gate, target, slot, float(weight), tuple(st))

    def delete_link(self, lid: int) -> None:
        del self.links[lid]

    def set_weight(self, lid: int, weight: float) -> None:
        self.links[lid].weight = float(weight)

    def set_gate_params(self, uid: str, gate: str, **params: Any) -> None:
        self.nodes[uid].gates[gate].update(params)

    def set_params(self, uid: str, params: Mapping[str, Any]) -> None:
        self.nodes[uid].params.update(params)

    def move_node_to(self, uid: str, ns: str) -> None:
        self.nodes[uid].ns = ns

    def set_activator(self, ns: str, gate_type: str, value: float) -> None:
        self.fixed_activators[(ns, gate_type)] = float(value)

    def set_gate_output(self, uid: str, gate: str, value: float) -> None:
        self.nodes[uid].gates[gate]["out"] = float(value)

    def set_datasources(self, values: Mapping[str, float], ns: str = "root") -> None:
        for name, v in values.items():
            self.datasources[(ns, name)] = float(v)

    # ------------------------------------------------------------------ reading
    def io_owner(self, ns: str) -> str:
        """The nearest node space (itself or an ancestor) that owns DataSources/DataTargets."""
        while not self.nodespaces[ns].own_io:
            parent = self.nodespaces[ns].parent
            assert parent is not None
            ns = parent
        return ns

    def gate_out(self, uid: str, gate: str) -> float:
        return self.nodes[uid].gates[gate]["out"]

    def datatargets_of(self, ns: str) -> dict[str, float]:
        return {name: v for (owner, name), v in self.datatargets.items() if owner == ns}

    # ------------------------------------------------------------------ the step
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self._step_once()

    def _step_once(self) -> None:
        nodes = self.nodes
        # 1. propagate: every slot sums ω·out over its incoming links (previous outputs)
        new_in = {uid: dict.fromkeys(node.slots, 0.0) for uid, node in nodes.items()}
        mag = {uid: dict.fromkeys(node.slots, 0.0) for uid, node in nodes.items()}
        fine = {uid: dict.fromkeys(node.slots, True) for uid, node in nodes.items()}
        for lk in self.links.values():
            term = lk.weight * nodes[lk.source].gates[lk.gate]["out"]
            new_in[lk.target][lk.slot] += term
            mag[lk.target][lk.slot] += abs(term)
            fine[lk.target][lk.slot] &= exact(term)
        self.slot_mag = mag
        self.slot_exact = {
            uid: {s: ok and exact(mag[uid][s]) for s, ok in f.items()} for uid, f in fine.items()
        }
        for uid, node in nodes.items():
            node.slots = new_in[uid]
        # 2. gate inputs of the built-in types
        x: dict[str, dict[str, float]] = {}
        for uid, node in nodes.items():
            if node.type in ("register", "concept"):
                x[uid] = {g: node.slots["gen"] for g in node.gates}
            elif node.type == "sensor":
                x[uid] = {"gen": self._read_ds(node.ns, node.params["datasource"])}
            elif node.type == "actuator":
                fb = node.params["datasource"] or node.params["datatarget"]
                x[uid] = {"gen": self._read_ds(node.ns, fb)}
            else:
                x[uid] = dict.fromkeys(node.gates, 0.0)
        # 3. activators: the activator node created last wins, then set values, then 1; an
        # activator node's value is limited to +-1e6 (docs/semantics.md, Activators)
        from_nodes: dict[tuple[str, str], float] = {}
        self.act_mag = {}
        for uid, node in nodes.items():
            if node.type == "activator":
                value = min(max(node.slots["gen"], -1e6), 1e6)
                from_nodes[(node.ns, node.params["gate_type"])] = value
                self.act_mag[(node.ns, node.params["gate_type"])] = mag[uid]["gen"]
        self.activator_values = {**self.fixed_activators, **from_nodes}
        # 4. native modules, in creation order, with this step's slots and last step's gates
        for uid, node in nodes.items():
            if node.type not in self.native_types:
                continue
            t = self.native_types[node.type]
            if not t.always_run and not any(v != 0.0 for v in node.slots.values()):
                continue
            gate_in: dict[str, float] = {}
            try:
                assert t.function is not None
                t.function(RNodeView(self, node, gate_in), self)
            except Exception as exc:  # recorded; the module's gates get 0 this step
                gate_in = {}
                self.native_errors.append(f"{uid}: {exc!r}")
            x[uid].update(gate_in)
        self.gate_x = x
        # 5. gate function: out = act · amp · clip(f_act(x, θ), min, max)
        for uid, node in nodes.items():
            for g, gp in node.gates.items():
                alpha = f_act(gp["fact"], x[uid][g], gp["theta"])
                act = self.activator_values.get((node.ns, g), 1.0)
                gp["out"] = act * gp["amp"] * min(max(alpha, gp["minimum"]), gp["maximum"])
        # 6. actuators: each DataTarget is the sum of its actuators' in(gen) in this step
        self.datatargets = dict.fromkeys(self.datatargets, 0.0)
        for node in nodes.values():
            if node.type == "actuator" and node.params["datatarget"]:
                key = (self.io_owner(node.ns), node.params["datatarget"])
                self.datatargets[key] = self.datatargets.get(key, 0.0) + node.slots["gen"]
        # 7. associators, one after another, in creation order
        for node in nodes.values():
            if node.type == "associator":
                self._associate(node)
        self.step_count += 1

    def _read_ds(self, ns: str, name: str) -> float:
        if not name:
            return 0.0
        return self.datasources.get((self.io_owner(ns), name), 0.0)

    def _associate(self, assoc: RNode) -> None:
        a = assoc.slots["gen"]
        if a <= 0.0:
            return
        rate, max_w = assoc.params["rate"], assoc.params["max_weight"]
        for lk in self.links.values():
            src, dst = self.nodes[lk.source], self.nodes[lk.target]
            if src.ns != assoc.ns or dst.ns != assoc.ns:
                continue
            target_act = dst.gates["gen"]["out"] if "gen" in dst.gates else 0.0
            co = max(src.gates[lk.gate]["out"], 0.0) * max(target_act, 0.0)
            if co > 0.0:
                lk.weight = max(lk.weight, min(lk.weight + rate * a * co, max_w))
