"""Editor benchmark: open a 1,000-node / 3,000-link node space in headless Chromium, then
measure the delay from a step on the server to that step's colours being applied in the
browser while the net runs at 20 steps/s, and the stepping rate with and without a browser.

How the delay is measured: the browser subscribes to viser's scene store
(``window.__viserSceneTree``) and, whenever the batched colour attribute of the node fills
(``/net/act/nodes``, the node fills) changes, records the step the update carries and the time (and the time
of the next animation frame, i.e. when it is drawn). The step number rides in the update
itself: the benchmark sets the first node's colour to the step number (24
bits), so each arrival names its step exactly. Delay = arrival - the step's time.

The same browser also opens a near-empty viser page (one 1-instance mesh recoloured at
20 Hz, nothing else) and measures the same delays there: the **floor** any scene has in this
browser. Frames are counted as animation frames in which WebGL drew (cleared),
and on Linux the CPU time of Chromium's GPU process (SwiftShader draws there) per render.

The machine's load drifts while it runs, so the editor and the near-empty page are measured
in turn, ``--rounds=N`` times each (3 by default; the editor's page is opened anew each
round): every ratio is taken within a round, and the medians over the rounds are reported
(each round's figures too).

Run with ``python -m bench.editor_bench [--fixed-dpr] [--rounds=N]``; writes
bench/results/editor.json (editor-fixed-dpr.json with ``--fixed-dpr``).
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from bench.chromium import ARGS, CHROMIUM, chromium_cpu

RESULTS = Path(__file__).resolve().parent / "results" / "editor.json"
WATCHED = "/net/act/nodes"
# (no ports, and bodies are dots at the fitted zoom of this space: nodes are ~4 px there;
# the links are one scene node under /net/links/, whatever it is called)
SCENE_DONE = ["/net/act/nodes", "/net/links/dots"]
LINKS = "/net/links/"

_WATCH = """(key) => {
  window.__arrivals = [];
  window.__frames = 0;
  const count = () => { window.__frames++; requestAnimationFrame(count); };
  requestAnimationFrame(count);
  let last = null;
  const check = () => {
    const n = window.__viserSceneTree.getState()[key];
    const c = n && n.message && n.message.props && n.message.props.colors;
    if (!c || c === last) return;
    last = c;
    const b = new Uint8Array(c.buffer, c.byteOffset, c.byteLength);
    const rec = [b[0] + 256 * b[1] + 65536 * b[2], Date.now() / 1000, 0];
    window.__arrivals.push(rec);
    requestAnimationFrame(() => { rec[2] = Date.now() / 1000; });
  };
  window.__unwatch = window.__viserSceneTree.subscribe(check);
}"""


def _pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * (len(xs) - 1) + 0.5))]


def _stats(prefix: str, xs: list[float]) -> dict[str, float]:
    if not xs:
        return {f"{prefix}_median_ms": float("nan"), f"{prefix}_p95_ms": float("nan")}
    return {
        f"{prefix}_median_ms": 1000 * statistics.median(xs),
        f"{prefix}_p95_ms": 1000 * _pct(xs, 0.95),
        f"{prefix}_max_ms": 1000 * max(xs),
    }


# Counts frames in which WebGL drew: three.js clears at the start of each render (autoClear);
# clears in the same animation frame (same timeline time) count once.
_COUNT_RENDERS = """(() => {
  window.__renders = 0;
  let last = null;
  for (const C of [WebGLRenderingContext, WebGL2RenderingContext]) {
    const clear = C.prototype.clear;
    C.prototype.clear = function (m) {
      const t = document.timeline.currentTime;
      if (t !== last) { last = t; window.__renders++; }
      return clear.call(this, m);
    };
  }
})();"""


def _gpu_cpu_s() -> float | None:
    """CPU seconds used so far by this benchmark's Chromium GPU process (None if not found)."""
    return chromium_cpu().get("gpu-process")


def _per_render(gpu0: float | None, gpu1: float | None, renders: int) -> float:
    if gpu0 is None or gpu1 is None or renders <= 0:
        return float("nan")
    return 1000 * (gpu1 - gpu0) / renders


