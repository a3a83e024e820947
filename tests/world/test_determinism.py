"""Lock-step runs are bit-for-bit reproducible under a seed."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from core.world import ACTIONS, World, generate_island

from .helpers import CODE


def run(seed: int, policy_seed: int, reverse: bool = False, ticks: int = 60) -> World:
    world = generate_island(seed=4, size=32)
    world.reset(seed)  # placement below draws from the world's rng
    grid = [world.add_agent() for _ in range(3)]
    wheels = [world.add_agent(locomotion="wheels") for _ in range(3)]
    policy = np.random.default_rng(policy_seed)
    for _ in range(ticks):
        calls = []
        for aid in grid:
            calls.append((aid, ACTIONS[policy.integers(len(ACTIONS))]))
        for aid in wheels:
            calls.append((aid, tuple(policy.uniform(-1, 1, 2))))
        for aid, what in reversed(calls) if reverse else calls:
            if isinstance(what, str):
                world.act(aid, what)
            else:
                world.set_wheels(aid, *what)
        world.step()
    return world


def same(a: World, b: World) -> bool:
    sa, sb = a.state_arrays(), b.state_arrays()
    return all(
        sa[k] == sb[k] if k in ("rng", "tick") else np.array_equal(sa[k], sb[k]) for k in sa
    ) and all(a.results(i) == b.results(i) for i in a.agents.row_of)


def test_same_seed_same_run_bit_for_bit() -> None:
    assert same(run(11, 5), run(11, 5))


def test_order_of_requests_within_a_tick_does_not_matter() -> None:
    assert same(run(11, 5), run(11, 5, reverse=True))


def test_another_seed_places_agents_elsewhere() -> None:
    a, b = run(11, 5, ticks=1), run(12, 5, ticks=1)
    assert not np.array_equal(a.agents.pos, b.agents.pos)


def test_the_default_island_is_generated_reproducibly() -> None:
    a, b = generate_island(seed=9, size=24), generate_island(seed=9, size=24)
    assert np.array_equal(a.terrain.codes, b.terrain.codes)
    assert np.array_equal(a.objects.pos, b.objects.pos)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.sampled_from(ACTIONS), min_size=5, max_size=40))
def test_bodies_stay_in_bounds_whatever_the_actions(seed: int, actions: list[str]) -> None:
    world = generate_island(seed=4, size=24)
    world.reset(seed)
    aid = world.add_agent()
    for action in actions:
        world.act(aid, action)
        world.step(2)
        levels = world.agents.levels
        assert ((levels >= 0) & (levels <= 1)).all()
        code = world.terrain.codes_at(world.agents.pos[0])
        assert world.terrain.passable[code]
        assert code != CODE["deep_water"]
