"""Many agents of mixed kinds in one world: the world steps once per round, every agent's own
tick count equals the world's, bodies age once per round; in lock-step and asynchronously.
Saved runs continue exactly; seeds make runs reproducible."""

from __future__ import annotations

import threading

import pytest

from core.agents import Agent, build_agent_net
from core.agents.simulation import Simulation
from core.world import AsyncRunner, WorldAdapter, WorldError, run_agent
from tests.waiting import limit

from .population import KINDS, NET_STEPS, WATER_DECAY, mixed

ROUNDS = 60


def check_one_world_step_per_round(sim: Simulation, rounds: int) -> None:
    w = sim.world
    assert w.tick == rounds
    for (aid, m), kind, steps in zip(sim, KINDS, NET_STEPS, strict=True):
        b = w.body(aid)
        assert m.mind.kind == kind
        assert m.controller.ticks == rounds, f"agent {aid} counted {m.controller.ticks}"
        assert b.alive and b.age == rounds
        # One world step per round: water fell by one tick's decay per round, not six.
        assert b.water == pytest.approx(1.0 - rounds * WATER_DECAY, abs=1e-12)
        if kind == "net":
            assert m.net.step_count == rounds * steps


def test_six_agents_of_mixed_kinds_share_one_world_in_lock_step() -> None:
    sim = mixed()
    sim.tick(ROUNDS)
    check_one_world_step_per_round(sim, ROUNDS)
    # The motivated agents really thought: each explored and remembered places.
    for _, m in sim:
        if m.motivated is not None:
            assert m.motivated.log.explorations > 0
            assert m.motivated.memory.stats()["situations"] > 1


def test_six_agents_of_mixed_kinds_on_their_own_clocks() -> None:
    sim = mixed()
    until = 40
    stop = threading.Event()
    loops = {}

    def loop(aid: int, agent) -> None:
        loops[aid] = run_agent(agent, stop, rate=None, until=until, since=0)

    threads = [
        threading.Thread(target=loop, args=(aid, m.controller), daemon=True) for aid, m in sim
    ]
    for t in threads:
        t.start()
    clock = AsyncRunner(sim.world, rate=200.0, until=until)
    clock.start()
    try:
        assert clock.join(limit())
        for t in threads:
            t.join(limit())
    finally:
        stop.set()
        clock.stop()
    assert clock.error is None and all(not t.is_alive() for t in threads)
    w = sim.world
    assert w.tick == until
    for aid, m in sim:
        b = w.body(aid)
        assert m.controller.ticks == until  # it lived through every world tick
        assert b.age == until
        assert b.water == pytest.approx(1.0 - until * WATER_DECAY, abs=1e-12)
        assert 1 <= loops[aid] <= until  # at most one round per world tick


def test_an_agent_alone_ticks_its_world_but_not_a_shared_one() -> None:
    sim = mixed()
    agent = next(m.controller for _, m in sim if isinstance(m.controller, Agent))
    with pytest.raises(WorldError, match="shares its world with other living agents"):
        agent.tick()
    assert sim.world.tick == 0
    from core.agents import island

    world, aid = island(2)
    alone = Agent(build_agent_net(), world, aid)
    assert alone.run(5) == 5 and world.tick == 5 and world.body(aid).age == 5


def test_a_saved_run_continues_exactly_with_every_net_and_motivation(tmp_path) -> None:
    sim = mixed(seed=3)
    sim.tick(80)
    path = tmp_path / "run.json"
    sim.save(path)
    again = Simulation.load(path)
    assert again.dumps() == path.read_text()  # save -> load -> save is a fixed point
    sim.tick(40)
    again.tick(40)
    assert again.dumps() == sim.dumps()  # the world, every net, every motivation and plan
    for (_, a), (_, b) in zip(sim, again, strict=True):
        assert a.controller.ticks == b.controller.ticks == 120


def test_reset_with_a_seed_reruns_the_same_start_and_seeds_every_agent() -> None:
    def trace(sim: Simulation, rounds: int) -> list[tuple]:
        out = []
        for _ in range(rounds):
            sim.tick()
            out.append(tuple(sim.world.agents.pos.ravel().tolist()))
        return out

    sim = mixed()
    first = trace(sim, 50)
    sim.reset(7)
    seven = trace(sim, 50)
    sim.reset(7)
    assert trace(sim, 50) == seven  # a seed makes the run reproducible
    assert seven != first  # and another seed gives another run (the agents decide otherwise)
    sim.reset(7)
    assert sim.world.tick == 0 and all(m.controller.ticks == 0 for _, m in sim)


def test_members_are_built_from_the_world_file_kinds() -> None:
    sim = mixed()
    kinds = [type(m.controller) for _, m in sim]
    assert kinds[:2] == [Agent, Agent] and all(k is WorldAdapter for k in kinds[2:])
    assert [m.controller.net_steps for _, m in list(sim)[2:]] == list(NET_STEPS[2:])


def test_a_net_or_state_that_does_not_load_is_refused_naming_the_json_path(tmp_path) -> None:
    import json

    from core.agents.worlds import BRAITENBERG, ISLAND
    from core.world import WorldFileError

    def refused(data: dict, folder) -> str:
        path = folder / "w.json"
        path.write_text(json.dumps(data))
        with pytest.raises(WorldFileError) as err:
            Simulation.load(path)
        assert str(path) in str(err.value) and "\n" not in str(err.value)
        return f"{err.value.where}: {err.value.message}"

    data = json.loads(BRAITENBERG.read_text())
    net = json.loads((BRAITENBERG.parent / data["agents"][0]["mind"]["net"]).read_text())
    net["nodes"][1]["type"] = "wizard"
    data["agents"][0]["mind"]["net"] = net
    msg = refused(data, tmp_path)
    assert msg.startswith("$.agents[0].mind.net.nodes[1]: unknown node type 'wizard'")

    def absolute(data: dict, world) -> dict:
        for a in data["agents"]:  # the nets by absolute path: the copy lives in tmp_path
            a["mind"]["net"] = str((world.parent / a["mind"]["net"]).resolve())
        return data

    data = absolute(json.loads(BRAITENBERG.read_text()), BRAITENBERG)
    data["agents"][0]["mind"]["state"] = {"seen": {"eat": "x"}}
    assert refused(data, tmp_path).startswith(
        "$.agents[0].mind.state.seen.eat: Input should be a valid integer"
    )
    island = absolute(json.loads(ISLAND.read_text()), ISLAND)
    island["agents"][0]["mind"]["state"] = {"rng": {}, "motivation": {}}
    msg = refused(island, tmp_path)
    assert msg == "$.agents[0].mind.state.motivation.levels: Field required"
    sim = mixed()
    sim.tick(30)
    good = json.loads(sim.dumps())
    good["agents"][0]["mind"]["state"]["plan"] = {
        "steps": [["n999", "eat", None]],
        "kind": "search",
        "nodespace": "nowhere",
        "top": "n1",
        "source": "n1",
    }
    msg = refused(good, tmp_path)
    assert msg == "$.agents[0].mind.state.plan.nodespace: the net has no node space nowhere"
