"""World-view benchmark: 100 agents with nets among 1,000 objects, shown in a real browser.

Run with `python -m bench.worldview_bench`. 90 reflex foragers and 10 motivated agents
(core.agents, default net) on a 128 x 128 map. It waits (up to WAIT_QUIET s) for the 1-minute
load average to fall below QUIET_LOAD, because other processes on a 2-core machine take the
CPU from both the simulation and the software-rendering browser, and records the load.

1. Without a browser: the cost of one tick by phase (every agent senses, thinks, acts; the
   world steps once) and of building one frame; then the app server
   running the world with no browser connected.
2. With headless Chromium on the app's server (free loopback port): after what a user does
   once (close viser's software-WebGL notice, *Look at world*), the world runs at 20 ticks/s
   with frames at up to 20/s; the page records when each frame (the world clock label)
   arrives, and Chromium's CPU time per process type is read from /proc. Reports achieved ticks/s, late ticks, frames deferred so a tick could run,
   frames the browser applied per second, its animation frames per second, frame delay
   (server send to browser receipt, same machine clock) and whether the simulation or the view
   fell behind.

Writes bench/results/worldview.json; main() returns the same dict. Skips (returns a note)
when /usr/bin/chromium is missing.
"""

from __future__ import annotations

import json
import os
import platform
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.chromium import ARGS, CHROMIUM, chromium_cpu
from bench.editor_bench import _COUNT_RENDERS, floor

RESULTS = Path(__file__).parent / "results" / "worldview.json"
AGENTS, MOTIVATED, OBJECTS, RATE, SECONDS = 100, 10, 1000, 20.0, 12.0
QUIET_LOAD, WAIT_QUIET = 1.5, 120.0

# Polls the scene tree every animation frame and records (tick, Date.now()) for each new
# world-clock text: the moment the browser has that frame's state.
RECORDER = """() => {
  window.__frames = []; window.__raf = 0; let last = null;
  const loop = () => {
    window.__raf++;
    const n = window.__viserSceneTree?.getState()['/world/clock'];
    const t = n?.props?.text ?? n?.message?.props?.text;
    if (t && t !== last) { last = t; window.__frames.push([parseInt(t.slice(5)), Date.now()]); }
    requestAnimationFrame(loop);
  };
  requestAnimationFrame(loop);
}"""


def build_session() -> Any:
    from app.worldview.model import WorldSession
    from app.worldview.nets import NetCatalogue
    from bench.world_bench import build

    world = build(0, OBJECTS, seed=3)
    session = WorldSession(world, NetCatalogue(None))
    for i in range(AGENTS):
        x, y = world.random_free_position()
        if i < MOTIVATED:
            net = "motivated:default"
        else:
            net = "forager:mushroom" if i % 2 == 0 else "forager:nut"
        session.add_agent(x, y, net)
    return session


def wait_quiet() -> dict[str, Any]:
    """Wait until the 1-minute load average is below QUIET_LOAD (at most WAIT_QUIET s)."""
    t0 = time.monotonic()
    while os.getloadavg()[0] >= QUIET_LOAD and time.monotonic() - t0 < WAIT_QUIET:
        time.sleep(5)
    load = os.getloadavg()
    return {
        "load_average_at_start": [round(x, 2) for x in load],
        "waited_s_for_quiet": round(time.monotonic() - t0, 1),
        "quiet": bool(load[0] < QUIET_LOAD),
    }


def tick_profile(session: Any, ticks: int = 60) -> dict[str, Any]:
    """Milliseconds per tick by phase, in the order WorldSession.tick runs them."""
    from app.worldview.view import agent_frame, object_groups

    phases = ("sense", "think", "act", "world_step")
    cost: dict[str, list[float]] = {k: [] for k in phases}
    total: list[float] = []
    frame: list[float] = []
    w = session.world
    for _ in range(ticks):
        agents = session.sim.controllers()  # plain nets and motivated agents alike
        t = [time.perf_counter()]
        for a in agents:
            a.sense()
        t.append(time.perf_counter())
        for a in agents:
            a.think(1)
        t.append(time.perf_counter())
        for a in agents:
            a.act()
        t.append(time.perf_counter())
        w.step()
        t.append(time.perf_counter())
        for k, name in enumerate(phases):
            cost[name].append((t[k + 1] - t[k]) * 1000)
        total.append((t[-1] - t[0]) * 1000)
        f0 = time.perf_counter()
        agent_frame(w, session.motivation_bars(w.agents.ids))
        object_groups(w)
        frame.append((time.perf_counter() - f0) * 1000)
    out: dict[str, Any] = {k: round(float(np.median(v)), 2) for k, v in cost.items()}
    out["tick_total"] = _stats(total, 2)
    out["frame_build"] = _stats(frame, 2)
    return out


