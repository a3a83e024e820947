"""``python -m app [--host H] [--port P] [--net FILE] [--no-world]``: start the editor."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

try:  # the web stack is the [app] extra; a headless install has none of it
    import viser  # noqa: F401
except ModuleNotFoundError:
    sys.exit("error: viser is not installed; install the web app's extra with: pip install .[app]")

from core.nodenet.native import NativeModules

from .editor import EditorPanel
from .editor.demo import pulse_driver
from .editor.panel import DEFAULT_NETS_DIR, default_session
from .server import AppServer

NATIVE_DIR = Path(__file__).resolve().parents[1] / "native_modules"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m app", description=__doc__)
    ap.add_argument("--host", default="127.0.0.1", help="address to bind (default: loopback only)")
    ap.add_argument("--port", type=int, default=8080)
    ap.add_argument("--net", type=Path, default=None, help="a net file to open")
    ap.add_argument("--nets-dir", type=Path, default=DEFAULT_NETS_DIR, help="folder of saved nets")
    ap.add_argument("--no-world", action="store_true", help="do not load a world")
    # --- world view (app/worldview) ---
    ap.add_argument("--world", type=Path, default=None, help="a world file (default: the island)")
    ap.add_argument("--worlds-dir", type=Path, default=None, help="folder of saved worlds")
    # --- end world view ---
    ap.add_argument("--native-modules", type=Path, default=NATIVE_DIR, help="native-module folder")
    args = ap.parse_args(argv)
    natives = NativeModules(args.native_modules)
    report = natives.load()
    for f, err in report.errors.items():
        print(f"native module {f} failed to load:\n{err}")
    natives.watch()
    session = default_session(args.net, args.nets_dir, natives.install)
    # Until the world view lands, a stand-in environment feeds the demo's DataSources.
    driver = None if args.no_world else pulse_driver()
    panel = EditorPanel(session, args.nets_dir, before_step=driver, natives=natives)
    panels: list[Any] = [panel]
    if not args.no_world:  # --- world view (app/worldview): its own tab ---
        from .worldview import attach as attach_world

        attach_world(panels, args.world, args.worlds_dir)
    server = AppServer(panels, host=args.host, port=args.port)
    print(f"MicroPsi editor: {server.url}", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
        natives.stop()


if __name__ == "__main__":
    main()
