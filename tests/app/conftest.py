"""Fixtures for the editor tests: a headless Chromium (REQUIRE_BROWSER rules) and live servers."""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from bench.chromium import ARGS, CHROMIUM

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


def need_chromium() -> None:
    """Skip without chromium, unless REQUIRE_BROWSER is set: then a missing browser fails."""
    if os.path.exists(CHROMIUM):
        return
    if os.environ.get("REQUIRE_BROWSER"):
        pytest.fail(f"REQUIRE_BROWSER is set but {CHROMIUM} is missing (apt-get install chromium)")
    pytest.skip(f"{CHROMIUM} not installed")


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """One headless Chromium per test module."""
    need_chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def artifacts() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="module")
def nets_dir() -> Iterator[Path]:
    with tempfile.TemporaryDirectory(prefix="editor-nets-") as d:
        yield Path(d)


def start_editor(net: Any, nets_dir: Path, before_step: Any = None) -> tuple[Any, Any]:
    """An in-process editor server on a free loopback port; returns (server, panel)."""
    from app.editor import EditorPanel
    from app.editor.session import Session
    from app.server import AppServer

    panel = EditorPanel(Session(net), nets_dir, before_step=before_step)
    server = AppServer([panel], host="127.0.0.1", port=0)
    return server, panel


DISMISS_SOFTWARE_GL_NOTICE = """
new MutationObserver(() => {
  for (const el of document.querySelectorAll('.mantine-Notification-root')) {
    if (el.innerText.includes('Software WebGL')) {
      const b = el.querySelector('button');
      if (b) b.click(); else el.remove();
    }
  }
}).observe(document, {childList: true, subtree: true});
"""


def open_page(browser: Any, url: str, width: int = 1280, height: int = 720) -> Any:
    """A new page on the editor, connected, with the software-GL notice dismissed."""
    ctx = browser.new_context(viewport={"width": width, "height": height}, accept_downloads=True)
    page = ctx.new_page()
    # The software-GL notice can appear late (after the FPS check) and then covers the canvas
    # where tests click; close it whenever it shows up, not just once.
    page.add_init_script(DISMISS_SOFTWARE_GL_NOTICE)
    page.goto(url + "?fixedDpr=1&hideViserLogo")
    page.wait_for_function(
        "() => !document.body.innerText.includes('Connecting...')", timeout=30000
    )
    note = page.locator(".mantine-Notification-root", has_text="Software WebGL")
    try:
        note.wait_for(timeout=5000)
        note.locator("button").click()
    except Exception:  # noqa: BLE001 - the notice does not appear with hardware GL
        pass
    return page


def wait_until(cond: Any, timeout: float = 15.0, what: str = "condition") -> None:
    """Poll ``cond()`` until true (browser round trips have no fixed duration)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")
