"""Promoter data: a fast honest check of KBANN refinement, and the saved trained net."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from core.learning.backprop import TrainConfig, train
from core.learning.data import load_promoters
from core.learning.netbridge import read_layered
from core.learning.promoters import (
    PromoterConfig,
    inner_folds,
    kbann_layered,
    kbann_nodenet,
    omega_scores,
    untrained_errors,
)
from core.nodenet.persist import load_net

SAVED = Path(__file__).resolve().parents[2] / "saved_nets" / "promoters_kbann.json"


def test_data_loads_as_one_hot() -> None:
    data = load_promoters()
    assert data.x.shape == (106, 228) and int(data.y.sum()) == 53
    np.testing.assert_array_equal(data.x.reshape(106, 57, 4).sum(axis=2), 1.0)
    assert data.features[:5] == ("p-50=a", "p-50=c", "p-50=g", "p-50=t", "p-49=a")


def test_training_the_net_beats_the_untrained_theory_on_a_fixed_split() -> None:
    data = load_promoters()
    cfg = PromoterConfig()
    net, ns = kbann_nodenet(data, cfg)
    layered, _ = read_layered(net, ns)
    order = np.random.default_rng(123).permutation(106)
    tr, te = order[:70], order[70:]
    test_set = data.model_copy(update={"x": data.x[te], "y": data.y[te]})
    before = untrained_errors(layered, test_set)
    trained = train(layered, data.x[tr], data.y[tr], cfg.kbann)
    after = untrained_errors(trained, test_set)
    assert before == int(data.y[te].sum())  # the theory calls every example a non-promoter
    assert before >= 15 and after <= 4, (before, after)


def test_saved_promoter_net_is_the_trained_kbann_net() -> None:
    data = load_promoters()
    net = load_net(SAVED)
    (ns,) = [s for s in net.nodespaces() if net.nodespace(s).name == "promoters"]
    layered, _ = read_layered(net, ns)
    assert len(layered.inputs) == 228 and layered.depth == 4
    assert layered.units[layered.outputs[0]] == "promoter"
    assert untrained_errors(layered, data) == 0  # trained on all 106 examples


def test_inner_folds_partition_each_training_set() -> None:
    sets = np.array([[1, 1, 1, 1, 1, 0, 1], [0, 1, 1, 1, 1, 1, 1], [1] * 7], dtype=float)
    fold = inner_folds(sets, 3, np.random.default_rng(0))
    for row, f in zip(sets, fold, strict=True):
        assert np.all(f[row == 0] == -1)
        sizes = np.bincount(f[row > 0], minlength=3)
        assert sizes.sum() == row.sum() and sizes.max() - sizes.min() <= 1


def _quick(**update: object) -> PromoterConfig:
    cheap = TrainConfig(epochs=4, learning_rate=0.5, momentum=0.9, precision="float64")
    return PromoterConfig(kbann=cheap, inner_folds=3, **update)


def test_omega_scores_equal_separate_inner_trainings() -> None:
    """Differential check of the batched inner cross-validation against plain loops."""
    data = load_promoters()
    cfg = _quick(omegas=(3.0, 4.0))
    sets = np.ones((2, 106))
    sets[0, 5] = sets[1, 60] = 0.0
    scores = omega_scores(data, cfg, sets)
    fold = inner_folds(sets, cfg.inner_folds, np.random.default_rng(1000 + cfg.seed))
    for i, omega in enumerate(cfg.omegas):
        net = kbann_layered(data, cfg, omega=omega)
        for f in range(2):
            total = 0.0
            for j in range(cfg.inner_folds):
                keep, held = (fold[f] >= 0) & (fold[f] != j), fold[f] == j
                trained = train(net, data.x[keep], data.y[keep], cfg.kbann)
                p = np.clip(trained.predict(data.x[held])[:, 0], 1e-6, 1 - 1e-6)
                y = data.y[held]
                total += float(-(y * np.log(p) + (1 - y) * np.log(1 - p)).sum())
            assert scores[i, f] == pytest.approx(total, rel=1e-9)


def test_the_held_out_example_does_not_influence_the_choice_of_omega() -> None:
    data = load_promoters()
    cfg = _quick(omegas=(2.0, 4.0))
    sets = np.ones((1, 106))
    sets[0, 7] = 0.0
    flipped = data.model_copy(update={"x": data.x.copy(), "y": data.y.copy()})
    flipped.y[7] = 1.0 - flipped.y[7]
    flipped.x[7] = 1.0 - data.x[7]  # also a different held-out sequence
    np.testing.assert_array_equal(omega_scores(data, cfg, sets), omega_scores(flipped, cfg, sets))
    included = np.ones((1, 106))  # ...while a training example does change the scores
    assert not np.array_equal(
        omega_scores(data, cfg, included), omega_scores(flipped, cfg, included)
    )


@pytest.mark.parametrize("omegas", [(), (0.0, 4.0), (float("nan"),), (3.0, 3.0)])
def test_bad_omega_candidates_are_refused(omegas: tuple[float, ...]) -> None:
    with pytest.raises(ValidationError, match="omegas"):
        PromoterConfig(omegas=omegas)
