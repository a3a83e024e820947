"""Accommodation: an initial partonomy from basic perceptual levels (Doerner; paper 4.1).

A percept (gestalt id, extent, position, colour, weight, sub-parts) becomes a graph of four
levels: ``object`` -> ``gestalt:<id>`` -> parts (``part:<id>``) and features; every part
has its own features. Features are the quantised modalities (colour name, extent class,
weight class), the lowest level, where sensors would ground them. Percepts are then
assimilated into a PrototypeMemory, and the prototypes can be written into a node net as
concept nodes joined by sub/sur links (weights = the prototype's link weights).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from core.learning.graphs import PerceptGraph
from core.learning.prototypes import Assimilation, PrototypeMemory
from core.nodenet import Nodenet

PALETTE: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.1, 0.1),
    "green": (0.2, 0.5, 0.15),
    "olive": (0.35, 0.4, 0.15),
    "blue": (0.3, 0.5, 0.85),
    "brown": (0.5, 0.35, 0.18),
    "white": (0.92, 0.88, 0.78),
    "grey": (0.5, 0.5, 0.5),
    "purple": (0.6, 0.3, 0.7),
    "yellow": (0.9, 0.85, 0.2),
    "black": (0.05, 0.05, 0.05),
}
EXTENT_CLASSES = ((0.125, "tiny"), (0.25, "small"), (0.5, "medium"), (1.0, "large"))
WEIGHT_CLASSES = ((0.1, "light"), (10.0, "medium"), (1000.0, "heavy"))


class Percept(BaseModel):
    """What an agent perceives of one object; parts are positioned relative to it."""

    model_config = ConfigDict(frozen=True, allow_inf_nan=False)

    gestalt: str = Field(min_length=1)
    extent: float = Field(gt=0)
    position: tuple[float, float] = (0.0, 0.0)
    colour: tuple[float, float, float] = (0.5, 0.5, 0.5)
    weight: float = Field(1.0, ge=0)
    parts: tuple[Percept, ...] = ()


def _classify(value: float, classes: tuple[tuple[float, str], ...], top: str) -> str:
    return next((name for bound, name in classes if value < bound), top)


def features(p: Percept) -> list[str]:
    """The feature labels of a percept: colour name, extent class and weight class."""
    colour = min(PALETTE, key=lambda c: math.dist(PALETTE[c], p.colour))
    return [
        f"colour:{colour}",
        f"extent:{_classify(p.extent, EXTENT_CLASSES, 'huge')}",
        f"weight:{_classify(p.weight, WEIGHT_CLASSES, 'massive')}",
    ]


def percept_graph(p: Percept) -> PerceptGraph:
    """The four-level partonomic graph of a percept (edges weight 1, whole -> part)."""
    nodes = ["object", "gestalt"]
    labels = ["object", f"gestalt:{p.gestalt}"]
    edges = [("object", "gestalt", 1.0)]

    def add_features(owner: str, q: Percept) -> None:
        for f in features(q):
            uid = f"{owner}/{f.split(':')[0]}"
            nodes.append(uid)
            labels.append(f)
            edges.append((owner, uid, 1.0))

    add_features("gestalt", p)
    for k, part in enumerate(p.parts):
        uid = f"part{k}"
        nodes.append(uid)
        labels.append(f"part:{part.gestalt}")
        edges.append(("gestalt", uid, 1.0))
        add_features(uid, part)
    return PerceptGraph(nodes=tuple(nodes), labels=tuple(labels), edges=tuple(edges))


def percepts_from_world(world) -> list[Percept]:  # noqa: ANN001 (core.world.World)
    """One Percept per top-level object of a core.world World, with its sub-objects."""
    ob = world.objects

    def build(row: int) -> Percept:
        kind = ob.kinds[int(ob.kind[row])]
        children = [r for r in range(row + 1, len(ob)) if int(ob.parent[r]) == row]
        return Percept(
            gestalt=kind.gestalt,
            extent=kind.radius,
            position=(float(ob.rel[row][0]), float(ob.rel[row][1])),
            colour=tuple(float(c) for c in kind.colour),
            weight=kind.weight,
            parts=tuple(build(c) for c in children),
        )

    return [build(r) for r in range(len(ob)) if int(ob.parent[r]) < 0]


def accommodate(
    percepts: list[Percept], memory: PrototypeMemory | None = None
) -> tuple[PrototypeMemory, list[Assimilation]]:
    """Assimilate percepts one by one; returns the memory and what happened to each."""
    memory = memory or PrototypeMemory(threshold=0.95)
    return memory, [memory.add(percept_graph(p)) for p in percepts]


def prototypes_to_nodenet(memory: PrototypeMemory, net: Nodenet, name: str = "prototypes") -> str:
    """Write every prototype as concept nodes with sub/sur links into a new node space."""
    ns = net.create_nodespace(net.root, name=name)
    for k, proto in enumerate(memory.prototypes):
        uids = {}
        for i, (node, label) in enumerate(zip(proto.nodes, proto.labels, strict=True)):
            uids[node] = net.create_node(
                "concept", ns, name=f"{k}:{label}", position=(6.0 * k + 0.8 * (i % 6), -i // 6)
            )
        for s, d, w in proto.edges:
            net.link_with_reciprocal(uids[s], uids[d], "sub", weight=float(np.round(w, 12)))
    return ns
