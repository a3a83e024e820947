"""The example nets in saved_nets/ load and behave as the paper's examples say."""

from __future__ import annotations

from pathlib import Path

import pytest

from core.nodenet import script_module as sm
from core.nodenet.perception import FACE_FEATURES, Perception, example_nets
from core.nodenet.persist import dumps, load_net, net_to_model
from core.nodenet.scripts import request, run_until_done

SAVED = Path(__file__).resolve().parents[2] / "saved_nets"
ALL = {f"see_{f}": 1.0 for f in FACE_FEATURES}


def load(name):
    return load_net(SAVED / f"{name}.json", prepare=sm.install)


def by_name(net, name):
    (uid,) = net.find_nodes(name)
    return uid


@pytest.mark.parametrize("name", sorted(example_nets()))
def test_saved_file_matches_its_builder(name):
    assert (SAVED / f"{name}.json").read_text() == dumps(net_to_model(example_nets()[name]))


@pytest.mark.parametrize(
    ("missing", "confirmed", "failed"),
    [(None, ["face"], ["clown"]), ("see_nose", [], ["face"])],  # no nose: no clown hypothesis
)
def test_face_recognition_net(missing, confirmed, failed):
    net = load("face_recognition")
    values = dict(ALL)
    if missing:
        values[missing] = 0.0
    net.set_datasources(values)
    got = Perception(net).run()
    assert sorted(net.node(u).name for u in got["confirmed"]) == confirmed
    assert sorted(net.node(u).name for u in got["failed"]) == failed


@pytest.mark.parametrize(("missing", "result"), [(None, 1.0), ("see_lower_lip", -1.0)])
def test_face_script_module_net(missing, result):
    net = load("face_script_module")
    values = dict(ALL)
    if missing:
        values[missing] = 0.0
    net.set_datasources(values)
    request(net, by_name(net, "source"))
    module = by_name(net, "executor")
    for _ in range(200):
        net.step()
        if sm.result(net, module):
            break
    assert sm.result(net, module) == result


@pytest.mark.parametrize("encoding", ["clique", "weights", "converging"])
@pytest.mark.parametrize(("fz", "expect"), [(1.0, "confirmed"), (-1.0, "failed")])
def test_each_conjunction_encoding_needs_all_parts(encoding, fz, expect):
    net = load("conjunctions")
    net.set_datasources({"fx": 1.0, "fy": 1.0, "fz": fz})
    request(net, by_name(net, f"{encoding}:source"))
    assert run_until_done(net, by_name(net, f"{encoding}:T"))[0] == expect


@pytest.mark.parametrize(
    ("grip", "push", "result"), [(-1.0, 1.0, 1.0), (1.0, -1.0, 1.0), (-1.0, -1.0, -1.0)]
)
def test_backtracking_net(grip, push, result):
    net = load("backtracking")
    net.set_datasources({"gripper": grip, "pusher": push})
    request(net, by_name(net, "source"))
    module = by_name(net, "executor")
    tried = []
    for _ in range(100):
        net.step()
        for name in ("grab", "push"):
            if sm.module_states(net).get(by_name(net, name)) == "active" and name not in tried:
                tried.append(name)
        if sm.result(net, module):
            break
    assert sm.result(net, module) == result
    assert tried == (["grab"] if grip > 0 else ["grab", "push"])
