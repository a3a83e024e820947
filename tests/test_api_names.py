"""One name for one thing across the API (issue 21.2): a node's parameter values are ``params``,
the two script mechanisms' final states share one outcome, and a heading is radians in Python
and units of π for a net, each named and converted in one place."""

from __future__ import annotations

import math
import warnings

import pytest

from core.nodenet import Nodenet
from core.nodenet.scripts import FAILURE, SUCCESS, outcome
from core.world import BodyState, default_world, heading_in_pi


def test_a_nodes_parameter_values_are_params_everywhere() -> None:
    net = Nodenet(seed=0)
    s = net.create_node("sensor", net.root, params={"datasource": "light"})
    assert net.node(s).params == {"datasource": "light"}
    net.set_params(s, {"datasource": "dark"})
    assert net.node(s).params == {"datasource": "dark"}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert net.node(s).params  # the new name does not warn
    with pytest.warns(DeprecationWarning, match="use NodeInfo.params"):
        assert net.node(s).parameters == {"datasource": "dark"}


def test_both_script_mechanisms_end_in_one_outcome() -> None:
    # request/confirm nodes confirm, the script-execution module's options are accomplished
    # (the paper's words for its two mechanisms); both are a success.
    assert outcome("confirmed") == outcome("accomplished") == "success"
    assert outcome("failed") == "failure"
    assert SUCCESS == {"confirmed", "accomplished"} and FAILURE == {"failed"}
    with pytest.raises(Exception, match="not an outcome"):
        outcome("waiting")


@pytest.mark.parametrize(
    ("radians", "in_pi"),
    [
        (0.0, 0.0),
        (math.pi / 2, 0.5),
        (math.pi, -1.0),  # [-1, 1): +pi and -pi are the same direction, read as -1
        (-math.pi / 2, -0.5),
        (-14.29, -14.29 / math.pi + 4.0),  # two turns clockwise and a bit: -0.5486 ...
        (5 * math.pi / 2, 0.5),
    ],
)
def test_heading_in_pi_wraps_radians_to_units_of_pi(radians: float, in_pi: float) -> None:
    assert heading_in_pi(radians) == pytest.approx(in_pi, abs=1e-12)
    assert -1.0 <= heading_in_pi(radians) < 1.0


def test_the_body_heading_datasource_is_the_bodys_heading_in_units_of_pi() -> None:
    world = default_world()
    world.reset(seed=3)
    aid = world.add_agent(locomotion="wheels", heading=-14.29)
    body = world.body(aid)
    assert isinstance(body, BodyState)
    assert body.heading == -14.29  # radians, not wrapped, as in the world file and the trace
    seen = world.observe(aid)["body.heading"]
    assert seen == body.heading_pi == pytest.approx(-0.548648, abs=1e-6)
