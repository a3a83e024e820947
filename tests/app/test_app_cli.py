"""``python -m app`` flags and files (issue 16): one ``error:`` line, exit status 2, no
traceback and no server started."""

from __future__ import annotations

from pathlib import Path

import pytest

from app.__main__ import main


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--port", "99999"], "error: argument --port: must be a whole number from 0 to 65535"),
        (["--port", "-1"], "error: argument --port: must be a whole number from 0 to 65535"),
        (["--port", "http"], "error: argument --port: must be a whole number from 0 to 65535"),
        (["--net", "NOPE", "--no-world"], "at $: cannot read file: No such file or directory"),
        (["--net", "DEEP", "--no-world"], "at $: nested deeper than 48 levels"),
        (["--world", "NOPE"], "cannot read the file (No such file or directory)"),
        (["--world", "DEEP"], "at $: nested deeper than 64 levels"),
    ],
)
def test_bad_flags_and_files_are_one_line(tmp_path: Path, capsys, argv, message) -> None:
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 5000 + "]" * 5000)
    names = {"NOPE": str(tmp_path / "nope.json"), "DEEP": str(deep)}
    with pytest.raises(SystemExit) as info:
        main([names.get(a, a) for a in argv] + ["--native-modules", str(tmp_path / "none")])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and message in err, err
