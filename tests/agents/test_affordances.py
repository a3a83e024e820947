"""Feature-level affordances, place-level planning and urgency on hand-built situations."""

import pytest

from core.agents import Agent, build_agent_net, island
from core.agents.memory import AFF_EXTINCTION, AFF_RATE, EFFECT_GAIN, ProtocolMemory, Situation
from core.agents.motivation import URGENCY_GAIN, URGENCY_LEVEL, Motivation
from core.agents.planner import search
from core.nodenet import Nodenet


def test_drink_in_shallow_water_generalises_to_other_shallow_cells():
    mem = ProtocolMemory(Nodenet())
    here = Situation((3, 4), 3, ())  # shallow water (ground 3), nothing else in reach
    mem.learn_affordance(here.here(), "drink", {"water": 0.2})
    # one feature (ground.3) takes all of the step: 0.5 * (4 * 0.2 - 0)
    other = Situation((20, 9), 3, ("bush.1@N",))  # another cell, other objects further away
    assert mem.predict(other.here(), "drink")["water"] == pytest.approx(AFF_RATE * 0.8)
    assert mem.predict(Situation((3, 4), 0, ()).here(), "drink") == {}  # grass: nothing known
    assert not mem.untested(other.here(), "drink") and mem.untested(other.here(), "eat")


def test_rescorla_wagner_gives_the_credit_to_the_feature_only_present_in_successes():
    mem = ProtocolMemory(Nodenet())
    nut = Situation((1, 1), 0, ("nut.1@here",)).here()  # ground.0 and the nut concept nut.1
    assert nut == ("ground.0", "nut.1")
    grass = Situation((2, 1), 0, ()).here()  # ground.0
    mem.learn_affordance(nut, "eat", {"food": 0.15})
    first = mem.predict(nut, "eat")["food"]
    assert first == pytest.approx(AFF_RATE * EFFECT_GAIN * 0.15)  # summed over both features
    for _ in range(20):  # eating nuts works, eating grass does not
        mem.learn_affordance(nut, "eat", {"food": 0.15})
        mem.learn_affordance(grass, "eat", {})
    assert mem.predict(grass, "eat")["food"] == pytest.approx(0.0, abs=0.05)
    assert mem.predict(nut, "eat")["food"] == pytest.approx(EFFECT_GAIN * 0.15, abs=0.05)
    assert mem.aff_w[("nut.1", "eat")]["food"] > 0.5
    # a used-up nut (nothing came of it) weakens the prediction only by AFF_EXTINCTION
    before = mem.predict(nut, "eat")["food"]
    mem.learn_affordance(nut, "eat", {})
    assert mem.predict(nut, "eat")["food"] == pytest.approx(before * (1 - AFF_EXTINCTION))
    with pytest.raises(ValueError, match="affordances"):
        mem.learn_affordance(nut, "move_east", {})


def test_harm_is_learned_with_the_benefit_and_survives_save_and_load(tmp_path):
    from core.nodenet.persist import load_net, save_net

    mem = ProtocolMemory(Nodenet())
    agaric = Situation((5, 5), 0, ("mushroom.1@here",)).here()
    mem.learn_affordance(agaric, "eat", {"food": 0.1, "integrity": -0.35})
    p = mem.predict(agaric, "eat")
    assert p["food"] > 0 and p["integrity"] < 0
    save_net(mem.net, tmp_path / "m.json")
    mem2 = ProtocolMemory(load_net(tmp_path / "m.json"))
    assert mem2.predict(agaric, "eat") == pytest.approx(p)
    assert mem2.affordance_total("food") == pytest.approx(mem.affordance_total("food"))


def test_plans_run_over_places_so_a_changed_view_keeps_its_ways():
    mem = ProtocolMemory(Nodenet())
    with_nut = mem.recognise(Situation((0, 0), 0, ("nut.1@here",)), 3)[0]
    without = mem.recognise(Situation((0, 0), 0, ()), 3)[0]
    b = mem.recognise(Situation((1, 0), 3, ()), 3)[0]
    assert with_nut != without
    mem.record(with_nut, "move_east", b)  # the way east was learned while the nut was there
    p = search(mem, without, {b: "drink"}, max_depth=3)
    assert p is not None and p.actions == ["move_east", "drink"]


