"""Hypothesis-based perception (§4) with the face of §3.1."""

from __future__ import annotations

import pytest

from core.nodenet import Nodenet, NodenetError
from core.nodenet.perception import (
    FACE_FEATURES,
    Perception,
    build_face,
    build_perception_scene,
    face_script,
)
from core.nodenet.recon import recon_state
from core.nodenet.scripts import request, run_until_done

ALL = {f"see_{f}": 1.0 for f in FACE_FEATURES}


def names(net, uids):
    return sorted(net.node(u).name for u in uids)


def test_face_recognised_and_placed_in_percept_space():
    net = Nodenet()
    face, clown = build_perception_scene(net)
    net.set_datasources(ALL)
    p = Perception(net)
    got = p.run()
    assert names(net, got["confirmed"]) == ["face"]
    assert names(net, got["failed"]) == ["clown"]  # raised by the shared nose sensor
    percept = p.percepts[face.uid("face")]
    assert net.node(percept).nodespace == p.percept_space
    assert net.nodes(p.percept_space) == [percept]
    assert [li.target for li in net.outgoing_links(percept, "cat")] == [face.uid("face")]
    assert net.outgoing_links(p.source, "gen") == [] or all(
        li.target == p.source for li in net.outgoing_links(p.source, "gen")
    )  # decided hypotheses are released from the activation source


@pytest.mark.parametrize("missing", FACE_FEATURES)
def test_face_fails_when_a_feature_is_missing(missing):
    net = Nodenet()
    face, _ = build_perception_scene(net)
    net.set_datasources({**ALL, f"see_{missing}": 0.0})
    got = Perception(net).run()
    assert face.uid("face") in got["failed"]
    assert recon_state(net, face.uid("face")) in ("failed", "inactive")


def test_hypotheses_come_from_triggered_sensors_only():
    net = Nodenet()
    face, clown = build_perception_scene(net)
    net.set_datasources({"see_hat": 1.0})
    p = Perception(net)
    p.step()
    assert names(net, p.hypotheses) == ["clown"]
    assert p.concepts_of(face.uid("see_nose")) == sorted([face.uid("face"), clown.uid("clown")])
    with pytest.raises(NodenetError, match="not a sensor"):
        p.concepts_of(face.uid("face"))


def test_sensory_schema_is_a_script():
    # the same face structure executes as a plan from an ordinary request
    net = Nodenet()
    sn = build_face(net)
    net.set_datasources(ALL)
    request(net, sn.source)
    assert run_until_done(net, sn.uid("face"))[0] == "confirmed"


def test_face_has_spatial_annotations_in_por_order():
    net = Nodenet()
    sn = build_face(net)
    le, re = sn.uid("left_eye"), sn.uid("right_eye")
    (link,) = [li for li in net.outgoing_links(le, "por")]
    assert link.target == re and link.st == (2.0, 0.0, 0.0, 0.0)
    (back,) = net.outgoing_links(re, "ret")
    assert back.target == le and back.st == link.st
    assert face_script().contains["mouth"] == ["upper_lip", "lower_lip"]
