"""Bad calls raise WorldError naming the problem and change nothing."""

from __future__ import annotations

import math

import pytest

from core.world import WorldError, dumps

from .helpers import CODE, flat, make_world


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda w: w.add_object("boulder", math.nan, 1.0), "finite"),
        (lambda w: w.add_object("unicorn", 1.0, 1.0), "unknown object kind 'unicorn'"),
        (lambda w: w.add_object("boulder", 50.0, 1.0), "off the map"),
        (lambda w: w.add_object("hazelnut", 0.1, 0.1, parent=999), "unknown parent object 999"),
        (lambda w: w.add_object("waterhole", 1.0, 1.0, amount=7), "amount 7"),
        (lambda w: w.add_agent(math.inf, 2.0), "finite"),
        (lambda w: w.add_agent(2.0, 2.0, locomotion="legs"), "unknown locomotion 'legs'"),
        (lambda w: w.add_agent(7.5, 7.5), "impassable"),
        (lambda w: w.add_agent(5.5, 5.5), "overlaps agent 1"),
        (lambda w: w.set_levels(1, food=math.nan), "food must be in"),
        (lambda w: w.set_levels(1, mana=0.5), "unknown body level 'mana'"),
        (lambda w: w.set_wheels(2, 0.1, math.nan), "finite"),
        (lambda w: w.body(99), "unknown agent 99"),
        (lambda w: w.remove_object(99), "unknown object 99"),
        (lambda w: w.paint_terrain(20, 1, "grass"), "off the map"),
    ],
)
def test_bad_calls_are_refused_and_change_nothing(call, message: str) -> None:
    codes = flat()
    codes[7, 7] = CODE["cliff"]
    world = make_world(codes)
    world.add_agent(5.5, 5.5)
    world.add_agent(2.0, 2.0, locomotion="wheels")
    world.add_object("hazel_bush", 8.5, 2.5)
    before = dumps(world)
    with pytest.raises(WorldError, match=message):
        call(world)
    assert dumps(world) == before