def floor_mesh(scene: Any, size: float = 1.0) -> Any:
    """The near-empty page's content: one 1-instance batched mesh (a triangle ``size`` wide)
    that the benchmarks recolour at 20 Hz."""
    import numpy as np

    v = size * np.array([[1, 0, 0], [-0.5, 0.87, 0], [-0.5, -0.87, 0]], np.float32)
    return scene.add_batched_meshes_simple(
        "/floor",
        v,
        np.array([[0, 1, 2]], np.uint32),
        batched_wxyzs=np.array([[1.0, 0, 0, 0]], np.float32),
        batched_positions=np.zeros((1, 3), np.float32),
        batched_colors=np.zeros((1, 3), np.uint8),
        lod="off",
        cast_shadow=False,
        receive_shadow=False,
    )


def updating_at_20_hz(page: Any, update: Any, seconds: float) -> tuple[float, float]:
    """Call ``update(k)`` for k = 1, 2, ... at 20 Hz for ``seconds`` while ``page`` renders;
    returns (GPU-process CPU ms per render, renders per second)."""
    stop = threading.Event()

    def loop() -> None:
        k, nxt = 0, time.perf_counter()
        while not stop.is_set():
            k += 1
            update(k)
            nxt += 0.05
            time.sleep(max(0.0, nxt - time.perf_counter()))

    r0, g0 = page.evaluate("() => window.__renders"), _gpu_cpu_s()
    th = threading.Thread(target=loop, daemon=True)
    t0 = time.perf_counter()
    th.start()
    time.sleep(seconds)
    stop.set()
    th.join()
    renders = page.evaluate("() => window.__renders") - r0
    g1, dt = _gpu_cpu_s(), time.perf_counter() - t0
    return _per_render(g0, g1, renders), renders / dt


def floor(browser: Any, seconds: float = 6.0, fixed_dpr: bool = False) -> dict[str, Any]:
    """The same open time and step -> colour delays for a near-empty viser page: one
    1-instance batched mesh recoloured at 20 Hz (what any scene costs in this browser)."""
    import numpy as np
    import viser

    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        h = floor_mesh(srv.scene)
        page = browser.new_page(viewport={"width": 1280, "height": 720})
        page.add_init_script(_COUNT_RENDERS)
        t0 = time.perf_counter()
        page.goto(f"http://127.0.0.1:{srv.get_port()}/" + ("?fixedDpr=1" if fixed_dpr else ""))
        page.wait_for_function(
            "() => !!window.__viserSceneTree?.getState()['/floor']", timeout=60000, polling=10
        )
        page.evaluate(
            "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"
        )
        out: dict[str, Any] = {"floor_open_s": time.perf_counter() - t0}
        time.sleep(2.0)
        page.evaluate(_WATCH.replace("props.colors", "props.batched_colors"), "/floor")
        stepped: dict[int, float] = {}

        def update(k: int) -> None:
            stepped[k] = time.time()
            h.batched_colors = np.array([[k & 255, (k >> 8) & 255, 0]], np.uint8)

        per_render, rate = updating_at_20_hz(page, update, seconds)
        out["floor_renders_per_s"] = rate
        out["floor_gpu_cpu_ms_per_render"] = per_render
        time.sleep(0.5)
        arrivals = page.evaluate("() => window.__arrivals")
        page.close()
    finally:
        srv.stop()
    applied = [a - stepped[int(k)] for k, a, _ in arrivals if int(k) in stepped]
    drawn = [d - stepped[int(k)] for k, _, d in arrivals if int(k) in stepped and d]
    out.update(_stats("floor_applied", applied))
    out.update(_stats("floor_drawn", drawn))
    return out


def _rate(ctl: Any, rate: float | None, seconds: float = 3.0) -> float:
    """Steps per second the runner reaches at ``rate`` (None: as fast as it can)."""
    n0 = ctl.net.step_count
    t = time.perf_counter()
    if rate is None:
        ctl.runner.run(None)
    else:
        ctl.call(None, ctl.stepper.run, rate)
    time.sleep(seconds)
    ctl.call(None, ctl.stepper.pause)
    return (ctl.net.step_count - n0) / (time.perf_counter() - t)


def _drive(net: Any) -> None:
    """The benchmark's load: big_net's sensors read DataSource ``drive``, a sine of the step."""
    import math

    net.set_datasources({"drive": math.sin(0.4 * net.step_count)})


