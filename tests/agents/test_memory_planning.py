"""Protocol memory, learned effects, decay and planning on hand-built situations (§2, §4.3)."""

import pytest

from core.agents.memory import DECAY, KEEP, TRACE_DISCOUNT, W_NEW, ProtocolMemory, Situation
from core.agents.planner import automatism, make_plan, search
from core.nodenet import Nodenet


def three(mem):
    """A, B, C at places 0..2; from A east leads to B (where drinking worked), north to C."""
    a, b, c = (mem.recognise(Situation((i, 0), 0, ()), 3)[0] for i in range(3))
    mem.record(a, "move_east", b)
    mem.record(a, "move_north", c)
    d = mem.record(b, "drink", b)
    mem.learn_effect(d, "water", 0.25)
    return a, b, c, d


def test_recognition_tests_only_as_many_features_as_resolution_allows():
    mem = ProtocolMemory(Nodenet())
    s1 = Situation((3, 4), 0, ("bush@here", "pool@N"))
    uid, known = mem.recognise(s1, 2)
    assert not known
    s2 = Situation((3, 4), 0, ("bush@here", "stone@E"))
    assert mem.recognise(s2, 1) == (uid, True)  # only the first feature tested
    uid2, known2 = mem.recognise(s2, 2)
    assert not known2 and uid2 != uid


def test_three_situation_protocol_planning_finds_the_water_chain():
    mem = ProtocolMemory(Nodenet())
    a, b, c, d = three(mem)
    goals = {mem.sit_of_do[g]: mem.action_of[g] for g, _ in mem.goals("water")}
    assert goals == {b: "drink"}
    p = search(mem, a, goals, max_depth=5)
    assert p is not None and p.actions == ["move_east", "drink"]
    assert p.steps[0].expect == b
    # weak links (0.2 < KEEP) are no automatism; reinforcement makes one
    assert automatism(mem, a, goals, 5) is None
    mem.trace = [mem.succ[mem.do_of[(a, "move_east")]][b]]
    mem.reinforce(0.4)
    assert make_plan(mem, a, goals, 5).kind == "automatism"
    assert search(mem, c, goals, 5) is None  # nothing leads from C to water


def test_reinforcement_follows_the_size_of_the_change_and_discounts_back():
    mem = ProtocolMemory(Nodenet())
    s = [mem.recognise(Situation((i, 0), 0, ()), 3)[0] for i in range(3)]
    mem.record(s[0], "move_east", s[1])
    mem.record(s[1], "move_east", s[2])
    l0, l1 = mem.trace
    mem.reinforce(-0.1)  # a harm counts by its size too
    assert mem.strength(l1) == pytest.approx(W_NEW + 0.1)
    assert mem.strength(l0) == pytest.approx(W_NEW + 0.1 * TRACE_DISCOUNT)
    assert mem.net.get_link_weights([mem.ret_of[l1]])[0] == pytest.approx(W_NEW + 0.1)


def test_unreinforced_links_decay_away_and_strong_ones_persist():
    mem = ProtocolMemory(Nodenet())
    a, b, c, d = three(mem)
    east = mem.succ[mem.do_of[(a, "move_east")]][b]
    mem.trace = [east]
    mem.reinforce(0.5)  # 0.7 >= KEEP
    north = mem.succ[mem.do_of[(a, "move_north")]][c]
    ticks = int(W_NEW / DECAY) + 1
    assert mem.decay(ticks // 2) == 0
    assert mem.strength(north) == pytest.approx(W_NEW - DECAY * (ticks // 2))
    gone = mem.decay(ticks)
    assert gone == 2  # a -north-> c and b -drink-> b
    assert (
        north not in mem.ret_of
        and mem.net.find_link(mem.do_of[(a, "move_north")], "por", c, "gen") is None
    )
    assert mem.strength(east) == pytest.approx(0.7) and mem.strength(east) >= KEEP


def test_urge_preactivates_associated_schema_and_situation():
    net = Nodenet()
    mem = ProtocolMemory(net)
    a, b, c, d = three(mem)
    net.set_datasources({"urge.water": 1.0})
    net.step(3)  # sensor -> need -> do (gen)
    assert net.gate(d, "gen") == pytest.approx(1.0)  # effect link 4 * 0.25 = 1
    net.step()  # do -> its situation b along ret (weight 0.95)
    assert net.gate(b, "gen") == pytest.approx(0.95)
    assert net.gate(c, "gen") == 0.0


def test_memory_survives_save_and_load(tmp_path):
    from core.nodenet.persist import load_net, save_net

    mem = ProtocolMemory(Nodenet())
    a, b, c, d = three(mem)
    save_net(mem.net, tmp_path / "m.json")
    mem2 = ProtocolMemory(load_net(tmp_path / "m.json"))
    assert mem2.stats() == mem.stats()
    goals = {mem2.sit_of_do[g]: mem2.action_of[g] for g, _ in mem2.goals("water")}
    assert search(mem2, a, goals, 5).actions == ["move_east", "drink"]


def test_bad_input():
    mem = ProtocolMemory(Nodenet())
    a = mem.recognise(Situation((0, 0), 0, ()), 1)[0]
    with pytest.raises(ValueError, match="unknown action"):
        mem.schema(a, "fly")
    with pytest.raises(ValueError, match="not a situation"):
        mem.record(a, "eat", "nope")
    with pytest.raises(ValueError, match=">= 0"):
        mem.recognise(Situation((0, 0), 0, ()), -1)