def _stats(values: Any, digits: int = 1) -> dict[str, float]:
    if not len(values):
        return {"median": float("nan"), "p95": float("nan"), "max": float("nan")}
    a = np.asarray(values, float)
    return {
        "median": round(float(np.median(a)), digits),
        "p95": round(float(np.percentile(a, 95)), digits),
        "max": round(float(a.max()), digits),
    }


def run_server_only(seconds: float = 6.0) -> dict[str, Any]:
    """The app server with the world tab running at RATE, no browser connected: what the
    controller thread achieves next to viser's threads (same process, shared GIL)."""
    from app.server import AppServer
    from app.worldview import WorldViewPanel

    session = build_session()
    panel = WorldViewPanel(session, Path(tempfile.gettempdir()) / "worldview-bench-worlds")
    server = AppServer([panel], host="127.0.0.1", port=0)
    ctl = panel.controller
    ctl.rate, ctl.max_fps = RATE, RATE
    try:
        tick0, t0 = session.world.tick, time.perf_counter()
        ctl.call(None, ctl.run)
        time.sleep(seconds)
        ctl.call(None, ctl.pause)
        wall = time.perf_counter() - t0
    finally:
        server.stop()
    return {
        "achieved_ticks_per_s": round((session.world.tick - tick0) / wall, 2),
        "late_ticks": ctl.late_ticks,
        "tick_ms": _stats(np.asarray(ctl.tick_cost) * 1000, 2),
        "frame_publish_ms": _stats(np.asarray(ctl.frame_cost) * 1000, 2),
    }


def _user_setup(page: Any, panel: Any) -> None:
    """What a user does once after opening the page: close viser's "Software WebGL rendering
    detected" notice (it sits over the canvas and is re-composited with every frame) and
    press *Look at world*, so the whole map is in view whatever the connection order."""
    note = page.locator(".mantine-Notification-root", has_text="Software WebGL rendering detected")
    try:
        note.wait_for(timeout=5000)
        note.locator("button").click()
    except Exception:  # noqa: BLE001 - no notice (hardware WebGL): nothing to close
        pass
    for cid in list(panel.uis):
        panel.controller.call(cid, panel.controller.look_world)