def _editor_round(
    browser: Any, server: Any, panel: Any, seconds: float, fixed_dpr: bool, first: bool
) -> dict[str, Any]:
    """Open the editor in a new page, run the net at 20 steps/s for ``seconds`` and measure
    (the page is closed at the end, so the next round opens it again)."""
    ctl, net = panel.controller, panel.controller.net
    out: dict[str, Any] = {}
    page = browser.new_page(viewport={"width": 1280, "height": 720})
    page.add_init_script(_COUNT_RENDERS)
    # viser logs its adaptive resolution changes ("[Performance] Setting DPR to ...")
    dpr_log: list[tuple[float, str]] = []
    page.on(
        "console",
        lambda m: (
            "Setting DPR" in m.text
            and dpr_log.append((time.perf_counter(), m.text.split(";")[0].split()[-1]))
        ),
    )
    before = set(panel.uis)
    t0 = time.perf_counter()
    # By default the page adapts its resolution to its frame rate, as it does for users;
    # --fixed-dpr draws every frame at full resolution (the slowest case).
    page.goto(server.url + ("?fixedDpr=1" if fixed_dpr else ""))
    page.wait_for_function(
        "([ns, links]) => { const s = window.__viserSceneTree?.getState();"
        " return !!s && ns.every((n) => !!s[n])"
        " && Object.keys(s).some((k) => k.startsWith(links) && s[k].message); }",
        arg=[SCENE_DONE, LINKS],
        timeout=60000,
        polling=10,
    )
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    out["open_s"] = time.perf_counter() - t0
    time.sleep(2.0)  # shader compile, DPR settling
    ui = next(panel.uis[k] for k in panel.uis if k not in before)
    d = ui.detail(ui._lay)
    out["detail"] = {
        "node_radius_px": round(ui._lay.r / d.wpp, 2),
        "drawn_radius_px": round(d.body / d.wpp, 2),
        "dots": d.dots,
        "ports": d.ports,
        "arrowheads": d.heads,
        "node_labels": d.node_labels,
        "weight_labels": d.weight_labels,
    }
    out["scene_nodes"] = page.evaluate(
        "() => Object.keys(window.__viserSceneTree.getState()).filter(k => k.startsWith('/net/'))"
    )
    sent: list[int] = []
    show = ui.show_activity

    def recording(lay: Any, act: Any) -> None:
        # The step number rides in the update itself: the first node's
        # colour encodes it (same message, same size as without the marker).
        if len(act.node):
            node = act.node.copy()
            k = act.step
            node[0] = (k & 255, (k >> 8) & 255, (k >> 16) & 255)
            act = replace(act, node=node)
            sent.append(k)
        show(lay, act)

    ui.show_activity = recording  # type: ignore[method-assign]
    stepped: dict[int, float] = {}
    hook = lambda k: stepped.__setitem__(k, time.time())  # noqa: E731
    ctl.step_hooks.append(hook)
    page.evaluate(_WATCH, WATCHED)
    n0 = net.step_count
    r0, g0 = page.evaluate("() => window.__renders"), _gpu_cpu_s()
    t1 = time.perf_counter()
    ctl.call(None, ctl.stepper.run, 20)
    time.sleep(seconds)
    ctl.call(None, ctl.stepper.pause)
    renders = page.evaluate("() => window.__renders") - r0
    g1, dt = _gpu_cpu_s(), time.perf_counter() - t1
    ctl.step_hooks.remove(hook)
    # (seconds after the run started when the benchmark received the console message,
    # which can be later than the change; the new device-pixel ratio)
    out["dpr_changes"] = [(round(t - t1, 1), float(d)) for t, d in dpr_log]
    out["renders_per_s_while_running"] = renders / dt
    out["gpu_cpu_ms_per_render"] = _per_render(g0, g1, renders)
    out["steps_per_s_at_20_with_browser"] = (net.step_count - n0) / (time.perf_counter() - t1)
    time.sleep(1.0)  # the last updates arrive
    arrivals: list[list[float]] = page.evaluate("() => window.__arrivals")
    out["browser_fps_while_running"] = page.evaluate("() => window.__frames") / (
        time.perf_counter() - t1
    )
    out["browser_fps"] = page.evaluate(
        "() => new Promise(r => { let n = 0; const t = performance.now();"
        " const f = () => { n++; if (performance.now() - t < 2000) requestAnimationFrame(f);"
        " else r(n / ((performance.now() - t) / 1000)); }; requestAnimationFrame(f); })"
    )
    if first:
        out["steps_per_s_max_with_browser"] = _rate(ctl, None)
        page.screenshot(path=str(Path("test-artifacts") / "bench-1000.png"))
    page.close()
    applied, drawn = [], []
    for k, t_arr, t_draw in arrivals:
        t_step = stepped.get(int(k))
        if t_step is None:
            continue  # colours from before the run
        applied.append(t_arr - t_step)
        if t_draw:
            drawn.append(t_draw - t_step)
    out["steps_run"] = len(stepped)
    out["colour_updates_sent"] = len(sent)  # during the 20 steps/s run
    out["colour_updates_matched"] = len(applied)
    out.update(_stats("applied", applied))
    out.update(_stats("drawn", drawn))
    return out


