"""Fixtures for the editor tests: a headless Chromium (REQUIRE_BROWSER rules) and live servers."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from bench.chromium import ARGS, CHROMIUM
from tests.app.browser import open_page
from tests.waiting import wait_until

__all__ = ["open_page", "start_editor", "wait_until"]

ARTIFACTS = Path(__file__).resolve().parents[2] / "test-artifacts"


def need_chromium() -> None:
    """Skip without chromium, unless REQUIRE_BROWSER is set: then a missing browser fails."""
    if os.path.exists(CHROMIUM):
        return
    if os.environ.get("REQUIRE_BROWSER"):
        pytest.fail(f"REQUIRE_BROWSER is set but {CHROMIUM} is missing (apt-get install chromium)")
    pytest.skip(f"{CHROMIUM} not installed")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every test that uses the ``browser`` fixture, directly or through another fixture,
    carries the ``browser`` mark, so ``-m browser`` and ``-m "not browser"`` select by what
    a test needs, not by whether its module remembered to say so."""
    for item in items:
        if "browser" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.browser)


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
