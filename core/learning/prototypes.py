"""Prototype memory: merge a percept into the most similar prototype, or keep it as new.

Merging follows the match mapping: matched nodes with equal labels are identified; the
percept's other nodes are added (a node whose label differs is added as an alternative,
so the prototype becomes a disjunction of the variants). Every prototype edge weight is
the mean over the merged examples, counting 0 where an example lacks the edge.
"""

from __future__ import annotations

from collections import Counter

from pydantic import BaseModel, ConfigDict

from core.learning.graphs import PerceptGraph
from core.learning.matchbox import Match, MatchConfig, match, normaliser


class Assimilation(BaseModel):
    """What happened to one percept."""

    model_config = ConfigDict(frozen=True)

    prototype: int
    merged: bool  # False: it became a new prototype
    similarity: float  # to the best prototype before merging (0 if there was none)


def _similarity_bound(g1: PerceptGraph, g2: PerceptGraph) -> float:
    """An upper bound of the match similarity from label counts and sizes alone (cheap)."""
    c1, c2 = Counter(g1.labels), Counter(g2.labels)
    same = sum(min(c1[k], c2[k]) for k in c1)
    lower_cost = max(g1.size, g2.size) - same + abs(len(g1.edges) - len(g2.edges))
    z = normaliser(g1, g2)
    return 1.0 if z == 0 else 1.0 - lower_cost / z


def merge(proto: PerceptGraph, count: int, percept: PerceptGraph, m: Match) -> PerceptGraph:
    """Merge ``percept`` into ``proto`` (which summarises ``count`` examples) along ``m``."""
    lab_p = dict(zip(proto.nodes, proto.labels, strict=True))
    lab_q = dict(zip(percept.nodes, percept.labels, strict=True))
    ident = {q: p for q, p in m.mapping.items() if lab_p[p] == lab_q[q]}
    nodes, labels = list(proto.nodes), list(proto.labels)
    taken = set(nodes)
    for q in percept.nodes:
        if q not in ident:
            new, k = q, 1
            while new in taken:
                new, k = f"{q}~{k}", k + 1
            ident[q] = new
            taken.add(new)
            nodes.append(new)
            labels.append(lab_q[q])
    rate = 1.0 / (count + 1)
    weights = {(s, d): w * (1 - rate) for s, d, w in proto.edges}
    for s, d, w in percept.edges:
        key = (ident[s], ident[d])
        weights[key] = weights.get(key, 0.0) + rate * w
    edges = tuple((s, d, w) for (s, d), w in weights.items())
    return PerceptGraph(nodes=tuple(nodes), labels=tuple(labels), edges=edges)


class PrototypeMemory:
    """Prototypes of percept graphs with a similarity threshold for merging."""

    def __init__(self, threshold: float = 0.8, config: MatchConfig | None = None) -> None:
        if not 0.0 <= threshold <= 1.0:
            raise ValueError(f"threshold must lie in [0, 1], got {threshold!r}")
        self.threshold = threshold
        self.config = config or MatchConfig(restarts=2)
        self.prototypes: list[PerceptGraph] = []
        self.counts: list[int] = []

    def best_match(self, percept: PerceptGraph) -> tuple[int, Match | None]:
        """Index and match of the most similar prototype (-1, None if none can pass)."""
        best: tuple[int, Match | None] = (-1, None)
        for k, proto in enumerate(self.prototypes):
            floor = best[1].similarity if best[1] is not None else self.threshold - 1e-12
            if _similarity_bound(percept, proto) < floor:
                continue  # cannot beat the best so far or reach the threshold
            m = match(percept, proto, self.config)
            if best[1] is None or m.similarity > best[1].similarity:
                best = (k, m)
        return best

    def add(self, percept: PerceptGraph) -> Assimilation:
        """Merge ``percept`` into its best prototype if similar enough, else store it as new."""
        k, m = self.best_match(percept)
        if m is not None and m.similarity >= self.threshold:
            self.prototypes[k] = merge(self.prototypes[k], self.counts[k], percept, m)
            self.counts[k] += 1
            return Assimilation(prototype=k, merged=True, similarity=m.similarity)
        self.prototypes.append(percept)
        self.counts.append(1)
        sim = m.similarity if m is not None else 0.0
        return Assimilation(prototype=len(self.prototypes) - 1, merged=False, similarity=sim)
