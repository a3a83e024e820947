"""Backpropagation: gradients against finite differences, fold batching, bad input."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from pydantic import ValidationError

from core.learning.backprop import TrainConfig, cross_entropy, train, train_many
from core.learning.kbann import extend, perceptron_net, translate
from core.learning.network import LayeredNet, forward
from core.learning.theory import parse_theory
from tests.learning.helpers import all_assignments


def _small_net():
    theory = parse_theory("a :- b, not c.\nd :- a, e.\nd :- not b.")
    return extend(translate(theory), np.random.default_rng(3), hidden_per_level=1, weak=0.3)


def test_one_step_equals_finite_difference_gradient() -> None:
    net = _small_net()
    x = all_assignments(net.n_inputs)
    y = np.array([(row[0] + row[2]) % 2 for row in x])  # a target the theory gets wrong
    lr = 1e-3
    cfg = TrainConfig(epochs=1, learning_rate=lr, momentum=0.0)
    stepped = train(net, x, y, cfg)
    grad_w = (net.weights - stepped.weights) / lr
    grad_t = (net.theta - stepped.theta) / lr
    eps = 1e-6
    for u, s in zip(*np.nonzero(net.mask), strict=True):
        w = net.weights.copy()
        w[u, s] += eps
        up = cross_entropy(net.with_params(w, net.theta), x, y)
        w[u, s] -= 2 * eps
        down = cross_entropy(net.with_params(w, net.theta), x, y)
        assert grad_w[u, s] == pytest.approx((up - down) / (2 * eps), abs=1e-7)
    for u in range(len(net.units)):
        t = net.theta.copy()
        t[u] += eps
        up = cross_entropy(net.with_params(net.weights, t), x, y)
        t[u] -= 2 * eps
        down = cross_entropy(net.with_params(net.weights, t), x, y)
        assert grad_t[u] == pytest.approx((up - down) / (2 * eps), abs=1e-7)
    # No weight appears where there is no link.
    assert np.all(stepped.weights[~net.mask] == 0)


def test_xor_is_learned_and_training_is_reproducible() -> None:
    x = all_assignments(2)
    y = np.array([0.0, 1.0, 1.0, 0.0])
    net = perceptron_net(["p", "q"], 3, np.random.default_rng(0), scale=1.0)
    cfg = TrainConfig(epochs=600, learning_rate=1.0, seed=4, init_noise=0.1)
    trained = train(net, x, y, cfg)
    np.testing.assert_array_equal(trained.predict(x)[:, 0] > 0.5, y > 0.5)
    again = train(net, x, y, cfg)
    np.testing.assert_array_equal(again.weights, trained.weights)
    assert net.weights is not trained.weights and np.all(net.theta == 0)  # input untouched


def test_stacked_folds_equal_separate_trainings() -> None:
    net = _small_net()
    x = all_assignments(net.n_inputs)
    y = x[:, 0] * (1 - x[:, 1])
    ew = 1.0 - np.eye(len(x))[:3]
    cfg = TrainConfig(epochs=20, learning_rate=0.3)
    w, theta = train_many(net, x, y, ew, cfg)
    for f in range(3):
        single = train(net, x, y, cfg, example_weights=ew[f])
        np.testing.assert_allclose(w[f], single.weights, atol=1e-12)
        np.testing.assert_allclose(theta[f], single.theta, atol=1e-12)


def test_training_reduces_the_error_of_a_wrong_theory() -> None:
    net = _small_net()
    x = all_assignments(net.n_inputs)
    y = x[:, 2]  # d should simply be e
    before = cross_entropy(net, x, y)
    after = train(net, x, y, TrainConfig(epochs=300, learning_rate=0.5))
    assert cross_entropy(after, x, y) < before / 5
    np.testing.assert_array_equal(after.predict(x)[:, 0] > 0.5, y > 0.5)


@pytest.mark.parametrize(
    ("where", "match"), [("x", r"x\(1, 2\) is nan"), ("y", r"y\(3, 0\) is inf")]
)
def test_non_finite_data_is_rejected(where: str, match: str) -> None:
    net = _small_net()
    x = all_assignments(net.n_inputs)
    y = np.zeros(len(x))
    if where == "x":
        x[1, 2] = np.nan
    else:
        y[3] = np.inf
    weights = net.weights.copy()
    with pytest.raises(ValueError, match=match):
        train(net, x, y, TrainConfig(epochs=1))
    np.testing.assert_array_equal(net.weights, weights)


def test_shape_errors() -> None:
    net = _small_net()
    with pytest.raises(ValueError, match="x must have shape"):
        train(net, np.zeros((4, 7)), np.zeros(4), TrainConfig())
    with pytest.raises(ValueError, match="targets must lie in"):
        train(net, np.zeros((4, net.n_inputs)), np.full(4, 2.0), TrainConfig())
    with pytest.raises(ValueError):
        TrainConfig(learning_rate=float("nan"))


def _skip_net(rng: np.random.Generator) -> LayeredNet:
    """A net with links from the inputs into every level (not only the first)."""
    net = _small_net()
    src_levels = np.concatenate([np.zeros(net.n_inputs, dtype=int), net.levels])
    add = (src_levels[None, :] < net.levels[:, None]) & ~net.mask
    w = net.weights.copy()
    w[add] = rng.normal(0.0, 0.7, int(add.sum()))
    return replace(net, weights=w, mask=net.mask | add)


def test_forward_over_linked_columns_equals_the_full_product() -> None:
    rng = np.random.default_rng(8)
    net = _skip_net(rng)
    x = all_assignments(net.n_inputs)
    w = np.stack([net.weights, net.weights * 0.5])
    t = np.stack([net.theta, net.theta + 0.25])
    groups = net.level_groups()
    full = forward(w, t, x, net.n_inputs, groups)
    fast = forward(w, t, x, net.n_inputs, groups, net.level_sources())
    per_set_x = forward(w, t, np.stack([x, x]), net.n_inputs, groups, net.level_sources())
    np.testing.assert_allclose(fast, full, rtol=0, atol=1e-12)
    np.testing.assert_allclose(per_set_x, full, rtol=0, atol=1e-12)
    # Independent check of one unit: sigmoid of its weighted sum minus theta.
    u = len(net.units) - 1
    z = full[1, :, : net.n_inputs + u] @ w[1, u, : net.n_inputs + u] - t[1, u]
    np.testing.assert_allclose(full[1, :, net.n_inputs + u], 1 / (1 + np.exp(-z)), atol=1e-12)


def test_float32_training_follows_float64() -> None:
    net = _skip_net(np.random.default_rng(2))
    x = all_assignments(net.n_inputs)
    y = np.array([(row[0] + row[2]) % 2 for row in x])
    cfg = TrainConfig(epochs=30, learning_rate=0.5, momentum=0.9)
    w64, t64 = train_many(net, x, y, np.ones((2, len(x))), cfg)
    w32, t32 = train_many(
        net, x, y, np.ones((2, len(x))), cfg.model_copy(update={"precision": "float32"})
    )
    assert w32.dtype == np.float32 and w64.dtype == np.float64
    np.testing.assert_allclose(w32, w64, atol=1e-3)
    np.testing.assert_allclose(t32, t64, atol=1e-3)
    assert np.abs(w64 - net.weights).max() > 0.1  # it did train


def test_precision_must_be_a_known_dtype() -> None:
    with pytest.raises(ValidationError, match="precision"):
        TrainConfig(precision="float16")  # type: ignore[arg-type]
