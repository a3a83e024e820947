"""The editing API: move, re-kind and refill objects, move agents, paint with a brush."""

from __future__ import annotations

import math

import numpy as np
import pytest

from core.world import WorldError, dumps

from .helpers import CODE, flat, make_world


def island():
    """10 x 10 grass, a cliff cell at (7, 7); a grid agent at (5.5, 5.5), a wheeled one at
    (2, 2), a hazel bush (ids 1-4: the bush and its three nuts) at (8.5, 2.5)."""
    codes = flat()
    codes[7, 7] = CODE["cliff"]
    world = make_world(codes)
    world.add_agent(5.5, 5.5)
    world.add_agent(2.0, 2.0, locomotion="wheels")
    world.add_object("hazel_bush", 8.5, 2.5)
    return world


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda w: w.move_object(99, 1.0, 1.0), "unknown object 99"),
        (lambda w: w.move_object(1, math.nan, 1.0), "finite"),
        (lambda w: w.move_object(1, 11.0, 1.0), "would put it off the map"),
        (lambda w: w.move_object(1, 9.9, 5.0), "would put its part"),
        (lambda w: w.move_object(1, 5.5, 5.0), "solid hazel_bush .* would overlap agent 1"),
        (lambda w: w.set_object_amount(2, 2.0), r"amount 2.0 of a hazelnut must be in \[0, 1"),
        (lambda w: w.set_object_amount(2, math.nan), "amount nan"),
        (lambda w: w.set_object_amount(99, 0.5), "unknown object 99"),
        (lambda w: w.set_object_kind(1, "unicorn"), "unknown object kind 'unicorn'"),
        (lambda w: w.set_object_kind(99, "boulder"), "unknown object 99"),
        (lambda w: w.move_agent(1, math.inf, 2.0), "finite"),
        (lambda w: w.move_agent(99, 2.0, 2.0), "unknown agent 99"),
        (lambda w: w.move_agent(1, -3.0, 2.0), "off the map"),
        (lambda w: w.move_agent(1, 7.5, 7.5), "terrain 'cliff' is impassable"),
        (lambda w: w.move_agent(2, 5.3, 5.5), "overlaps agent 1"),
        (lambda w: w.move_agent(1, 8.5, 2.5), "overlaps hazel_bush 1"),
        (lambda w: w.paint_brush(1.0, 1.0, "lava"), "unknown terrain type 'lava'"),
        (lambda w: w.paint_brush(10.0, 1.0, "sand"), "off the map"),
        (lambda w: w.paint_brush(math.nan, 1.0, "sand"), "finite"),
        (lambda w: w.paint_brush(1.0, 1.0, "sand", 0), "brush must be an integer >= 1"),
        (lambda w: w.paint_brush(1.0, 1.0, "sand", 1.5), "brush must be an integer >= 1"),
        (lambda w: w.paint_brush(1.0, 1.0, "sand", True), "brush must be an integer >= 1"),
        (lambda w: w.paint_brush(5.5, 5.5, "deep_water"), "would trap agent 1"),
    ],
)
def test_bad_edits_are_refused_and_change_nothing(call, message: str) -> None:
    world = island()
    before = dumps(world)
    with pytest.raises(WorldError, match=message):
        call(world)
    assert dumps(world) == before


def test_a_refused_kind_change_puts_the_old_object_back() -> None:
    world = island()
    world.add_object("champignon", 5.5, 6.2)  # id 5, next to agent 1
    before = dumps(world)
    with pytest.raises(WorldError, match="solid boulder .* would overlap agent 1"):
        world.set_object_kind(5, "boulder")
    assert dumps(world) == before


def test_move_object_moves_its_parts_and_keeps_ids_amounts_and_order() -> None:
    world = island()
    world.set_object_amount(3, 0.25)
    ob = world.objects
    ids, pos, rel = ob.ids.copy(), ob.pos.copy(), ob.rel.copy()
    world.move_object(1, 3.5, 7.0)
    np.testing.assert_array_equal(ob.ids, ids)
    np.testing.assert_allclose(ob.pos, pos + np.array([3.5 - 8.5, 7.0 - 2.5]))
    np.testing.assert_allclose(ob.rel[1:], rel[1:])  # parts keep their offsets
    assert ob.amount.tolist() == [0.0, 1.0, 0.25, 1.0]
    assert sorted(ob.within(np.array([3.5, 7.0]), 0.01).tolist()) == [0]
    # The bush is solid where it now stands and no longer where it stood.
    with pytest.raises(WorldError, match="overlaps hazel_bush 1"):
        world.add_agent(3.5, 6.5)
    assert world.add_agent(8.5, 2.5) == 3


def test_move_part_of_an_object() -> None:
    world = island()
    world.move_object(2, 8.0, 3.0)
    ob = world.objects
    r = ob.row_of[2]
    assert ob.pos[r].tolist() == [8.0, 3.0]
    assert ob.rel[r].tolist() == pytest.approx([-0.5, 0.5])  # relative to the bush


def test_set_object_kind_keeps_id_and_place() -> None:
    world = island()
    world.set_object_kind(1, "boulder")
    info = world.objects_view()
    assert info["id"].tolist() == [1]
    assert world.objects.kinds[int(info["kind"][0])].name == "boulder"
    assert info["pos"].tolist() == [[8.5, 2.5]]
    world.set_object_kind(1, "hazel_bush")  # parts come back with fresh ids
    assert world.objects_view()["id"].tolist() == [1, 5, 6, 7]


def test_move_agent_snaps_keeps_state_and_stops_actions() -> None:
    world = island()
    world.set_levels(1, food=0.4)
    world.act(1, "move_north")
    world.step()  # the move is under way
    assert world.body(1).pending == "move_north"
    world.move_agent(1, 3.2, 7.9)
    b = world.body(1)
    assert (b.x, b.y, b.food, b.pending) == (3.5, 7.5, 0.4, None)
    assert world.agents_view()["id"].tolist() == [1, 2]
    world.step()
    b = world.body(1)
    assert (b.x, b.y) == (3.5, 7.5)  # stands still
    world.set_wheels(2, 0.2, 0.2)
    world.step()
    world.move_agent(2, 4.0, 2.0)
    world.step()
    assert (world.body(2).x, world.body(2).y) == (4.0, 2.0)


def test_dead_agents_cannot_be_moved() -> None:
    world = island()
    world.agents.alive[0] = False
    with pytest.raises(WorldError, match="agent 1 is dead"):
        world.move_agent(1, 3.5, 3.5)


def test_paint_brush_paints_a_clipped_square_and_skips_trapping_cells() -> None:
    world = island()
    assert world.paint_brush(1.5, 8.5, "sand", 2) == 9
    assert (world.terrain.codes[7:10, 0:3] == CODE["sand"]).all()
    assert world.paint_brush(0.5, 0.5, "sand", 2) == 4  # clipped at the corner
    assert world.paint_brush(0.5, 0.5, "sand", 2) == 0  # nothing left to change
    # Deep water around agent 1 (at 5.5, 5.5): its own cell would trap it and is skipped.
    assert world.paint_brush(5.5, 5.5, "deep_water", 2) == 8
    assert world.terrain.codes[5, 5] == CODE["grass"]
    assert int((world.terrain.codes == CODE["deep_water"]).sum()) == 8
