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