def main(seconds: float = 10.0, fixed_dpr: bool = False, rounds: int = 3) -> dict[str, Any]:
    """The editor and the near-empty page measured in turn, ``rounds`` times each in the
    same browser: the machine's load drifts, so each ratio is taken within a round (editor,
    then floor, a few seconds apart) and the median over the rounds is reported."""
    from playwright.sync_api import sync_playwright

    from app.editor import EditorPanel
    from app.editor.demo import big_net
    from app.editor.session import Session
    from app.server import AppServer

    net = big_net(1000, 3000)
    panel = EditorPanel(Session(net), Path(tempfile.mkdtemp()), before_step=_drive)
    server = AppServer([panel], host="127.0.0.1", port=0)
    ctl = panel.controller
    out: dict[str, Any] = {
        "nodes": net.node_count,
        "links": net.link_count,
        "fixed_dpr": fixed_dpr,
        "rounds": rounds,
    }
    out["load_before"] = os.getloadavg()
    # without any browser: the runner alone
    out["steps_per_s_max_no_browser"] = _rate(ctl, None)
    out["steps_per_s_at_20_no_browser"] = _rate(ctl, 20)
    net.reset()  # the marker colour encodes steps in 24 bits
    per_round: list[dict[str, Any]] = []
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            for k in range(rounds):
                r = _editor_round(browser, server, panel, seconds, fixed_dpr, first=k == 0)
                r.update(floor(browser, fixed_dpr=fixed_dpr))
                r["ratios"] = ratios(r)
                r["load"] = os.getloadavg()[0]
                per_round.append(r)
            browser.close()
    finally:
        server.stop()
    # every figure: the median over the rounds; ratios: the median of the rounds' ratios
    for key, v in per_round[0].items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            out[key] = statistics.median(float(r[key]) for r in per_round if key in r)
        elif key not in ("ratios", "load"):
            out[key] = v  # the first round's (detail, scene nodes, DPR changes)
    out["ratios"] = {
        key: round(statistics.median(r["ratios"][key] for r in per_round), 2)
        for key in per_round[0]["ratios"]
    }
    out["per_round"] = [
        {
            "load": round(r["load"], 2),
            "open_s": round(r["open_s"], 2),
            "floor_open_s": round(r["floor_open_s"], 2),
            "gpu_cpu_ms_per_render": round(r["gpu_cpu_ms_per_render"], 1),
            "floor_gpu_cpu_ms_per_render": round(r["floor_gpu_cpu_ms_per_render"], 1),
            "drawn_median_ms": round(r["drawn_median_ms"], 1),
            "floor_drawn_median_ms": round(r["floor_drawn_median_ms"], 1),
            "ratios": r["ratios"],
        }
        for r in per_round
    ]
    out["load_after"] = os.getloadavg()
    return out


def ratios(r: dict[str, Any]) -> dict[str, float]:
    """Each figure over the near-empty page's, measured in the same run (issue 18's targets:
    GPU-process CPU per frame ≤ 2×, opening ≤ 1.5×)."""

    def q(a: str, b: str) -> float:
        return round(float(r[a]) / float(r[b]), 2) if r.get(b) else float("nan")

    return {
        "gpu_cpu_per_render": q("gpu_cpu_ms_per_render", "floor_gpu_cpu_ms_per_render"),
        "drawn_median": q("drawn_median_ms", "floor_drawn_median_ms"),
        "drawn_p95": q("drawn_p95_ms", "floor_drawn_p95_ms"),
        "open": q("open_s", "floor_open_s"),
    }


