"""Grounded perception (issue 19): sensors at the bottom of every concept, recognition by
hypothesis-based perception in the agent's net, accommodation with MatchBox prototypes, the
ablated agent, situations as arrangements of recognised objects."""

from __future__ import annotations

import pytest

from core.agents import Agent, build_agent_net, island, senses
from core.agents.layout import ensure_layout
from core.agents.recognition import MERGE, Recogniser
from core.nodenet import Nodenet
from core.nodenet.recon import recon_state
from core.nodenet.runtime import Runner

GESTALTS = ("nut", "bush", "mushroom", "pool")
HAZEL = ((0.20, 0.50, 0.15), 1.2, 40.0, 2)
THORN = ((0.35, 0.40, 0.15), 1.2, 30.0, 2)
CHAMPIGNON = ((0.92, 0.88, 0.78), 0.3, 0.05, 3)
AGARIC = ((0.85, 0.10, 0.10), 0.3, 0.05, 3)


def seen(kind: tuple, x: float = 1.0) -> senses.Seen:
    colour, extent, weight, gid = kind
    return senses.Seen(
        key=(gid, x, 0.0),
        gestalt=gid,
        dx=x,
        dy=0.0,
        dist=x,
        bearing=0.0,
        extent=extent,
        colour=colour,
        weight=weight,
        where="here",
    )


def recogniser(modalities: tuple[str, ...] | None = None) -> Recogniser:
    net = build_agent_net(gestalts=GESTALTS, modalities=modalities)
    return Recogniser(net, Runner(net, history=0), ensure_layout(net, GESTALTS), GESTALTS)


def grounded(net: Nodenet) -> set[str]:
    """The nodes with a sensor (or actuator) beneath them: sensors and actuators themselves,
    nodes a sensor feeds (a feature's condition, a need's urge), and nodes with a sub link to
    a grounded node; computed to a fixed point."""
    infos = [net.link_info(lid) for lid in net.links()]
    kind = {u: net.node(u).type for u in net.nodes()}
    out = {u for u, t in kind.items() if t in ("sensor", "actuator")}
    out |= {li.target for li in infos if li.gate == "gen" and kind[li.source] == "sensor"}
    parents: dict[str, list[str]] = {}
    for li in infos:
        if li.gate == "sub":
            parents.setdefault(li.target, []).append(li.source)
    todo = list(out)
    while todo:  # climb the sub links up from what is grounded
        for p in parents.get(todo.pop(), []):
            if p not in out:
                out.add(p)
                todo.append(p)
    return out


def test_after_a_long_life_every_concept_rests_on_sensors() -> None:
    w, aid = island(3)
    ag = Agent(build_agent_net(), w, aid, seed=3)
    assert ag.run(2500) == 2500
    net = ag.net
    ok = grounded(net)
    spaces = {net.nodespace(s).name: s for s in net.nodespaces(net.root)}
    checked = 0
    for name in ("features", "schemas", "objects", "affordances", "protocol", "actions"):
        for u in net.nodes(spaces[name]):
            if net.node(u).type in ("concept", "recon"):
                checked += 1
                assert u in ok, f"{net.node(u).name} ({name}) has no sensor beneath it"
    assert checked > 300
    # what was there before: free-floating feature strings; now objects and features
    names = [net.node(u).name for u in net.nodes()]
    assert not [n for n in names if n.startswith("feat.")]
    objects = sorted(n for n in (net.node(u).name for u in net.nodes(spaces["objects"])))
    # the island's nine kinds of object it met, one concept each, and the grounds it stood on
    assert [n for n in objects if not n.startswith("ground.")] == [
        "bush.1",
        "bush.2",
        "herb.1",
        "mushroom.1",
        "mushroom.2",
        "nut.1",
        "pool.1",
        "stone.1",
        "tree.1",
    ]
    assert {"ground.0", "ground.1", "ground.3"} <= set(objects)
    assert ag.result()["perception"]["schemas"] == 9


