"""Small reflex nets driven through a WorldAdapter (no motivation): a wheeled seeker, a grid
forager and a wheeled grazer. The grazer is shipped as saved_nets/grazer.json, the island's
simple agent (core.agents.worlds)."""

from __future__ import annotations

from core.nodenet.net import Nodenet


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


def grazer_net(seed: int = 0) -> Nodenet:
    """A wheeled grazer (saved_nets/grazer.json, the island's simple agent): it cruises,
    turns left while it is held up (its speed below the cruising speed, e.g. against a wall),
    steers towards the nearest nut and eats it, and drinks when thirsty (on a shore, say).

    Wheels: left = 0.6 − 0.8·bearing, right = 1.1 − 3·speed + 0.8·bearing (bearing of the
    nearest nut, positive to the left); cruising at 0.15 units a tick the −3·speed cancels
    the extra 0.5 on the right wheel, so it goes straight.
    """
    net = Nodenet(seed=seed, name="grazer")
    root = net.root

    def sensor(name: str, ds: str, x: float) -> str:
        return net.create_node(
            "sensor", root, name=name, position=(x, 3.0), params={"datasource": ds}
        )

    def actuator(name: str, dt: str, x: float) -> str:
        return net.create_node(
            "actuator", root, name=name, position=(x, -3.0), params={"datatarget": dt}
        )

    alive = sensor("bias", "body.alive", -6)
    speed = sensor("speed", "body.speed", -3)
    bearing = sensor("nut bearing", "seen.nut.bearing", 0)
    present = sensor("nut seen", "seen.nut.present", 3)
    thirst = sensor("thirst", "demand.water", 6)
    left = actuator("wheel left", "wheel_left", -4.5)
    right = actuator("wheel right", "wheel_right", -1.5)
    eat = actuator("eat", "eat", 1.5)
    drink = actuator("drink", "drink", 4.5)
    net.create_link(alive, "gen", left, "gen", weight=0.6)
    net.create_link(alive, "gen", right, "gen", weight=1.1)
    net.create_link(speed, "gen", right, "gen", weight=-3.0)
    net.create_link(bearing, "gen", left, "gen", weight=-0.8)
    net.create_link(bearing, "gen", right, "gen", weight=0.8)
    net.create_link(present, "gen", eat, "gen", weight=0.7)
    net.create_link(thirst, "gen", drink, "gen", weight=4.0)
    return net
