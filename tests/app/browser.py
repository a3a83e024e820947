"""Driving the app in headless Chromium without racing it.

Nothing here sleeps for a fixed time. A test waits for what it needs, as the browser reports
it: scene nodes in viser's scene tree, the camera where the tab asked for it, frames drawn
after that. Clicks on the canvas are placed with the browser's own camera (the one that will
turn the click into a ray), so they land where the test means once the camera is framed.
The browser-side state is read through the hooks viser 1.1.1 exposes for end-to-end tests
(``window.__viserSceneTree``, ``window.__viserMutable``, ``window.__viserTestpoints``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tests.waiting import limit, wait_until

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

# Two frames rendered from now on (the canvas renders on demand: ask for them).
DRAWN = """() => new Promise((resolve) => {
  const m = window.__viserMutable, t = window.__viserTestpoints;
  if (!m || !t) { resolve(false); return; }
  const info = t.rendererInfo, f0 = info.render.frame;
  const tick = () => {
    if (info.render.frame >= f0 + 2 && m.messageQueue.length === 0) { resolve(true); return; }
    m.requestRender();
    requestAnimationFrame(tick);
  };
  m.requestRender();
  requestAnimationFrame(tick);
})"""

# The browser's camera in scene coordinates: [position, look-at], or null before it exists.
CAMERA = """() => {
  const m = window.__viserMutable;
  const root = m && m.nodeRefFromName[""], cam = m && m.camera, cc = m && m.cameraControl;
  if (!root || !cam || !cc) return null;
  root.updateWorldMatrix(true, false);
  const V = root.position.constructor, inv = root.matrixWorld.clone().invert();
  return [cam.position.clone().applyMatrix4(inv).toArray(),
          cc.getTarget(new V()).applyMatrix4(inv).toArray()];
}"""

# Page pixel of a scene point through the browser's camera (null before the scene exists).
SCREEN_POINT = """([x, y, z]) => {
  const m = window.__viserMutable;
  const root = m && m.nodeRefFromName[""], cam = m && m.camera;
  if (!root || !cam || !m.canvas) return null;
  root.updateWorldMatrix(true, false);
  cam.updateMatrixWorld();
  const V = root.position.constructor;
  const p = new V(x, y, z).applyMatrix4(root.matrixWorld).project(cam);
  const r = m.canvas.getBoundingClientRect();
  return [r.left + (p.x + 1) / 2 * r.width, r.top + (1 - p.y) / 2 * r.height];
}"""

# What a pointer at each page pixel would reach instead of the 3D canvas, or null when every
# one reaches it. Every notification is closed first, as a user closes those over the spot
# they mean to click: they stack at the top left, over the canvas, and slide up as one closes,
# so a click in the gap between two can land on one.
COVERING = """(points) => {
  for (const b of document.querySelectorAll('.mantine-Notification-root button')) b.click();
  if (document.querySelector('.mantine-Notification-root')) return 'a notification (closing)';
  const canvas = window.__viserMutable && window.__viserMutable.canvas;
  for (const [x, y] of points) {
    const el = document.elementFromPoint(x, y);
    if (canvas && el === canvas) continue;
    const tag = el && el.tagName.toLowerCase(), cls = el && el.getAttribute("class");
    const what = el ? `<${tag} class="${cls}">` : "nothing";
    return `${what} at (${Math.round(x)}, ${Math.round(y)})`;
  }
  return null;
}"""

HAS_NODES = """(names) => {
  const s = window.__viserSceneTree && window.__viserSceneTree.getState();
  return !!s && names.every((n) => !!s[n]);
}"""

# uint8 colours a point cloud shows now, as a flat list (null if it does not exist).
POINT_COLOURS = """(name) => {
  const s = window.__viserSceneTree && window.__viserSceneTree.getState()[name];
  return s ? Array.from(s.message.props.colors) : null;
}"""

# A float32 property of a scene node (e.g. batched positions) as a flat list, or null.
FLOATS = """([name, prop]) => {
  const s = window.__viserSceneTree && window.__viserSceneTree.getState()[name];
  const v = s && s.message.props[prop];
  return v ? Array.from(v) : null;
}"""


def open_page(
    browser: Any, url: str, width: int = 1280, height: int = 720, init: str | None = None
) -> Any:
    """A new page on the app, connected, with the software-GL notice dismissed (``init``:
    a script run before the page's own, e.g. to count WebGL calls)."""
    ctx = browser.new_context(viewport={"width": width, "height": height}, accept_downloads=True)
    page = ctx.new_page()
    page.set_default_timeout(limit() * 1000)
    # The software-GL notice can appear late (after the FPS check) and then covers the canvas
    # where tests click; close it whenever it shows up, not just once.
    page.add_init_script(DISMISS_SOFTWARE_GL_NOTICE)
    if init is not None:
        page.add_init_script(init)
    page.goto(url + "?fixedDpr=1&hideViserLogo")
    page.wait_for_function("() => !document.body.innerText.includes('Connecting...')")
    page.wait_for_function("() => !!window.__viserMutable && !!window.__viserTestpoints")
    return page


def wait_drawn(page: Any) -> None:
    """Until the browser has applied every message it got and drawn two frames since."""
    assert page.evaluate(DRAWN), "the page exposes no viser test hooks"


def wait_scene(page: Any, *names: str) -> None:
    """Until the scene tree holds every node in ``names``, then until it is drawn."""
    page.wait_for_function(HAS_NODES, arg=list(names), polling=50)
    wait_drawn(page)


def browser_camera(page: Any) -> tuple[np.ndarray, np.ndarray] | None:
    cam = page.evaluate(CAMERA)
    return None if cam is None else (np.asarray(cam[0]), np.asarray(cam[1]))


def wait_framed(page: Any, view: Any, after: int = 0, what: str = "the tab") -> None:
    """Until the tab's camera was sent more than ``after`` times and the browser's camera is
    the pose sent last, then until a frame is drawn with it."""

    def framed() -> bool:
        want = view.requested
        if view.frames <= after or want is None:
            return False
        cam = browser_camera(page)
        if cam is None:
            return False
        tol = 1e-3 * max(1.0, float(np.linalg.norm(want.position)))
        return bool(
            np.allclose(cam[0], want.position, atol=tol)
            and np.allclose(cam[1], want.look_at, atol=tol)
        )

    wait_until(
        framed,
        what=f"{what}'s camera in the browser",
        detail=lambda: (
            f"the browser's camera is {browser_camera(page)}, the pose sent last "
            f"{view.requested} ({view.frames} sent)"
        ),
    )
    wait_drawn(page)


def screen_point(page: Any, xyz: tuple[float, float, float]) -> tuple[float, float]:
    """Where scene point ``xyz`` is on the page, through the browser's current camera."""
    p = page.evaluate(SCREEN_POINT, [float(v) for v in xyz])
    assert p is not None, "no scene in the page yet"
    return float(p[0]), float(p[1])


def on_canvas(page: Any, *pixels: tuple[float, float]) -> None:
    """Until a pointer at each page pixel reaches the 3D canvas: notifications are closed
    (see ``COVERING``), and anything else over a pixel (a floating panel, an open dropdown)
    fails the wait by name. Call it right before pressing the mouse on the canvas."""
    points = [[float(x), float(y)] for x, y in pixels]
    last: list[Any] = [None]

    def clear() -> bool:
        last[0] = page.evaluate(COVERING, points)
        return last[0] is None

    wait_until(clear, what="the canvas under the pointer", detail=lambda: f"covered by {last[0]}")


def click_canvas(page: Any, xy: tuple[float, float], **kw: Any) -> None:
    """Click page pixel ``xy`` once it reaches the 3D canvas (``on_canvas``)."""
    on_canvas(page, xy)
    page.mouse.click(*xy, **kw)


def drag_canvas(page: Any, a: tuple[float, float], b: tuple[float, float], steps: int) -> None:
    """Press at page pixel ``a``, move to ``b`` in ``steps`` and release, once both reach the
    3D canvas (``on_canvas``)."""
    on_canvas(page, a, b)
    page.mouse.move(*a)
    page.mouse.down()
    page.mouse.move(*b, steps=steps)
    page.mouse.up()


def point_colours(page: Any, name: str) -> np.ndarray | None:
    """The (n, 3) uint8 colours point cloud ``name`` has in the browser's scene."""
    flat = page.evaluate(POINT_COLOURS, name)
    return None if flat is None else np.asarray(flat, np.uint8).reshape(-1, 3)


def scene_floats(page: Any, name: str, prop: str) -> np.ndarray | None:
    """A float32 array property of scene node ``name`` as the browser has it (flat)."""
    flat = page.evaluate(FLOATS, [name, prop])
    return None if flat is None else np.asarray(flat, np.float32)


def panel_tab(page: Any, name: str) -> None:
    """Open the editor panel's tab ``name`` (Run, Edit, Monitors, Files, Legend), as a user
    does before using a control in it."""
    page.get_by_role("tab", name=name, exact=True).filter(visible=True).first.click()


def back_to_run_tab(page: Any) -> None:
    """After a test: the editor's Run tab again (where the panel opens), if it is in view."""
    tab = page.get_by_role("tab", name="Run", exact=True).filter(visible=True)
    if tab.count():
        tab.first.click()