def test_recognition_is_hypotheses_tested_top_down_in_the_net() -> None:
    rec = recogniser()
    states: dict[str, set[str]] = {}

    def watch(net: Nodenet) -> None:
        for sc in rec.schemas.values():
            states.setdefault(sc.name, set()).add(recon_state(net, sc.uid))

    rec.runner.add_step_hook(watch)
    (first,), _ = rec.perceive([seen(HAZEL)])
    assert first.how == "new" and first.name == "bush.1"  # nothing known: accommodated
    sc = rec.of_concept[first.concept]
    assert sc.label() == "gestalt=bush red=2 green=5 blue=1 extent=large weight=heavy"
    (again,), _ = rec.perceive([seen(HAZEL, 2.0)])
    assert again.how == "searched" and again.concept == first.concept and again.tested == 1
    assert {"requested", "requesting", "waiting", "confirmed"} <= states["bush.1"]
    assert again.steps == 8  # one step to sense, seven to request, test and confirm
    (thorn,), _ = rec.perceive([seen(THORN)])
    assert thorn.how == "new" and thorn.name == "bush.2"
    assert "failed" in states["bush.1"]  # the hazel hypothesis failed on the thorn bush
    states.clear()
    (h,), _ = rec.perceive([seen(HAZEL, 3.0)])
    (t,), _ = rec.perceive([seen(THORN, 3.0)])
    assert (h.concept, t.concept) == (first.concept, thorn.concept)
    assert h.tested == t.tested == 2  # both bush schemas were hypotheses each time
    assert {"confirmed", "failed"} <= states["bush.1"] and {"confirmed", "failed"} <= states[
        "bush.2"
    ]
    # a percept nothing matches is not learned when learning is off
    (m,), _ = rec.perceive([seen(CHAMPIGNON)], learn=False)
    assert m.how == "unknown" and m.concept is None and len(rec.of_concept) == 2
    # the features are request/confirm nodes on detector sensors, shared by the schemas
    net = rec.net
    red2 = rec.features[("red", "2")]
    assert net.node(red2).type == "recon"
    (cond,) = [li for li in net.incoming_links(red2) if li.gate == "gen"]
    assert net.node(cond.source).name == "att.red.2"
    bush = rec.features[("gestalt", "bush")]
    parents = {li.target for li in net.outgoing_links(bush, "sur")}
    assert parents == {first_schema.uid for first_schema in rec.schemas.values()}


def test_urges_and_expectation_pre_activate_a_hypothesis_that_is_tested_first() -> None:
    rec = recogniser()
    net = rec.net
    (hazel,), _ = rec.perceive([seen(HAZEL)])
    (thorn,), _ = rec.perceive([seen(THORN)])
    (r,), _ = rec.perceive([seen(THORN, 2.0)])
    assert r.how == "searched" and r.tested == 2  # no expectation: every candidate at once
    # hunger, and a learned affordance: eating where the hazel bush is feeds
    from core.agents.memory import ProtocolMemory

    mem = ProtocolMemory(net, rec.ids, rec.things)
    mem.learn_affordance(("bush.1",), "eat", {"food": 0.2})
    net.set_datasources({"urge.food": 1.0})
    rec.runner.step(4)  # urge sensor -> need -> affordance -> object concept
    assert net.gate(hazel.concept, "gen") == pytest.approx(0.8)  # 4 * 0.2 * urge 1
    assert net.gate(thorn.concept, "gen") == 0.0
    (r,), _ = rec.perceive([seen(HAZEL, 2.0)])
    assert r.how == "expected" and r.tested == 1 and r.concept == hazel.concept
    # the urge does not make a thorn bush a hazel: the first round fails, the rest is searched
    (r,), _ = rec.perceive([seen(THORN, 2.0)])
    assert r.how == "searched" and r.concept == thorn.concept and r.tested == 2
    # expectation: a situation that contained the thorn bush, activated, pre-activates it
    net.set_datasources({"urge.food": 0.0})
    rec.runner.step(4)
    from core.agents.memory import Situation

    sit, _ = mem.recognise(Situation((4, 4), 0, ("bush.2@here",)), 3)
    (r,), _ = rec.perceive([seen(THORN, 2.0)], expected={sit: 1.0})
    assert r.how == "expected" and r.concept == thorn.concept and r.tested == 1


