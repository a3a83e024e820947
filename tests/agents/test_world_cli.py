"""``python -m core world run``: per-tick traces that match an in-process run, seeds, saving,
and one-line errors (exit 2, nothing written) for bad input."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from pathlib import Path

from core.agents.cli import FIELDS, trace_rows
from core.agents.simulation import Simulation
from core.agents.worlds import BRAITENBERG, ISLAND
from core.cli import main
from tests.waiting import limit

ROOT = Path(__file__).resolve().parents[2]


def run(*argv: str, tty: bool = False) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    if tty:
        err.isatty = lambda: True  # type: ignore[method-assign]
    code = main(list(argv), out, err)
    return code, out.getvalue(), err.getvalue()


def reference(path: Path, ticks: int, seed: int | None = None) -> list[dict]:
    sim = Simulation.load(path)
    if seed is not None:
        sim.reset(seed)
    rows = trace_rows(sim)
    for _ in range(ticks):
        sim.tick()
        rows += trace_rows(sim)
    return rows


def test_csv_trace_is_every_agent_at_every_tick_exactly_as_in_process(tmp_path: Path) -> None:
    trace = tmp_path / "t.csv"
    code, out, err = run("world", "run", str(ISLAND), "--ticks", "40", "--trace", str(trace))
    assert code == 0 and err == ""
    assert "ran 40 ticks of 'island': now at tick 40" in out
    assert "agent 1 explorer (motivated): alive" in out and "agent 2 grazer (net): alive" in out
    with trace.open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == FIELDS and len(rows) == 41 * 2  # tick 0 (the start) to 40
    want = reference(ISLAND, 40)
    for got, ref in zip(rows, want, strict=True):
        assert int(got["tick"]) == ref["tick"] and int(got["agent"]) == ref["agent"]
        assert got["name"] == ref["name"] and bool(int(got["alive"])) == ref["alive"]
        for k in ("x", "y", "heading", "food", "water", "integrity"):
            assert float(got[k]) == ref[k]  # written exactly (repr of the float)


def test_jsonl_trace_seed_and_save(tmp_path: Path) -> None:
    a, b, c = (tmp_path / f"{n}.jsonl" for n in "abc")
    saved = tmp_path / "after.json"
    for path, seed in ((a, "5"), (b, "5"), (c, "6")):
        code, _, _ = run(
            "world", "run", str(ISLAND), "--ticks", "60", "--seed", seed, "--trace", str(path)
        )
        assert code == 0
    rows = [json.loads(line) for line in a.read_text().splitlines()]
    assert rows == reference(ISLAND, 60, seed=5)
    assert a.read_text() == b.read_text() and a.read_text() != c.read_text()
    code, _, _ = run("world", "run", str(BRAITENBERG), "--ticks", "30", "--save", str(saved))
    assert code == 0
    again = Simulation.load(saved)
    assert again.world.tick == 30 and next(iter(again.members.values())).controller.ticks == 30


def test_progress_bar_on_a_terminal_only() -> None:
    code, _, err = run("world", "run", str(BRAITENBERG), "--ticks", "20", tty=True)
    assert code == 0 and "20/20" in err
    assert run("world", "run", str(BRAITENBERG), "--ticks", "20", "--quiet", tty=True)[2] == ""


def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path: Path) -> None:
    bad_net = tmp_path / "w.json"
    data = json.loads(BRAITENBERG.read_text())
    data["agents"][0]["mind"]["net"] = "../saved_nets/nothing.json"
    bad_net.write_text(json.dumps(data))
    trace = tmp_path / "t.csv"
    cases = [
        (["world", "run", str(tmp_path / "none.json"), "--ticks", "5"], "cannot read the file"),
        (["world", "run", str(ISLAND), "--ticks", "-1"], "--ticks: must be a whole number of at"),
        (["world", "run", str(ISLAND)], "--ticks"),
        (["world", "run", str(ISLAND), "--ticks", "x"], "--ticks: must be a whole number of at"),
        (["world", "run", str(ISLAND), "--ticks", "1", "--trace", "t.txt"], ".csv or .jsonl"),
        (["world", "run", str(ISLAND), "--ticks", "1", "--trace", "/no/dir/t.csv"], "cannot write"),
        (["world", "run", str(ISLAND), "--ticks", "1", "--save", "/no/dir/w.json"], "no such"),
        (["world", "run", str(bad_net), "--ticks", "1", "--trace", str(trace)], "$.agents[0]"),
        (["world"], "world_command"),
    ]
    for argv, message in cases:
        code, out, err = run(*argv)
        assert code == 2, argv
        assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
        assert out == ""
    assert not trace.exists()  # the bad world was refused before anything was written


def test_the_module_entry_point_runs_a_shipped_world(tmp_path: Path) -> None:
    trace = tmp_path / "t.csv"
    p = subprocess.run(
        [sys.executable, "-m", "core", "world", "run", "saved_worlds/braitenberg.json"]
        + ["--ticks", "10", "--trace", str(trace)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=limit(120),
    )
    assert p.returncode == 0, p.stderr
    assert p.stderr == "" and "now at tick 10" in p.stdout
    assert len(trace.read_text().splitlines()) == 1 + 11
