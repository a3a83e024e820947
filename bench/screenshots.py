"""Screenshots of the editor with each shipped net, and of the world view, for the docs.

``python -m bench.screenshots [--out docs/img] [--only NAME ...]`` (or ``make screenshots``)
starts the app in this process on a free loopback port, opens each net of saved_nets/ through
Files → Open in headless Chromium at 1366×768, waits until the browser has drawn it framed, and
writes ``editor-<net>.png``; then ``worldview.png`` of the World tab. docs/editor.md and
docs/worldview.md show these files.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from bench.chromium import ARGS, CHROMIUM

ROOT = Path(__file__).resolve().parents[1]
SIZE = {"width": 1366, "height": 768}


def _settle(page: Any, panel: Any, seconds: float = 1.0) -> None:
    """Until the controller has applied everything posted and the browser drew it."""
    from tests.app.browser import wait_drawn

    ctl = panel.controller
    ctl.flush()
    time.sleep(seconds)  # labels and the camera arrive over a few frames
    wait_drawn(page)


def editor_shots(out: Path, only: list[str] | None = None) -> list[Path]:
    """One screenshot per shipped net (or the ``only`` ones)."""
    from playwright.sync_api import sync_playwright

    from app.editor import EditorPanel
    from app.editor.panel import DEFAULT_NETS_DIR, default_session
    from app.server import AppServer
    from tests.app.browser import open_page, wait_scene
    from tests.waiting import wait_until

    names = sorted(p.stem for p in DEFAULT_NETS_DIR.glob("*.json"))
    names = [n for n in names if not only or n in only]
    panel = EditorPanel(default_session(None, DEFAULT_NETS_DIR), DEFAULT_NETS_DIR)
    server = AppServer([panel], host="127.0.0.1", port=0)
    written = []
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = open_page(browser, server.url, **SIZE)
            ctl = panel.controller
            # the first browser's panel and net are in place before the first net is opened
            wait_until(lambda: any(u.gui_ready for u in panel.uis.values()), what="the panel")
            wait_scene(page, "/net/act/nodes")
            for name in names:
                ctl.call(None, ctl.files.open, name)
                _settle(page, panel, 2.0)
                path = out / f"editor-{name}.png"
                page.screenshot(path=str(path))
                written.append(path)
            browser.close()
    finally:
        server.stop()
    return written


def worldview_shot(out: Path) -> Path:
    """The World tab of the default app (the island with its agents), one agent selected."""
    from playwright.sync_api import sync_playwright

    from app.__main__ import build_panels, parser
    from app.server import AppServer
    from tests.app.browser import open_page

    args = parser().parse_args(["--port", "0"])
    panels = build_panels(args)
    server = AppServer(panels, host="127.0.0.1", port=0)
    path = out / "worldview.png"
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = open_page(browser, server.url, **SIZE)
            page.get_by_role("tab", name="World").click()
            wctl = panels[-1].controller
            time.sleep(2.0)
            ids = wctl.session.world.agents.ids
            if len(ids) and wctl.clients:  # one agent selected: its bars are named
                wctl.call(next(iter(wctl.clients)), wctl.select, "agent", int(ids[0]))
            time.sleep(2.0)
            page.screenshot(path=str(path))
            browser.close()
    finally:
        server.stop()
    return path


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m bench.screenshots", description=__doc__)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--only", nargs="*", default=None, help="net names (default: all)")
    ap.add_argument("--no-world", action="store_true")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    for p in editor_shots(a.out, a.only):
        print(p.relative_to(ROOT) if p.is_relative_to(ROOT) else p)
    if not a.no_world and not a.only:
        print(worldview_shot(a.out))


if __name__ == "__main__":
    main()
