"""The tutorial's screenshots (docs/tutorial/*.png), made again from the tutorial itself.

``python -m tools.screenshots`` runs docs/tutorial.md's blocks in a temp folder (so the net is
the one the tutorial builds), starts ``python -m app --net my_face.json --no-world`` on a free
loopback port, and photographs the editor with headless Chromium (Debian's ``/usr/bin/chromium``
through the playwright package) at the steps in ``SHOTS``, stepping with **Step N**.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from bench.chromium import ARGS, CHROMIUM
from tests.app.browser import open_page, wait_drawn
from tests.docs.blocks import ROOT, run_document

OUT = ROOT / "docs" / "tutorial"
# (step, file): as opened; the request half way down the parts; the face confirmed
SHOTS = ((0, "editor-open.png"), (15, "editor-step-15.png"), (25, "editor-recognised.png"))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _wait_for_app(url: str, proc: subprocess.Popen[bytes], timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"the app exited with status {proc.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.2)
    raise SystemExit(f"the app did not answer at {url} within {timeout:.0f} s")


def _step_to(page: object, now: int, target: int) -> None:
    """Type the steps into N steps, press Step N, wait until the page shows the new step."""
    field = page.locator(  # type: ignore[attr-defined]
        "xpath=//label[normalize-space(.)='N steps']"
        "/following::input[not(@type) or @type='text'][1]"
    ).first
    field.fill(str(target - now))
    field.press("Tab")
    page.get_by_role("button", name="Step N", exact=True).click()  # type: ignore[attr-defined]
    page.wait_for_function(  # type: ignore[attr-defined]
        f"() => document.body.innerText.includes('step {target} ')", timeout=60_000
    )
    wait_drawn(page)


def main() -> int:
    """Make the screenshots in docs/tutorial/ (``SHOTS``)."""
    from playwright.sync_api import sync_playwright

    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="tutorial-") as d:
        work = Path(d)
        run_document(ROOT / "docs" / "tutorial.md", work)
        port = _free_port()
        cmd = [sys.executable, "-m", "app", "--net", "my_face.json", "--no-world"]
        cmd += ["--port", str(port), "--nets-dir", str(work)]
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        proc = subprocess.Popen(cmd, cwd=work, env=env, stdout=subprocess.DEVNULL)
        try:
            url = f"http://127.0.0.1:{port}"
            _wait_for_app(url, proc)
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
                page = open_page(browser, url, width=1280, height=720)
                page.wait_for_function("() => document.body.innerText.includes('step 0 ')")
                wait_drawn(page)
                now = 0
                for step, name in SHOTS:
                    if step != now:
                        _step_to(page, now, step)
                        now = step
                    page.screenshot(path=str(OUT / name))
                browser.close()
        finally:
            proc.terminate()
            proc.wait(10)
    for _, name in SHOTS:
        print(OUT / name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