def test_urgency_rises_steeply_near_zero_and_wins_selection():
    assert Motivation.urgency("water", 0.5) == 1.0
    assert Motivation.urgency("water", URGENCY_LEVEL) == pytest.approx(1.0)
    assert Motivation.urgency("water", 0.0) == pytest.approx(1.0 + URGENCY_GAIN)
    assert Motivation.urgency("certainty", 0.0) == 1.0
    import numpy as np

    m = Motivation()
    # food 0.3 -> intensity 0.625; water 0.1 -> 0.875 * (1 + 3 * (1 - 0.1/0.35)^2) = 2.21
    m.update({"food": 0.3, "water": 0.1, "integrity": 1.0})
    m.select({"food": 1.0, "water": 0.5}, np.random.default_rng(0))
    assert m.strengths["water"] == pytest.approx(0.5 * 0.875 * (1 + 3 * (1 - 0.1 / 0.35) ** 2))
    assert m.strengths["water"] > 1.5 * m.strengths["food"]


def test_agent_targets_any_remembered_place_with_a_learned_affordance():
    net = build_agent_net()
    w, aid = island(0)
    ag = Agent(net, w, aid)
    mem = ag.memory
    s1 = mem.recognise(Situation((3, 4), 3, ()), 3)[0]
    s2 = mem.recognise(Situation((9, 9), 3, ("stone.1@E",)), 3)[0]
    mem.recognise(Situation((5, 5), 0, ()), 3)
    agaric = mem.recognise(Situation((7, 7), 0, ("mushroom.2@here",)), 3)[0]
    mem.learn_affordance(("ground.3",), "drink", {"water": 0.2})
    mem.learn_affordance(("ground.0", "mushroom.2"), "eat", {"food": 0.1, "integrity": -0.3})
    assert mem.predict(mem.here_of[agaric], "eat")["food"] > 0  # it does feed ...
    assert ag._targets("water") == {s1: "drink", s2: "drink"}
    assert agaric not in ag._targets("food")  # it feeds, but the harm rules it out
    ag.depleted[((3, 4), "drink")] = ag.log.ticks
    assert ag._targets("water") == {s2: "drink"}  # just found used up: left alone for a while


def _values(objs, parts=()):
    """World DataSources for senses.field(): objs = [(gestalt id, dx, dy, extent, (r, g, b),
    weight)] in near slots, parts = [(gestalt name, dx, dy, extent, (r, g, b), weight)]."""
    v = {"body.x": 5.5, "body.y": 7.5, "body.terrain": 0.0}

    def put(prefix, dx, dy, ext, rgb, weight):
        v.update(
            {
                f"{prefix}.present": 1.0,
                f"{prefix}.dx": dx,
                f"{prefix}.dy": dy,
                f"{prefix}.dist": (dx * dx + dy * dy) ** 0.5,
                f"{prefix}.extent": ext,
                f"{prefix}.red": rgb[0],
                f"{prefix}.green": rgb[1],
                f"{prefix}.blue": rgb[2],
                f"{prefix}.weight": weight,
            }
        )

    for i, (gid, dx, dy, ext, rgb, weight) in enumerate(objs):
        put(f"near.{i}", dx, dy, ext, rgb, weight)
        v[f"near.{i}.gestalt"] = float(gid)
    for g, dx, dy, ext, rgb, weight in parts:
        put(f"seen.{g}", dx, dy, ext, rgb, weight)
    return v


