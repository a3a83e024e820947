"""``python -m core run --set / --set-file``: DataSource values from the command line, per step,
in node spaces with their own DataSources; the trace's columns; bad values refused."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import pytest

from core.cli import main
from core.nodenet import Nodenet
from core.nodenet.persist import MonitorModel, save_net

MONITORS = ["--monitor", "gate:s_root", "--monitor", "gate:s_eye", "--monitor", "gate:s_plain"]


def run_cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(args), out, err)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture
def net_file(tmp_path: Path) -> Path:
    """Sensors reading "light": in root, in "eye" (own DataSources), in "plain" (root's)."""
    net = Nodenet(name="eyes")
    net.create_node("sensor", net.root, name="s_root", params={"datasource": "light"})
    eye = net.create_nodespace(net.root, name="eye", own_io=True)
    net.create_node("sensor", eye, name="s_eye", params={"datasource": "light"})
    plain = net.create_nodespace(net.root, name="plain")
    net.create_node("sensor", plain, name="s_plain", params={"datasource": "light"})
    path = tmp_path / "eyes.json"
    save_net(net, path)
    return path


def trace(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(path.open()))


def column(rows: list[dict[str, str]], name: str) -> list[float]:
    return [float(r[f"gate gen @ {name}"]) for r in rows]


def uid_of(net_file: Path, name: str) -> str:
    data = json.loads(net_file.read_text())
    return next(n["uid"] for n in data["nodes"] if n["name"] == name)


def test_set_writes_root_and_node_space_datasources(net_file: Path, tmp_path: Path) -> None:
    code, out, err = run_cli(
        "run", str(net_file), "--steps", "3", *MONITORS,
        "--set", "light=0.5", "--set", "eye/light=0.25", "--set", "light=0.75",
        "--trace", str(tmp_path / "t.csv"),
    )  # fmt: skip
    assert code == 0, err
    assert err == ""
    rows = trace(tmp_path / "t.csv")
    assert [r["step"] for r in rows] == ["1", "2", "3"]
    # the last --set of a name wins; "plain" has no DataSources of its own, it reads root's
    assert column(rows, uid_of(net_file, "s_root")) == [0.75] * 3
    assert column(rows, uid_of(net_file, "s_eye")) == [0.25] * 3
    assert column(rows, uid_of(net_file, "s_plain")) == [0.75] * 3


def test_set_addresses_a_node_space_by_uid_too(net_file: Path) -> None:
    eye = next(
        ns["uid"] for ns in json.loads(net_file.read_text())["nodespaces"] if ns["name"] == "eye"
    )
    code, out, err = run_cli(
        "run", str(net_file), "--steps", "1", "--set", f"{eye}/light=2",
        "--monitor", f"datasource:{eye}/light", "--monitor", "datasource:eye/light",
    )  # fmt: skip
    assert code == 0, err
    assert f"datasource {eye}/light: 2\n" in out and "datasource eye/light: 2\n" in out


def test_set_file_csv_rows_per_step_and_the_last_row_holds(net_file: Path, tmp_path: Path) -> None:
    (tmp_path / "in.csv").write_text("light,eye/light\n0.1,0.2\n,0.3\n\n0.4,\n")
    code, _, err = run_cli(
        "run", str(net_file), "--steps", "5", *MONITORS, "--set", "light=9",
        "--set-file", str(tmp_path / "in.csv"), "--trace", str(tmp_path / "t.csv"),
    )  # fmt: skip
    assert code == 0, err
    rows = trace(tmp_path / "t.csv")
    # row k before step k (the file's row 1 overrides --set); an empty cell keeps the value;
    # a blank line is no row; after the last row the values stay
    assert column(rows, uid_of(net_file, "s_root")) == [0.1, 0.1, 0.4, 0.4, 0.4]
    assert column(rows, uid_of(net_file, "s_eye")) == [0.2, 0.3, 0.3, 0.3, 0.3]


def test_set_file_jsonl_with_step_numbers(net_file: Path, tmp_path: Path) -> None:
    lines = [{"step": 2, "light": 1}, {"light": 0.5, "eye/light": None}, {"step": 5, "light": 0}]
    (tmp_path / "in.jsonl").write_text("\n".join(json.dumps(x) for x in lines) + "\n")
    code, _, err = run_cli(
        "run", str(net_file), "--steps", "6", "--monitor", "gate:s_root", "--set", "light=0.25",
        "--set-file", str(tmp_path / "in.jsonl"), "--trace", str(tmp_path / "t.csv"),
    )  # fmt: skip
    assert code == 0, err
    # step 1: --set; step 2: 1; the next line is step 3; then held until step 5
    assert column(trace(tmp_path / "t.csv"), uid_of(net_file, "s_root")) == [
        0.25, 1.0, 0.5, 0.5, 0.0, 0.0,
    ]  # fmt: skip


def test_set_file_steps_count_like_the_trace_from_the_saved_step(tmp_path: Path) -> None:
    net = Nodenet()
    s = net.create_node("sensor", net.root, name="s", params={"datasource": "light"})
    net.step(10)
    save_net(net, tmp_path / "n.json", include_state=True)
    (tmp_path / "in.csv").write_text("step,light\n12,0.5\n")
    code, _, err = run_cli(
        "run", str(tmp_path / "n.json"), "--steps", "3", "--monitor", f"gate:{s}",
        "--set-file", str(tmp_path / "in.csv"), "--trace", str(tmp_path / "t.csv"),
    )  # fmt: skip
    assert code == 0, err
    rows = trace(tmp_path / "t.csv")
    assert [(r["step"], float(r[f"gate gen @ {s}"])) for r in rows] == [
        ("11", 0.0), ("12", 0.5), ("13", 0.5),
    ]  # fmt: skip
    (tmp_path / "old.csv").write_text("step,light\n10,3\n")
    code, _, err = run_cli(
        "run", str(tmp_path / "n.json"), "--steps", "1", "--set-file", str(tmp_path / "old.csv")
    )
    assert code == 2 and "line 2: step 10 must be after 10" in err


def test_a_name_no_sensor_reads_is_warned_about_and_written(net_file: Path) -> None:
    code, out, err = run_cli(
        "run", str(net_file), "--steps", "1", "--set", "lihgt=1", "--set", "eye/light=1",
        "--set", "/a/b=4", "--monitor", "datasource:lihgt", "--monitor", "datasource:/a/b",
    )  # fmt: skip
    assert code == 0
    assert err.splitlines() == [
        "warning: --set 'lihgt': no sensor of node space root reads DataSource 'lihgt' "
        "(the value is written anyway)",
        "warning: --set '/a/b': no sensor of node space root reads DataSource 'a/b' "
        "(the value is written anyway)",
    ]
    assert "datasource lihgt: 1\n" in out and "datasource a/b: 4\n" in out


def test_jsonl_trace_writes_null_where_a_monitor_has_no_value(tmp_path: Path) -> None:
    net = Nodenet()
    net.create_node("register", net.root, name="r")
    custom = MonitorModel(kind="custom", expression="float('nan')", name="gone")
    save_net(net, tmp_path / "n.json", monitors=[custom])
    code, _, err = run_cli(
        "run", str(tmp_path / "n.json"), "--steps", "2", "--monitor", "gate:r",
        "--trace", str(tmp_path / "t.jsonl"),
    )  # fmt: skip
    assert code == 0, err
    text = (tmp_path / "t.jsonl").read_text()
    assert "NaN" not in text
    r = net.find_nodes("r")[0]
    assert [json.loads(x) for x in text.splitlines()] == [
        {"step": 1, "gone": None, f"gate gen @ {r}": 0.0},
        {"step": 2, "gone": None, f"gate gen @ {r}": 0.0},
    ]


@pytest.mark.parametrize(
    ("args", "files", "message"),
    [
        (["--set", "light"], {}, "--set 'light': expected NAME=VALUE"),
        (["--set", "=1"], {}, "--set '=1': expected NAME=VALUE"),
        (["--set", "light=abc"], {}, "--set 'light=abc': 'abc' is not a number"),
        (["--set", "light=nan"], {}, "--set 'light=nan': 'nan' is not a finite number"),
        (["--set", "eye/=1"], {}, "--set 'eye/=1': empty DataSource name"),
        (["--set", "ghost/light=1"], {}, "no node space with uid or name 'ghost'"),
        (
            ["--set", "plain/light=1"],
            {},
            "--set 'plain/light=1': node space 'plain' has no DataSources of its own (its "
            "sensors read those of 'root'); write 'light'",
        ),
        (["--set-file", "F/missing.csv"], {}, "missing.csv: cannot read file"),
        (["--set-file", "F/in.txt"], {"in.txt": "light\n1\n"}, "expected a .csv or .jsonl file"),
        (["--set-file", "F/in.csv"], {"in.csv": ""}, "in.csv: the file is empty"),
        (["--set-file", "F/in.csv"], {"in.csv": "light,light\n1,2\n"}, "repeated columns"),
        (["--set-file", "F/in.csv"], {"in.csv": "step\n1\n"}, "header needs DataSource names"),
        (
            ["--set-file", "F/in.csv"],
            {"in.csv": "light,eye/light\n1,2\n3,x\n"},
            "in.csv: line 3, column 'eye/light': 'x' is not a number",
        ),
        (["--set-file", "F/in.csv"], {"in.csv": "light\n1\n2,3\n"}, "line 3: 2 cells, the header"),
        (
            ["--set-file", "F/in.csv"],
            {"in.csv": "step,light\n2,1\n2,1\n"},
            "line 3: step 2 must be after 2",
        ),
        (["--set-file", "F/in.csv"], {"in.csv": "step,light\n0,1\n"}, "step '0' is not a whole"),
        (["--set-file", "F/in.csv"], {"in.csv": "ghost/light\n1\n"}, "line 2: 'ghost/light': no"),
        (
            ["--set-file", "F/in.jsonl"],
            {"in.jsonl": '{"light": 1}\n{light}\n'},
            "line 2: not valid",
        ),
        (["--set-file", "F/in.jsonl"], {"in.jsonl": "[1]\n"}, "line 1: expected an object"),
        (
            ["--set-file", "F/in.jsonl"],
            {"in.jsonl": '{"light": "1"}\n'},
            "line 1: 'light': '1' is not a finite number",
        ),
        (["--set-file", "F/in.jsonl"], {"in.jsonl": '{"light": true}\n'}, "True is not a finite"),
        (["--set-file", "F/in.jsonl"], {"in.jsonl": '{"step": 1.5}\n'}, "step 1.5 is not a whole"),
        (["--monitor", "datasource:plain/light"], {}, "--monitor 'datasource:plain/light': node"),
    ],
)
def test_bad_inputs_are_one_line_errors_naming_the_option_and_change_nothing(
    net_file: Path, tmp_path: Path, args: list[str], files: dict[str, str], message: str
) -> None:
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    args = [a.replace("F/", f"{tmp_path}/") for a in args]
    trace_path = tmp_path / "t.csv"
    code, out, err = run_cli(
        "run", str(net_file), "--steps", "2", *args, "--trace", str(trace_path)
    )
    assert code == 2 and out == ""
    assert message in err
    assert err.startswith("error: --") and len(err.strip().splitlines()) == 1
    assert not trace_path.exists()  # nothing ran, nothing was written


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.mark.parametrize("tty", [True, False])
def test_the_progress_bar_goes_to_a_terminal_only(net_file: Path, tty: bool) -> None:
    err = Terminal() if tty else io.StringIO()
    assert main(["run", str(net_file), "--steps", "7"], io.StringIO(), err) == 0
    if tty:
        assert "\r[..............................] 0/7 steps" in err.getvalue()
        assert "\r[##############################] 7/7 steps (" in err.getvalue()
        assert err.getvalue().endswith("\n")
    else:
        assert err.getvalue() == ""
    quiet = Terminal()
    assert main(["run", str(net_file), "--steps", "7", "--quiet"], io.StringIO(), quiet) == 0
    assert quiet.getvalue() == ""


def test_the_warning_says_where_a_misplaced_name_is_read(net_file: Path, tmp_path: Path) -> None:
    net = Nodenet()
    eye = net.create_nodespace(net.root, name="eye", own_io=True)
    net.create_node("sensor", eye, name="s", params={"datasource": "glow"})
    save_net(net, tmp_path / "n.json")
    (tmp_path / "in.csv").write_text("glow\n1\n")
    code, _, err = run_cli(
        "run", str(tmp_path / "n.json"), "--steps", "1", "--set-file", str(tmp_path / "in.csv")
    )
    assert code == 0
    assert err == (
        f"warning: --set-file {tmp_path / 'in.csv'}: 'glow': no sensor of node space root reads "
        "DataSource 'glow'; sensors read 'eye/glow' (the value is written anyway)\n"
    )
