"""Point-cloud benchmark: what 1,000 dots cost a software-GL browser, still or recoloured.

Each variant is the editor benchmark's near-empty page (one 1-instance mesh recoloured at
20 Hz) plus 1,000 dots on a grid, in headless Chromium; the figure is the CPU time of
Chromium's GPU process (where SwiftShader draws) per render, and its ratio to the page
without dots measured in the same round (``--rounds=N``, 2 by default, medians reported).

It shows where the editor's per-frame cost came from when nodes are dots (issue 18,
item 7): still dots cost almost nothing, recoloured dots cost the same whatever their size,
because viser 1.1.1 makes a new material for every change and three.js compiles the point
shader again once the old material is gone; one still point cloud (``keep_point_shader``,
which the app adds) keeps the shader compiled.

Run with ``python -m bench.point_shader_bench [--rounds=N]``; writes
bench/results/point_shader.json.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from bench.chromium import ARGS, CHROMIUM
from bench.editor_bench import _COUNT_RENDERS, floor_mesh, updating_at_20_hz

RESULTS = Path(__file__).resolve().parent / "results" / "point_shader.json"
FOV = float(np.deg2rad(40))
HEIGHT = 10.0  # the camera's height over the dots (top-down)
DOTS = 1000


class Variant(NamedTuple):
    """What the near-empty page gets in addition."""

    name: str
    dots: int = 0
    px: float = 4.0  # the dots' diameter on screen
    recolour: bool = False
    keeper: bool = False


VARIANTS = [
    Variant("near-empty page"),
    Variant("1,000 still dots", DOTS),
    Variant("1,000 dots recoloured at 20 Hz", DOTS, recolour=True),
    Variant("the same, 0.04 px", DOTS, px=0.04, recolour=True),
    Variant("the same, 12 px", DOTS, px=12.0, recolour=True),
    Variant("1,000 recoloured dots + keep_point_shader", DOTS, recolour=True, keeper=True),
]


def _world(px: float, screen_h: int = 720) -> float:
    """World units that are ``px`` pixels on screen at HEIGHT."""
    return px * 2 * HEIGHT * float(np.tan(FOV / 2)) / screen_h


def measure(browser: Any, v: Variant, seconds: float = 6.0) -> dict[str, float]:
    """GPU-process CPU per render and renders/s of one variant's page while it updates."""
    import viser

    from app.server import keep_point_shader

    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        mesh = floor_mesh(srv.scene, 0.01)  # small: it covers no dot
        rng = np.random.default_rng(0)
        dots = None
        if v.dots:
            side = int(np.ceil(np.sqrt(v.dots)))
            grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)
            xy = (grid[: v.dots] / side - 0.5) * _world(600)
            dots = srv.scene.add_point_cloud(
                "/dots",
                np.c_[xy, np.zeros(v.dots)].astype(np.float32),
                rng.integers(0, 256, (v.dots, 3), dtype=np.uint8),
                point_size=0.5 * _world(v.px),  # viser draws a point twice point_size wide
                point_shape="circle",
                precision="float32",
            )
        if v.keeper:
            keep_point_shader(srv.scene)

        @srv.on_client_connect
        def _(client: Any) -> None:
            client.camera.position = (0.0, 0.0, HEIGHT)
            client.camera.look_at = (0.0, 0.0, 0.0)
            client.camera.up_direction = (0.0, 1.0, 0.0)
            client.camera.fov = FOV

        page = browser.new_page(viewport={"width": 1280, "height": 720})
        page.add_init_script(_COUNT_RENDERS)
        page.goto(f"http://127.0.0.1:{srv.get_port()}/")
        page.wait_for_function(
            "() => !!window.__viserSceneTree?.getState()['/floor']", timeout=60000, polling=10
        )
        time.sleep(3.0)  # shader compile, first frames

        def update(k: int) -> None:
            mesh.batched_colors = np.array([[k & 255, (k >> 8) & 255, 0]], np.uint8)
            if dots is not None and v.recolour:
                dots.colors = rng.integers(0, 256, (v.dots, 3), dtype=np.uint8)

        per_render, rate = updating_at_20_hz(page, update, seconds)
        page.close()
    finally:
        srv.stop()
    return {"gpu_cpu_ms_per_render": per_render, "renders_per_s": rate}


def main(rounds: int = 2) -> dict[str, Any]:
    """Every variant in turn, ``rounds`` times; medians and ratios to the near-empty page."""
    from playwright.sync_api import sync_playwright

    per_round: list[list[dict[str, float]]] = []
    load = [os.getloadavg()[0]]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        for _ in range(rounds):
            per_round.append([measure(browser, v) for v in VARIANTS])
        browser.close()
    load.append(os.getloadavg()[0])
    out: dict[str, Any] = {"rounds": rounds, "load_before_after": load, "variants": []}
    for k, v in enumerate(VARIANTS):
        ms = [r[k]["gpu_cpu_ms_per_render"] for r in per_round]
        ratio = [r[k]["gpu_cpu_ms_per_render"] / r[0]["gpu_cpu_ms_per_render"] for r in per_round]
        out["variants"].append(
            {
                "name": v.name,
                "gpu_cpu_ms_per_render": round(statistics.median(ms), 1),
                "ratio_to_near_empty": round(statistics.median(ratio), 2),
                "renders_per_s": round(
                    statistics.median(r[k]["renders_per_s"] for r in per_round), 1
                ),
                "per_round_ms": [round(x, 1) for x in ms],
            }
        )
    return out


def _report(r: dict[str, Any]) -> None:
    w = max(len(v["name"]) for v in r["variants"])
    print(f"{'variant':<{w}}  GPU CPU/render  × near-empty  renders/s")
    for v in r["variants"]:
        print(
            f"{v['name']:<{w}}  {v['gpu_cpu_ms_per_render']:>11.1f} ms"
            f"  {v['ratio_to_near_empty']:>10.2f}×  {v['renders_per_s']:>9.1f}"
        )
    print(
        f"load average before / after: {r['load_before_after'][0]:.2f} / {r['load_before_after'][1]:.2f}"
    )


if __name__ == "__main__":
    if not os.path.exists(CHROMIUM):
        raise SystemExit(f"{CHROMIUM} is needed for this benchmark (apt-get install chromium)")
    n = next((int(a.split("=")[1]) for a in sys.argv if a.startswith("--rounds=")), 2)
    res = main(rounds=n)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(res, indent=2))
    _report(res)
