"""Light sources and the two light sensors: values by hand, and Braitenberg's vehicle 2b."""

from __future__ import annotations

import math

import pytest

from core.world import (
    DEFAULT_TERRAIN_TYPES,
    ObjectKind,
    Terrain,
    World,
    WorldConfig,
    WorldError,
)

from .helpers import STILL, flat

LAMP = ObjectKind("lamp", "lamp", 0.25, (1.0, 0.9, 0.3), 2.0, light=20.0)
DIM = ObjectKind("dim", "lamp", 0.25, light=5.0)


def lit_world(*lamps: tuple[float, float], kinds=(LAMP,), config=STILL) -> World:
    world = World(Terrain(flat(), DEFAULT_TERRAIN_TYPES), kinds, config)
    for x, y in lamps:
        world.add_object(kinds[0].name, x, y)
    return world


def by_hand(agent: tuple[float, float], heading: float, lamp: tuple[float, float], i: float):
    """intensity · (1 + cos θ) / 2 / (d + 1)² at each sensor, written out without numpy."""
    out = []
    for side in (+1, -1):
        a = heading + side * math.pi / 4
        sx, sy = agent[0] + 0.35 * math.cos(a), agent[1] + 0.35 * math.sin(a)
        dx, dy = lamp[0] - sx, lamp[1] - sy
        d = math.sqrt(dx * dx + dy * dy)
        cos = (dx * math.cos(a) + dy * math.sin(a)) / d
        out.append(i * (1 + cos) / 2 / (d + 1) ** 2)
    return out


@pytest.mark.parametrize(
    ("lamp", "heading"), [((8.0, 5.0), 0.0), ((5.0, 8.0), 0.0), ((2.0, 3.0), 1.0)]
)
def test_brightness_at_the_two_sensors_is_the_documented_formula(lamp, heading) -> None:
    world = lit_world(lamp)
    aid = world.add_agent(5.0, 5.0, locomotion="wheels", heading=heading)
    v = world.observe(aid)
    left, right = by_hand((5.0, 5.0), heading, lamp, 20.0)
    assert v["light.left"] == pytest.approx(left, rel=1e-12)
    assert v["light.right"] == pytest.approx(right, rel=1e-12)


def test_a_light_ahead_lights_both_sensors_alike_a_light_to_the_left_the_left_one_more() -> None:
    world = lit_world((8.0, 5.0))
    ahead = world.add_agent(5.0, 5.0, locomotion="wheels", heading=0.0)
    v = world.observe(ahead)
    assert v["light.left"] == pytest.approx(v["light.right"], rel=1e-12)
    world.remove_agent(ahead)
    turned = world.add_agent(5.0, 5.0, locomotion="wheels", heading=-math.pi / 2)  # south
    v = world.observe(turned)
    assert v["light.left"] > 2 * v["light.right"]  # the lamp (east) is on its left


def test_lights_add_up_and_nothing_is_sensed_without_them_or_when_dead() -> None:
    one = lit_world((8.0, 5.0))
    two = lit_world((8.0, 5.0), (5.0, 8.0))
    a1 = one.add_agent(5.0, 5.0, locomotion="wheels")
    a2 = two.add_agent(5.0, 5.0, locomotion="wheels")
    east, north = by_hand((5, 5), 0, (8, 5), 20), by_hand((5, 5), 0, (5, 8), 20)
    expected = [east[0] + north[0], east[1] + north[1]]
    v = two.observe(a2)
    assert [v["light.left"], v["light.right"]] == pytest.approx(expected, rel=1e-12)
    assert one.observe(a1)["light.left"] < v["light.left"]
    dark = lit_world()
    assert dark.observe(dark.add_agent(5.0, 5.0, locomotion="wheels"))["light.left"] == 0.0
    thirsty = lit_world((8.0, 5.0), config=WorldConfig(water_decay=0.6))
    a3 = thirsty.add_agent(5.0, 5.0, locomotion="wheels")
    assert thirsty.observe(a3)["light.right"] > 0.0
    thirsty.step(2)
    assert not thirsty.body(a3).alive and thirsty.observe(a3)["light.right"] == 0.0


def test_light_is_a_kind_property_checked_and_saved(tmp_path) -> None:
    from core.world import load_world, save_world

    with pytest.raises(WorldError, match="light >= 0"):
        lit_world(kinds=(ObjectKind("bad", "lamp", 0.2, light=-1.0),))
    world = lit_world((3.0, 3.0), kinds=(DIM,))
    save_world(world, tmp_path / "w.json")
    again = load_world(tmp_path / "w.json")
    assert again.objects.kinds[0].light == 5.0
    aid = again.add_agent(5.0, 5.0, locomotion="wheels")
    assert again.observe(aid)["light.left"] == pytest.approx(
        by_hand((5, 5), 0.0, (3, 3), 5.0)[0], rel=1e-12
    )
