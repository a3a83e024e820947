"""KBANN translation of a Horn-clause theory into a layered sigmoid net (Towell and Shavlik).

Positive antecedent: weight +omega; negated antecedent: -omega. A conjunctive unit has
threshold (P - 1/2)*omega, P counting the positive antecedents only (counting negated ones
too is a known bug of a public implementation). A head with several rules becomes a
disjunctive unit over one unit per rule (weights omega, threshold omega/2); a rule whose
body is a single positive atom links that atom to the disjunction directly.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import expit

from core.learning.network import LayeredNet
from core.learning.theory import Clause, Theory, TheoryError

DEFAULT_OMEGA = 4.0  # Towell and Shavlik's value; the start of sufficient_omega's search


def translate(
    theory: Theory, features: Sequence[str] | None = None, omega: float | None = None
) -> LayeredNet:
    """Translate a theory; ``features`` fixes the input order (default: the theory's inputs).

    ``omega`` is the link weight. By default it is ``sufficient_omega(theory)``: the
    conventional 4 where that provably reproduces every clause, else the first of 8, 16, ...
    that does (deep theories lose margin level by level, so ω = 4 can read a true head as
    false). Pass a number to fix it (e.g. ``omega=4.0`` for the published setting).

    Raises TheoryError (with the literal's line and column) for an antecedent that is
    neither a head nor one of ``features``.
    """
    if omega is None:
        omega = sufficient_omega(theory)
    if not np.isfinite(omega) or omega <= 0:
        raise ValueError(f"omega must be a positive finite number, got {omega!r}")
    inputs = tuple(features) if features is not None else tuple(theory.inputs)
    if len(set(inputs)) != len(inputs):
        raise ValueError("duplicate feature names")
    heads = set(theory.heads)
    clash = heads.intersection(inputs)
    if clash:
        raise ValueError(f"features that are also derived propositions: {sorted(clash)}")
    known = set(inputs)
    for clause in theory.clauses:
        for lit in clause.body:
            if lit.atom not in heads and lit.atom not in known:
                raise TheoryError(f"unknown attribute test {lit.atom!r}", lit.line, lit.column)

    # Each entry: (name, kind, [(source name, weight)], theta); sources precede their users.
    specs: list[tuple[str, str, list[tuple[str, float]], float]] = []

    def conj(name: str, clause: Clause, kind: str) -> None:
        links = [(lit.atom, -omega if lit.negated else omega) for lit in clause.body]
        positives = sum(not lit.negated for lit in clause.body)
        specs.append((name, kind, links, (positives - 0.5) * omega))

    for head in theory.head_order():
        rules = theory.rules_for(head)
        if len(rules) == 1:
            conj(head, rules[0], "and")
            continue
        links: list[tuple[str, float]] = []
        for k, rule in enumerate(rules, start=1):
            if len(rule.body) == 1 and not rule.body[0].negated:
                links.append((rule.body[0].atom, omega))
            else:
                conj(f"{head}#{k}", rule, "and")
                links.append((f"{head}#{k}", omega))
        specs.append((head, "or", links, 0.5 * omega))
    return _build(inputs, specs, theory)


def _build(
    inputs: tuple[str, ...],
    specs: list[tuple[str, str, list[tuple[str, float]], float]],
    theory: Theory,
) -> LayeredNet:
    units = tuple(s[0] for s in specs)
    n_in, n_u = len(inputs), len(units)
    col = {name: i for i, name in enumerate(inputs + units)}
    weights = np.zeros((n_u, n_in + n_u))
    theta = np.array([s[3] for s in specs], dtype=float)
    levels = np.zeros(n_u, dtype=int)
    for u, (_, _, links, _) in enumerate(specs):
        lv = 0
        for src, w in links:
            weights[u, col[src]] = w
            if col[src] >= n_in:
                lv = max(lv, levels[col[src] - n_in])
        levels[u] = lv + 1
    outputs = tuple(units.index(o) for o in theory.outputs)
    return LayeredNet(
        inputs=inputs,
        units=units,
        kinds=tuple(s[1] for s in specs),
        levels=levels,
        weights=weights,
        mask=weights != 0,
        theta=theta,
        outputs=outputs,
    )


def extend(
    net: LayeredNet,
    rng: np.random.Generator,
    hidden_per_level: int = 2,
    weak: float = 0.05,
    jitter: float = 0.0,
) -> LayeredNet:
    """Add ``hidden_per_level`` new units at every level below the top, and weak links.

    Every unit at level l gets a link from every source at level l-1 (inputs are level 0)
    that it is not yet linked to, with weights uniform in [-weak, weak]; new units get
    threshold 0. ``jitter`` perturbs the theory weights by N(0, jitter). The theory's
    links keep their meaning, so the extended net still evaluates the clauses (for small
    ``weak``) while learning can add features (new units), generalise and specialise.
    """
    if hidden_per_level < 0 or not np.isfinite(weak) or weak < 0 or jitter < 0:
        raise ValueError("hidden_per_level, weak and jitter must be non-negative and finite")
    n_in, n_old = net.n_inputs, len(net.units)
    new_levels = [lv for lv in range(1, net.depth) for _ in range(hidden_per_level)]
    n_new = len(new_levels)
    n_u = n_old + n_new
    # Insert new units after the old ones; levels keep the evaluation order valid.
    levels = np.concatenate([net.levels, np.array(new_levels, dtype=int)])
    names = net.units + tuple(f"hidden{lv}.{k}" for k, lv in enumerate(new_levels, start=1))
    kinds = net.kinds + ("hidden",) * n_new
    weights = np.zeros((n_u, n_in + n_u))
    weights[:n_old, : n_in + n_old] = net.weights
    if jitter:
        weights[net.mask.nonzero()] += rng.normal(0.0, jitter, int(net.mask.sum()))
    mask = np.zeros_like(weights, dtype=bool)
    mask[:n_old, : n_in + n_old] = net.mask
    theory_mask = mask.copy()
    src_levels = np.concatenate([np.zeros(n_in, dtype=int), levels])
    weak_mask = (src_levels[None, :] == levels[:, None] - 1) & ~mask
    weights[weak_mask] = rng.uniform(-weak, weak, int(weak_mask.sum()))
    mask |= weak_mask
    theta = np.concatenate([net.theta, np.zeros(n_new)])
    return LayeredNet(
        inputs=net.inputs,
        units=names,
        kinds=kinds,
        levels=levels,
        weights=weights,
        mask=mask,
        theta=theta,
        outputs=net.outputs,
        theory_mask=theory_mask,
    )


def perceptron_net(
    inputs: Sequence[str], n_hidden: int, rng: np.random.Generator, scale: float = 0.1
) -> LayeredNet:
    """A plain fully connected net: inputs -> n_hidden sigmoid units -> one output unit."""
    if n_hidden < 1:
        raise ValueError(f"n_hidden must be >= 1, got {n_hidden}")
    n_in = len(inputs)
    n_u = n_hidden + 1
    weights = np.zeros((n_u, n_in + n_u))
    mask = np.zeros_like(weights, dtype=bool)
    mask[:n_hidden, :n_in] = True
    mask[n_hidden, n_in : n_in + n_hidden] = True
    weights[mask] = rng.uniform(-scale, scale, int(mask.sum()))
    return LayeredNet(
        inputs=tuple(inputs),
        units=tuple(f"hidden1.{k}" for k in range(1, n_hidden + 1)) + ("output",),
        kinds=("hidden",) * n_hidden + ("output",),
        levels=np.array([1] * n_hidden + [2]),
        weights=weights,
        mask=mask,
        theta=np.zeros(n_u),
        outputs=(n_hidden,),
        theory_mask=np.zeros_like(mask),
    )


def guaranteed_exact(theory: Theory, omega: float = DEFAULT_OMEGA) -> bool:
    """Whether the translation with this omega provably evaluates every clause exactly.

    Interval propagation: for every proposition a lower bound of its activation when true
    and an upper bound when false, bottom-up. With omega = 4 deep hierarchies can fail
    (a true conjunction of true derived units sums less than P * omega), so this check is
    sufficient, not necessary.
    """
    lo_true: dict[str, float] = {a: 1.0 for a in theory.inputs}
    hi_false: dict[str, float] = {a: 0.0 for a in theory.inputs}
    ok = True

    def sig(z: float) -> float:
        return float(expit(z))  # no overflow warning for the large nets of deep theories

    def rule_bounds(clause: Clause) -> tuple[float, float]:
        pos = [lit.atom for lit in clause.body if not lit.negated]
        neg = [lit.atom for lit in clause.body if lit.negated]
        theta = (len(pos) - 0.5) * omega
        true_net = omega * (sum(lo_true[a] for a in pos) - sum(hi_false[a] for a in neg)) - theta
        false_nets = [omega * (hi_false[a] - 0.5) for a in pos]
        false_nets += [omega * (0.5 - lo_true[a]) for a in neg]
        # A fact is never false: its false bound is vacuous.
        return sig(true_net), (sig(max(false_nets)) if false_nets else 0.0)

    for head in theory.head_order():
        bounds = [rule_bounds(rule) for rule in theory.rules_for(head)]
        if len(bounds) > 1:
            ok &= all(t > 0.5 and f < 0.5 for t, f in bounds)
            lo = sig(omega * min(t for t, _ in bounds) - 0.5 * omega)
            hi = sig(omega * sum(f for _, f in bounds) - 0.5 * omega)
        else:
            lo, hi = bounds[0]
        ok &= lo > 0.5 and hi < 0.5
        lo_true[head], hi_false[head] = lo, hi
    return bool(ok)


def sufficient_omega(theory: Theory, start: float = DEFAULT_OMEGA, limit: float = 1e3) -> float:
    """The first of start, 2*start, 4*start, ... for which :func:`guaranteed_exact` holds
    (what :func:`translate` uses unless it is given ``omega``)."""
    omega = start
    while omega <= limit:
        if guaranteed_exact(theory, omega):
            return omega
        omega *= 2
    raise TheoryError(
        f"no omega up to {limit:g} makes the translation provably exact (the theory is too "
        "deep or too wide); pass omega= to translate"
    )
