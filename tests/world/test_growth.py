"""Plant growth as a separable, pure component."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from core.world import GrowthState, grow

from .helpers import make_world


def test_growth_by_hand() -> None:
    s = GrowthState(
        np.array([0.0, 2.5, 3.0, 7.0]),
        np.array([1.0, 3.0, 3.0, 0.0]),
        np.array([0.25, 1.0, 1.0, 1.0]),
    )
    out = grow(s)
    assert out.amount.tolist() == [0.25, 3.0, 3.0, 7.0]
    assert s.amount.tolist() == [0.0, 2.5, 3.0, 7.0]  # the input is left alone


@given(
    st.integers(1, 20).flatmap(
        lambda n: st.tuples(
            arrays(float, n, elements=st.floats(0, 10)),
            arrays(float, n, elements=st.floats(0, 10)),
            arrays(float, n, elements=st.floats(0, 1)),
        )
    )
)
def test_growth_never_exceeds_capacity_and_never_shrinks(arrs) -> None:
    amount, capacity, rate = arrs
    amount = np.minimum(amount, capacity)
    out = grow(GrowthState(amount, capacity, rate)).amount
    res = capacity > 0
    assert (out[res] <= capacity[res]).all() and (out >= amount).all()
    assert np.array_equal(out[~res], amount[~res])


def test_world_uses_its_growth_component() -> None:
    world = make_world()
    hole = world.add_object("waterhole", 5.0, 5.0, amount=1.0)

    class Double:
        def step(self, state: GrowthState) -> GrowthState:
            return GrowthState(state.amount * 2, state.capacity, state.rate)

    world.growth = Double()
    world.step(2)
    assert world.objects.amount[world.objects.row_of[hole]] == 4.0
