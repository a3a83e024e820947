"""File helpers shared by the net, world and sweep formats."""

from __future__ import annotations

import os
import re
import stat
import tempfile
import time
from pathlib import Path

from .validation import json_path

#: A temp file of ours older than this (by modification time) is litter of a save that was
#: killed mid-write; the next save to its folder removes it. A save in progress rewrites its
#: temp file within seconds, so a concurrent save's file is never this old.
STALE_TEMP_SECONDS = 3600.0
# ".NAME.XXXXXXXX.tmp": mkstemp's eight random characters between our prefix and suffix.
_OUR_TEMP = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write via a temp file in the same directory, fsync, rename: no half-written files.

    A crash or kill during the write leaves the previous file intact.
    """
    target = Path(path)
    directory = target.parent
    remove_stale_temps(directory)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        # mkstemp makes 0600 files; keep an existing file's mode, else the usual 0644.
        mode = target.stat().st_mode & 0o777 if target.exists() else 0o644
        os.chmod(tmp, mode)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    try:
        dfd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(dfd)
    finally:
        os.close(dfd)


def remove_stale_temps(directory: str | os.PathLike[str], now: float | None = None) -> list[str]:
    """Delete our temp files (``.NAME.XXXXXXXX.tmp``) in ``directory`` that are older than
    :data:`STALE_TEMP_SECONDS`; returns their names. Errors are ignored: cleaning up must
    never make a save fail."""
    now = time.time() if now is None else now
    removed: list[str] = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for entry in entries:
        if not _OUR_TEMP.match(entry.name):
            continue
        try:
            info = entry.stat(follow_symlinks=False)
            if not stat.S_ISREG(info.st_mode) or now - info.st_mtime < STALE_TEMP_SECONDS:
                continue
            if hasattr(os, "getuid") and info.st_uid != os.getuid():
                continue  # someone else's: not ours to delete
            os.unlink(entry.path)
            removed.append(entry.name)
        except OSError:
            continue
    return removed


__all__ = ["STALE_TEMP_SECONDS", "atomic_write_text", "json_path", "remove_stale_temps"]