def test_low_level_processing_field_reach_and_detectors():
    from core.agents import senses

    gestalts = ("bush", "mushroom", "nut")
    # a hazel bush east (edge 0.4 away: in reach), a fly agaric on the diagonal cell (edge
    # 1.26 away: out of reach), a nut on the bush (a part, seen with its whole) and the nearest
    # nut of another bush far away, which is not in the field
    values = _values(
        [(1, 1.0, 0.0, 1.2, (0.2, 0.5, 0.15), 40.0), (2, 1.0, 1.0, 0.3, (0.85, 0.1, 0.1), 0.05)],
        parts=[("nut", 1.3, 0.2, 0.2, (0.55, 0.35, 0.15), 0.01)],
    )
    fld = senses.field(values, gestalts, near_slots=2)
    # nearest first: the nut (1.32 away) before the agaric (1.41)
    assert [(s.gestalt, s.where) for s in fld] == [(1, "here"), (3, "here"), (2, "NE")]
    bush, nut, agaric = fld
    assert bush.key == (1, 6.5, 7.5) and nut.key == (3, 6.8, 7.7)  # identity: where it stands
    mods = senses.MODALITIES
    assert bush.features(gestalts, mods) == {
        "gestalt": "bush",
        "red": "2",
        "green": "5",
        "blue": "1",
        "extent": "large",
        "weight": "heavy",
    }
    assert agaric.features(gestalts, mods)["red"] == "8"  # not a champignon (9, 8, 7)
    assert nut.features(gestalts, ("gestalt", "extent"))["extent"] == "tiny"
    far = _values(
        [(1, 1.0, 0.0, 1.2, (0.2, 0.5, 0.15), 40.0)],
        parts=[("nut", 6.0, 2.0, 0.2, (0.55, 0.35, 0.15), 0.01)],
    )
    assert [s.gestalt for s in senses.field(far, gestalts, 1)] == [1]
    det = senses.attention(bush, gestalts, mods)
    assert det["att.gestalt.bush"] == 1.0 and det["att.gestalt.nut"] == -1.0
    assert det["att.red.2"] == 1.0 and det["att.red.3"] == -1.0 and det["att.dx"] == 1.0
    assert set(senses.attention(None, gestalts, mods).values()) == {0.0}  # nothing attended
    assert senses.terrain(3, range(8))["terrain.3"] == 1.0
    assert senses.terrain(3, range(8))["terrain.0"] == -1.0
    # the thorn bush shares the gestalt, extent and weight class, not the colour
    thorn = senses.field(_values([(1, 0.0, 1.0, 1.2, (0.35, 0.40, 0.15), 30.0)]), gestalts, 1)
    f = thorn[0].features(gestalts, mods)
    assert (f["red"], f["green"], f["weight"]) == ("3", "4", "heavy")


def test_a_stronger_rival_motive_takes_over_a_running_plan():
    from core.agents.planner import make_plan

    w, aid = island(0)
    ag = Agent(build_agent_net(), w, aid)
    ag.run(1)
    b = w.body(aid)
    codes = w.terrain_codes()
    x, y = int(b.x), int(b.y)
    assert codes[y, x + 1] == 0 and codes[y, x + 2] == 0  # grass to the east (seed 0)
    mem = ag.memory
    here = ag.sit
    nxt = mem.recognise(Situation((x + 1, y), 0, ()), 3)[0]
    far = mem.recognise(Situation((x + 2, y), 0, ("nut.1@here",)), 3)[0]
    mem.record(here, "move_east", nxt)
    mem.record(nxt, "move_east", far)
    mem.learn_affordance(("ground.0", "nut.1"), "eat", {"food": 0.15})
    w.set_levels(aid, food=0.5)
    ag.motivation.motive = "food"
    plan = make_plan(mem, here, ag._targets("food"), 5)
    assert plan is not None and plan.actions == ["move_east", "move_east", "eat"]
    ag._start_plan(plan, "food")
    w.set_levels(aid, water=0.05)  # thirst becomes urgent while the plan runs
    for _ in range(30):
        ag.tick()
        if ag.plan is None:
            break
    assert ag.plan is None and ag.log.plans_switched == 1
    assert ag.motivation.motive == "water"