def run_browser(nice: int = 0) -> dict[str, Any]:
    """One browser run: the world at RATE ticks/s for SECONDS with Chromium watching.

    ``nice`` > 0 starts Chromium through ``nice -n`` so it gets only the CPU the simulation
    leaves: on this 2-core machine the browser's software WebGL otherwise takes CPU from
    the simulation, which a browser on the user's own machine would not.
    """
    from playwright.sync_api import sync_playwright

    from app.server import AppServer
    from app.worldview import WorldViewPanel

    exe = CHROMIUM
    tmp = None
    if nice:
        tmp = tempfile.NamedTemporaryFile("w", suffix=".sh", delete=False)
        tmp.write(f'#!/bin/sh\nexec nice -n {int(nice)} {CHROMIUM} "$@"\n')
        tmp.close()
        os.chmod(tmp.name, 0o755)
        exe = tmp.name
    session = build_session()
    panel = WorldViewPanel(session, Path(tempfile.gettempdir()) / "worldview-bench-worlds")
    server = AppServer([panel], host="127.0.0.1", port=0)
    ctl = panel.controller
    ctl.rate, ctl.max_fps = RATE, RATE
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=exe, headless=True, args=ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 720})
            page.add_init_script(_COUNT_RENDERS)  # WebGL renders, as the floor counts them
            t_open = time.perf_counter()
            page.goto(server.url + "?fixedDpr=1&hideViserLogo")
            # opened: the terrain, the objects and the agents are in the page and drawn
            page.wait_for_function(
                "() => { const s = window.__viserSceneTree?.getState(); return !!(s &&"
                " s['/world/agents'] && s['/world/terrain'] && Object.keys(s).some("
                "k => k.startsWith('/world/object'))); }",
                timeout=60000,
                polling=10,
            )
            page.evaluate(
                "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"
            )
            open_s = time.perf_counter() - t_open
            _user_setup(page, panel)
            time.sleep(2.0)  # shader compile, first frames
            page.evaluate(RECORDER)
            ctl.frame_log.clear()
            ctl.late_ticks = ctl.frames_deferred = 0
            ctl.tick_cost.clear()
            ctl.frame_cost.clear()
            load0 = [round(x, 2) for x in os.getloadavg()]
            tick0, t0, cpu0 = session.world.tick, time.perf_counter(), time.process_time()
            chrome0 = chromium_cpu()
            renders0 = page.evaluate("() => window.__renders")
            ctl.call(None, ctl.run)
            time.sleep(SECONDS)
            ctl.call(None, ctl.pause)
            wall = time.perf_counter() - t0
            cpu = time.process_time() - cpu0
            chrome = {k: v - chrome0.get(k, 0.0) for k, v in chromium_cpu().items()}
            renders = page.evaluate("() => window.__renders") - renders0
            ticks = session.world.tick - tick0
            time.sleep(0.5)  # let the last frames arrive
            frames = page.evaluate("window.__frames")
            raf = page.evaluate("window.__raf")
            page.close()
            # the near-empty viser page in the same browser, same run (editor_bench.floor)
            floor_out = floor(browser, fixed_dpr=True)
            browser.close()
    finally:
        server.stop()
        if tmp is not None:
            os.unlink(tmp.name)
    sent = {tick: ts for tick, ts in ctl.frame_log}
    got = [(tk, ms / 1000.0) for tk, ms in frames if tk in sent and tk > tick0]
    delays = [(ts - sent[tk]) * 1000 for tk, ts in got]
    span = got[-1][1] - got[0][1] if len(got) > 1 else float("nan")
    fps = (len(got) - 1) / span if len(got) > 1 else 0.0
    third = max(1, len(delays) // 3)
    early, late = _stats(delays[:third]), _stats(delays[-third:])
    tick_rate = ticks / wall
    gpu_ms = 1000 * chrome.get("gpu-process", 0.0) / max(len(got), 1)
    per_render = 1000 * chrome.get("gpu-process", 0.0) / max(renders, 1)
    fl_gpu, fl_drawn = floor_out["floor_gpu_cpu_ms_per_render"], floor_out["floor_drawn_median_ms"]
    fl_open = floor_out["floor_open_s"]
    return {
        "floor": {k: round(v, 3) if isinstance(v, float) else v for k, v in floor_out.items()},
        # issue 18's figures: this scene's GPU-process CPU per render (what the floor and
        # the editor bench count) and per applied world frame, tick -> drawn delay and
        # opening time, as multiples of the near-empty page's (target ≤ 2.5× per frame)
        "ratio_gpu_cpu_per_render": round(per_render / fl_gpu, 2) if fl_gpu else None,
        "ratio_gpu_cpu_per_frame": round(gpu_ms / fl_gpu, 2) if fl_gpu else None,
        "ratio_delay_median": round(_stats(delays)["median"] / fl_drawn, 2) if fl_drawn else None,
        "ratio_open": round(open_s / fl_open, 2) if fl_open else None,
        "open_s": round(open_s, 2),
        "renders_per_s": round(renders / wall, 2),
        "chromium_gpu_process_cpu_ms_per_render": round(per_render, 1),
        "chromium_nice": nice,
        "load_average_before_run": load0,
        "seconds": round(wall, 2),
        "ticks": ticks,
        "achieved_ticks_per_s": round(tick_rate, 2),
        "late_ticks": ctl.late_ticks,
        "frames_deferred_for_ticks": ctl.frames_deferred,
        "tick_ms_live": _stats(np.asarray(ctl.tick_cost) * 1000, 2),
        "frame_publish_ms_live": _stats(np.asarray(ctl.frame_cost) * 1000, 2),
        "server_cpu_share": round(cpu / wall, 2),
        "frames_sent": len(sent),
        "frames_seen_in_browser": len(got),
        "browser_frames_applied_per_s": round(fps, 2),
        # CPU seconds per second of wall time of Chromium's processes (software WebGL runs
        # in the GPU process), and milliseconds of it per applied frame.
        "chromium_cpu_per_s": {k: round(v / wall, 2) for k, v in chrome.items()},
        "chromium_gpu_process_cpu_ms_per_frame": round(
            1000 * chrome.get("gpu-process", 0.0) / max(len(got), 1), 1
        ),
        "browser_animation_frames_per_s": round(raf / (wall + 0.5), 1),
        "frame_delay_ms": _stats(delays),
        "frame_delay_ms_first_third": early,
        "frame_delay_ms_last_third": late,
        "simulation_fell_behind": bool(tick_rate < 0.95 * RATE),
        "view_fell_behind_simulation": bool(
            late["median"] > early["median"] + 50 or fps < 0.9 * min(RATE, tick_rate)
        ),
    }


def main() -> dict[str, Any]:
    if not os.path.exists(CHROMIUM):
        result: dict[str, Any] = {"skipped": f"{CHROMIUM} not installed"}
        print(result)
        return result
    quiet = wait_quiet()
    profile = tick_profile(build_session())
    server_only = run_server_only()
    same = run_browser(0)
    niced = run_browser(10)
    result = {
        "benchmark": "world view in headless Chromium",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        **quiet,
        "agents": AGENTS,
        "motivated_agents": MOTIVATED,
        "objects": OBJECTS,
        "viewport": "1280x720, fixedDpr=1, software WebGL (SwiftShader)",
        "target_ticks_per_s": RATE,
        "target_frames_per_s": RATE,
        "tick_ms_no_browser": profile,
        "server_no_browser": server_only,
        "browser_same_priority": same,
        "browser_niced": niced,
        "load_average_at_end": [round(x, 2) for x in os.getloadavg()],
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    for k, v in result.items():
        print(f"{k:24} {v}")
    return result


if __name__ == "__main__":
    main()
