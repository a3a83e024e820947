"""KBANN nets inside the real node-net engine: evaluation, training write-back, saving."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from core.learning.backprop import TrainConfig, train
from core.learning.kbann import extend, sufficient_omega, translate
from core.learning.netbridge import build_nodenet, read_layered, run_in_net, write_back
from core.learning.theory import Theory, parse_theory
from core.nodenet.persist import load_net, save_net
from tests.learning.helpers import all_assignments, small_theories

THEORY = """
a :- b, not c.
d :- a, e.
d :- not b.
f :- d, not a.
"""


def _check_exact(theory: Theory) -> None:
    layered = translate(theory, omega=sufficient_omega(theory))
    net, binding = build_nodenet(layered)
    x = all_assignments(layered.n_inputs)
    acts = run_in_net(net, binding, layered, x)
    for row, act in zip(x, acts, strict=True):
        truth = theory.evaluate(dict(zip(layered.inputs, map(bool, row), strict=True)))
        for head, value in truth.items():
            assert (act[layered.unit_index(head)] > 0.5) == value, (head, row)


def test_spreading_activation_evaluates_every_clause() -> None:
    _check_exact(parse_theory(THEORY))
    _check_exact(parse_theory("a :- b, not c."))


@settings(max_examples=15, deadline=None)
@given(small_theories(max_inputs=3))
def test_spreading_activation_is_exact_on_random_theories(theory: Theory) -> None:
    _check_exact(theory)


def test_structure_in_the_net() -> None:
    layered = translate(parse_theory("a :- b, not c.\nd :- a, e."))
    net, binding = build_nodenet(layered)
    a, d = binding.units
    assert net.node(a).name == "a" and net.gate_params(a, "sur")["fact"] == "sigmoid"
    assert net.gate_params(d, "sur")["theta"] == 6.0
    up = net.find_link(a, "sur", d, "gen")
    down = net.find_link(d, "sub", a, "gen")
    assert up is not None and net.link_info(up).weight == 4.0
    assert down is not None and net.activator(binding.nodespace, "sub") == 0.0
    b_sensor = binding.sensors[0]
    assert net.node(b_sensor).params["datasource"] == "b"
    assert net.link_info(net.find_link(binding.sensors[1], "gen", a, "gen")).weight == -4.0


def test_trained_weights_go_back_into_the_net(tmp_path) -> None:
    theory = parse_theory(THEORY)
    layered = extend(translate(theory), np.random.default_rng(0), hidden_per_level=1)
    net, binding = build_nodenet(layered)
    # Train on what the net itself holds, then write back.
    from_net, binding2 = read_layered(net, binding.nodespace)
    x = all_assignments(layered.n_inputs)
    y = x[:, 0] * x[:, 2]  # "f" should become b and e
    trained = train(from_net, x, y, TrainConfig(epochs=200, learning_rate=0.5))
    write_back(net, binding2, trained)
    acts = run_in_net(net, binding2, trained, x)
    np.testing.assert_allclose(acts, trained.activations(x)[:, trained.n_inputs :], atol=1e-12)
    # The saved net is an ordinary net file that loads back to the same function.
    path = tmp_path / "kbann.json"
    save_net(net, path)
    loaded = load_net(path)
    again, _ = read_layered(loaded, binding.nodespace)
    np.testing.assert_allclose(again.predict(x), trained.predict(x), atol=1e-12)


def test_write_back_refuses_nan_and_changes_nothing() -> None:
    layered = translate(parse_theory(THEORY))
    net, binding = build_nodenet(layered)
    before = net.get_link_weights(binding.link_ids.tolist())
    bad = layered.with_params(layered.weights, np.full(len(layered.units), np.nan))
    with pytest.raises(ValueError, match="non-finite"):
        write_back(net, binding, bad)
    np.testing.assert_array_equal(net.get_link_weights(binding.link_ids.tolist()), before)
