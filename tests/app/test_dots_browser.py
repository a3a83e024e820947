"""A zoomed-out net in a real browser: its links are one see-through image, and the browser
shows each link where it runs, in its type's colour (issue 18, items 3 and 7).

The texture's colours are precompensated for the canvas's tone mapping (``app.glb``); this
checks what the browser shows against the link type's own colour, independently of that
model: a thin link's pixels lie between the white page and its colour (coverage blends
them), a pixel it covers shows its colour, and the page is white a few pixels beside it.
Recolouring the activity dots on a step compiles no shader in the browser.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from app.editor.demo import big_net
from app.editor.view import dot_segments, type_colors
from app.server import POINT_SHADER_KEEPER
from tests.app.browser import (
    open_page,
    point_colours,
    screen_point,
    wait_drawn,
    wait_framed,
    wait_scene,
)
from tests.app.conftest import start_editor
from tests.waiting import wait_until

W, H = 1366, 768


def _dist(p: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distance of point ``p`` from each segment of ``seg`` (n, 2, 2)."""
    a, b = seg[:, 0], seg[:, 1]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12), 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * ab - p, axis=1)


def test_zoomed_out_links_are_one_image_in_their_type_colours(browser: Any, tmp_path: Path) -> None:
    server, panel = start_editor(big_net(), tmp_path)
    page = open_page(browser, server.url, W, H)
    try:
        wait_scene(page, "/net/act/nodes", "/net/links/dots")
        wait_until(lambda: bool(panel.uis), what="the editor's panel")
        ui = next(iter(panel.uis.values()))
        ctl = panel.controller
        ctl.call(None, lambda _cs: ctl.publish())
        wait_framed(page, ui.view, what="the Node net tab")
        tree = page.evaluate("() => Object.keys(window.__viserSceneTree.getState())")
        links = [k for k in tree if k.startswith("/net/links/")]
        assert links == ["/net/links/dots"]  # one scene node for every link
        lay, d = ui._lay, ui.detail(ui._lay)
        assert d.dots
        seg, shown = dot_segments(lay, lay.pos, d.body)
        colours = type_colors(list(lay.link_type)).astype(int)
        shot = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)
        px = d.wpp  # world units per CSS pixel, as the canvas drew the image
        checked = full = 0
        for k in np.argsort(-np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)):
            if not shown[k]:
                continue
            a, b = seg[k]
            at = a + 0.2 * (b - a)  # near the source, where the wedge is widest
            normal = np.array([a[1] - b[1], b[0] - a[0]]) / np.linalg.norm(b - a)
            beside = at + 7 * px * normal
            others = np.delete(seg[shown], np.count_nonzero(shown[:k]), axis=0)
            if _dist(at, others).min() < 6 * px or _dist(beside, seg[shown]).min() < 5 * px:
                continue
            if np.linalg.norm(lay.pos - beside, axis=1).min() < d.body + 5 * px:
                continue
            x, y = screen_point(page, (float(at[0]), float(at[1]), 0.0))
            patch = shot[int(y) - 2 : int(y) + 3, int(x) - 2 : int(x) + 3].reshape(-1, 3)
            darkest = patch[np.argmax((255 - patch).sum(1))]
            # white + coverage × (colour − white), coverage in (0.25, 1]
            want = colours[k] - 255
            cover = float(((darkest - 255) * want).sum() / (want * want).sum())
            assert 0.25 < cover <= 1.05, (k, darkest.tolist(), colours[k].tolist())
            assert np.abs(255 + cover * want - darkest).max() <= 12, (k, darkest.tolist())
            bx, by = screen_point(page, (float(beside[0]), float(beside[1]), 0.0))
            assert shot[int(by), int(bx)].min() >= 250  # the page beside the link
            checked += 1
            full += int(np.abs(darkest - colours[k]).max() <= 3)  # a texel fully covered
            if checked == 5:
                break
        assert checked == 5, f"only {checked} links lie apart from the others"
        # where a link covers a whole pixel, the browser shows its type's own colour (the
        # texture is precompensated for tone mapping: without, grey 150 shows as 166)
        assert full >= 3, f"only {full} of 5 links show their colour at full coverage"
    finally:
        page.context.close()
        server.stop()


# Records every shader program the page links (compiles), in every WebGL context it makes:
# whether it is viser's point-cloud shader (its fragment shader has ``point_ball_norm``).
COUNT_LINKED = """(() => {
  window.__linked = [];
  for (const C of [WebGLRenderingContext, WebGL2RenderingContext]) {
    const link = C.prototype.linkProgram;
    C.prototype.linkProgram = function (p) {
      const src = (this.getAttachedShaders(p) || []).map((s) => this.getShaderSource(s)).join("");
      window.__linked.push(src.includes("point_ball_norm") ? "points" : "other");
      return link.call(this, p);
    };
  }
})();"""


def test_recolouring_the_activity_dots_compiles_no_shader(browser: Any, tmp_path: Path) -> None:
    """Zoomed out, the activity dots are the scene's only point cloud that the server
    changes. viser rebuilds a point cloud's material on every change; without the app's
    point-shader keeper (``app.server.keep_point_shader``) the browser compiled the point
    shader again on every step (about 25 ms of software-GL time per update)."""

    def drive(net: Any) -> None:
        net.set_datasources({"drive": 1.0 - 0.3 * net.step_count})  # new colours every step

    server, panel = start_editor(big_net(), tmp_path, before_step=drive)
    page = open_page(browser, server.url, W, H, init=COUNT_LINKED)
    try:
        wait_scene(page, "/net/act/nodes", "/net/links/dots", POINT_SHADER_KEEPER)
        wait_until(lambda: bool(panel.uis), what="the editor's panel")
        ui = next(iter(panel.uis.values()))
        ctl = panel.controller
        ctl.call(None, lambda _cs: ctl.publish())
        wait_framed(page, ui.view, what="the Node net tab")
        assert ui.detail(ui._lay).dots and "gates/outer" not in ui._handles
        far = page.evaluate("() => window.__viserMutable.camera.far")
        assert 0 < far < 1e19  # the keeper's points (1e20 away) are beyond it
        linked = page.evaluate("() => window.__linked")
        assert "points" in linked  # the counter sees the point shader's first compile
        seen = [point_colours(page, "/net/act/nodes")]
        for k in range(6):
            ctl.call(None, ctl.stepper.step, "1")

            def published(before: np.ndarray = seen[-1]) -> list[np.ndarray]:
                now = np.array(ui._handles["act/nodes"].colors, np.uint8)  # a copy
                return [] if np.array_equal(now, before) else [now]

            (sent,) = wait_until(published, what=f"step {k + 1}'s activity colours sent")
            wait_until(
                lambda sent=sent: np.array_equal(point_colours(page, "/net/act/nodes"), sent),
                what=f"step {k + 1}'s activity colours in the browser",
            )
            wait_drawn(page)
            seen.append(sent)
        assert len({c.tobytes() for c in seen if c is not None}) == 7  # every step recoloured
        # Other programs may still be compiled (the links' glTF quad loads asynchronously);
        # the point shader must not be, on any step.
        during = page.evaluate("() => window.__linked")[len(linked) :]
        assert "points" not in during, f"programs linked during the steps: {during}"
    finally:
        page.context.close()
        server.stop()
