"""Atomic saves leave no litter: stale temp files of our own naming go on the next save."""

from __future__ import annotations

import os
import time
from pathlib import Path

from core.files import STALE_TEMP_SECONDS, atomic_write_text, remove_stale_temps


def aged(path: Path, seconds: float, text: str = "x") -> Path:
    path.write_text(text)
    t = time.time() - seconds
    os.utime(path, (t, t))
    return path


def test_a_killed_save_s_temp_file_is_removed_by_the_next_save(tmp_path: Path) -> None:
    # What a save killed mid-write leaves: ".NAME." + mkstemp's 8 characters + ".tmp".
    stale = aged(tmp_path / ".island.json.k3j_x9q2.tmp", STALE_TEMP_SECONDS + 60, "x" * 1000)
    other_net = aged(tmp_path / ".agent.json.a1b2c3d4.tmp", STALE_TEMP_SECONDS * 3, "{")
    # a concurrent save, still writing: younger than the bound
    fresh = aged(tmp_path / ".island.json.zzzzzzzz.tmp", STALE_TEMP_SECONDS - 60, "partial")
    not_ours = [
        aged(tmp_path / n, STALE_TEMP_SECONDS * 10, "keep")
        for n in (".notes.tmp", "island.json.abcdefgh.tmp", ".x.ABCDEFGH.tmp")
    ]
    atomic_write_text(tmp_path / "island.json", "{}\n")
    assert (tmp_path / "island.json").read_text() == "{}\n"
    assert not stale.exists() and not other_net.exists()  # any of ours in that folder
    assert fresh.read_text() == "partial"  # younger than the bound: never touched
    assert all(p.read_text() == "keep" for p in not_ours)
    assert sorted(p.name for p in tmp_path.glob(".*.tmp")) == sorted(
        [fresh.name, ".notes.tmp", ".x.ABCDEFGH.tmp"]
    )


def test_remove_stale_temps_skips_folders_links_and_missing_directories(tmp_path: Path) -> None:
    d = tmp_path / ".dir.abcdefgh.tmp"
    d.mkdir()
    os.utime(d, (0, 0))
    target = tmp_path / "t"
    target.write_text("t")
    link = tmp_path / ".link.abcdefgh.tmp"
    link.symlink_to(target)
    now = time.time() + STALE_TEMP_SECONDS * 2
    assert remove_stale_temps(tmp_path, now=now) == []
    assert d.is_dir() and link.is_symlink() and target.exists()
    assert remove_stale_temps(tmp_path / "missing", now=now) == []


def test_a_failed_write_leaves_the_old_file_and_no_temp(tmp_path: Path) -> None:
    path = tmp_path / "net.json"
    atomic_write_text(path, "old\n")
    try:
        atomic_write_text(path, "bad \ud800")
    except UnicodeEncodeError:
        pass
    assert path.read_text() == "old\n"
    assert list(tmp_path.glob(".*.tmp")) == []
