"""Bad command-line input (issue 16): one ``error:`` line that names the option, exit 2, no
traceback, nothing run or written; long values are cut."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from core.nodenet import Nodenet
from core.nodenet.persist import save_net
from core.validation import MAX_SEED

from .test_cli_inputs import run_cli

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def net_file(tmp_path: Path) -> Path:
    """A sensor reading the DataSource "light"."""
    net = Nodenet(name="eye")
    net.create_node("sensor", net.root, name="s", params={"datasource": "light"})
    save_net(net, tmp_path / "eye.json")
    return tmp_path / "eye.json"


def refused(*args: str) -> str:
    code, out, err = run_cli(*args)
    assert code == 2, (out, err)
    assert out == "" and err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err
    return err.strip()


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        ("-1", "'-1'"),
        (str(2**63), f"'{2**63}'"),
        ("1e3", "'1e3'"),
        ("1.0", "'1.0'"),
        ("true", "'true'"),
        ("9" * 5000, "(5,002 characters)"),
    ],
)
def test_seed_must_be_a_whole_number_in_range(net_file: Path, value: str, shown: str) -> None:
    err = refused("run", str(net_file), "--steps", "1", "--seed", value)
    assert err.startswith(f"error: argument --seed: must be a whole number from 0 to {MAX_SEED}")
    assert shown in err and len(err) < 200


def test_seed_at_the_bounds_runs(net_file: Path) -> None:
    for seed in ("0", str(MAX_SEED)):
        code, out, err = run_cli("run", str(net_file), "--steps", "1", "--seed", seed)
        assert code == 0, err


def test_trace_problems_name_the_option_and_nothing_runs(net_file: Path, tmp_path: Path) -> None:
    missing = tmp_path / "no" / "t.csv"
    assert refused("run", str(net_file), "--steps", "1", "--trace", str(missing)) == (
        f"error: --trace {missing}: cannot write (No such file or directory)"
    )
    bad = tmp_path / "t.txt"
    assert refused("run", str(net_file), "--steps", "1", "--trace", str(bad)) == (
        f"error: --trace {bad}: the file name must end in .csv or .jsonl"
    )
    assert not bad.exists()


def test_long_values_are_cut_in_messages(net_file: Path) -> None:
    err = refused("run", str(net_file), "--steps", "1", "--set", "light=" + "7" * 100_067 + "x")
    assert len(err) < 700 and "characters)" in err and err.startswith("error: --set ")
    err = refused("run", str(net_file), "--steps", "1", "--monitor", "gate:" + "n" * 100_000)
    assert len(err) < 700 and err.startswith("error: --monitor ")


@pytest.mark.parametrize(
    ("name", "content", "message"),
    [
        ("in.csv", "light\n" + "1" * 200_000 + "\n", "line 2: not valid CSV (field larger than field limit"),
        ("in.csv", "light\n1\x00\n", "line 2, column 'light': '1\\x00' is not a number"),
        ("in.jsonl", '{"light": ' + "[" * 3000 + "]" * 3000 + "}\n", "line 1: nested deeper than 64"),
        ("in.jsonl", '{"light": 1}\n{"light": ' + "9" * 5000 + "}\n", "line 2: an integer of 5000 digits"),
        ("in.jsonl", '{"light": 1e999}\n', "line 1: the value is too large"),
        ("in.jsonl", '{"light": 1}\n\n{"light\u2028": 1, "x": }\n', "line 3: not valid JSON"),
        ("in.jsonl", '{"light": "\\ud800"}\n', "line 1: the string '\\ud800' has a lone surrogate"),
    ],
)  # fmt: skip
def test_set_file_problems_are_one_line(
    net_file: Path,
    tmp_path: Path,
    name: str,
    content: str,
    message: str,
) -> None:
    path = tmp_path / name
    path.write_text(content, encoding="utf-8")
    err = refused("run", str(net_file), "--steps", "1", "--set-file", str(path))
    assert err.startswith(f"error: --set-file {path}: ") and message in err


def test_csv_rows_end_only_at_newlines(net_file: Path, tmp_path: Path) -> None:
    # U+2028 inside a quoted cell is part of the cell, not a row break: row 3 is the bad one
    path = tmp_path / "in.csv"
    path.write_text('light,step\n"1",1\n"x\u2028y",2\n', encoding="utf-8")
    err = refused("run", str(net_file), "--steps", "2", "--set-file", str(path))
    assert "line 3, column 'light'" in err


def test_the_real_process_prints_no_traceback(tmp_path: Path) -> None:
    net = ROOT / "saved_nets" / "braitenberg.json"
    done = subprocess.run(
        [sys.executable, "-m", "core", "run", str(net), "--steps", "1", "--seed", "-1"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith("error: argument --seed:") and done.stderr.count("\n") == 1
