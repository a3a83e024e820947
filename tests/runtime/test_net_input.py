"""Net files as input (issue 16): every crash class refused with NetFileError and one line;
nothing that loads becomes unsaveable; the engine's API keeps that promise too."""

from __future__ import annotations

import io
import json
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from core.cli import main
from core.nodenet import Nodenet, NodenetError
from core.nodenet.errors import NetFileError
from core.nodenet.persist import NET_DEPTH, dumps, loads_net, net_to_model, save_net

ROOT = Path(__file__).resolve().parents[2]


def small() -> dict[str, Any]:
    net = Nodenet(name="small", seed=3)
    a = net.create_node("register", name="a")
    b = net.create_node("register", name="b")
    net.create_link(a, "gen", b, "gen", 0.5)
    net.set_state(a, {"note": "x"})
    return json.loads(dumps(net_to_model(net, include_state=True)))


def refusal(data: Any, text: str | None = None) -> NetFileError:
    with pytest.raises(NetFileError) as info:
        loads_net(json.dumps(data) if text is None else text, "n.json")
    msg = str(info.value)
    assert "\n" not in msg and len(msg) < 600, msg
    return info.value


def deep(levels: int) -> Any:
    v: Any = 0
    for _ in range(levels):
        v = {"a": v}
    return v


@pytest.mark.parametrize("levels", [NET_DEPTH - 2, 400, 1000, 50_000])
def test_deep_nesting_is_refused_with_the_place(levels: int) -> None:
    text = json.dumps(small()).replace('{"note": "x"}', '{"a": ' * levels + "0" + "}" * levels)
    e = refusal(None, text)
    assert e.problem == f"nested deeper than {NET_DEPTH} levels"
    # below Python's own recursion limit the place is known; beyond it only the file
    assert e.where.startswith("$.nodes[0].state.a") if levels < 900 else e.where == "$"


