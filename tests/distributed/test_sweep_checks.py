"""A sweep spec is checked whole before anything runs (issue 16): exit 2, nothing run or
written; and a failed run's reason reads the same on Ray and with --serial."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

from core.cli import main
from core.distributed import sweep
from core.distributed.sweep import SweepSpec, SweepSpecError, load_spec, run_sweep
from core.nodenet.errors import NetFileError

from .test_sweep import write_spec


@pytest.fixture
def no_runs(monkeypatch: pytest.MonkeyPatch) -> list[dict]:
    """Records runs instead of doing them: a refused spec must not reach one."""
    calls: list[dict] = []
    monkeypatch.setattr(sweep, "run_one", lambda run: calls.append(run) or {})
    return calls


BAD = [
    ({"seeds": [1, -1]}, "$.seeds[1]: seeds[1] must be at least 0, got the number -1"),
    ({"seeds": [True]}, "$.seeds[0]: seeds[0] must be a whole number, got true"),
    ({"seeds": [1.0]}, "$.seeds[0]: seeds[0] must be a whole number, got the number 1.0"),
    ({"seeds": [2**64]}, "seeds[0] must be at most 9223372036854775807"),
    ({"steps": True}, "$.steps: steps must be a whole number, got true"),
    ({"steps": 10**12}, "$.steps: steps must be at most 10000000"),
    ({"retries": "1"}, "$.retries: retries must be a whole number, got the string '1'"),
    (
        {"parameters": {"adapter.net_steps": [0]}},
        "adapter.net_steps[0] must be a whole number from 1 to 1000, got the number 0",
    ),
    (
        {"parameters": {"adapter.net_steps": [1.5]}},
        "adapter.net_steps[0] must be a whole number from 1 to 1000, got the number 1.5",
    ),
    (
        {"parameters": {"adapter.threshold": ["abc"]}},
        "adapter.threshold[0] must be a positive number, got the string 'abc'",
    ),
    (
        {"parameters": {"adapter.threshold": [True]}},
        "adapter.threshold[0] must be a positive number, got true",
    ),
    (
        {"parameters": {"world.grid_move_ticks": [2.0]}},
        "world.grid_move_ticks[0] must be a whole number, got the number 2.0",
    ),
    (
        {"parameters": {"world.food_decay": [True]}},
        "world.food_decay[0] must be a number, got true",
    ),
    ({"parameters": {"world.food_decay": [[1]]}}, "got the list [1]"),
    ({"name": "\ud800"}, "$.name: the string '\\ud800' has a lone surrogate"),
    (
        {"agents": [{"name": "x", "kind": "net", "net": "missing.json"}]},
        "$.agents[0].net: ",
    ),
    ({"world": "no_world.json"}, "$.world: "),
    ({"monitors": ["gate:no_such_node"]}, "the monitor 'gate:no_such_node' fits no agent's net"),
    ({"output": ""}, "$.output: a file name must be non-empty"),
    (
        {"parameters": {"world.agent_radius": [0.35, 0.01], "world.max_wheel_speed": [0.5]}},
        "with world.agent_radius=0.01, world.max_wheel_speed=0.5: max_wheel_speed 0.5 is more "
        "than the physics can simulate",
    ),
    (
        {"parameters": {"world.agent_radius": [0.01], "world.grid_move_ticks": [1]}},
        "a grid move of one cell (1) in grid_move_ticks 1 ticks is faster than the physics",
    ),
]


@pytest.mark.parametrize(("over", "message"), BAD, ids=[str(b[0])[:40] for b in BAD])
def test_a_bad_spec_is_refused_before_anything_runs(
    tmp_path: Path, no_runs: list[dict], over: dict, message: str
) -> None:
    path = write_spec(tmp_path, **over)
    with pytest.raises(SweepSpecError) as info:
        load_spec(path)
    assert message in str(info.value)
    err = io.StringIO()
    assert main(["sweep", str(path), "--serial"], io.StringIO(), err) == 2
    assert err.getvalue() == f"error: {info.value}\n"
    assert no_runs == [] and not (tmp_path / "results.csv").exists()


def test_a_missing_net_names_the_spec_place_and_the_net_file(tmp_path: Path) -> None:
    path = write_spec(tmp_path, agents=[{"name": "x", "kind": "net", "net": "missing.json"}])
    with pytest.raises(SweepSpecError) as info:
        load_spec(path)
    e = info.value
    assert e.where == "$.agents[0].net"
    assert "missing.json: at $: cannot read file" in e.problem


def test_a_broken_net_file_is_refused_like_a_missing_one(tmp_path: Path) -> None:
    path = write_spec(tmp_path)
    (tmp_path / "forager.json").write_text('{"format_version": true}')
    with pytest.raises(SweepSpecError, match=r"\$\.agents\[1\]\.net: .*forager.json"):
        load_spec(path)


@pytest.mark.parametrize(
    ("text", "suffix", "message"),
    [
        ("", ".json", "at $: the file is empty or not JSON"),
        ("[1, 2]", ".json", "at $: a sweep file is an object, got the list [1, 2]"),
        ('{"seeds": ' + "[" * 2000 + "]" * 2000 + "}", ".json", "nested deeper than 64"),
        ('{"steps": 1e999}', ".json", "at $.steps: the value is too large"),
        ("steps = inf\n", ".toml", "at $.steps: the value is too large"),
        ("seeds = [" + "9" * 5000 + "]\n", ".toml", "not valid TOML"),
    ],
)
def test_unreadable_spec_files_read_plainly(
    tmp_path: Path, text: str, suffix: str, message: str
) -> None:
    path = tmp_path / f"spec{suffix}"
    path.write_text(text)
    err = io.StringIO()
    assert main(["sweep", str(path), "--serial"], io.StringIO(), err) == 2
    assert message in err.getvalue() and err.getvalue().count("\n") == 1


def test_non_utf8_and_missing_specs_are_one_line_errors(tmp_path: Path) -> None:
    path = tmp_path / "spec.json"
    path.write_bytes(b'{"name": "\xff"}')
    err = io.StringIO()
    assert main(["sweep", str(path)], io.StringIO(), err) == 2
    assert "not UTF-8 text" in err.getvalue()
    err = io.StringIO()
    assert main(["sweep", str(tmp_path / "nope.json")], io.StringIO(), err) == 2
    assert (
        err.getvalue()
        == f"error: {tmp_path / 'nope.json'}: at $: cannot read file (No such file or directory)\n"
    )


def test_output_folder_and_workers_are_checked_first(tmp_path: Path, no_runs: list) -> None:
    path = write_spec(tmp_path)
    err = io.StringIO()
    missing = tmp_path / "no" / "out.csv"
    assert main(["sweep", str(path), "--serial", "--output", str(missing)], io.StringIO(), err) == 2
    assert err.getvalue().startswith(f"error: --output {missing}: no such folder")
    err = io.StringIO()
    assert main(["sweep", str(path), "--workers", "0"], io.StringIO(), err) == 2
    assert "argument --workers: must be a whole number of at least 1, got '0'" in err.getvalue()
    assert no_runs == []


def test_an_address_nobody_answers_is_refused_at_once(tmp_path: Path, no_runs: list) -> None:
    import socket

    path = write_spec(tmp_path)
    with socket.socket() as s:  # a port that was free a moment ago: nobody listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    for address, message in [
        (
            f"127.0.0.1:{port}",
            f"cannot reach the Ray cluster at 127.0.0.1:{port} (Connection refused)",
        ),
        (
            f"ray://127.0.0.1:{port}",
            f"cannot reach the Ray cluster at ray://127.0.0.1:{port} (Connection refused)",
        ),
        ("nowhere", "--address 'nowhere': expected HOST:PORT, auto or ray://HOST:PORT"),
        (
            "127.0.0.1:99999",
            "--address '127.0.0.1:99999': expected HOST:PORT, auto or ray://HOST:PORT",
        ),
    ]:
        err = io.StringIO()
        assert main(["sweep", str(path), "--address", address], io.StringIO(), err) == 2
        assert err.getvalue() == f"error: {message}\n"
    assert no_runs == []


def test_a_world_file_with_agents_of_its_own_runs_the_sweep_s_agent_alone(tmp_path: Path) -> None:
    # found by the fuzzer: a motivated agent refuses a world shared with other living agents
    root = Path(__file__).resolve().parents[2]
    spec = SweepSpec(
        agents=[{"name": "m"}, {"name": "r", "kind": "random"}],
        world=str(root / "saved_worlds" / "island.json"),
        seeds=[1],
        steps=3,
        retries=0,
    )
    rows = run_sweep(spec, tmp_path, serial=True)
    assert [r["status"] for r in rows] == ["ok", "ok"], rows
    assert all(r["steps_survived"] == 3 for r in rows)


def test_run_sweep_checks_the_spec_too(tmp_path: Path, no_runs: list) -> None:
    spec = SweepSpec(agents=[{"name": "n", "kind": "net", "net": "gone.json"}], seeds=[1], steps=2)
    with pytest.raises(SweepSpecError, match="gone.json"):
        run_sweep(spec, tmp_path, serial=True)
    assert no_runs == []


# --------------------------------------------------------------------- the same reason on Ray
def failing(run: dict) -> dict:
    raise NetFileError("agent.json", "$.nodes[3].type", "unknown node type 'x'" + "y" * 400)


def test_a_failed_row_reads_the_same_on_ray_and_serial(ray_session, tmp_path: Path) -> None:
    ray_session.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    spec = SweepSpec(agents=[{"name": "r", "kind": "random"}], seeds=[1, 2], steps=3, retries=1)
    on_ray = run_sweep(spec, tmp_path, task=failing)
    serial = run_sweep(spec, tmp_path, task=failing, serial=True)
    reasons = [r["retried_after"] for r in on_ray]
    assert reasons == [r["retried_after"] for r in serial]
    one = reasons[0].split(" | ")
    assert len(one) == 2 and one[0] == one[1]
    assert one[0].startswith("NetFileError: agent.json: at $.nodes[3].type: unknown node type 'x")
    assert "RayTaskError" not in reasons[0] and "Unserializable" not in reasons[0]
    assert all(r["status"] == "failed" for r in on_ray)
