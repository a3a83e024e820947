"""Native modules (load, run, reload keeping instances, broken files) and the CLI."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from core.cli import main
from core.nodenet import Nodenet
from core.nodenet.native import NativeModules
from core.nodenet.persist import save_net
from tests.waiting import wait_until

ROOT = Path(__file__).resolve().parents[2]

V1 = """
from core.nodenet.native import native_module

@native_module(slots=["gen"], gates=["gen", "count"], parameters={"step": 1.0})
def Counter(node, net):
    node.state["n"] = node.state.get("n", 0) + node.params["step"]
    node.set_gate("count", node.state["n"] / 10)
    node.set_gate("gen", node.slot("gen"))
"""


def test_native_module_runs_and_reloads_keeping_instances(tmp_path: Path) -> None:
    (tmp_path / "counter.py").write_text(V1)
    nm = NativeModules(tmp_path)
    assert nm.load().loaded == {str(tmp_path / "counter.py"): ["Counter"]}
    net = Nodenet()
    nm.install(net)
    src = net.create_node("register")
    net.create_link(src, "gen", src, "gen", 1.0)
    net.set_gate_output(src, "gen", 1.0)
    c = net.create_node("Counter", params={"step": 2.0})
    net.create_link(src, "gen", c, "gen", 1.0)
    net.step(3)
    assert net.gate(c, "count") == pytest.approx(0.6)
    assert net.node_state(c) == {"n": 6.0}
    # a new version of the file: instances keep links and state, the new function runs
    (tmp_path / "counter.py").write_text(V1.replace("/ 10", "/ 100"))
    report = nm.load()
    assert report.ok
    net.step()
    assert net.gate(c, "count") == pytest.approx(0.08)
    assert net.links(c) and net.node_state(c) == {"n": 8.0}
    # a broken version is reported with its traceback and the previous one stays active
    (tmp_path / "counter.py").write_text("def broken(:\n")
    bad = nm.load()
    assert "SyntaxError" in bad.errors[str(tmp_path / "counter.py")]
    net.step()
    assert net.gate(c, "count") == pytest.approx(0.10)


def test_native_module_reload_by_watching(tmp_path: Path) -> None:
    (tmp_path / "counter.py").write_text(V1)
    nm = NativeModules(tmp_path)
    nm.load()
    reports = []
    nm.add_listener(reports.append)
    nm.watch()
    edits = 0

    def edit_and_look() -> list:
        # The watcher reports changes made after it started: edit until one is reported
        # (each edit is new text, so every one of them is a change).
        nonlocal edits
        edits += 1
        (tmp_path / "counter.py").write_text(V1.replace("/ 10", "/ 1000") + f"# edit {edits}\n")
        return reports

    try:
        wait_until(edit_and_look, what="a reload report after editing the file", interval=0.5)
    finally:
        nm.stop()
    assert reports[-1].ok and str(tmp_path / "counter.py") in reports[-1].loaded


def test_native_error_is_recorded_and_net_keeps_running(tmp_path: Path) -> None:
    (tmp_path / "bad.py").write_text(
        "from core.nodenet.native import native_module\n"
        "@native_module(always_run=True)\n"
        "def Boom(node, net):\n    raise RuntimeError('kaput')\n"
    )
    nm = NativeModules(tmp_path)
    nm.load()
    net = Nodenet()
    nm.install(net)
    b = net.create_node("Boom")
    net.step(2)
    assert net.step_count == 2 and net.gate(b) == 0.0
    assert "kaput" in net.native_errors[-1]


def run_cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(args), out, err)
    return code, out.getvalue(), err.getvalue()


def test_cli_run_with_monitors_and_traces(tmp_path: Path) -> None:
    net_path = ROOT / "saved_nets" / "nested_spaces.json"
    code, out, err = run_cli(
        "run",
        str(net_path),
        "--steps",
        "5",
        "--monitor",
        "gate:a",
        "--trace",
        str(tmp_path / "t.csv"),
    )
    assert code == 0, err
    assert "ran 5 steps" in out and "gate gen @ n3: 1" in out
    rows = (tmp_path / "t.csv").read_text().splitlines()
    assert rows[0] == "step,c,gate gen @ n3" and len(rows) == 6
    code, _, _ = run_cli(
        "run",
        str(net_path),
        "--steps",
        "3",
        "--monitor",
        "gate:c",
        "--trace",
        str(tmp_path / "t.jsonl"),
    )
    lines = [json.loads(x) for x in (tmp_path / "t.jsonl").read_text().splitlines()]
    assert code == 0 and [x["step"] for x in lines] == [1, 2, 3]


def test_cli_info_validate_schema(tmp_path: Path) -> None:
    code, out, _ = run_cli("info", str(ROOT / "saved_nets" / "nested_spaces.json"))
    assert code == 0 and "concept: 3" in out and "chain (s2): 5 nodes" in out
    code, out, _ = run_cli("validate", str(ROOT / "saved_nets" / "braitenberg.json"))
    assert code == 0 and "valid (4 nodes, 2 links)" in out
    code, out, _ = run_cli("schema")
    assert code == 0 and json.loads(out)["title"] == "NetFile"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "missing.json", "--steps", "2"], "cannot read file"),
        (["run", "NET", "--steps", "-3"], "--steps: must be a whole number of at least 0"),
        (["run", "NET", "--steps", "two"], "--steps: must be a whole number of at least 0"),
        (
            ["run", "NET", "--steps", "2", "--monitor", "gate:ghost"],
            "no node with uid or name 'ghost'",
        ),
        (["run", "NET", "--steps", "2", "--monitor", "bogus"], "expected gate:NODE"),
        (["validate", "BAD"], "at $.links[0].weight"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_cli_bad_input_one_line_nonzero(tmp_path: Path, args: list[str], message: str) -> None:
    net = Nodenet()
    a = net.create_node("register")
    net.create_link(a, "gen", a, "gen")
    save_net(net, tmp_path / "net.json")
    bad = json.loads((tmp_path / "net.json").read_text())
    bad["links"][0]["weight"] = "x"
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    args = [
        str(tmp_path / "net.json")
        if a == "NET"
        else str(tmp_path / "bad.json")
        if a == "BAD"
        else a
        for a in args
    ]
    code, out, err = run_cli(*args)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