def test_validate_of_a_deeply_nested_file_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "deep.json"
    path.write_text("[" * 1000 + "]" * 1000)
    for argv in (["validate", str(path)], ["run", str(path), "--steps", "1"]):
        err = io.StringIO()
        assert main(argv, io.StringIO(), err) == 2
        assert err.getvalue() == f"error: {path}: at $: nested deeper than {NET_DEPTH} levels\n"
    done = subprocess.run(
        [sys.executable, "-m", "core", "validate", str(path)], capture_output=True, text=True
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1


@pytest.mark.parametrize(
    ("change", "where", "problem"),
    [
        (lambda d: d.update(seed=-1), "$.seed", "seed must be at least 0, got the number -1"),
        (lambda d: d.update(seed=2**64), "$.seed", "seed must be at most 9223372036854775807"),
        (lambda d: d.update(seed=True), "$.seed", "seed must be a whole number, got true"),
        (lambda d: d.update(seed=1.0), "$.seed", "seed must be a whole number, got the number 1.0"),
        (lambda d: d.update(format_version=True), "$.format_version", "format_version must be the number 1, got true"),
        (lambda d: d.update(format_version=1.0), "$.format_version", "format_version must be the number 1, got the number 1.0"),
        (lambda d: d.update(format_version="1"), "$.format_version", "format_version must be the number 1, got the string '1'"),
        (lambda d: d.update(format_version=2), "$.format_version", "unsupported format version 2 (this program reads 1)"),
        (lambda d: d["links"][0].update(weight=True), "$.links[0].weight", "weight must be a number, got true"),
        (lambda d: d["links"][0].update(weight=1e300), "$.links[0].weight", "weight must be at most 1000000"),
        (lambda d: d["nodes"][0].update(position=[0, -1e7]), "$.nodes[0].position[1]", "at least -1000000"),
        (lambda d: d["nodes"][0].update(name=7), "$.nodes[0].name", "name must be a string, got the number 7"),
        (lambda d: d["state"].update(rng={"bit_generator": "PCG64", "state": {"state": 2**128, "inc": 1}, "has_uint32": 0, "uinteger": 0}), "$.state.rng.state.state", "less than"),
        (lambda d: d["state"].update(rng={"bit_generator": "PCG64", "state": {"state": -1, "inc": 1}, "has_uint32": 0, "uinteger": 0}), "$.state.rng.state.state", "at least 0"),
        (lambda d: d["state"]["gates"].update(x={"gen": "1"}), "$.state.gates.x.gen", "must be a number, got the string '1'"),
    ],
)  # fmt: skip
def test_values_are_checked_strictly(change, where: str, problem: str) -> None:
    data = small()
    change(data)
    e = refusal(data)
    assert (e.where, e.problem[: len(problem)]) == (where, problem) or (
        e.where == where and problem in e.problem
    ), (e.where, e.problem)


@pytest.mark.parametrize(
    ("text", "where", "problem"),
    [
        ("", "$", "the file is empty or not JSON"),
        ("   ", "$", "the file is empty or not JSON"),
        ("hello", "$", "the file is empty or not JSON"),
        ('{"format_version": 1, "name": "\\ud800", "nodespaces": []}', "$.name", "lone surrogate"),
        (
            '{"format_version": 1, "name": "x", "seed": 1e999, "nodespaces": []}',
            "$.seed",
            "too large",
        ),
        ("[1]", "$", "a net file is an object, got the list [1]"),
    ],
)
def test_unreadable_text_reads_plainly(text: str, where: str, problem: str) -> None:
    e = refusal(None, text)
    assert e.where == where and e.problem.startswith(problem) or problem in e.problem, e


def test_numbers_in_node_states_must_read_back_equal() -> None:
    text = json.dumps(small()).replace('"note": "x"', '"note": 1e999')
    e = refusal(None, text)
    assert e.where == "$.nodes[0].state.note" and "too large for a number" in e.problem


def test_a_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    path = tmp_path / "bom.json"
    path.write_text("\ufeff" + json.dumps(small()), encoding="utf-8")
    err = io.StringIO()
    assert main(["validate", str(path)], io.StringIO(), err) == 0, err.getvalue()


def test_what_loads_saves_and_loads_back_equal_at_the_limits(tmp_path: Path) -> None:
    data = small()
    data["seed"] = 2**63 - 1
    data["nodes"][0]["state"] = deep(NET_DEPTH - 3)  # the deepest a node state may be
    data["nodes"][0]["name"] = "\U0001f600 " + "n" * 5000
    data["links"][0]["weight"] = -1e6
    net, _ = loads_net(json.dumps(data), "limits.json")
    net.step(2)
    save_net(net, tmp_path / "a.json", include_state=True)
    again, _ = loads_net((tmp_path / "a.json").read_text(), "a.json")
    assert dumps(net_to_model(again, include_state=True)) == (tmp_path / "a.json").read_text()


# ------------------------------------------------------------------------- the API side
def test_the_api_refuses_what_could_not_be_saved() -> None:
    net = Nodenet()
    a = net.create_node("register")
    before = dumps(net_to_model(net, include_state=True))
    bad_calls = [
        (lambda: net.rename_node(a, "a\ud800"), "lone surrogate"),
        (lambda: net.create_node("register", name="\udfff"), "lone surrogate"),
        (lambda: net.set_state(a, deep(NET_DEPTH - 2)), f"nested deeper than {NET_DEPTH - 3}"),
        (lambda: net.set_state(a, {"x": float("inf")}), "too large"),
        (lambda: net.set_state(a, {"x": (1, 2)}), "tuple value cannot be saved"),
        (lambda: net.set_state(a, {"x": np.int64(3)}), "int64 value cannot be saved"),
        (lambda: net.set_state(a, {1: 2}), "key 1 is not a string"),
        (lambda: net.create_link(a, "gen", a, "gen", 1e7), r"between -1e\+06 and 1e\+06"),
        (lambda: net.set_activator(net.root, "gen", 10**5000), "an integer of about 5000 digits"),
        (lambda: net.set_datasources({"x": 2e6}), r"between -1e\+06 and 1e\+06"),
    ]
    for call, message in bad_calls:
        with pytest.raises(NodenetError, match=message):
            call()
    assert dumps(net_to_model(net, include_state=True)) == before


def test_saving_a_state_a_native_module_spoiled_is_a_clear_error(tmp_path: Path) -> None:
    from core.nodenet.types import NodeType

    def spoil(node, net) -> None:  # a module keeping a tuple in its state
        node.state.setdefault("stack", []).append(("tuple", 1))

    net = Nodenet()
    net.register_type(
        NodeType("spoiler", ("gen",), ("gen",), "native", function=spoil, always_run=True)
    )
    net.create_node("spoiler")
    net.step()
    path = tmp_path / "n.json"
    path.write_text("old")
    with pytest.raises(
        NodenetError, match=r"cannot save the net: at \$\.nodes\[0\]\.state\.stack\[0\]"
    ):
        save_net(net, path, include_state=True)
    assert path.read_text() == "old"


def test_activator_feedback_stays_finite() -> None:
    # a register whose gate is modulated by an activator node it feeds: the activator would
    # double every step and overflow within a few hundred steps without the activator bound
    net = Nodenet()
    r = net.create_node("register", name="r")
    act = net.create_node("activator", params={"gate_type": "gen"})
    net.create_link(r, "gen", r, "gen", 1.0)
    net.create_link(r, "gen", act, "gen", 2.0)
    net.set_gate_params(r, "gen", maximum=1e6, amp=1e6)
    net.set_gate_output(r, "gen", 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        net.step(2000)
    assert net.gate(r, "gen") == 1e6 * 1e6 * 1e6  # maximum x amp x the bounded activator
    assert loads_net(dumps(net_to_model(net, include_state=True)))[0].gate(r, "gen") == 1e18