def test_a_similar_percept_extends_a_prototype_as_a_disjunction() -> None:
    rec = recogniser()
    (hazel,), _ = rec.perceive([seen(HAZEL)])
    variant = ((0.35, 0.50, 0.15), 1.2, 40.0, 2)  # a hazel bush one red tenth redder
    (m,), _ = rec.perceive([seen(variant)])
    # one of six feature labels differs: MatchBox similarity 1 - 1 / (7 + 7 + 6 + 6)
    assert m.how == "merged" and m.concept == hazel.concept
    assert m.similarity == pytest.approx(1 - 1 / 26) and m.similarity >= MERGE
    sc = rec.of_concept[hazel.concept]
    assert sc.groups["red"] == {"2": 0.5, "3": 0.5} and sc.examples == 2
    assert sc.label() == "gestalt=bush red=2|3 green=5 blue=1 extent=large weight=heavy"
    (alt,) = sc.parts
    assert rec.net.node(alt).name == "bush.1 red=2|3" and rec.net.node(alt).type == "recon"
    for kind in (HAZEL, variant):  # both variants now confirm the one schema
        (r,), _ = rec.perceive([seen(kind, 2.0)])
        assert r.how == "searched" and r.concept == hazel.concept
    (t,), _ = rec.perceive([seen(THORN)])  # red and green differ: a new prototype
    assert t.how == "new" and t.similarity < MERGE and len(rec.of_concept) == 2
    # the merged schema survives save and load (its disjunction and weights)
    from core.nodenet.persist import loads_net, net_to_model

    net2 = loads_net(net_to_model(rec.net).model_dump_json())[0]
    rec2 = Recogniser(net2, Runner(net2, history=0), ensure_layout(net2, GESTALTS), GESTALTS)
    assert rec2.table() == rec.table()
    (r,), _ = rec2.perceive([seen(variant)])
    assert r.name == "bush.1" and r.how == "searched"


def test_without_colour_the_agent_cannot_tell_agarics_from_champignons() -> None:
    full, blind = recogniser(), recogniser(("gestalt", "extent", "weight"))
    assert blind.modalities == ("gestalt", "extent", "weight")
    assert not [n for n in blind.sensors if n.startswith("att.red.")]
    names = {}
    for label, rec in (("full", full), ("blind", blind)):
        got = [rec.perceive([seen(k)])[0][0].name for k in (CHAMPIGNON, AGARIC, HAZEL, THORN)]
        names[label] = got
    assert names["full"] == ["mushroom.1", "mushroom.2", "bush.1", "bush.2"]
    assert names["blind"] == ["mushroom.1", "mushroom.1", "bush.1", "bush.1"]
    assert blind.stats["new"] == 2 and blind.stats["searched"] == 2


def test_situations_are_spatial_arrangements_of_recognised_objects() -> None:
    w, aid = island(3)
    ag = Agent(build_agent_net(), w, aid, seed=3)
    ag.run(600)
    net, mem = ag.net, ag.memory
    with_objects = [u for u, s in mem.situation.items() if s.objects]
    assert with_objects
    checked = 0
    for uid in with_objects[:40]:
        s = mem.situation[uid]
        subs = {li.target: li for li in net.outgoing_links(uid, "sub")}
        ground = mem.things[f"ground.{s.ground}"]
        assert subs[ground].st == (float(s.place[0]), float(s.place[1]), 0.0, 0.0)
        for o in s.objects:
            name = o.rsplit("@", 1)[0]
            li = subs[mem.things[name]]
            assert net.node(li.target).name == name
            dx, dy = li.st[0], li.st[1]
            assert senses.where(dx, dy, (dx * dx + dy * dy) ** 0.5, 0.0) != "" and li.st[2:] == (
                0,
                0,
            )
            back = net.find_link(li.target, "sur", uid, "gen")
            assert back is not None  # the reciprocal
            checked += 1
    assert checked > 20
    # a step: sit --por--> do --por--> sit', the second link's st = (dx, dy, 0, ticks)
    moves = [(do, a) for do, a in mem.action_of.items() if a == "move_east" and mem.succ[do]]
    assert moves
    do, _ = moves[0]
    sit2, lid = next(iter(mem.succ[do].items()))
    st = net.link_info(lid).st
    assert st[:3] == (1.0, 0.0, 0.0) and st[3] >= 4  # one cell east, at least 4 ticks
    # the percepts space holds the field: an instance per object, cat-linked to its concept
    ps = ag.recogniser.perception.percept_space
    percepts = net.nodes(ps)
    assert len(percepts) == len(ag.field.tracked) > 0
    for t in ag.field.tracked.values():
        (cat,) = net.outgoing_links(t.percept, "cat")
        assert cat.target == t.concept
