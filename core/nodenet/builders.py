"""Builders for the representations of paper §3.1-§3.2 (reciprocal links always in pairs).

Slot conventions: a link of type t ending at a ``recon`` node lands in that node's slot t
(sub, sur, por, ret) or gen; at every other node type it lands in the gen slot.
"""

from __future__ import annotations

from collections.abc import Sequence

from .errors import NodenetError
from .net import Nodenet
from .recon import TYPE_NAME as RECON
from .types import RECIPROCAL

_RECON_SLOTS = {"sub": "sub", "sur": "sur", "por": "por", "ret": "ret"}
Pos4 = tuple[float, float, float, float]


def slot_for(net: Nodenet, uid: str, link_type: str) -> str:
    """The slot a link of ``link_type`` uses at node ``uid``."""
    if net.node(uid).type == RECON:
        return _RECON_SLOTS.get(link_type, "gen")
    return "gen"


def link_pair(
    net: Nodenet,
    a: str,
    b: str,
    link_type: str,
    weight: float = 1.0,
    reciprocal_weight: float | None = None,
    st: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
) -> tuple[int, int]:
    """Link ``a --link_type--> b`` and the reciprocal ``b --> a`` (paper §3.1)."""
    if link_type not in RECIPROCAL:
        raise NodenetError(
            f"link type {link_type!r} has no reciprocal; use {', '.join(RECIPROCAL)}"
        )
    back = RECIPROCAL[link_type]
    rw = weight if reciprocal_weight is None else reciprocal_weight
    ids = net.create_links(
        [a, b],
        [link_type, back],
        [b, a],
        [slot_for(net, b, link_type), slot_for(net, a, back)],
        [weight, rw],
        [tuple(st), tuple(st)],
    )
    return ids[0], ids[1]


def partonomy(
    net: Nodenet, whole: str, parts: Sequence[str], weights: Sequence[float] | None = None
) -> None:
    """``whole`` sub-links each part; each part sur-links back with weight ω (fig. 5)."""
    ws = [1.0] * len(parts) if weights is None else list(weights)
    if len(ws) != len(parts):
        raise NodenetError(f"{len(ws)} weights given for {len(parts)} parts")
    for p, w in zip(parts, ws, strict=True):
        _check_part(net, whole, p)
        link_pair(net, whole, p, "sub", 1.0, reciprocal_weight=w)


def _check_part(net: Nodenet, whole: str, part: str) -> None:
    if whole == part:
        raise NodenetError(f"node {whole} cannot be part of itself")
    if net.node(whole).type in ("sensor", "actuator"):
        raise NodenetError("sensors and actuators are the lowest level: they have no parts")


def sequence(
    net: Nodenet,
    parent: str | None,
    elements: Sequence[str],
    sts: Sequence[Sequence[float]] | None = None,
) -> str:
    """A por/ret chain (fig. 6), each element also part of ``parent``; returns the head.

    ``sts`` annotates the por links (spatial/temporal offsets, eq. 7), one per gap.
    """
    if len(elements) < 1:
        raise NodenetError("a sequence needs at least one element")
    if len(set(elements)) != len(elements):
        raise NodenetError("a sequence cannot contain the same node twice")
    if sts is not None and len(sts) != len(elements) - 1:
        raise NodenetError(f"{len(elements) - 1} st annotations needed, got {len(sts)}")
    if parent is not None:
        partonomy(net, parent, elements)
    for k in range(len(elements) - 1):
        st = tuple(sts[k]) if sts is not None else (0.0, 0.0, 0.0, 0.0)
        link_pair(net, elements[k], elements[k + 1], "por", st=st)
    return elements[0]


def disjunction(net: Nodenet, parent: str, alternatives: Sequence[str]) -> None:
    """Alternatives: parts of ``parent`` that are not por-linked to each other (§3.1)."""
    partonomy(net, parent, alternatives)


def conjunction_weights(
    net: Nodenet,
    parent: str,
    parts: Sequence[str],
    weights: Sequence[float] | None = None,
    threshold: float | None = None,
) -> float:
    """Fig. 7a: sur weights ω and a threshold θ with Σω > θ and Σω − ω_j < θ for every j.

    Defaults: ω = 1 and θ = n − 0.5. θ is stored as the recon ``threshold`` parameter, or for
    concept nodes as the θ of the parent's sur gate. Returns θ.
    """
    ws = [1.0] * len(parts) if weights is None else [float(w) for w in weights]
    theta = len(parts) - 0.5 if threshold is None else float(threshold)
    total = sum(ws)
    if not total > theta or any(not (total - w < theta) for w in ws):
        raise NodenetError(
            f"weights {ws} and threshold {theta} do not encode a conjunction: "
            "need Σω > θ and Σω − ω_j < θ for every part"
        )
    partonomy(net, parent, parts, ws)
    set_threshold(net, parent, theta)
    return theta


