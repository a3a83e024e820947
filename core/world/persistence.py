"""Saving and loading worlds: versioned JSON (schema.py), atomic writes, checked loads, nets
named by path read in (the model <-> world conversion is codec.py)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from core.files import atomic_write_text, json_path

from . import codec
from .codec import kind_from_model, kind_to_model, world_to_model
from .errors import WorldFileError
from .schema import VERSION, WorldFileModel
from .world import World

__all__ = [
    "dumps",
    "kind_from_model",
    "kind_to_model",
    "load_world",
    "load_world_model",
    "parse_world_text",
    "resolve_nets",
    "save_world",
    "world_from_model",
    "world_to_model",
]


def world_from_model(m: WorldFileModel, path: str = "<world>") -> World:
    """Build a world from a validated model; WorldFileError names the JSON path of a problem."""
    return codec.world_from_model(m, path, World)


def dumps(world: World) -> str:
    """The canonical JSON text of a world (save -> load -> save gives the same text)."""
    return json.dumps(world_to_model(world).model_dump(mode="json"), indent=1) + "\n"


def parse_world_text(text: str, path: str = "<text>") -> WorldFileModel:
    """Validate world-file text; WorldFileError names the JSON path of the first problem."""

    def no_constants(token: str) -> Any:
        raise ValueError(f"{token} is not a valid number in a world file")

    try:
        raw = json.loads(text, parse_constant=no_constants)
    except json.JSONDecodeError as exc:
        raise WorldFileError(path, f"line {exc.lineno} column {exc.colno}", exc.msg) from None
    except ValueError as exc:
        raise WorldFileError(path, "$", str(exc)) from None
    if not isinstance(raw, dict):
        raise WorldFileError(path, "$", "a world file must hold a JSON object")
    if raw.get("format") != "micropsi-world":
        raise WorldFileError(path, "$.format", "not a world file (format must be 'micropsi-world')")
    if raw.get("format_version") != VERSION:
        raise WorldFileError(
            path,
            "$.format_version",
            f"unsupported format version {raw.get('format_version')!r} "
            f"(this program reads {VERSION})",
        )
    try:
        return WorldFileModel.model_validate(raw)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise WorldFileError(path, json_path(err["loc"]), err["msg"]) from None


def _read_json(path: Path, what: str) -> Any:
    def no_constants(token: str) -> Any:
        raise ValueError(f"{token} is not a valid number in {what}")

    text = path.read_text(encoding="utf-8")
    return json.loads(text, parse_constant=no_constants)


def resolve_nets(m: WorldFileModel, base: Path, path: str = "<world>") -> WorldFileModel:
    """Replace every agent's net named by path (relative to ``base``, the world file's folder)
    with the content of that file, so the world carries its nets by content from here on.
    WorldFileError names the agent's JSON path and the file."""
    for i, a in enumerate(m.agents):
        mind = a.mind
        if mind is None or not isinstance(mind.net, str):
            continue
        where = f"$.agents[{i}].mind.net"
        ref = Path(mind.net)
        full = ref if ref.is_absolute() else base / ref
        try:
            data = _read_json(full, "a net file")
        except (OSError, UnicodeDecodeError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise WorldFileError(
                path, where, f"cannot read net file {mind.net!r} ({reason})"
            ) from None
        except ValueError as exc:
            raise WorldFileError(
                path, where, f"net file {mind.net!r} is not JSON ({exc})"
            ) from None
        if not isinstance(data, dict):
            raise WorldFileError(path, where, f"net file {mind.net!r} does not hold a JSON object")
        a.mind = mind.model_copy(update={"net": data, "source": mind.source or mind.net})
    return m


def load_world_model(path: str | os.PathLike[str]) -> WorldFileModel:
    """Read and validate a world file, with its agents' nets read in (``resolve_nets``)."""
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise WorldFileError(name, "$", f"cannot read the file ({exc})") from None
    return resolve_nets(parse_world_text(text, name), Path(path).parent, name)


def load_world(path: str | os.PathLike[str]) -> World:
    """Load a world file; raises WorldFileError (file + JSON path) on any problem."""
    return world_from_model(load_world_model(path), str(path))


def save_world(world: World, path: str | os.PathLike[str]) -> None:
    """Save a world atomically as JSON."""
    atomic_write_text(path, dumps(world))
