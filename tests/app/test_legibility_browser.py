"""Every shipped net opens readable in a real browser at 1366×768 (issue 18).

Label boxes are measured in the browser, independently of the editor's own estimate: each
label's anchor point is projected through the browser's camera, its text measured with the
browser's canvas in the font stack viser's labels use at viser's screen size (a 12 px em
times ``font_screen_scale``), padded as viser pads a label's background. No two boxes may
overlap. The panel is checked at the same size: Run, the Edit tab (Create) and the Inspector
are in view without scrolling, and after linking two nodes the Inspector shows the new link.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.editor.canvas import _safe
from app.editor.panel import DEFAULT_NETS_DIR
from app.editor.session import open_session
from tests.app.browser import open_page, wait_drawn
from tests.app.conftest import start_editor
from tests.app.worldview_helpers import button
from tests.waiting import wait_until

NETS = sorted(p.stem for p in DEFAULT_NETS_DIR.glob("*.json"))
W, H = 1366, 768

# Boxes (left, top, right, bottom) in page pixels of the labels ``[name, x, y, z]`` as the
# browser has them: text, anchor and scale from its scene tree, the anchor point projected
# through its camera (viser keeps label positions in its label renderer, not in the tree).
LABEL_BOXES = """(labels) => {
  const m = window.__viserMutable, tree = window.__viserSceneTree.getState();
  const root = m.nodeRefFromName[""], cam = m.camera, rect = m.canvas.getBoundingClientRect();
  root.updateWorldMatrix(true, false);
  cam.updateMatrixWorld();
  const V = root.position.constructor;
  const font = '-apple-system, BlinkMacSystemFont, "Segoe UI", "Roboto", "Helvetica Neue", Arial, sans-serif';
  const ctx = document.createElement("canvas").getContext("2d");
  const out = [];
  for (const [name, x, y, z] of labels) {
    const node = tree[name];
    if (!node || !node.message || node.message.type !== "LabelMessage") continue;
    const p = node.message.props, px = 12 * p.font_screen_scale;
    ctx.font = `${px}px ${font}`;
    const lines = p.text.split("\\n");
    const mt = ctx.measureText("Hg");
    const lineH = mt.fontBoundingBoxAscent + mt.fontBoundingBoxDescent;
    const w = Math.max(...lines.map((s) => ctx.measureText(s).width));
    const pad = 0.2 * lineH, bw = w + pad, bh = lines.length * lineH + pad;
    const v = new V(x, y, z).applyMatrix4(root.matrixWorld).project(cam);
    const sx = rect.left + (v.x + 1) / 2 * rect.width, sy = rect.top + (1 - v.y) / 2 * rect.height;
    const [ay, ax] = p.anchor.includes("-") ? p.anchor.split("-") : [p.anchor, p.anchor];
    const left = sx - (ax === "left" ? 0 : ax === "right" ? bw : bw / 2);
    const top = sy - (ay === "top" ? 0 : ay === "bottom" ? bh : bh / 2);
    out.push([name, p.text, left, top, left + bw, top + bh]);
  }
  return out;
}"""


def _label_boxes(page: Any, ui: Any) -> list[list[Any]]:
    sent = [
        [f"/net/labels/{_safe(k)}", *map(float, p)] for k, (_text, p) in ui._label_state.items()
    ]
    return page.evaluate(LABEL_BOXES, sent)


@pytest.fixture(scope="module")
def editor(browser: Any) -> Any:
    server, panel = start_editor(
        open_session(DEFAULT_NETS_DIR / f"{NETS[0]}.json").net, DEFAULT_NETS_DIR
    )
    page = open_page(browser, server.url, W, H)
    wait_until(lambda: bool(panel.uis), what="the editor's panel")
    yield page, panel
    page.context.close()
    server.stop()


def _open(page: Any, panel: Any, name: str) -> Any:
    ctl = panel.controller
    ctl.call(None, ctl.files.open, name)
    ui = next(iter(panel.uis.values()))
    net = ctl.net

    def settled() -> bool:
        ctl.flush()
        wait_drawn(page)
        lay = next(iter(ctl.clients.values())).layout
        if lay is None or lay.version != net.version:
            return False
        want = {f"/net/labels/{_safe(k)}": ui._label_state[k][0] for k in ui._labels}
        got = {b[0]: b[1] for b in _label_boxes(page, ui)}
        return ui._lay is lay and bool(want) and want == got

    wait_until(settled, what=f"{name}'s labels in the browser")
    return ui


def _overlaps(boxes: list[list[Any]]) -> list[tuple[str, str]]:
    out = []
    for i, a in enumerate(boxes):
        for b in boxes[i + 1 :]:
            if a[2] < b[4] - 0.5 and b[2] < a[4] - 0.5 and a[3] < b[5] - 0.5 and b[3] < a[5] - 0.5:
                out.append((a[1], b[1]))
    return out


@pytest.mark.parametrize("name", NETS)
def test_no_two_labels_overlap_on_a_shipped_net(editor: Any, name: str, artifacts: Path) -> None:
    page, panel = editor
    ui = _open(page, panel, name)
    boxes = _label_boxes(page, ui)
    page.screenshot(path=str(artifacts / f"legible-{name}.png"))
    assert boxes, f"{name}: no labels drawn"
    assert not _overlaps(boxes), f"{name}: overlapping labels {_overlaps(boxes)[:5]}"
    lay = ui._lay
    # every child node space is named with what it holds
    for k, u in enumerate(lay.ns_uids):
        text = ui._label_state[f"ns:{u}"][0]
        assert text.startswith(lay.ns_names[k])
    # a node space with few enough nodes has most of them named at the fitted zoom
    if 0 < len(lay.uids) <= 30:
        named = sum(f"n:{u}" in ui._labels for u in lay.uids)
        assert named >= 0.6 * len(lay.uids), f"{name}: only {named} of {len(lay.uids)} named"


def _in_view(page: Any, locator: Any) -> bool:
    box = locator.bounding_box()
    return box is not None and box["y"] >= 0 and box["y"] + box["height"] <= H


def test_run_create_and_the_inspector_fit_a_1366x768_screen(editor: Any) -> None:
    page, panel = editor
    _open(page, panel, "braitenberg")
    assert _in_view(page, button(page, "Step"))
    assert _in_view(page, page.get_by_text("Inspector", exact=True).first)
    page.get_by_role("tab", name="Edit").click()
    create = page.get_by_text("Create", exact=True).first
    create.wait_for()
    assert _in_view(page, create)
    assert _in_view(page, button(page, "Layout"))
    assert _in_view(page, page.get_by_text("Inspector", exact=True).first)
    page.get_by_role("tab", name="Run").click()
    # link two nodes through the controller, as clicks on a gate port and a node do
    ctl = panel.controller
    cs = next(iter(ctl.clients.values()))
    net = ctl.net
    a, b = net.find_nodes("light left")[0], net.find_nodes("wheel left")[0]  # not yet linked
    assert net.find_link(a, "gen", b, "gen") is None
    ctl.call(cs.id, ctl.edits.select, [a])
    cs.link_source = (a, "gen")
    ctl.call(cs.id, ctl.edits.click, *net.node(b).position)
    lid = net.find_link(a, "gen", b, "gen")
    assert lid is not None and cs.link == lid
    title = f"Link {a}.gen → {b}.gen"
    wait_until(lambda: page.get_by_text(title).count() > 0, what="the inspector on the new link")
    assert _in_view(page, page.get_by_text(title).first)
    np.testing.assert_equal(cs.selection, [])
