"""The worlds in saved_worlds/: what the generator makes, they open with living agents, every
shipped net's DataSources and DataTargets exist in the world it is meant for, and the
Braitenberg vehicle turns towards the light."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from core.agents import MOTIVATIONAL_DATASOURCES, MOTIVATIONAL_DATATARGETS, senses
from core.agents.simulation import Simulation
from core.agents.worlds import (
    BRAITENBERG,
    GRAZER_NET,
    ISLAND,
    SAVED_NETS,
    SAVED_WORLDS,
    SHIPPED,
    grazer_net,
)
from core.nodenet.persist import load_net
from core.world import DATATARGETS, dumps, load_world

ROOT = Path(__file__).resolve().parents[2]
WORLDS = sorted(SAVED_WORLDS.glob("*.json"))

# Shipped nets that no shipped world runs, and what feeds them instead.
NOT_FOR_A_WORLD = {
    "backtracking.json": "script-execution example: its actuators are a gripper and a pusher",
    "conjunctions.json": "perception example fed by feature DataSources fx, fy, fz",
    "face_partonomy.json": "perception example: face features",
    "face_recognition.json": "perception example: face features",
    "face_script_module.json": "script-execution example: face features",
    "nested_spaces.json": "node-space example with one 'signal' DataSource",
    "promoters_kbann.json": "KBANN promoter classifier: DNA sequence DataSources",
}


def test_the_shipped_worlds_and_grazer_net_are_what_the_generator_makes() -> None:
    assert sorted(SHIPPED) == WORLDS == [BRAITENBERG, ISLAND]
    for path, build in SHIPPED.items():
        assert dumps(build()) == path.read_text(), f"{path.name}: run python -m core.agents.worlds"
    net = load_net(GRAZER_NET)
    built = grazer_net()
    assert net.node_count == built.node_count and net.link_count == built.link_count


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.name)
def test_every_shipped_world_opens_with_living_moving_agents(path: Path) -> None:
    sim = Simulation.load(path)
    start = {aid: (sim.world.body(aid).x, sim.world.body(aid).y) for aid, _ in sim}
    assert start and len(sim.members) == len(sim.world.agents)  # every body has a mind
    sim.tick(300)
    for aid, m in sim:
        b = sim.world.body(aid)
        assert b.alive and m.controller.ticks == 300 == b.age
        assert math.hypot(b.x - start[aid][0], b.y - start[aid][1]) > 1.0, f"{b.name} stood"
    # A world file names its nets by paths relative to itself, as a person writes them.
    raw = json.loads(path.read_text())
    for a in raw["agents"]:
        ref = a["mind"]["net"]
        assert isinstance(ref, str) and (path.parent / ref).resolve().is_file()


def test_every_shipped_net_fits_the_world_it_is_meant_for() -> None:
    used: set[str] = set()
    for path in WORLDS:
        world = load_world(path)
        for aid, mind in world.minds.items():
            used.add(Path(mind.source).name)
            spec = world.spec(mind.near_slots)
            sources, targets = set(spec.datasources), set(DATATARGETS)
            if mind.kind == "motivated":
                # its own: motivation, and the low-level processing's detectors and motor
                sources |= set(MOTIVATIONAL_DATASOURCES) | set(senses.datasources(spec.gestalts))
                targets |= set(MOTIVATIONAL_DATATARGETS)
            net = Simulation(world).members[aid].net
            where = f"{mind.source} in {path.name}"
            assert set(net.datasource_names()) <= sources, where
            assert set(net.datatarget_names()) <= targets, where
    shipped = {p.name for p in SAVED_NETS.glob("*.json")}
    assert {"agent_default.json", "braitenberg.json", "grazer.json"} <= used
    assert shipped == used | set(NOT_FOR_A_WORLD), "a new saved net must be classified here"
    assert not used & set(NOT_FOR_A_WORLD)


def test_the_names_agree_with_docs_world_md() -> None:
    doc = (ROOT / "docs" / "world.md").read_text()
    world = load_world(BRAITENBERG)
    names = [
        *world.spec().datasources,
        *MOTIVATIONAL_DATASOURCES,
        *MOTIVATIONAL_DATATARGETS,
        *senses.datasources(world.gestalts),
    ]
    for name in names:
        family = re.sub(r"\.(\d+|lamp)\.", ".<x>.", name).split(".")[0]
        assert f"`{family}" in doc, name
    for name in ("light.left", "light.right", "agents.near", "body.age", "wheel_left", "eat"):
        assert f"`{name}`" in doc, name


def nearest_lamp(sim: Simulation, aid: int) -> tuple[float, float]:
    """(distance, |bearing| in units of pi) of the nearest lamp from the vehicle."""
    w = sim.world
    b = w.body(aid)
    lamps = w.objects.pos[w.objects.k_light[w.objects.kind] > 0]
    d = np.hypot(lamps[:, 0] - b.x, lamps[:, 1] - b.y)
    k = int(np.argmin(d))
    angle = math.atan2(lamps[k, 1] - b.y, lamps[k, 0] - b.x) - b.heading
    return float(d[k]), abs((angle / math.pi + 1) % 2 - 1)


def uncrossed(sim: Simulation, aid: int) -> None:
    """Braitenberg's vehicle 2a instead of 2b: each sensor drives the wheel on its own side."""
    net = sim.members[aid].net
    for li in [net.link_info(lid) for lid in net.links()]:
        net.delete_link(li.id)
        other = "wheel right" if net.node(li.target).name == "wheel left" else "wheel left"
        net.create_link(li.source, "gen", net.find_nodes(other)[0], "gen", li.weight)


def test_the_braitenberg_vehicle_turns_towards_the_light_and_stays_near_it() -> None:
    sim = Simulation.load(BRAITENBERG)
    (aid,) = sim.members
    d0, b0 = nearest_lamp(sim, aid)
    assert d0 > 10 and b0 > 0.1  # far away, and not heading at it
    sim.tick(60)
    d1, b1 = nearest_lamp(sim, aid)
    assert b1 < b0 / 2 and d1 < d0  # it turned towards the light and came closer
    track = []
    for _ in range(400):
        sim.tick()
        track.append(nearest_lamp(sim, aid)[0])
    assert min(track) < 1.5 and max(track[-200:]) < 3.0  # it reached the light and circles it
    # The same vehicle wired uncrossed (2a) turns away and never gets near.
    fear = Simulation.load(BRAITENBERG)
    uncrossed(fear, aid)
    away = []
    for _ in range(460):
        fear.tick()
        away.append(nearest_lamp(fear, aid)[0])
    assert min(away) > 4.0
