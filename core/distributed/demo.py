"""Small nets driven through the WorldAdapter, for distributed runs, tests and benchmarks."""

from __future__ import annotations

from core.nodenet.net import Nodenet
from core.world import World, default_world


def seeker_net(gestalt: str = "mushroom", seed: int = 0) -> Nodenet:
    """A Braitenberg vehicle on wheels: cruises (bias from ``body.alive``), steers toward the
    nearest ``gestalt`` (its bearing drives the wheels crosswise) and eats when one is seen."""
    net = Nodenet(seed=seed, name=f"seek {gestalt}")
    root = net.root
    alive = net.create_node("sensor", root, name="bias", params={"datasource": "body.alive"})
    bearing = net.create_node(
        "sensor", root, name="bearing", params={"datasource": f"seen.{gestalt}.bearing"}
    )
    present = net.create_node(
        "sensor", root, name="seen", params={"datasource": f"seen.{gestalt}.present"}
    )
    left = net.create_node("actuator", root, name="left", params={"datatarget": "wheel_left"})
    right = net.create_node("actuator", root, name="right", params={"datatarget": "wheel_right"})
    eat = net.create_node("actuator", root, name="eat", params={"datatarget": "eat"})
    net.create_link(alive, "gen", left, "gen", weight=0.6)
    net.create_link(alive, "gen", right, "gen", weight=0.6)
    net.create_link(bearing, "gen", left, "gen", weight=-0.8)
    net.create_link(bearing, "gen", right, "gen", weight=0.8)
    net.create_link(present, "gen", eat, "gen", weight=0.7)
    return net


def forager_net(seed: int = 0) -> Nodenet:
    """A grid walker: heads east, turns north when it sees a bush, eats when hungry,
    drinks when thirsty."""
    net = Nodenet(seed=seed, name="grid forager")
    root = net.root
    alive = net.create_node("sensor", root, name="bias", params={"datasource": "body.alive"})
    bush = net.create_node("sensor", root, name="bush", params={"datasource": "seen.bush.present"})
    blocked = net.create_node("sensor", root, name="blocked", params={"datasource": "move_east"})
    hunger = net.create_node("sensor", root, name="hunger", params={"datasource": "demand.food"})
    thirst = net.create_node("sensor", root, name="thirst", params={"datasource": "demand.water"})
    east = net.create_node("actuator", root, name="east", params={"datatarget": "move_east"})
    north = net.create_node("actuator", root, name="north", params={"datatarget": "move_north"})
    eat = net.create_node("actuator", root, name="eat", params={"datatarget": "eat"})
    drink = net.create_node("actuator", root, name="drink", params={"datatarget": "drink"})
    net.create_link(alive, "gen", east, "gen", weight=0.6)
    net.create_link(bush, "gen", north, "gen", weight=0.7)
    net.create_link(blocked, "gen", north, "gen", weight=-0.8)  # east failed (-1): go north
    net.create_link(hunger, "gen", eat, "gen", weight=4.0)
    net.create_link(thirst, "gen", drink, "gen", weight=4.0)
    return net


def demo_world(seed: int = 0, wheeled: int = 1, grid: int = 1) -> tuple[World, list[int]]:
    """The default island with agents placed at random cells drawn under ``seed``."""
    import numpy as np

    world = default_world()
    world.rng = np.random.default_rng(seed)
    ids = [world.add_agent(locomotion="wheels") for _ in range(wheeled)]
    ids += [world.add_agent(locomotion="grid") for _ in range(grid)]
    return world, ids
