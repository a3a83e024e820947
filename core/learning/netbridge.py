"""Put a LayeredNet into a node net, read it back, and write trained parameters into it.

Layout in the net (one node space with its own DataSources):

* one sensor node per input, DataSource named like the input (``p-37=c``);
* one concept node per unit; its ``gen`` and ``sur`` gates are sigmoid with theta = the
  unit's threshold;
* an upward link per weight: ``sensor.gen -> unit.gen`` or ``child.sur -> parent.gen`` (the
  paper: precedents are sur-linked to their antecedents);
* for the theory's concept-to-concept links a reciprocal ``parent.sub -> child.gen`` link
  (weight 1) so the editor shows the partonomy; the node space's sub activator is 0, so the
  downward links carry no activation and do not disturb the evaluation.

Spreading activation delays by one step per link, so a net of depth D has settled D + 1
steps after its DataSources were set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from core.learning.network import LayeredNet
from core.nodenet import Nodenet, NodenetError

UNIT_GATES = ("gen", "sur")


@dataclass(frozen=True)
class NetBinding:
    """Where a LayeredNet lives in a node net: uids and the link id of every weight."""

    nodespace: str
    sensors: tuple[str, ...]  # uid per input
    units: tuple[str, ...]  # uid per unit
    link_ids: np.ndarray  # engine link id per weight
    rows: np.ndarray  # unit index of each weight
    cols: np.ndarray  # source index (inputs, then units) of each weight


def build_nodenet(
    layered: LayeredNet, net: Nodenet | None = None, name: str = "kbann"
) -> tuple[Nodenet, NetBinding]:
    """Create the hierarchy in a new node space of ``net`` (a new net if None)."""
    net = net if net is not None else Nodenet(seed=0, name=name)
    ns = net.create_nodespace(net.root, name=name, own_io=True)
    net.set_activator(ns, "sub", 0.0)
    sensors = [
        net.create_node("sensor", ns, name=inp, position=(0.5 * i, 0.0), params={"datasource": inp})
        for i, inp in enumerate(layered.inputs)
    ]
    units: list[str] = []
    per_level: dict[int, int] = {}
    for u, unit in enumerate(layered.units):
        lv = int(layered.levels[u])
        k = per_level.get(lv, 0)
        per_level[lv] = k + 1
        uid = net.create_node("concept", ns, name=unit, position=(2.0 * k, 4.0 * lv))
        for gate in UNIT_GATES:
            net.set_gate_params(uid, gate, fact="sigmoid", theta=float(layered.theta[u]))
        units.append(uid)
    rows, cols = np.nonzero(layered.mask)
    n_in = layered.n_inputs
    src = [sensors[c] if c < n_in else units[c - n_in] for c in cols]
    gates = ["gen" if c < n_in else "sur" for c in cols]
    lids = net.create_links(
        src, gates, [units[r] for r in rows], ["gen"] * len(rows), layered.weights[rows, cols]
    )
    down = [(r, c) for r, c in zip(rows, cols, strict=True) if c >= n_in]
    down = [(r, c) for r, c in down if layered.theory_mask[r, c]]
    if down:
        net.create_links(
            [units[r] for r, _ in down],
            ["sub"] * len(down),
            [units[c - n_in] for _, c in down],
            ["gen"] * len(down),
            np.ones(len(down)),
        )
    binding = NetBinding(ns, tuple(sensors), tuple(units), np.array(lids), rows, cols)
    return net, binding


def read_layered(net: Nodenet, nodespace: str) -> tuple[LayeredNet, NetBinding]:
    """Reconstruct the LayeredNet stored in ``nodespace`` (e.g. of a loaded saved net).

    Weights are the upward links into concept gen slots; thresholds the sur gates' theta.
    """
    sensors = net.nodes(nodespace, type="sensor")
    units = net.nodes(nodespace, type="concept")
    if not units:
        raise NodenetError(f"node space {nodespace!r} holds no concept nodes")
    col = {uid: i for i, uid in enumerate(sensors + units)}
    edges: list[tuple[int, int, int, float]] = []  # (unit, source col, link id, weight)
    for u, uid in enumerate(units):
        for info in net.incoming_links(uid, "gen"):
            ok = (info.source in col) and (
                (info.gate == "gen" and col[info.source] < len(sensors))
                or (info.gate == "sur" and col[info.source] >= len(sensors))
            )
            if ok:
                edges.append((u, col[info.source], info.id, info.weight))
    # Levels by longest path; a cycle of sur links is not a layered net.
    n_in, n_u = len(sensors), len(units)
    levels = np.ones(n_u, dtype=int)
    for _ in range(n_u + 1):
        changed = False
        for u, c, _, _ in edges:
            if c >= n_in and levels[u] < levels[c - n_in] + 1:
                levels[u] = levels[c - n_in] + 1
                changed = True
        if not changed:
            break
    else:
        raise NodenetError(f"node space {nodespace!r}: the sur links form a cycle")
    order = np.argsort(levels, kind="stable")  # keep creation order within a level
    new_index = np.empty(n_u, dtype=int)
    new_index[order] = np.arange(n_u)
    units_sorted = [units[i] for i in order]
    rows = np.array([new_index[u] for u, _, _, _ in edges], dtype=int)
    cols = np.array([c if c < n_in else n_in + new_index[c - n_in] for _, c, _, _ in edges])
    weights = np.zeros((n_u, n_in + n_u))
    weights[rows, cols] = [w for _, _, _, w in edges]
    mask = np.zeros_like(weights, dtype=bool)
    mask[rows, cols] = True
    has_parent = np.zeros(n_u, dtype=bool)
    has_parent[cols[cols >= n_in] - n_in] = True
    layered = LayeredNet(
        inputs=tuple(net.node(s).params["datasource"] for s in sensors),
        units=tuple(net.node(u).name for u in units_sorted),
        kinds=tuple("unit" for _ in units_sorted),
        levels=levels[order],
        weights=weights,
        mask=mask,
        theta=np.array([net.gate_params(u, "sur")["theta"] for u in units_sorted]),
        outputs=tuple(int(i) for i in np.flatnonzero(~has_parent)),
    )
    lids = np.array([lid for _, _, lid, _ in edges], dtype=int)
    return layered, NetBinding(nodespace, tuple(sensors), tuple(units_sorted), lids, rows, cols)


def write_back(net: Nodenet, binding: NetBinding, layered: LayeredNet) -> None:
    """Write a (trained) LayeredNet's weights and thresholds into the bound node net."""
    w = layered.weights[binding.rows, binding.cols]
    if not np.all(np.isfinite(w)) or not np.all(np.isfinite(layered.theta)):
        raise ValueError("refusing to write non-finite weights or thresholds into the net")
    net.set_link_weights(binding.link_ids.tolist(), w)
    for u, uid in enumerate(binding.units):
        for gate in UNIT_GATES:
            net.set_gate_params(uid, gate, theta=float(layered.theta[u]))


def run_in_net(net: Nodenet, binding: NetBinding, layered: LayeredNet, x: np.ndarray) -> np.ndarray:
    """Spread activation for each input row in the node net; returns unit activations.

    Reads each unit's sur gate after depth + 1 steps. Result shape (n_rows, n_units).
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    out = np.zeros((len(x), len(binding.units)))
    names = layered.inputs
    for r, row in enumerate(x):
        net.set_datasources(dict(zip(names, row.tolist(), strict=True)), binding.nodespace)
        net.step(layered.depth + 1)
        out[r] = [net.gate(uid, "sur") for uid in binding.units]
    return out
