"""Partonomic percept graphs: labelled nodes and weighted directed part-of (sub) edges."""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, model_validator


class PerceptGraph(BaseModel):
    """A labelled digraph; an edge (whole, part, weight) is a sub link from whole to part."""

    model_config = ConfigDict(frozen=True)

    nodes: tuple[str, ...]
    labels: tuple[str, ...]
    edges: tuple[tuple[str, str, float], ...] = ()

    @model_validator(mode="after")
    def _valid(self) -> PerceptGraph:
        if len(self.labels) != len(self.nodes):
            raise ValueError("nodes and labels must have the same length")
        if len(set(self.nodes)) != len(self.nodes):
            raise ValueError("duplicate node ids")
        ids = set(self.nodes)
        seen: set[tuple[str, str]] = set()
        for src, dst, w in self.edges:
            if src not in ids or dst not in ids:
                raise ValueError(f"edge ({src!r}, {dst!r}) names an unknown node")
            if src == dst:
                raise ValueError(f"self-loop on {src!r}")
            if not math.isfinite(w):
                raise ValueError(f"edge ({src!r}, {dst!r}) has non-finite weight {w!r}")
            if (src, dst) in seen:
                raise ValueError(f"duplicate edge ({src!r}, {dst!r})")
            seen.add((src, dst))
        return self

    @property
    def size(self) -> int:
        """The number of nodes."""
        return len(self.nodes)

    def index(self) -> dict[str, int]:
        """Each node's index in ``nodes``."""
        return {n: i for i, n in enumerate(self.nodes)}

    def edge_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Source indices, target indices, weights."""
        idx = self.index()
        src = np.array([idx[s] for s, _, _ in self.edges], dtype=int)
        dst = np.array([idx[d] for _, d, _ in self.edges], dtype=int)
        return src, dst, np.array([w for _, _, w in self.edges], dtype=float)

    def weight_matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """(weights, present) n x n matrices."""
        n = self.size
        w = np.zeros((n, n))
        present = np.zeros((n, n), dtype=bool)
        src, dst, ws = self.edge_arrays()
        w[src, dst] = ws
        present[src, dst] = True
        return w, present

    def permuted(self, order: list[int], prefix: str = "") -> PerceptGraph:
        """The same graph with its nodes listed in another order (and optionally renamed)."""
        rename = {n: prefix + n for n in self.nodes}
        return PerceptGraph(
            nodes=tuple(rename[self.nodes[i]] for i in order),
            labels=tuple(self.labels[i] for i in order),
            edges=tuple((rename[s], rename[d], w) for s, d, w in self.edges),
        )
