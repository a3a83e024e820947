"""Layered sigmoid network: the numpy form of a KBANN hierarchy, independent of the engine.

Sources are the inputs followed by the units; unit ``u`` has incoming weights
``weights[u, s]`` (present where ``mask[u, s]``) and threshold ``theta[u]``, and computes
``sigmoid(sum_s weights[u, s] * a[s] - theta[u])`` -- the engine's sigmoid gate with
theta = threshold. Units only receive from sources of a lower level, so one pass per level
evaluates the net exactly as spreading activation does once it has settled.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


def sigmoid(z: np.ndarray) -> np.ndarray:
    """Logistic function, overflow-safe."""
    return 0.5 * (1.0 + np.tanh(0.5 * z))


@dataclass(frozen=True)
class LayeredNet:
    """A feed-forward net of sigmoid units grouped by level (level 0 = inputs)."""

    inputs: tuple[str, ...]
    units: tuple[str, ...]
    kinds: tuple[str, ...]  # "and", "or", "hidden" or "output" per unit
    levels: np.ndarray  # (n_units,) int >= 1
    weights: np.ndarray  # (n_units, n_inputs + n_units)
    mask: np.ndarray  # bool, same shape: which links exist
    theta: np.ndarray  # (n_units,)
    outputs: tuple[int, ...]  # unit indices of the outputs
    theory_mask: np.ndarray = field(default=None)  # type: ignore[assignment]  # links from rules

    def __post_init__(self) -> None:
        if self.theory_mask is None:
            object.__setattr__(self, "theory_mask", self.mask.copy())

    @property
    def n_inputs(self) -> int:
        """The number of input units."""
        return len(self.inputs)

    @property
    def depth(self) -> int:
        """Highest level (number of link layers on the longest path)."""
        return int(self.levels.max()) if len(self.units) else 0

    def level_groups(self) -> list[np.ndarray]:
        """Unit indices per level, lowest level first."""
        return [np.flatnonzero(self.levels == lv) for lv in range(1, self.depth + 1)]

    def level_sources(self) -> list[np.ndarray]:
        """Per level, the source columns any of its units has a link from (lowest level first)."""
        return [np.flatnonzero(self.mask[idx].any(axis=0)) for idx in self.level_groups()]

    def unit_index(self, name: str) -> int:
        """The index of the unit called ``name``."""
        return self.units.index(name)

    def source_names(self) -> tuple[str, ...]:
        """Names of the weight matrix's columns: the inputs, then the units."""
        return self.inputs + self.units

    def with_params(self, weights: np.ndarray, theta: np.ndarray) -> LayeredNet:
        """A copy with new weights (zero where there is no link) and thresholds."""
        return replace(self, weights=np.where(self.mask, weights, 0.0), theta=theta.copy())

    def activations(self, x: np.ndarray) -> np.ndarray:
        """All source activations (batch, n_inputs + n_units) for inputs x (batch, n_inputs)."""
        return forward(self.weights[None], self.theta[None], x, self.n_inputs, self.level_groups())[
            0
        ]

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Output activations (batch, n_outputs)."""
        a = self.activations(x)
        return a[:, [self.n_inputs + o for o in self.outputs]]


def forward(
    weights: np.ndarray,
    theta: np.ndarray,
    x: np.ndarray,
    n_in: int,
    groups: list[np.ndarray],
    sources: list[np.ndarray] | None = None,
) -> np.ndarray:
    """Batched over F parameter sets: weights (F, U, S), theta (F, U), x (B, n_in) or (F, B, n_in).

    ``sources[k]`` optionally lists the source columns that level k's units are linked from
    (see :meth:`LayeredNet.level_sources`); other columns must have zero weight. Returns
    activations (F, B, S) in the weights' dtype: the inputs, then the units.
    """
    if sources is None:
        sources = [np.arange(weights.shape[2]) for _ in groups]
    u = forward_units(weights, theta, x, n_in, groups, sources)
    a = np.empty((*u.shape[:2], weights.shape[2]), dtype=weights.dtype)
    a[:, :, :n_in] = x
    a[:, :, n_in:] = u
    return a


def forward_units(
    weights: np.ndarray,
    theta: np.ndarray,
    x: np.ndarray,
    n_in: int,
    groups: list[np.ndarray],
    sources: list[np.ndarray],
) -> np.ndarray:
    """The units' activations only (F, B, U); see :func:`forward`."""
    n_sets = weights.shape[0]
    u = np.zeros((n_sets, x.shape[-2], weights.shape[1]), dtype=weights.dtype)
    for idx, cols in zip(groups, sources, strict=True):
        z = level_input(weights, x, u, n_in, idx, cols)
        u[:, :, idx] = sigmoid(z - theta[:, None, idx])
    return u


def level_input(
    weights: np.ndarray, x: np.ndarray, u: np.ndarray, n_in: int, idx: np.ndarray, cols: np.ndarray
) -> np.ndarray:
    """Net input (F, B, len(idx)) of units ``idx`` from source columns ``cols``.

    ``u`` holds the units' activations (F, B, U). Inputs shared by all F parameter sets
    (x of shape (B, n_in)) go through one large matrix product instead of F small ones.
    """
    n_sets, batch = u.shape[0], u.shape[1]
    ins, units = cols[cols < n_in], cols[cols >= n_in]
    z = np.zeros((n_sets, batch, len(idx)), dtype=u.dtype)
    if len(ins):
        w_in = weights[:, idx[:, None], ins[None, :]]  # (F, k, c)
        if x.ndim == 2:
            flat = x[:, ins] @ w_in.reshape(n_sets * len(idx), len(ins)).T  # (B, F*k)
            z += flat.reshape(batch, n_sets, len(idx)).transpose(1, 0, 2)
        else:
            z += x[:, :, ins] @ w_in.transpose(0, 2, 1)
    if len(units):
        w_u = weights[:, idx[:, None], units[None, :]]
        z += u[:, :, units - n_in] @ w_u.transpose(0, 2, 1)
    return z
