"""Files for the distributed tests: a project folder (a world naming its nets by path, a net
whose node type comes from a native module, a sweep spec) as a researcher has it on disk."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from core.agents.reflexes import seeker_net
from core.nodenet import Nodenet
from core.nodenet.native import NativeModules
from core.nodenet.persist import save_net

ROOT = Path(__file__).resolve().parents[2]

# A node type of the user's own: the push it gives the left wheel grows with the bias it gets.
PUSH = """
from core.nodenet.native import native_module


@native_module(slots=["gen"], gates=["gen"], parameters={"push": 0.5}, always_run=True)
def Push(node, net):
    node.set_gate("gen", node.params["push"] * (1.0 + node.slot("gen")))
"""


def push_net(natives: NativeModules) -> Nodenet:
    """A wheeled net that needs the ``Push`` native module: it cruises in a curve (Push on
    the left wheel) and eats mushrooms it sees."""
    net = Nodenet(seed=3, name="pusher")
    natives.install(net)
    root = net.root
    bias = net.create_node("sensor", root, name="bias", params={"datasource": "body.alive"})
    seen = net.create_node(
        "sensor", root, name="seen", params={"datasource": "seen.mushroom.present"}
    )
    push = net.create_node("Push", root, name="push", params={"push": 0.4})
    left = net.create_node("actuator", root, name="left", params={"datatarget": "wheel_left"})
    right = net.create_node("actuator", root, name="right", params={"datatarget": "wheel_right"})
    eat = net.create_node("actuator", root, name="eat", params={"datatarget": "eat"})
    net.create_link(bias, "gen", push, "gen", weight=0.5)
    net.create_link(push, "gen", left, "gen", weight=1.0)
    net.create_link(bias, "gen", right, "gen", weight=0.3)
    net.create_link(seen, "gen", eat, "gen", weight=0.7)
    return net


def project(folder: Path) -> Path:
    """``folder``/project: native_modules/push.py, nets/ (the pusher, a seeker, the island's
    two nets), worlds/island.json (the shipped island, its nets named by path, plus a pusher
    agent) and sweep.json; returns the project folder."""
    p = folder / "project"
    (p / "native_modules").mkdir(parents=True)
    (p / "native_modules" / "push.py").write_text(PUSH)
    natives = NativeModules(p / "native_modules")
    assert natives.load().ok
    (p / "nets").mkdir()
    save_net(push_net(natives), p / "nets" / "pusher.json")
    save_net(seeker_net("mushroom", 1), p / "nets" / "seeker.json")
    for name in ("agent_default.json", "grazer.json"):
        shutil.copy(ROOT / "saved_nets" / name, p / "nets" / name)
    world = json.loads((ROOT / "saved_worlds" / "island.json").read_text())
    for a in world["agents"]:
        a["mind"]["net"] = "../nets/" + Path(a["mind"]["net"]).name
    third = json.loads(json.dumps(world["agents"][1]))  # the grazer's body, moved a little
    third.update(id=world["next_agent_id"], name="pusher", x=third["x"] + 6.0)
    third["mind"] = {**third["mind"], "net": "../nets/pusher.json", "name": "pusher"}
    world["agents"].append(third)
    world["next_agent_id"] += 1
    (p / "worlds").mkdir()
    (p / "worlds" / "island.json").write_text(json.dumps(world, indent=1))
    spec = {
        "name": "moved",
        "agents": [
            {"name": "pusher", "kind": "net", "net": "nets/pusher.json", "locomotion": "wheels"},
            {"name": "seeker", "kind": "net", "net": "nets/seeker.json", "locomotion": "wheels"},
        ],
        "world": "worlds/island.json",
        "native_modules": "native_modules",
        "parameters": {"world.food_decay": [0.001, 0.01]},
        "seeds": [5],
        "steps": 25,
        "monitors": ["body.food", "gate:push"],
        "output": "moved.csv",
    }
    (p / "sweep.json").write_text(json.dumps(spec))
    return p
