"""Run every benchmark module present and print their tables (``make bench``)."""

from __future__ import annotations

import importlib
import sys
import time

MODULES = [
    "bench.engine_bench",
    "bench.scripts_bench",
    "bench.world_bench",
    "bench.agents_bench",
    "bench.kbann_bench",
    "bench.editor_bench",
    "bench.point_shader_bench",
    "bench.worldview_bench",
    "bench.distributed_bench",
]


def main() -> int:
    failed = []
    for name in MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue  # that benchmark does not exist (yet)
            raise
        t0 = time.perf_counter()
        print(f"\n=== {name} ===", flush=True)
        try:
            mod.main()
        except Exception as exc:  # one broken benchmark must not hide the others
            failed.append(name)
            print(f"{name} failed: {type(exc).__name__}: {exc}")
        print(f"({name}: {time.perf_counter() - t0:.1f} s)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
