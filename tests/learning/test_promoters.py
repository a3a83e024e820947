"""Promoter data: a fast honest check of KBANN refinement, and the saved trained net."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from core.learning.backprop import train
from core.learning.data import load_promoters
from core.learning.netbridge import read_layered
from core.learning.promoters import PromoterConfig, kbann_nodenet, untrained_errors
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
