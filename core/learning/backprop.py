"""Backpropagation on a LayeredNet's own weights and thresholds (numpy, vectorised).

Training is full-batch gradient descent with momentum on the cross-entropy of the output
units, optionally with weight decay towards the initial weights (which keeps a KBANN net
close to its theory where the data do not argue otherwise). Many independent trainings --
e.g. the folds of a leave-one-out run -- are done at once by stacking parameter sets along a
leading axis and giving each its own per-example weights.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from core.learning.network import LayeredNet, forward_units


class TrainConfig(BaseModel):
    """Hyper-parameters of backpropagation."""

    model_config = ConfigDict(frozen=True)

    epochs: int = Field(300, ge=0)
    learning_rate: float = Field(0.5, gt=0, allow_inf_nan=False)
    momentum: float = Field(0.9, ge=0, lt=1, allow_inf_nan=False)
    decay: float = Field(0.0, ge=0, allow_inf_nan=False)  # L2 pull towards initial weights
    seed: int = 0  # seeds the initial perturbation of the weights
    init_noise: float = Field(0.0, ge=0, allow_inf_nan=False)
    # float32 halves memory traffic (the batched trainings are bandwidth-bound); float64 is
    # the default so gradient checks and small nets keep full precision.
    precision: Literal["float64", "float32"] = "float64"


def _check(x: np.ndarray, y: np.ndarray, net: LayeredNet) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if x.ndim != 2 or x.shape[1] != net.n_inputs:
        raise ValueError(f"x must have shape (n, {net.n_inputs}), got {x.shape}")
    if y.shape != (x.shape[0], len(net.outputs)):
        raise ValueError(f"y must have shape ({x.shape[0]}, {len(net.outputs)}), got {y.shape}")
    for name, arr in (("x", x), ("y", y)):
        bad = np.argwhere(~np.isfinite(arr))
        if len(bad):
            raise ValueError(f"{name}{tuple(int(i) for i in bad[0])} is {arr[tuple(bad[0])]}")
    if np.any((y < 0) | (y > 1)):
        raise ValueError("targets must lie in [0, 1]")
    return x, y


def train_many(
    net: LayeredNet,
    x: np.ndarray,
    y: np.ndarray,
    example_weights: np.ndarray,
    config: TrainConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """Train F copies of ``net`` at once; copy f weights example b by example_weights[f, b].

    Returns stacked weights (F, U, S) and thresholds (F, U). ``net`` is not modified.
    """
    x, y = _check(x, y, net)
    ew = np.asarray(example_weights, dtype=float)
    if ew.ndim != 2 or ew.shape[1] != x.shape[0] or not np.all(np.isfinite(ew)) or np.any(ew < 0):
        raise ValueError("example_weights must be finite, non-negative, shape (F, n_examples)")
    ew = ew / np.maximum(ew.sum(axis=1, keepdims=True), 1e-12)
    dtype = np.float32 if config.precision == "float32" else np.float64
    x, y, ew = x.astype(dtype), y.astype(dtype), ew.astype(dtype)
    n_sets = ew.shape[0]
    n_in = net.n_inputs
    groups = net.level_groups()
    # Only the columns a level is linked from take part: most units have no input links.
    sources = net.level_sources()
    out_units = np.array(net.outputs)
    mask = net.mask.astype(dtype)
    rng = np.random.default_rng(config.seed)

    w0 = np.broadcast_to(net.weights.astype(dtype), (n_sets, *net.weights.shape)).copy()
    t0 = np.broadcast_to(net.theta.astype(dtype), (n_sets, *net.theta.shape)).copy()
    if config.init_noise:
        w0 += (rng.normal(0.0, config.init_noise, w0.shape) * mask).astype(dtype)
    w, theta = w0.copy(), t0.copy()
    vw, vt = np.zeros_like(w), np.zeros_like(theta)
    lr, mom, decay = config.learning_rate, config.momentum, config.decay
    for _ in range(config.epochs):
        u = forward_units(w, theta, x, n_in, groups, sources)
        # dL/da of the units only: inputs need no gradient.
        d_u = np.zeros((n_sets, x.shape[0], len(net.units)), dtype=dtype)
        # Cross-entropy with a sigmoid output: dL/dz = a - y for the output units.
        d_z_out = (u[:, :, out_units] - y[None]) * ew[:, :, None]
        gw = np.zeros_like(w)
        gt = np.zeros_like(theta)
        for k in reversed(range(len(groups))):
            idx, cols = groups[k], sources[k]
            act = u[:, :, idx]
            d_z = d_u[:, :, idx] * act * (1.0 - act)
            hit = np.isin(out_units, idx)
            if hit.any():
                pos = np.searchsorted(idx, out_units[hit])
                d_z[:, :, pos] += d_z_out[:, :, hit]
            ins, units = cols[cols < n_in], cols[cols >= n_in]
            d_zt = d_z.transpose(0, 2, 1)  # (F, k, B)
            if len(ins):  # the inputs are shared: one large product
                g_in = d_zt.reshape(n_sets * len(idx), -1) @ x[:, ins]
                gw[:, idx[:, None], ins[None, :]] = g_in.reshape(n_sets, len(idx), len(ins))
            if len(units):
                gw[:, idx[:, None], units[None, :]] = d_zt @ u[:, :, units - n_in]
                d_u[:, :, units - n_in] += d_z @ w[:, idx[:, None], units[None, :]]
            gt[:, idx] = -d_z.sum(axis=1)
        gw = gw * mask + decay * (w - w0)
        gt = gt + decay * (theta - t0)
        vw = mom * vw - lr * gw
        vt = mom * vt - lr * gt
        w += vw
        theta += vt
    return w, theta


def train(
    net: LayeredNet,
    x: np.ndarray,
    y: np.ndarray,
    config: TrainConfig,
    example_weights: np.ndarray | None = None,
) -> LayeredNet:
    """Train one copy of ``net`` and return it (the argument is left unchanged)."""
    ew = np.ones((1, len(x))) if example_weights is None else np.asarray(example_weights)[None]
    w, theta = train_many(net, x, y, ew, config)
    return net.with_params(w[0], theta[0])


def cross_entropy(net: LayeredNet, x: np.ndarray, y: np.ndarray) -> float:
    """Mean cross-entropy of the outputs (for checks and monitoring)."""
    x, y = _check(x, y, net)
    p = np.clip(net.predict(x), 1e-12, 1 - 1e-12)
    return float(-np.mean(y * np.log(p) + (1 - y) * np.log(1 - p)))
