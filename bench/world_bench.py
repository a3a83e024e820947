"""World benchmark: lock-step world steps per second for n agents among m objects.

Run with `python -m bench.world_bench`; prints a table and writes bench/results/world.json.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from core.world import DEFAULT_KINDS, DEFAULT_TERRAIN_TYPES, GRID_MOVES, Terrain, World

RESULTS = Path(__file__).parent / "results" / "world.json"
CASES = [(1, 1000), (10, 1000), (100, 1000), (10, 500)]
SIZE = 128


def build(agents: int, objects: int, seed: int = 0) -> World:
    """A 128 x 128 map with lakes and cliffs, `objects` objects (parts included) and agents,
    half of them on the grid and half on wheels."""
    rng = np.random.default_rng(seed)
    names = [t.name for t in DEFAULT_TERRAIN_TYPES]
    codes = rng.choice(
        [names.index(n) for n in ("grass", "sand", "swamp", "rock")], size=(SIZE, SIZE)
    ).astype(np.int16)
    for _ in range(20):  # lakes and cliff blocks
        r, c = rng.integers(4, SIZE - 8, 2)
        codes[r : r + 4, c : c + 4] = names.index(rng.choice(["deep_water", "cliff"]))
    world = World(Terrain(codes), DEFAULT_KINDS, seed=seed)
    kinds = [k.name for k in DEFAULT_KINDS if k.name != "hazelnut"]
    passable = np.argwhere(world.terrain.passable[codes])
    while len(world.objects) < objects:
        kind = kinds[int(world.rng.integers(len(kinds)))]
        if kind == "hazel_bush" and objects - len(world.objects) < 4:
            kind = "champignon"
        row, col = passable[world.rng.integers(len(passable))]
        world.add_object(kind, col + 0.5, row + 0.5)
    for i in range(agents):
        world.add_agent(locomotion="grid" if i % 2 == 0 else "wheels")
    return world


def drive(world: World, rng: np.random.Generator) -> None:
    """One tick of random agent behaviour: new wheel speeds, moves, eat and drink."""
    ag = world.agents
    moves = list(GRID_MOVES)
    for row, aid in enumerate(ag.ids.tolist()):
        if not ag.alive[row]:
            continue
        if ag.mode[row] == 1:
            if rng.random() < 0.1:
                world.set_wheels(aid, *rng.uniform(-1, 1, 2))
        elif ag.pending[row] is None:
            action = moves[rng.integers(4)] if rng.random() < 0.8 else "eat"
            world.act(aid, action)


def measure(agents: int, objects: int, sense: bool, ticks: int) -> tuple[float, float]:
    """(steps per wall-clock second, steps per CPU second of this process)."""
    world = build(agents, objects)
    rng = np.random.default_rng(1)
    ids = world.agents.ids.tolist()
    for _ in range(20):  # warm up
        drive(world, rng)
        world.step()
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(ticks):
        drive(world, rng)
        world.step()
        if sense:
            for aid in ids:
                world.observe(aid)
    return ticks / (time.perf_counter() - start), ticks / (time.process_time() - cpu)


def main() -> dict:
    rows = []
    for agents, objects in CASES:
        ticks = 1000 if agents <= 10 else 200
        step_rate, step_cpu = measure(agents, objects, False, ticks)
        sense_rate, sense_cpu = measure(agents, objects, True, ticks // 2)
        rows.append(
            {
                "agents": agents,
                "objects": objects,
                "steps_per_s": round(step_rate, 1),
                "steps_per_cpu_s": round(step_cpu, 1),
                "steps_per_s_with_sensing": round(sense_rate, 1),
                "steps_per_cpu_s_with_sensing": round(sense_cpu, 1),
            }
        )
    result = {
        "benchmark": "world lock-step steps per second",
        "python": platform.python_version(),
        "machine": platform.machine(),
        "target": "1000 steps/s with 10 agents and 500 objects",
        "load_average": list(os.getloadavg()),
        "rows": rows,
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print("steps/s: lock-step world steps per second, wall clock (and per CPU second)")
    print(f"{'agents':>6} {'objects':>7} {'step only':>18} {'step + sensing':>18}")
    for r in rows:
        plain = f"{r['steps_per_s']:.0f} ({r['steps_per_cpu_s']:.0f})"
        sensed = f"{r['steps_per_s_with_sensing']:.0f} ({r['steps_per_cpu_s_with_sensing']:.0f})"
        print(f"{r['agents']:>6} {r['objects']:>7} {plain:>18} {sensed:>18}")
    return result


if __name__ == "__main__":
    main()
