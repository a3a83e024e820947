"""Action requests: timing, busy, unknown names, focus and probe."""

from __future__ import annotations

import logging

import pytest

from core.world import FAILURE, SUCCESS

from .helpers import make_world, run_until_result


def test_unknown_action_fails_with_a_logged_reason(caplog: pytest.LogCaptureFixture) -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    with caplog.at_level(logging.WARNING, logger="core.world"):
        res = world.act(aid, "fly")
    assert res is not None and res.outcome == FAILURE
    assert res.reason == "unknown action 'fly'"
    assert "unknown action 'fly'" in caplog.text
    assert world.results(aid)["fly"] == res
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="core.world"):
        again = world.act(aid, "fly")
    assert again is not None and again.outcome == FAILURE
    assert caplog.text == ""  # warned once, not on every request
    world.step()  # nothing else happened
    assert world.body(aid).pending is None


def test_request_for_an_unknown_agent_fails_without_crashing() -> None:
    world = make_world()
    res = world.act(42, "eat")
    assert res is not None and res.outcome == FAILURE and res.reason == "unknown agent 42"


def test_a_second_action_while_busy_fails_and_the_first_goes_on() -> None:
    world = make_world()
    world.add_object("champignon", 5.5, 6.0)
    aid = world.add_agent(5.5, 5.5)
    world.act(aid, "eat")
    world.step()
    world.act(aid, "move_north")
    world.act(aid, "eat")  # the same request again only continues the eating
    world.step()
    assert world.results(aid)["move_north"].reason == "busy with eat"
    assert world.body(aid).pending == "eat"
    world.step()
    res = world.results(aid)["eat"]
    assert res.outcome == SUCCESS and res.tick == 3


def test_eat_fails_at_once_when_nothing_is_in_reach() -> None:
    world = make_world()
    world.add_object("champignon", 8.5, 8.5)
    aid = world.add_agent(2.5, 2.5)
    world.act(aid, "eat")
    world.step()
    res = world.results(aid)["eat"]
    assert (res.outcome, res.tick, res.reason) == (FAILURE, 1, "nothing edible within reach")


def test_eat_fails_when_another_agent_ate_it_first() -> None:
    world = make_world()
    world.add_object("champignon", 5.5, 6.0)
    a = world.add_agent(5.5, 5.5)
    b = world.add_agent(5.5, 6.5)
    world.act(b, "eat")
    world.act(a, "eat")
    world.step(3)
    # Both started; a (lower id) finishes first in the same tick.
    assert world.results(a)["eat"].ok
    assert world.results(b)["eat"].reason.endswith("is used up")


def test_focus_probe_and_parts() -> None:
    world = make_world()
    bush = world.add_object("hazel_bush", 5.5, 7.0)
    rock = world.add_object("boulder", 2.0, 2.0)
    aid = world.add_agent(5.5, 5.5)
    world.act(aid, "focus")
    assert run_until_result(world, aid, "focus") == 1
    s = world.observe(aid)
    assert s["focus.present"] == 1.0 and s["focus.gestalt"] == world.gestalts.index("bush") + 1
    assert s["focus.probed"] == 0.0 and s["focus.parts"] == 0.0
    world.act(aid, "probe")
    assert run_until_result(world, aid, "probe") == 2
    s = world.observe(aid)
    assert (s["focus.probed"], s["focus.parts"], s["focus.amount"]) == (1.0, 3.0, 0.0)
    world.act(aid, "focus_part")
    run_until_result(world, aid, "focus_part")
    s = world.observe(aid)
    assert s["focus.gestalt"] == world.gestalts.index("nut") + 1
    assert s["focus.depth"] == 1.0
    assert s["focus.probed"] == 0.0  # the probe was of the bush
    world.act(aid, "focus_next")  # the next nut
    run_until_result(world, aid, "focus_next")
    first_nut = world.objects.ids[world.objects.parent == world.objects.row_of[bush]][0]
    assert world.agents.focus[0] != first_nut
    world.act(aid, "focus_parent")
    run_until_result(world, aid, "focus_parent")
    assert world.agents.focus[0] == bush
    world.act(aid, "focus_next")  # the next whole object: the boulder
    run_until_result(world, aid, "focus_next")
    assert world.agents.focus[0] == rock
    world.act(aid, "focus_parent")
    world.step()
    res = world.results(aid)["focus_parent"]
    assert res.outcome == FAILURE and "not part of another" in res.reason


def test_probe_without_focus_fails() -> None:
    world = make_world()
    aid = world.add_agent(5.5, 5.5)
    world.act(aid, "probe")
    world.step()
    assert world.results(aid)["probe"].reason == "nothing is focused"
    world.act(aid, "focus")
    world.step()
    assert world.results(aid)["focus"].reason == "nothing within sensing range"


def test_eat_prefers_the_focused_object() -> None:
    world = make_world()
    near = world.add_object("champignon", 5.5, 6.0)
    toad = world.add_object("fly_agaric", 6.1, 5.5)
    aid = world.add_agent(5.5, 5.5)
    world.act(aid, "focus")
    world.step()
    assert world.agents.focus[0] == near
    world.act(aid, "focus_next")
    world.step()
    assert world.agents.focus[0] == toad
    world.act(aid, "eat")
    run_until_result(world, aid, "eat")
    assert world.body(aid).integrity == pytest.approx(0.65)
