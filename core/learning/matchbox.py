"""MatchBox-style graph matching with a Hopfield-style network of correspondence units.

Unit x[i, j] in [0, 1] stands for "node i of G1 corresponds to node j of G2". A unit is
rewarded by label agreement, b[i, j] = 2 - label_cost, and pairs of units by consistent
topology and link weights: x[i, j] and x[k, l] support each other by 2 - edge_cost when
i->k is an edge of G1 and j->l an edge of G2. The energy

    E(x) = -(sum b x + sum_{edge pairs} v x[i, j] x[k, l])

is exactly the edit cost saved by the mapping, so the similarity of a mapping is
``1 - cost / Z`` with ``Z = n1 + n2 + |E1| + |E2|`` (the cost of deleting G1 and inserting
G2): 1 for isomorphic graphs with equal labels and weights, 0 for nothing in common. The
net is relaxed by deterministic annealing with Sinkhorn-normalised rows and columns
(graduated assignment), read out by the Hungarian method, and polished by improving swaps.

Edit costs (the same as the tests' networkx judge): node substitution 0 or 1 (labels equal
or not), node insertion/deletion 1, edge substitution min(|w - w'|, 2), edge
insertion/deletion 1.
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy.optimize import linear_sum_assignment

from core.learning.graphs import PerceptGraph

MAX_PAIRS = 40_000  # n1 * n2 correspondence units; beyond that the dense relaxation is too big


class MatchConfig(BaseModel):
    """Annealing schedule of the relaxation."""

    model_config = ConfigDict(frozen=True)

    beta0: float = Field(0.5, gt=0)
    beta_max: float = Field(30.0, gt=0)
    beta_rate: float = Field(1.1, gt=1)
    inner_iterations: int = Field(2, ge=1)
    sinkhorn_iterations: int = Field(10, ge=1)
    restarts: int = Field(4, ge=1)
    noise: float = Field(0.5, ge=0)  # perturbs node rewards on restarts after the first
    polish: bool = True
    seed: int = 0


class Match(BaseModel):
    """Result: similarity in [0, 1], the mapping G1 node -> G2 node, and its edit cost."""

    model_config = ConfigDict(frozen=True)

    similarity: float
    mapping: dict[str, str]
    cost: float


def edit_cost(g1: PerceptGraph, g2: PerceptGraph, mapping: dict[str, str]) -> float:
    """Edit cost of turning g1 into g2 when nodes are mapped by ``mapping`` (partial, 1-1)."""
    if len(set(mapping.values())) != len(mapping):
        raise ValueError("mapping is not one-to-one")
    lab1 = dict(zip(g1.nodes, g1.labels, strict=True))
    lab2 = dict(zip(g2.nodes, g2.labels, strict=True))
    cost = float(g1.size + g2.size - 2 * len(mapping))
    cost += sum(lab1[a] != lab2[b] for a, b in mapping.items())
    e2 = {(s, d): w for s, d, w in g2.edges}
    used: set[tuple[str, str]] = set()
    for s, d, w in g1.edges:
        image = (mapping.get(s), mapping.get(d))
        if image in e2:
            cost += min(abs(w - e2[image]), 2.0)  # type: ignore[index]
            used.add(image)  # type: ignore[arg-type]
        else:
            cost += 1.0
    return cost + len(e2) - len(used)


def normaliser(g1: PerceptGraph, g2: PerceptGraph) -> float:
    """Cost of deleting g1 and inserting g2: the largest possible edit cost."""
    return float(g1.size + g2.size + len(g1.edges) + len(g2.edges))


def similarity_of(g1: PerceptGraph, g2: PerceptGraph, mapping: dict[str, str]) -> float:
    """1 - edit_cost / normaliser."""
    z = normaliser(g1, g2)
    return 1.0 if z == 0 else 1.0 - edit_cost(g1, g2, mapping) / z


def _sinkhorn(m: np.ndarray, iterations: int) -> np.ndarray:
    """Alternate row/column normalisation; the last row and column are slack units."""
    for _ in range(iterations):
        m[:-1, :] /= m[:-1, :].sum(axis=1, keepdims=True)
        m[:, :-1] /= m[:, :-1].sum(axis=0, keepdims=True)
    return m


class _Problem:
    def __init__(self, g1: PerceptGraph, g2: PerceptGraph) -> None:
        self.n1, self.n2 = g1.size, g2.size
        lab = np.array(g1.labels, dtype=object)[:, None] != np.array(g2.labels, dtype=object)
        self.b = 2.0 - lab.astype(float)
        s1, d1, w1 = g1.edge_arrays()
        s2, d2, w2 = g2.edge_arrays()
        # All pairs (edge of G1, edge of G2): supports x[s1, s2] <-> x[d1, d2].
        self.i, self.j = np.repeat(s1, len(s2)), np.tile(s2, len(s1))
        self.k, self.l = np.repeat(d1, len(d2)), np.tile(d2, len(d1))
        diff = np.abs(w1[:, None] - w2[None, :]).ravel()
        self.v = 2.0 - np.minimum(diff, 2.0)

    def field(self, x: np.ndarray) -> np.ndarray:
        """dE/dx with the sign flipped: the support each correspondence unit receives."""
        n = self.n1 * self.n2
        q = self.b.ravel().copy()
        q += np.bincount(self.i * self.n2 + self.j, self.v * x[self.k, self.l], minlength=n)
        q += np.bincount(self.k * self.n2 + self.l, self.v * x[self.i, self.j], minlength=n)
        return q.reshape(self.n1, self.n2)

    def relax(self, cfg: MatchConfig, rng: np.random.Generator, jitter: float) -> np.ndarray:
        """Anneal the correspondence units; ``jitter`` perturbs the node rewards of a restart."""
        b = self.b + jitter * rng.standard_normal(self.b.shape)
        x = np.full((self.n1, self.n2), 1.0 / max(self.n1, self.n2))
        beta = cfg.beta0
        m = np.empty((self.n1 + 1, self.n2 + 1))
        while beta <= cfg.beta_max:
            for _ in range(cfg.inner_iterations):
                q = self.field(x) - self.b + b
                top = max(float(q.max()), 0.0)
                m[:-1, :-1] = np.exp(beta * (q - top))
                m[:-1, -1] = m[-1, :] = np.exp(-beta * top)  # slack units have field 0
                m += 1e-300  # keeps rows normalisable when everything underflows
                x = _sinkhorn(m, cfg.sinkhorn_iterations)[:-1, :-1].copy()
            beta *= cfg.beta_rate
        return x


def _polish(g1: PerceptGraph, g2: PerceptGraph, perm: dict[str, str]) -> dict[str, str]:
    """Improving pairwise swaps (and moves to unused G2 nodes) until none helps."""
    best = edit_cost(g1, g2, perm)
    improved = True
    while improved:
        improved = False
        keys = list(perm)
        free = [n for n in g2.nodes if n not in set(perm.values())]
        for a in range(len(keys)):
            candidates = [(keys[a], keys[c]) for c in range(a + 1, len(keys))]
            candidates += [(keys[a], f) for f in free]
            for u, other in candidates:
                trial = dict(perm)
                if other in perm:
                    trial[u], trial[other] = perm[other], perm[u]
                else:
                    trial[u] = other
                cost = edit_cost(g1, g2, trial)
                if cost < best - 1e-12:
                    perm, best, improved = trial, cost, True
                    break
            if improved:
                break
    return perm


def match(g1: PerceptGraph, g2: PerceptGraph, config: MatchConfig | None = None) -> Match:
    """Relax the correspondence network and return similarity, mapping and edit cost."""
    cfg = config or MatchConfig()
    if g1.size * g2.size > MAX_PAIRS:
        raise ValueError(f"graphs too large to match: {g1.size} x {g2.size} > {MAX_PAIRS}")
    if g1.size == 0 or g2.size == 0:
        return Match(similarity=similarity_of(g1, g2, {}), mapping={}, cost=edit_cost(g1, g2, {}))
    problem = _Problem(g1, g2)
    rng = np.random.default_rng(cfg.seed)
    best: tuple[float, dict[str, str]] | None = None
    for restart in range(cfg.restarts):
        x = problem.relax(cfg, rng, 0.0 if restart == 0 else cfg.noise)
        rows, cols = linear_sum_assignment(-x)
        mapping = {g1.nodes[r]: g2.nodes[c] for r, c in zip(rows, cols, strict=True)}
        if cfg.polish:
            mapping = _polish(g1, g2, mapping)
        cost = edit_cost(g1, g2, mapping)
        if best is None or cost < best[0]:
            best = (cost, mapping)
    cost, mapping = best  # type: ignore[misc]
    z = normaliser(g1, g2)
    return Match(similarity=1.0 - cost / z, mapping=mapping, cost=cost)
