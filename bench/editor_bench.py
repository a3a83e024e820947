"""Editor benchmark: open a 1,000-node / 3,000-link node space in Chromium, then measure the
delay from a step to its colours arriving in the browser while the net runs at 20 steps/s.

Run with ``python -m bench.editor_bench``; writes bench/results/editor.json.
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results" / "editor.json"
CHROMIUM = "/usr/bin/chromium"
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

# Records when each step's update arrives: the step counter is sent right after that step's
# colours (same controller pass, same websocket flush window), so its arrival marks theirs.
_WATCH = """() => {
  window.__arrivals = [];
  const seen = new Set();
  const check = () => {
    const m = document.body.innerText.match(/step (\\d+) · running/);
    if (m && !seen.has(m[1])) { seen.add(m[1]); window.__arrivals.push([+m[1], Date.now() / 1000]); }
  };
  new MutationObserver(check).observe(document.body, {subtree: true, childList: true, characterData: true});
}"""


def _pct(xs: list[float], q: float) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * (len(xs) - 1) + 0.5))]


def main(seconds: float = 8.0) -> dict[str, Any]:
    from playwright.sync_api import sync_playwright

    from app.editor import EditorPanel
    from app.editor.demo import big_net, pulse_driver
    from app.editor.session import Session
    from app.server import AppServer

    net = big_net(1000, 3000)
    panel = EditorPanel(Session(net), Path(tempfile.mkdtemp()), before_step=pulse_driver())
    server = AppServer([panel], host="127.0.0.1", port=0)
    ctl = panel.controller
    out: dict[str, Any] = {"nodes": net.node_count, "links": net.link_count}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 720})
            t0 = time.perf_counter()
            page.goto(server.url + "?fixedDpr=1")
            page.wait_for_function(
                "(n) => { const s = window.__viserSceneTree?.getState();"
                " return !!(s && s[n[0]] && s[n[1]] && s[n[2]]); }",
                arg=["/net/fill/disc", "/net/links/2", "/net/gates/inner"],
                timeout=60000,
                polling=20,
            )
            page.evaluate(
                "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"
            )
            out["open_s"] = time.perf_counter() - t0
            time.sleep(2.0)  # shaders, glyph atlas
            steps: list[tuple[int, float]] = []
            ctl.step_hooks.append(lambda k: steps.append((k, time.time())))
            page.evaluate(_WATCH)
            ctl.call(None, "run", 20)
            time.sleep(seconds)
            ctl.call(None, "pause")
            arrivals: list[list[float]] = page.evaluate("() => window.__arrivals")
            fps = page.evaluate(
                "() => new Promise(r => { let n = 0; const t = performance.now();"
                " const f = () => { n++; if (performance.now() - t < 2000) requestAnimationFrame(f);"
                " else r(n / ((performance.now() - t) / 1000)); }; requestAnimationFrame(f); })"
            )
            browser.close()
        times = [t for _, t in steps]
        at = dict(steps)
        delays = [a - at[int(k)] for k, a in arrivals if int(k) in at]
        out["steps"] = len(steps)
        out["steps_per_s"] = (len(steps) - 1) / (times[-1] - times[0]) if len(times) > 1 else 0.0
        out["updates_received"] = len(delays)
        out["delay_median_ms"] = 1000 * statistics.median(delays) if delays else float("nan")
        out["delay_p95_ms"] = 1000 * _pct(delays, 0.95) if delays else float("nan")
        out["delay_max_ms"] = 1000 * max(delays) if delays else float("nan")
        out["browser_fps"] = fps
        # Without a browser the same loop: stepping must not depend on drawing.
        out["steps_per_s_at_100_target"] = _rate_without_browser(ctl, 100)
    finally:
        server.stop()
    return out


def _rate_without_browser(ctl: Any, rate: float) -> float:
    n0 = ctl.session.net.step_count
    ctl.call(None, "run", rate)
    t = time.perf_counter()
    time.sleep(2.0)
    ctl.call(None, "pause")
    return (ctl.session.net.step_count - n0) / (time.perf_counter() - t)


def _report(r: dict[str, Any]) -> None:
    rows = [
        ("node space", f"{r['nodes']} nodes / {r['links']} links", ""),
        ("open (page load to scene complete)", f"{r['open_s']:.2f} s", "target 2 s"),
        ("step -> colours in browser, median", f"{r['delay_median_ms']:.1f} ms", "target 100 ms"),
        ("step -> colours in browser, p95", f"{r['delay_p95_ms']:.1f} ms", ""),
        ("step -> colours in browser, max", f"{r['delay_max_ms']:.1f} ms", ""),
        ("stepping rate at 20 steps/s target", f"{r['steps_per_s']:.1f} steps/s", ""),
        ("colour updates received", str(r["updates_received"]), f"of {r['steps']} steps"),
        ("browser frame rate (software GL)", f"{r['browser_fps']:.1f} fps", ""),
        (
            "stepping rate at 100 steps/s target",
            f"{r['steps_per_s_at_100_target']:.1f} steps/s",
            "",
        ),
    ]
    w = max(len(a) for a, _, _ in rows)
    for a, b, c in rows:
        print(f"{a:<{w}}  {b:>22}  {c}")


if __name__ == "__main__":
    if not os.path.exists(CHROMIUM):
        raise SystemExit(f"{CHROMIUM} is needed for this benchmark (apt-get install chromium)")
    res = main()
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(res, indent=2))
    _report(res)
