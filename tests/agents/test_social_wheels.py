"""Social urges through signals (issue 19, item 4) and wheeled motivated agents (item 5)."""

from __future__ import annotations

import math

import pytest

from core.agents import Agent, build_agent_net
from core.agents.motivation import AFFILIATION_DECAY, AFFILIATION_GAIN, Motivation
from core.agents.motor import STUCK_TICKS, Motor
from core.agents.simulation import Simulation, mind
from core.world import Lockstep, default_world

TICKS = 600
PLACES = ((25.5, 20.5), (26.5, 20.5), (25.5, 21.5))  # free grass cells, side by side


def affiliation_after(n: int, signalling: bool = True) -> list[float]:
    """The affiliation urge of ``n`` motivated agents started side by side on the island."""
    world = default_world()
    sim = Simulation(world)
    for k in range(n):
        aid = world.add_agent(*PLACES[k])
        net = build_agent_net()
        if not signalling:  # the same net without its greeting: it never signals
            greet, out = net.find_nodes("greet")[0], net.find_nodes("signal")[0]
            net.delete_link(net.find_link(greet, "gen", out, "gen"))
        sim.add(aid, mind("motivated", net, seed=k), net=net)
    sim.tick(TICKS)
    return [m.motivated.motivation.urges["affiliation"] for _, m in sim]


def test_agents_that_signal_keep_affiliation_lower_than_agents_alone() -> None:
    (alone,) = affiliation_after(1)
    together = affiliation_after(3)
    silent = affiliation_after(3, signalling=False)
    # alone the level only decays: 1 - 600 * 0.0002, and the urge is a quarter of the deficit
    assert alone == pytest.approx(0.25 * TICKS * AFFILIATION_DECAY)
    # side by side, each hears the others' friendly signals while they are in range: less
    # urgent for every one of them, and on the whole by far
    assert all(u < alone for u in together) and sum(together) / 3 < alone / 2
    # near each other but silent: presence alone does not satisfy affiliation
    assert silent == pytest.approx([alone] * 3)


def test_signals_are_heard_in_range_and_satisfy_affiliation() -> None:
    world = default_world()
    a = world.add_agent(*PLACES[0])
    b = world.add_agent(*PLACES[1])
    far = world.add_agent(*world.random_free_position())
    world.set_signal(b, 1.0)
    world.set_signal(far, -1.0)
    seen = world.observe(a)
    d = math.hypot(world.body(far).x - PLACES[0][0], world.body(far).y - PLACES[0][1])
    assert seen["signal.heard"] == (1.0 if d > 8.0 else 0.0)
    m = Motivation()
    m.update({"food": 1.0, "water": 1.0, "integrity": 1.0}, heard=-1.0)  # a hostile signal
    assert m.levels["affiliation"] == pytest.approx(1.0 - AFFILIATION_DECAY - AFFILIATION_GAIN)


def test_the_motor_program_drives_a_wheeled_body_to_the_next_cell() -> None:
    world = default_world()
    aid = world.add_agent(*PLACES[0], locomotion="wheels", heading=0.0)
    motor = Motor()
    motor.start("move_north", *PLACES[0])
    goal = (PLACES[0][0], PLACES[0][1] + 1.0)
    assert motor.goal == goal
    ticks, res = 0, None
    while res is None and ticks < 40:
        ticks += 1
        v = world.observe(aid)
        sig = motor.signals(v)
        go, turn = sig["motor.go"], sig["motor.turn"]
        world.set_wheels(aid, go - turn, go + turn)  # what the net's motor space computes
        world.step()
        res = motor.update(world.observe(aid))
    assert res == 1 and ticks <= 14
    b = world.body(aid)
    assert math.hypot(b.x - goal[0], b.y - goal[1]) <= 0.15  # it turned and drove north
    # held up (by the sea, say): no progress for STUCK_TICKS ticks and the move fails
    motor.start("move_west", 2.5, 2.5)
    v = {"body.x": 2.5, "body.y": 2.5, "body.heading": 1.0}
    results = [motor.update(v) for _ in range(STUCK_TICKS + 1)]
    assert results[:-1] == [None] * STUCK_TICKS and results[-1] == -1
    assert motor.action is None and motor.signals(v) == {"motor.go": 0.0, "motor.turn": 0.0}


def test_a_wheeled_motivated_agent_explores_learns_and_drinks() -> None:
    world = default_world()
    aid = world.add_agent(*PLACES[0], locomotion="wheels")
    world.set_levels(aid, water=0.5)
    ag = Agent(build_agent_net(), world, aid, seed=3)
    start = (world.body(aid).x, world.body(aid).y)
    assert ag.run(1500) == 1500 and ag.alive
    r = ag.result()
    b = world.body(aid)
    assert math.hypot(b.x - start[0], b.y - start[1]) > 3.0
    assert r["memory"]["situations"] > 30 and r["perception"]["schemas"] >= 5
    assert r["consumed"].get("drink", 0) >= 1  # it found water and drank
    # the wheels are the net's: its motor space's actuators write wheel_left/right
    t = ag.net.datatargets()
    assert {"wheel_left", "wheel_right", "signal"} <= set(t)
    assert r["explorations"] > 20


def test_a_saved_run_with_a_wheeled_motivated_agent_continues_exactly(tmp_path) -> None:
    world = default_world()
    sim = Simulation(world)
    for k, (loco, place) in enumerate((("wheels", PLACES[0]), ("grid", (34.5, 30.5)))):
        aid = world.add_agent(*place, locomotion=loco)
        net = build_agent_net()
        sim.add(aid, mind("motivated", net, seed=k), net=net)
    sim.tick(157)
    path = tmp_path / "run.json"
    sim.save(path)
    again = Simulation.load(path)
    sim.tick(120)
    again.tick(120)
    assert again.dumps() == sim.dumps()
    wheeled = next(m.motivated for _, m in again if m.motivated.wheeled)
    assert wheeled.recogniser.stats["new"] >= 3  # it perceived and learned, and kept count
    Lockstep(again.world, again.controllers()).tick(1)
