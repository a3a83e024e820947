"""KBANN translation: exact weights, exhaustive truth tables, extension."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from core.learning.data import load_promoters, promoter_theory_text
from core.learning.kbann import (
    extend,
    guaranteed_exact,
    perceptron_net,
    sufficient_omega,
    translate,
)
from core.learning.theory import Theory, TheoryError, parse_theory
from tests.learning.helpers import all_assignments, small_theories, truth_table

# Shaped like the promoter theory: an AND of ANDs over disjoint rules, three levels deep.
DEEP_THEORY = """
    top :- c1, c2.
    c1 :- m1, m2.
    m1 :- a1, a2.
    m1 :- b1, b2.
    m2 :- a3, a4.
    m2 :- b3, b4.
    c2 :- d1, d2.
    c2 :- e1, e2.
"""


def test_conjunction_with_negation_has_conventional_weights() -> None:
    # a :- b, not c: weights +4, -4; threshold (P - 1/2) * 4 with P = 1 positive antecedent.
    net = translate(parse_theory("a :- b, not c."))
    assert net.inputs == ("b", "c")
    np.testing.assert_array_equal(net.weights, [[4.0, -4.0, 0.0]])
    np.testing.assert_array_equal(net.theta, [2.0])
    x = all_assignments(2)
    fires = net.predict(x)[:, 0] > 0.5
    # Only b=1, c=0 (row 2 of 00, 01, 10, 11) fires.
    np.testing.assert_array_equal(fires, [False, False, True, False])
    # Margins are exactly sigmoid(+-2) or lower.
    np.testing.assert_allclose(net.predict(x)[:, 0], 1 / (1 + np.exp(-np.array([-2, -6, 2, -2]))))


def test_disjunction_gets_one_unit_per_rule() -> None:
    net = translate(parse_theory("d :- a, b.\nd :- not c.\nd :- e."))
    assert net.units == ("d#1", "d#2", "d")
    assert net.kinds == ("and", "and", "or")
    np.testing.assert_array_equal(net.theta, [6.0, -2.0, 2.0])
    d = net.unit_index("d")
    inputs = {name: i for i, name in enumerate(net.inputs)}
    assert net.weights[d, inputs["e"]] == 4.0  # a single positive antecedent links directly
    assert net.weights[d, net.n_inputs + net.unit_index("d#1")] == 4.0
    assert list(net.levels) == [1, 1, 2]


def test_small_theories_evaluate_exactly_for_every_assignment() -> None:
    text = """
        a :- b, not c.
        d :- a, e.
        d :- not b.
        f :- d, not a.
        g.
    """
    theory = parse_theory(text)
    net = translate(theory)
    expect, got = truth_table(theory, net, all_assignments(net.n_inputs))
    assert expect.any() and not expect.all()
    np.testing.assert_array_equal(got, expect)


@settings(max_examples=60, deadline=None)
@given(small_theories())
def test_random_layered_theories_are_exact(theory: Theory) -> None:
    net = translate(theory, omega=sufficient_omega(theory))
    expect, got = truth_table(theory, net, all_assignments(net.n_inputs))
    np.testing.assert_array_equal(got, expect)
    if guaranteed_exact(theory, 4.0):
        plain = translate(theory, omega=4.0)
        np.testing.assert_array_equal(
            truth_table(theory, plain, all_assignments(net.n_inputs))[1], expect
        )


@settings(max_examples=30, deadline=None)
@given(small_theories())
def test_extension_keeps_the_theory(theory: Theory) -> None:
    base = translate(theory, omega=sufficient_omega(theory))
    net = extend(base, np.random.default_rng(1), hidden_per_level=2, weak=0.05)
    assert len(net.units) == len(base.units) + 2 * (base.depth - 1)
    expect, got = truth_table(theory, net, all_assignments(net.n_inputs))
    np.testing.assert_array_equal(got, expect)


def test_extension_adds_weak_links_between_adjacent_levels() -> None:
    theory = parse_theory(promoter_theory_text())
    data = load_promoters()
    base = translate(theory, data.features)
    net = extend(base, np.random.default_rng(0), hidden_per_level=2, weak=0.05)
    weak = net.mask & ~net.theory_mask
    assert np.all(np.abs(net.weights[weak]) <= 0.05)
    np.testing.assert_array_equal(net.weights[net.theory_mask], base.weights[base.mask])
    # Every level-1 unit (12 rules + 2 new) sees all 228 inputs.
    level1 = np.flatnonzero(net.levels == 1)
    assert len(level1) == 14
    assert net.mask[level1, :228].all()
    # New units: 2 at each of levels 1..3 (the top, level 4, gets none).
    assert [n for n in net.units if n.startswith("hidden")] == [
        "hidden1.1", "hidden1.2", "hidden2.3", "hidden2.4", "hidden3.5", "hidden3.6",
    ]  # fmt: skip
    # Same seed, same net; another seed, other weak weights.
    again = extend(base, np.random.default_rng(0), hidden_per_level=2, weak=0.05)
    np.testing.assert_array_equal(again.weights, net.weights)
    other = extend(base, np.random.default_rng(1), hidden_per_level=2, weak=0.05)
    assert not np.array_equal(other.weights, net.weights)


def test_untrained_promoter_net_equals_the_symbolic_theory() -> None:
    theory = parse_theory(promoter_theory_text())
    data = load_promoters()
    net = translate(theory, data.features)
    expect, got = truth_table(theory, net, data.x)
    np.testing.assert_array_equal(got, expect)
    # As the theory file says: exact matching recognises none of the promoters.
    assert not expect[:, theory.heads.index("promoter")].any()
    assert int(((net.predict(data.x)[:, 0] > 0.5) != data.y).sum()) == 53


def test_unknown_attribute_is_reported_with_its_position() -> None:
    theory = parse_theory("a :- p1=a,\n     p9=z.")
    with pytest.raises(TheoryError, match=r"line 2, column 6: unknown attribute test 'p9=z'"):
        translate(theory, features=["p1=a", "p1=c"])


@pytest.mark.parametrize("omega", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_omega_is_rejected(omega: float) -> None:
    with pytest.raises(ValueError, match="omega"):
        translate(parse_theory("a :- b."), omega=omega)


def test_perceptron_net_shape() -> None:
    net = perceptron_net(["x", "y"], 3, np.random.default_rng(0))
    assert net.mask.sum() == 2 * 3 + 3
    assert list(net.levels) == [1, 1, 1, 2]
    assert net.outputs == (3,)


def test_omega_4_is_not_exact_for_deep_theories() -> None:
    # Shaped like the promoter theory (OR -> AND -> AND over disjoint rules): with omega = 4
    # the margins shrink level by level until a true "top" reads as false.
    theory = parse_theory(DEEP_THEORY)
    assert not guaranteed_exact(theory, 4.0)
    assert sufficient_omega(theory) == 8.0
    net4 = translate(theory, omega=4.0)
    x = np.array([[1.0 if f in {"a1", "a2", "a3", "a4", "d1", "d2"} else 0.0 for f in net4.inputs]])
    assert theory.evaluate(dict(zip(net4.inputs, map(bool, x[0]), strict=True)))["top"]
    sig = lambda z: 1 / (1 + np.exp(-z))  # noqa: E731
    m = sig(4 * (sig(2.0) + sig(-6.0)) - 2)  # one rule met exactly, the other far off
    top = sig(4 * (sig(4 * 2 * m - 6) + m) - 6)
    assert top < 0.5
    assert net4.predict(x)[0, 0] == pytest.approx(top, abs=1e-12)
    net8 = translate(theory, omega=8.0)
    expect, got = truth_table(theory, net8, all_assignments(net8.n_inputs))
    np.testing.assert_array_equal(got, expect)
    # The promoter theory has the same shape; its bound asks for omega = 8 as well.
    promoters = parse_theory(promoter_theory_text())
    assert not guaranteed_exact(promoters, 4.0) and sufficient_omega(promoters) == 8.0


def test_translate_picks_a_sufficient_omega_by_default() -> None:
    # Three levels of conjunctions over disjunctions: omega = 4 loses the margin on the way up.
    theory = parse_theory(DEEP_THEORY)
    net = translate(theory)
    # The default is sufficient_omega(theory) = 8: every theory link weighs +-8.
    assert set(np.abs(net.weights[net.mask]).tolist()) == {8.0}
    assert net.theta[net.unit_index("top")] == pytest.approx(1.5 * 8.0)
    x = all_assignments(net.n_inputs)
    expect, got = truth_table(theory, net, x)
    assert expect[:, theory.heads.index("top")].any()
    np.testing.assert_array_equal(got, expect)
    # The explicit conventional value is still there, and wrong here: some true "top" reads false.
    net4 = translate(theory, omega=4.0)
    assert set(np.abs(net4.weights[net4.mask]).tolist()) == {4.0}
    _, got4 = truth_table(theory, net4, x)
    top = theory.heads.index("top")
    assert (expect[:, top] & ~got4[:, top]).any()
    # A shallow theory keeps the conventional weights (its sufficient omega is 4).
    shallow = parse_theory("a :- b, not c.")
    np.testing.assert_array_equal(translate(shallow).weights, [[4.0, -4.0, 0.0]])
