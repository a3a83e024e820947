"""User journeys in headless Chromium: the app as ``make run`` starts it, driven through the page.

Each journey starts a fresh app on its defaults (saved_nets/braitenberg.json in the Node net
tab, saved_worlds/island.json with its living agents in the World tab) and opens the shipped
files a user would open; every action is a click, a key or typing in the page (see
``journey_page``). Screenshots go to JOURNEY_ARTIFACTS (default: a pytest tmp dir); the
best are in docs/images/journeys/ (docs/journeys.md).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core.nodenet import script_module as sm
from core.nodenet.perception import FACE_FEATURES
from core.nodenet.scripts import script_states

from .journey_page import AppPage, artifacts_dir, default_app, until

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def shots(tmp_path_factory: Any) -> Path:
    return artifacts_dir(tmp_path_factory)


@pytest.fixture
def user(browser: Any, tmp_path: Path, shots: Path) -> Iterator[AppPage]:
    """A fresh app on make run's defaults and a browser page on it."""
    with default_app(tmp_path) as app:
        page = AppPage(browser, app, shots)
        try:
            yield page
        finally:
            page.close()


def test_a_first_screen_shows_the_net_and_the_living_world(user: AppPage) -> None:
    # The Node net tab opens on the default net, framed, every node drawn.
    assert user.net.name == "braitenberg" and user.ecs.nodespace == "root"
    user.net_framed()
    uids = list(user.net.nodes())
    until(lambda: user.net_colours(uids) is not None, "the net's nodes in the page")
    user.shot("a-1-node-net-tab.png")
    # The World tab shows the island with its two agents where the world has them.
    user.tab("World")
    user.world_framed()
    until(user.agents_drawn, "the agents drawn")
    start = user.agents_in_page()
    w = user.wctl.session.world
    assert start is not None and len(start) == len(w.agents.ids) == 2
    assert w.tick == 0 and bool(w.agents.alive.all())
    user.shot("a-2-world-tab.png")
    # Run: both agents move in the page, alive, while the world clock advances.
    user.world_running(True)

    def moved() -> bool:
        now = user.agents_in_page()
        return now is not None and bool((np.hypot(*(now - start).T) > 0.5).all())

    until(moved, "every agent moving in the page")
    assert bool(w.agents.alive.all()) and w.tick > 0
    user.text_shown("World clock: tick")
    user.shot("a-3-world-running.png")
    user.world_running(False)


def test_b_build_a_net_from_nothing_step_and_undo(user: AppPage) -> None:
    old = user.net
    user.click("New")
    until(lambda: user.net is not old and user.net.node_count == 0, "a new, empty net")
    user.net_framed()
    # Two nodes: choose the type, click the canvas (twice: one node per choice).
    for k, px in enumerate([(300, 420), (620, 300)]):
        user.choose("Create", "register")
        until(lambda: user.ecs.place_type == "register", "Create armed")
        user.net_framed()
        user.page.mouse.click(*px)
        until(lambda k=k: user.net.node_count == k + 1, f"node {k + 1} created")
    a, b = user.net.nodes()
    n = user.eui.view.frames
    user.click("Fit")
    user.net_framed(n)
    # A link: a's gen gate port, then node b.
    user.click_net(user.gate_port(a))
    until(lambda: user.ecs.link_source == (a, "gen"), "linking from a's gen gate")
    user.click_net(user.net.node(b).position)
    until(lambda: user.net.find_link(a, "gen", b, "gen") is not None, "the link a → b")
    link = user.net.find_link(a, "gen", b, "gen")
    assert user.net.link_count == 1
    # Its weight: select the link (click its middle), type the weight, apply.
    mid = (np.asarray(user.net.node(a).position) + user.net.node(b).position) / 2
    user.click_net(mid)
    until(lambda: user.ecs.link == link, "the link selected")
    user.type_into("Weight", "0.5", user.eui)
    user.click("Apply link")
    until(lambda: user.net.link_info(link).weight == 0.5, "weight 0.5")
    user.shot("b-1-built.png")
    # Activation into a (its gen gate output), then one step: it spreads to b.
    user.click_uid(a)
    user.type_into("Gate output", "1", user.eui)
    user.click("Set gate output")
    until(lambda: user.net.gate(a, "gen") == 1.0, "a's output set")
    idle = user.net_colours([b])
    until(
        lambda: np.array_equal(user.net_colours([a]), user.sent_colours([a])), "a lit in the page"
    )
    user.click("Step")
    until(lambda: user.net.step_count == 1, "one step")
    assert user.net.activation(b) == pytest.approx(0.5)
    until(
        lambda: np.array_equal(user.net_colours([b]), user.sent_colours([b]))
        and not np.array_equal(user.net_colours([b]), idle),
        "b lit in the page",
    )
    user.shot("b-2-activation-spread.png")
    # Undo with the keyboard over the canvas: the weight goes back, then the link.
    user.page.mouse.move(*user.net_px((mid[0], mid[1] + 3 * user.ecs.layout.r)))
    user.page.keyboard.press("Control+z")
    until(lambda: user.net.link_info(link).weight == 1.0, "the weight undone")
    user.click("Undo")
    until(lambda: user.net.link_count == 0, "the link undone")
    user.page.wait_for_function(
        "() => !Object.keys(window.__viserSceneTree.getState()).some(k => k.startsWith('/net/links/'))",
        polling=50,
    )
    assert user.net.node_count == 2
    user.shot("b-3-undone.png")
