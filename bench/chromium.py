"""The headless Chromium the browser benchmarks and the browser tests drive, and its CPU use."""

from __future__ import annotations

import os
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"  # Debian's package; never a playwright-downloaded browser
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium_cpu() -> dict[str, float]:
    """CPU seconds used so far by this process's Chromium descendants, by process type
    (``gpu-process``, where software WebGL draws; ``renderer``; ``other``). Linux /proc."""
    tick = os.sysconf("SC_CLK_TCK")
    children: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_text()
        except OSError:
            continue
        children.setdefault(int(stat[stat.rfind(")") + 2 :].split()[1]), []).append(int(d))
    out: dict[str, float] = {}
    todo = [os.getpid()]
    while todo:
        for pid in children.get(todo.pop(), []):
            todo.append(pid)
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
                stat = Path(f"/proc/{pid}/stat").read_text()
            except OSError:
                continue
            if "chrom" not in cmd:
                continue
            kind = next((t for t in ("gpu-process", "renderer") if f"--type={t}" in cmd), "other")
            f = stat[stat.rfind(")") + 2 :].split()
            out[kind] = out.get(kind, 0.0) + (int(f[11]) + int(f[12])) / tick
    return out
