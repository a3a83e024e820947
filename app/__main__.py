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

from core.console import CliError, OneLineParser, whole_number
from core.errors import ProjectError
from core.nodenet.native import NativeModules

from .editor import EditorPanel
from .editor.panel import DEFAULT_NETS_DIR, default_session
from .server import AppServer

ROOT = Path(__file__).resolve().parents[1]
NATIVE_DIR = ROOT / "native_modules"
DEFAULT_WORLD = ROOT / "saved_worlds" / "island.json"  # the island with living agents


def parser() -> argparse.ArgumentParser:
    ap = OneLineParser(prog="python -m app", description=__doc__)
    ap.add_argument("--host", default="127.0.0.1", help="address to bind (default: loopback only)")
    ap.add_argument(
        "--port", type=lambda s: whole_number(s, 0, 65535), default=8080, help="0 .. 65535"
    )
    ap.add_argument("--net", type=Path, default=None, help="a net file to open")
    ap.add_argument("--nets-dir", type=Path, default=DEFAULT_NETS_DIR, help="folder of saved nets")
    ap.add_argument("--no-world", action="store_true", help="do not load a world")
    # --- world view (app/worldview) ---
    ap.add_argument(
        "--world",
        type=Path,
        default=None,
        help="a world file with its agents (default: saved_worlds/island.json)",
    )
    ap.add_argument("--worlds-dir", type=Path, default=None, help="folder of saved worlds")
    # --- end world view ---
    ap.add_argument("--native-modules", type=Path, default=NATIVE_DIR, help="native-module folder")
    return ap


def build_panels(args: argparse.Namespace, natives: Any = None) -> list[Any]:
    """The editor panel and (unless --no-world) the world view on the world file with its
    agents. What feeds a net's sensors is the world (an agent's live net) or nothing: the app
    installs no stand-in drivers."""
    setup = natives.install if natives is not None else None
    session = default_session(args.net, args.nets_dir, setup)
    panels: list[Any] = [EditorPanel(session, args.nets_dir, natives=natives)]
    if not args.no_world:  # --- world view (app/worldview): its own tab ---
        from .worldview import attach as attach_world

        attach_world(panels, world_file(args), args.worlds_dir)
    return panels


def world_file(args: argparse.Namespace) -> Path | None:
    """--world, else saved_worlds/island.json; None (the bare island of the installed package)
    when the app runs from an installation without the repository's saved_worlds/."""
    if args.world is not None:
        return args.world
    return DEFAULT_WORLD if DEFAULT_WORLD.is_file() else None


def main(argv: list[str] | None = None) -> None:
    ap = parser()
    try:
        args = ap.parse_args(argv)
    except CliError as exc:  # one line, exit status 2 (docs/validation.md)
        ap.exit(2, f"error: {exc}\n")
    natives = NativeModules(args.native_modules)
    report = natives.load()
    for f, err in report.errors.items():
        print(f"native module {f} failed to load:\n{err}")
    try:
        panels = build_panels(args, natives)
    except ProjectError as exc:  # a bad --net or --world file: one line, exit status 2
        ap.exit(2, f"error: {exc}\n")
    natives.watch()
    try:
        server = AppServer(panels, host=args.host, port=args.port)
    except OSError as exc:  # the port is taken, the address is not this machine's
        natives.stop()
        ap.exit(2, f"error: --host {args.host} --port {args.port}: {exc.strerror or exc}\n")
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
