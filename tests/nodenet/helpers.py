"""Shared test helpers: native module types and a full fingerprint of a net."""

from __future__ import annotations

from typing import Any

from core.nodenet import Nodenet, NodeType


def _scaler(node: Any, net: Any) -> None:
    """out = k·in(gen); gen = previous out + in(aux); fails when in(aux) > 1.5."""
    if node.slot("aux") > 1.5:
        raise RuntimeError("aux overload")
    node.set_gate("out", node.params["k"] * node.slot("gen"))
    node.set_gate("gen", node.gate("out") + node.slot("aux"))


def _clock(node: Any, net: Any) -> None:
    """Runs every step (always_run): toggles its gate between 0 and 1, plus its input."""
    node.set_gate("gen", 1.0 - node.gate("gen") + node.slot("gen"))


def scaler_type() -> NodeType:
    """A native type whose gen gate is not its first gate (the associator must still find it)."""
    return NodeType(
        name="scaler",
        slots=("gen", "aux"),
        gates=("out", "gen"),
        kind="native",
        parameters={"k": 0.5},
        function=_scaler,
    )


def clock_type() -> NodeType:
    return NodeType(
        name="clock",
        slots=("gen",),
        gates=("gen",),
        kind="native",
        function=_clock,
        always_run=True,
    )


def register_natives(net: Nodenet) -> None:
    net.register_type(scaler_type())
    net.register_type(clock_type())


def fingerprint(net: Nodenet) -> dict[str, Any]:
    """Everything observable about a net: structure, parameters, links and the dynamic state."""
    spaces = {}
    for ns in net.nodespaces():
        info = net.nodespace(ns)
        spaces[ns] = (
            info.name,
            info.parent,
            info.position,
            net.nodespace_owns_io(ns),
            sorted(net.activators(ns).items()),
            {g: net.activator(ns, g) for g in net.gate_types},
            sorted(net.datatargets(ns).items()) if net.nodespace_owns_io(ns) else None,
            {n: net.datasource(n, ns) for n in net.datasource_names()},
        )
    nodes = {}
    for uid in net.nodes():
        info = net.node(uid)
        t = net.node_type(uid)
        nodes[uid] = (
            info,
            net.node_state(uid),
            net.gates(uid),
            net.slots(uid),
            {g: net.gate_params(uid, g) for g in t.gates},
        )
    links = {lid: net.link_info(lid) for lid in net.links()}
    snap = net.snapshot()
    return {
        "spaces": spaces,
        "nodes": nodes,
        "links": links,
        "types": sorted(net.types),
        "gate_types": net.gate_types,
        "step": net.step_count,
        "version": net.version,
        "errors": list(net.native_errors),
        "g_in": snap["g_in"].tolist(),
        "g_out": snap["g_out"].tolist(),
        "s_in": snap["s_in"].tolist(),
        "l_w": snap["l_w"].tolist(),
        "act": snap["act_value"].tolist(),
        "ds": snap["ds"],
        "dt": snap["dt"],
        "rng": repr(snap["rng"]),
    }