def _report(r: dict[str, Any]) -> None:
    x = r.get("ratios") or ratios(r)
    rows = [
        (
            "× near-empty page: GPU CPU/frame; drawn median; open",
            f"{x['gpu_cpu_per_render']:.2f}× ; {x['drawn_median']:.2f}× ; {x['open']:.2f}×",
            "targets 2× ; - ; 1.5×",
        ),
        ("node space", f"{r['nodes']} nodes / {r['links']} links", ""),
        (
            "load average before / after",
            f"{r['load_before'][0]:.2f} / {r['load_after'][0]:.2f}",
            "",
        ),
        ("open (page load to scene drawn)", f"{r['open_s']:.2f} s", "target 2 s"),
        (
            "step -> colours applied, median / p95",
            f"{r['applied_median_ms']:.0f} / {r['applied_p95_ms']:.0f} ms",
            "target 100 ms",
        ),
        (
            "step -> colours drawn, median / p95",
            f"{r['drawn_median_ms']:.0f} / {r['drawn_p95_ms']:.0f} ms",
            "(next frame after applying)",
        ),
        (
            "colour updates matched / sent",
            f"{r['colour_updates_matched']} / {r['colour_updates_sent']}",
            "at 20 steps/s (the browser shows the newest per frame)",
        ),
        (
            "floor (near-empty page): open; drawn median / p95",
            f"{r['floor_open_s']:.2f} s; "
            f"{r['floor_drawn_median_ms']:.0f} / {r['floor_drawn_p95_ms']:.0f} ms",
            "one recoloured mesh, nothing else",
        ),
        (
            "renders/s while running; GPU-process CPU per render",
            f"{r['renders_per_s_while_running']:.1f}; {r['gpu_cpu_ms_per_render']:.0f} ms",
            f"floor {r['floor_renders_per_s']:.1f}; {r['floor_gpu_cpu_ms_per_render']:.0f} ms",
        ),
        (
            "browser frames/s while running / idle",
            f"{r['browser_fps_while_running']:.1f} / {r['browser_fps']:.1f}",
            "software GL",
        ),
        (
            "steps/s at 20 target, with / without browser",
            f"{r['steps_per_s_at_20_with_browser']:.1f} / {r['steps_per_s_at_20_no_browser']:.1f}",
            "",
        ),
        (
            "steps/s flat out, with / without browser",
            f"{r['steps_per_s_max_with_browser']:.0f} / {r['steps_per_s_max_no_browser']:.0f}",
            "",
        ),
    ]
    for k, pr in enumerate(r.get("per_round", [])):
        x = pr["ratios"]
        rows.append(
            (
                f"round {k + 1} (load {pr['load']:.1f}): GPU/frame; drawn; open",
                f"{x['gpu_cpu_per_render']:.2f}× ; {x['drawn_median']:.2f}× ; {x['open']:.2f}×",
                f"{pr['gpu_cpu_ms_per_render']:.0f}/{pr['floor_gpu_cpu_ms_per_render']:.0f} ms; "
                f"{pr['drawn_median_ms']:.0f}/{pr['floor_drawn_median_ms']:.0f} ms; "
                f"{pr['open_s']:.2f}/{pr['floor_open_s']:.2f} s",
            )
        )
    w = max(len(a) for a, _, _ in rows)
    for a, b, c in rows:
        print(f"{a:<{w}}  {b:>22}  {c}")


if __name__ == "__main__":
    if not os.path.exists(CHROMIUM):
        raise SystemExit(f"{CHROMIUM} is needed for this benchmark (apt-get install chromium)")
    fixed = "--fixed-dpr" in sys.argv
    n = next((int(a.split("=")[1]) for a in sys.argv if a.startswith("--rounds=")), 3)
    res = main(fixed_dpr=fixed, rounds=n)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    out = RESULTS.with_name("editor-fixed-dpr.json") if fixed else RESULTS
    out.write_text(json.dumps(res, indent=2))
    _report(res)
