"""The agent in the default island: coupling, determinism, second life, saving, baseline."""

import pytest

from core.agents import DEFAULT_NET, Agent, RandomAgent, build_agent_net, island, run_agent
from core.nodenet.persist import load_net, save_net


def test_saved_default_net_runs_in_default_world_deterministically():
    r1 = run_agent(DEFAULT_NET, world_seed=3, steps=300)
    r2 = run_agent(DEFAULT_NET, world_seed=3, steps=300)
    assert r1 == r2
    assert r1["steps"] == 300 and r1["alive"]
    assert r1["memory"]["situations"] > 5  # it explored and remembered


def test_agent_exposes_urges_and_modulators_to_its_net():
    net = build_agent_net()
    w, aid = island(0)
    ag = Agent(net, w, aid)
    w.set_levels(aid, water=0.4)
    ag.run(2)
    s = net.find_nodes("urge.water")[0]
    # sensor reads urge.water = (0.6 - 0.2) / 0.8 = 0.5 (less the tick's own decay)
    assert net.gate(s, "gen") == pytest.approx(0.5, abs=0.01)
    m = net.find_nodes("sense.mod.activation")[0]
    assert net.gate(m, "gen") == pytest.approx(ag.motivation.modulators["activation"], abs=0.2)
    # an actuator in the net sets a modulator
    setter = net.find_nodes("set.mod.securing")[0]
    reg = net.create_node("register", net.root)
    net.create_link(reg, "gen", setter, "gen", weight=0.9)
    net.create_link(reg, "gen", reg, "gen")
    net.set_gate_output(reg, "gen", 1.0)
    ag.run(3)
    assert ag.emotional_configuration()["securing"] == pytest.approx(0.9)


def test_drinking_links_action_situation_and_demand():
    net = build_agent_net()
    w, aid = island(0)
    # put the body on shallow water (terrain code 3) and make it thirsty
    codes = w.terrain_codes()
    row, col = next(
        (r, c)
        for r in range(codes.shape[0])
        for c in range(codes.shape[1])
        if codes[r, c] == 3 and 0 < r < 63 and 0 < c < 63
    )
    w.remove_agent(aid)
    aid = w.add_agent(col + 0.5, row + 0.5)
    w.set_levels(aid, water=0.3)
    ag = Agent(net, w, aid)
    ag.run(40)
    goals = ag.memory.goals("water")
    assert goals, "a drink in shallow water must be learned as a water goal"
    do, weight = goals[0]
    assert ag.memory.action_of[do] == "drink" and weight > 0
    assert ag.motivation.levels["water"] > 0.3


def test_second_life_keeps_memory_and_save(tmp_path):
    net = build_agent_net()
    w, aid = island(1)
    ag = Agent(net, w, aid, seed=1)
    ag.run(200)
    before = ag.memory.stats()["situations"]
    w2, _ = island(1)
    w2.remove_agent(1)
    ag.second_life(w2, seed=1)
    assert ag.alive and ag.log.ticks == 0
    assert ag.memory.stats()["situations"] == before
    ag.run(10)
    save_net(ag.net, tmp_path / "a.json")
    assert Agent(load_net(tmp_path / "a.json"), *island(1)).memory.stats()["situations"] >= before
    assert ag.state()["alive"]


def test_random_agent_and_errors():
    w, aid = island(2)
    r = RandomAgent(w, aid, seed=2)
    assert r.run(50) == 50
    with pytest.raises(TypeError):
        Agent("not a net", w)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Agent(build_agent_net(), *island(2)).run(-1)
