"""Saving and loading worlds: versioned JSON (schema.py), atomic writes, checked loads, nets
named by path read in (the model <-> world conversion is codec.py)."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from core.files import atomic_write_text
from core.validation import DocumentError, describe, problem_of, read_json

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
    """Validate world-file text through the validation layer (core/validation.py: nesting,
    finite numbers, saveable text, strict types); WorldFileError names the JSON path of the
    first problem."""
    text = text.removeprefix("\ufeff")
    try:
        raw = read_json(text)
    except DocumentError as exc:
        raise WorldFileError(path, exc.where, exc.problem) from None
    if not isinstance(raw, dict):
        raise WorldFileError(path, "$", f"a world file is an object, got {describe(raw)}")
    if raw.get("format") != "micropsi-world":
        raise WorldFileError(path, "$.format", "not a world file (format must be 'micropsi-world')")
    version = raw.get("format_version")
    if type(version) is int and version != VERSION:
        raise WorldFileError(
            path,
            "$.format_version",
            f"unsupported format version {version} (this program reads {VERSION})",
        )
    try:
        return WorldFileModel.model_validate_json(text, strict=True)
    except ValidationError as exc:
        p = problem_of(exc, raw)
        raise WorldFileError(path, p.where, p.problem) from None


def _read_json(path: Path) -> Any:
    return read_json(path.read_text(encoding="utf-8-sig"))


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
            data = _read_json(full)
        except DocumentError as exc:
            raise WorldFileError(
                path, where, f"net file {mind.net!r}: at {exc.where}: {exc.problem}"
            ) from None
        except (OSError, ValueError) as exc:  # ValueError: not UTF-8, a NUL in the path
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise WorldFileError(
                path, where, f"cannot read net file {mind.net!r} ({reason})"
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
    except OSError as exc:
        raise WorldFileError(name, "$", f"cannot read the file ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise WorldFileError(name, "$", f"not UTF-8 text ({exc.reason})") from None
    except ValueError as exc:  # a NUL in the path
        raise WorldFileError(name, "$", f"cannot read the file ({exc})") from None
    return resolve_nets(parse_world_text(text, name), Path(path).parent, name)


def load_world(path: str | os.PathLike[str]) -> World:
    """Load a world file; raises WorldFileError (file + JSON path) on any problem."""
    return world_from_model(load_world_model(path), str(path))


def save_world(world: World, path: str | os.PathLike[str]) -> None:
    """Save a world atomically as JSON."""
    atomic_write_text(path, dumps(world))
