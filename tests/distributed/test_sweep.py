"""Experiment sweeps: the spec, the table, retries of failed tasks, the CLI with and without Ray."""

from __future__ import annotations

import csv
import io
import json
import os
import sys
from pathlib import Path

import pytest

from core.cli import main
from core.distributed.demo import forager_net, seeker_net
from core.distributed.sweep import SweepSpec, expand, load_spec, run_one, run_sweep, table_text
from core.nodenet.persist import save_net


def write_spec(tmp_path: Path, **over) -> Path:
    save_net(seeker_net(), tmp_path / "seeker.json")
    save_net(forager_net(), tmp_path / "forager.json")
    spec = {
        "name": "t",
        "agents": [
            {"name": "seeker", "kind": "net", "net": "seeker.json", "locomotion": "wheels"},
            {"name": "forager", "kind": "net", "net": "forager.json"},
        ],
        "parameters": {"world.food_decay": [0.0005, 0.3]},
        "seeds": [3],
        "steps": 15,
        "monitors": ["body.food", "gate:eat"],
        "retries": 1,
        "output": "results.csv",
        **over,
    }
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def read_csv(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(path.open()))


# --------------------------------------------------------------------------- no Ray needed
def test_spec_grid_expands_agents_x_parameters_x_seeds(tmp_path: Path) -> None:
    spec = load_spec(write_spec(tmp_path, seeds=[1, 2]))
    runs = expand(spec, tmp_path)
    assert len(runs) == 2 * 2 * 2
    assert [r["run"] for r in runs] == list(range(8))
    assert {(r["agent"]["name"], r["params"]["world.food_decay"], r["seed"]) for r in runs} == {
        (a, d, s) for a in ("seeker", "forager") for d in (0.0005, 0.3) for s in (1, 2)
    }


def test_toml_spec_is_read_too(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text('seeds = [1]\nsteps = 5\n[[agents]]\nname = "r"\nkind = "random"\n')
    spec = load_spec(path)
    assert spec.agents[0].kind == "random" and spec.retries == 1


@pytest.mark.parametrize(
    ("over", "message"),
    [
        ({"parameters": {"world.no_such": [1]}}, "no field 'no_such'"),
        ({"parameters": {"world.food_decay": [-1]}}, "world.food_decay[0] must be at least 0"),
        ({"parameters": {"speed": [1]}}, "unknown parameter 'speed'"),
        ({"seeds": []}, "$.seeds"),
        ({"steps": 0}, "$.steps"),
        ({"agents": [{"name": "x", "kind": "net"}]}, "needs a 'net' file"),
        ({"colour": "red"}, "$.colour"),
    ],
)
def test_bad_specs_are_refused_with_the_place(tmp_path: Path, over: dict, message: str) -> None:
    with pytest.raises(ValueError, match=None) as info:
        load_spec(write_spec(tmp_path, **over))
    assert message in str(info.value)
    err = io.StringIO()
    assert main(["sweep", str(write_spec(tmp_path, **over))], io.StringIO(), err) == 2
    assert err.getvalue().count("\n") == 1 and message in err.getvalue()


def test_without_ray_the_sweep_says_how_to_install_it(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    err = io.StringIO()
    assert main(["sweep", str(write_spec(tmp_path))], io.StringIO(), err) == 2
    assert err.getvalue() == (
        "error: Ray is not installed; install the extra with: pip install .[distributed]\n"
    )


def test_serial_sweep_writes_the_table(tmp_path: Path) -> None:
    out = io.StringIO()
    assert main(["sweep", str(write_spec(tmp_path)), "--serial"], out, io.StringIO()) == 0
    rows = read_csv(tmp_path / "results.csv")
    assert len(rows) == 4
    assert "4 runs" in out.getvalue()
    by = {(r["agent"], r["world.food_decay"]): r for r in rows}
    # Starving fast (0.3 food per tick) kills within 4 ticks; slow decay survives all 15.
    assert by["seeker", "0.3"]["alive"] == "0" and int(by["seeker", "0.3"]["steps_survived"]) < 4
    assert by["seeker", "0.0005"]["steps_survived"] == "15"
    assert float(by["forager", "0.0005"]["body.food final"]) == pytest.approx(
        float(by["forager", "0.0005"]["food"])
    )
    assert all(r["status"] == "ok" and r["attempts"] == "1" for r in rows)


# ------------------------------------------------------------------------------- on Ray
def test_sweep_on_local_ray_matches_the_serial_rows(ray_session, tmp_path: Path) -> None:
    path = write_spec(tmp_path)
    err = io.StringIO()
    out = io.StringIO()
    assert (
        main(["sweep", str(path), "--progress", "--output", str(tmp_path / "r.csv")], out, err) == 0
    )
    assert "[##############################] 4/4 runs" in err.getvalue()
    spec = load_spec(path)
    serial = run_sweep(spec, tmp_path, serial=True)
    assert (tmp_path / "r.csv").read_text() == table_text(serial)  # same numbers either way


def flaky(run: dict) -> dict:
    """A task whose worker process dies on the first attempt of run 1; run 2 always fails."""
    marker = Path(run["params"]["marker"]) / f"run{run['run']}"
    if run["run"] == 1 and not marker.exists():
        marker.write_text("died once")
        os._exit(3)  # the worker process dies, as on a lost machine
    if run["run"] == 2:
        raise RuntimeError("this run always fails")
    clean = {**run, "params": {}}
    return run_one(clean)


def test_failed_tasks_are_retried_and_the_table_says_so(ray_session, tmp_path: Path) -> None:
    ray_session.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    spec = SweepSpec(
        agents=[{"name": "r", "kind": "random"}],
        seeds=[1, 2, 3],
        steps=10,
        retries=1,
    )
    spec.parameters["marker"] = [str(tmp_path)]  # smuggled in for the flaky task only
    rows = run_sweep(spec, tmp_path, task=flaky)
    assert [r["run"] for r in rows] == [0, 1, 2]
    assert rows[0]["attempts"] == 1 and rows[0]["status"] == "ok"
    assert rows[0]["retried_after"] == ""
    assert rows[1]["attempts"] == 2 and rows[1]["status"] == "ok"
    assert rows[1]["steps_survived"] == 10
    assert "died" in rows[1]["retried_after"].lower() or "crash" in rows[1]["retried_after"].lower()
    assert rows[2]["attempts"] == 2 and rows[2]["status"] == "failed"
    assert rows[2]["retried_after"].count("this run always fails") == 2
    text = table_text(rows)
    assert "attempts,status,retried_after" in text.splitlines()[0]


def test_the_cli_and_the_packages_import_without_ray() -> None:
    import subprocess

    code = (
        "import sys; sys.modules['ray'] = None\n"
        "import core.distributed.sweep, core.distributed, core.cli\n"
        "assert 'sweep' in core.cli.build_parser().format_help()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_motivated_agents_run_through_core_agents(tmp_path: Path) -> None:
    spec = SweepSpec(
        agents=[{"name": "m"}, {"name": "r", "kind": "random"}],
        parameters={"world.water_decay": [0.001]},
        seeds=[4],
        steps=8,
        monitors=["body.water"],
    )
    rows = run_sweep(spec, tmp_path, serial=True)
    m, r = rows
    assert m["kind"] == "motivated" and m["steps_survived"] == 8 and m["status"] == "ok"
    assert {"plans", "trials", "levels.competence"} <= set(m)  # Agent.result() columns
    assert r["steps_survived"] == 8 and "plans" not in r
    assert m["body.water final"] == m["water"]
