"""Screenshots of the editor with each shipped net, and of the world view, for the docs.

``python -m bench.screenshots [--out docs/img] [--only NAME ...]`` (or ``make screenshots``)
starts the app in this process on a free loopback port, opens each net of saved_nets/ through
Files → Open in headless Chromium at 1366×768, waits until the browser has drawn it framed, and
writes ``editor-<net>.png``; then ``worldview.png`` of the World tab (the whole map, drawn
without detail) and ``worldview-detail.png`` (zoomed in on the selected agent: shapes and
every agent's bars). docs/editor.md and docs/worldview.md show these files.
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


def worldview_shot(out: Path) -> list[Path]:
    """The World tab of the default app (the island with its agents), one agent selected:
    the whole map, then zoomed in on that agent (the level of detail switches)."""
    from playwright.sync_api import sync_playwright

    from app.__main__ import build_panels, parser
    from app.server import AppServer
    from tests.app.browser import open_page

    args = parser().parse_args(["--port", "0"])
    panels = build_panels(args)
    server = AppServer(panels, host="127.0.0.1", port=0)
    paths = [out / "worldview.png", out / "worldview-detail.png"]
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = open_page(browser, server.url, **SIZE)
            page.get_by_role("tab", name="World").click()
            wv = panels[-1]
            wctl = wv.controller
            time.sleep(2.0)
            ids = wctl.session.world.agents.ids
            cid = next(iter(wctl.clients), None)
            if len(ids) and cid is not None:  # one agent selected: its bars are named
                for _ in range(30):  # a living world: the urges and demands have grown
                    wctl.call(cid, wctl.step)
                wctl.call(cid, wctl.select, "agent", int(ids[0]))
            _settle(page, wv, 2.0)
            page.screenshot(path=str(paths[0]))
            if len(ids) and cid is not None:
                b = wctl.session.world.body(int(ids[0]))
                wv.uis[cid].look_at(b.x, b.y, 24.0)
            _settle(page, wv, 3.0)
            page.screenshot(path=str(paths[1]))
            browser.close()
    finally:
        server.stop()
    return paths


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m bench.screenshots", description=__doc__)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    ap.add_argument("--only", nargs="*", default=None, help="net names (default: all)")
    ap.add_argument("--no-world", action="store_true")
    ap.add_argument("--world-only", action="store_true", help="only the world view's pictures")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    for p in [] if a.world_only else editor_shots(a.out, a.only):
        print(p.relative_to(ROOT) if p.is_relative_to(ROOT) else p)
    if not a.no_world and not a.only:
        for p in worldview_shot(a.out):
            print(p.relative_to(ROOT) if p.is_relative_to(ROOT) else p)


if __name__ == "__main__":
    main()
