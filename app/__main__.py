"""``python -m app [--host H] [--port P] [--net FILE] [--no-world]``: start the editor."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .editor import EditorPanel
from .editor.demo import pulse_driver
from .editor.panel import DEFAULT_NETS_DIR, default_session
from .server import AppServer


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m app", description=__doc__)
    ap.add_argument("--host", default="127.0.0.1", help="address to bind (default: loopback only)")
    ap.add_argument("--port", type=int, default=8080)
    ap.add_argument("--net", type=Path, default=None, help="a net file to open")
    ap.add_argument("--nets-dir", type=Path, default=DEFAULT_NETS_DIR, help="folder of saved nets")
    ap.add_argument("--no-world", action="store_true", help="do not load a world")
    args = ap.parse_args(argv)
    session = default_session(args.net, args.nets_dir)
    # Until the world view lands, a stand-in environment feeds the demo's DataSources.
    driver = None if args.no_world else pulse_driver()
    panel = EditorPanel(session, args.nets_dir, before_step=driver)
    server = AppServer([panel], host=args.host, port=args.port)
    print(f"MicroPsi editor: {server.url}", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()


if __name__ == "__main__":
    main()
