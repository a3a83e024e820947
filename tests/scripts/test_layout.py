"""Script nets are drawn so every node can be seen and clicked in the editor."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from core.nodenet import Nodenet
from core.nodenet.perception import example_nets, face_script
from core.nodenet.scripts import SPACING, Script, build_net, script_layout


@pytest.mark.parametrize(
    "name", ["face_recognition", "face_script_module", "conjunctions", "backtracking"]
)
def test_no_two_nodes_of_a_shipped_script_net_share_a_place(name: str) -> None:
    net = example_nets()[name]
    pos = {u: np.asarray(net.node(u).position) for u in net.nodes()}
    close = [
        (net.node(a).name, net.node(b).name)
        for a, b in itertools.combinations(pos, 2)
        if np.linalg.norm(pos[a] - pos[b]) < 0.4 * SPACING
    ]
    assert close == []


def test_the_part_of_tree_is_drawn_top_down_with_leaves_below_their_option() -> None:
    at = script_layout(face_script())
    # the top highest, each option centred over its parts, parts one level lower
    # leaves from x 0 a slot apart: eyes 0, 100, nose 200, lips 300, 400 (mouth 350 over them)
    assert at["face"] == (175.0, 0.0)  # midway over its first and last part
    assert [at[p][1] for p in ("left_eye", "right_eye", "nose", "mouth")] == [-150.0] * 4
    assert at["mouth"] == ((at["upper_lip"][0] + at["lower_lip"][0]) / 2, -150.0)
    assert at["upper_lip"][1] == at["lower_lip"][1] == -300.0
    assert at["see_nose"] == (at["nose"][0], at["nose"][1] - 75.0)  # its sensor right below


def test_a_second_script_in_the_same_space_is_drawn_to_the_right() -> None:
    net = Nodenet()
    s = Script(top="T", contains={"T": ["a", "b"]}, conditions={"a": ["fa"], "b": ["fb"]})
    first = build_net(s, net, kind="recon", prefix="1:")
    right = max(net.node(u).position[0] for u in first.uids.values())
    second = build_net(s, net, kind="recon", prefix="2:")
    assert min(net.node(u).position[0] for u in [*second.uids.values(), second.source]) > right