def set_threshold(net: Nodenet, uid: str, theta: float) -> None:
    """Set an option's confirmation threshold θ (Σω·a_c of its children must exceed it)."""
    if net.node(uid).type == RECON:
        net.set_params(uid, {"threshold": theta})
    else:
        net.set_gate_params(uid, "sur", theta=theta)


def conjunction_converging(
    net: Nodenet, parent: str, chains: Sequence[Sequence[str]], successor: str
) -> None:
    """Fig. 7b: several por-chains, all parts of ``parent``, converging on ``successor``."""
    if len(chains) < 2:
        raise NodenetError("a converging conjunction needs at least two chains")
    for chain in chains:
        sequence(net, parent, chain)
        link_pair(net, chain[-1], successor, "por")
    partonomy(net, parent, [successor])


def conjunction_clique(net: Nodenet, parent: str, parts: Sequence[str]) -> None:
    """Fig. 7c: a fully por-connected group of parts, treated as conjunctive."""
    if len(parts) < 2:
        raise NodenetError("a conjunction needs at least two parts")
    partonomy(net, parent, parts)
    for i, a in enumerate(parts):
        for b in parts[i + 1 :]:
            link_pair(net, a, b, "por")
            link_pair(net, b, a, "por")


def taxonomy(net: Nodenet, category: str, exemplars: Sequence[str]) -> None:
    """Element abstraction (§3.2): ``category`` exp-links each exemplar; they cat-link back."""
    for e in exemplars:
        link_pair(net, category, e, "exp")


def macro(net: Nodenet, structural: str, concept: str) -> None:
    """Use ``concept`` as a macro at the place of ``structural`` (exp/cat, fig. 8b).

    In request/confirm nets the macro is requested like a part (sub/sur), because the
    recon type executes through sub/sur only.
    """
    if net.node(structural).type == RECON:
        partonomy(net, structural, [concept])
    else:
        link_pair(net, structural, concept, "exp")


def categorise(net: Nodenet, instance: str, concept: str) -> None:
    """``instance`` cat-links (is-a) to ``concept``; the concept exp-links back when it has an
    exp gate (recon nodes have none: they execute through sub/sur/por/ret only)."""
    if "cat" not in net.node_type(instance).gates:
        raise NodenetError(
            f"node {instance} ({net.node(instance).type}) has no cat gate to link an instance"
        )
    if "exp" in net.node_type(concept).gates:
        link_pair(net, instance, concept, "cat")
    else:
        net.create_link(instance, "cat", concept, "gen")


def label(net: Nodenet, concept: str, symbol: str) -> None:
    """Labelling: ``concept`` sym-links its symbol node; the symbol ref-links back."""
    link_pair(net, concept, symbol, "sym")


def instantiate(
    net: Nodenet, concept: str, nodespace: str | None = None, suffix: str = "'"
) -> dict[str, str]:
    """Temporary binding (§3.1): copy the part-tree of ``concept`` as instances.

    Every copied node cat-links to its original (the original exp-links back) before it can
    be referenced. Sensors and actuators are never instantiated: the instances link to the
    same ones. Returns original uid -> instance uid.
    """
    info = net.node(concept)
    if info.type in ("sensor", "actuator"):
        raise NodenetError("sensors and actuators are never instantiated")
    ns = nodespace if nodespace is not None else info.nodespace
    made: dict[str, str] = {}

    def copy(uid: str) -> str:
        if uid in made:
            return made[uid]
        node = net.node(uid)
        if node.type in ("sensor", "actuator"):
            return uid
        new = net.create_node(
            node.type, ns, name=node.name + suffix, position=node.position, params=node.params
        )
        made[uid] = new
        categorise(net, new, uid)
        return new

    todo = [concept]
    copy(concept)
    structural = {"sub", "sur", "por", "ret", "gen"}
    while todo:
        uid = todo.pop()
        for li in net.outgoing_links(uid):
            if li.gate not in structural:
                continue
            tgt_type = net.node(li.target).type
            if li.gate == "sub" or (li.gate == "gen" and tgt_type in ("sensor", "actuator")):
                if li.target not in made and tgt_type not in ("sensor", "actuator"):
                    todo.append(li.target)
                copy(li.target)
    # recreate the structural links among copies (and to the shared sensors/actuators)
    for orig, inst in list(made.items()):
        for li in net.outgoing_links(orig):
            if li.gate not in structural:
                continue
            t = made.get(li.target)
            if t is None and net.node(li.target).type in ("sensor", "actuator"):
                t = li.target
            if t is not None and net.find_link(inst, li.gate, t, li.slot) is None:
                net.create_link(inst, li.gate, t, li.slot, li.weight, li.st)
        for li in net.incoming_links(orig):
            if net.node(li.source).type in ("sensor", "actuator") and li.gate == "gen":
                if net.find_link(li.source, li.gate, inst, li.slot) is None:
                    net.create_link(li.source, li.gate, inst, li.slot, li.weight, li.st)
    return made
