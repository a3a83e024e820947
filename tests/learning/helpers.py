"""Shared helpers for the learning tests."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import strategies as st

from core.learning.network import LayeredNet
from core.learning.theory import Theory, parse_theory


def all_assignments(n: int) -> np.ndarray:
    """Every 0/1 row of length n (2**n rows)."""
    return np.array(list(itertools.product([0.0, 1.0], repeat=n)))


def truth_table(theory: Theory, net: LayeredNet, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(expected truth of every head, the net's unit for that head > 0.5) for each row."""
    heads = theory.heads
    expect = np.array(
        [
            [theory.evaluate(dict(zip(net.inputs, map(bool, row), strict=True)))[h] for h in heads]
            for row in x
        ]
    )
    act = net.activations(x)[:, [net.n_inputs + net.unit_index(h) for h in heads]]
    return expect, act > 0.5


@st.composite
def small_theories(draw: st.DrawFn, max_inputs: int = 4) -> Theory:
    """Layered theories over inputs i0..: up to 3 heads, 3 rules each, 3 antecedents a rule."""
    inputs = [f"i{k}" for k in range(draw(st.integers(1, max_inputs)))]
    lines: list[str] = []
    heads: list[str] = []
    for h in range(draw(st.integers(1, 3))):
        head = f"h{h}"
        for _ in range(draw(st.integers(1, 3))):
            pool = inputs + heads  # only earlier heads: never recursive
            atoms = draw(st.lists(st.sampled_from(pool), min_size=1, max_size=3, unique=True))
            lits = [("not " if draw(st.booleans()) else "") + a for a in atoms]
            lines.append(f"{head} :- {', '.join(lits)}.")
        heads.append(head)
    return parse_theory("\n".join(lines))
