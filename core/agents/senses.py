"""The agent's low-level processing of sensor data (paper §2: "predefined modes of access ...
sensors and actuators and some low-level processing for sensor data").

The world hands an agent measurements (docs/world.md): for the three nearest objects and the
nearest object of each gestalt, where it is and what it looks like (gestalt id, extent,
colour channels, weight). This module turns them into what the agent's sensor nodes read:

* the **field**: the objects the agent attends to, nearest first: the ``near.<i>`` objects and
  the parts seen with them (a hazelnut on its bush: a ``seen.<g>`` object that is not itself a
  near object and lies on one). Each gets a key (its gestalt and where it stands) so that an
  object recognised once is tracked while it stays in the field;
* **detectors**: one DataSource per value of each modality (``att.gestalt.bush``,
  ``att.red.2``, ``att.extent.large``, ``att.weight.heavy``) for the *attended* object: +1 if
  the attended object has that value, -1 if an object is attended but has another value, 0 when
  nothing is attended; and one per terrain type under the agent (``terrain.<code>``, +1 / -1).
  These are the paper's "direction sensitive detectors at the lowest level" for this world's
  modalities (Gestalt identifiers, spatial extension, colour values, weight);
* the attended object's raw position (``att.dx``, ``att.dy``, ``att.dist``, ``att.bearing``).

Everything above the detectors (features, object schemas, their recognition) is in the net.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

# Modalities of an attended object and their detector values.
COLOUR_CHANNELS: tuple[str, ...] = ("red", "green", "blue")
TENTHS: tuple[str, ...] = tuple(str(d) for d in range(10))
EXTENT_CLASSES: tuple[tuple[float, str], ...] = (
    (0.25, "tiny"),
    (0.5, "small"),
    (1.0, "medium"),
    (2.0, "large"),
)
EXTENT_TOP = "huge"
WEIGHT_CLASSES: tuple[tuple[float, str], ...] = (
    (0.1, "feather"),
    (1.0, "light"),
    (10.0, "handy"),
    (100.0, "heavy"),
    (1000.0, "bulky"),
)
WEIGHT_TOP = "massive"
MODALITIES: tuple[str, ...] = ("gestalt", "colour", "extent", "weight")
RAW_ATTENTION: tuple[str, ...] = ("present", "dx", "dy", "dist", "bearing")
TERRAIN_CODES: tuple[int, ...] = tuple(range(8))  # the default terrain types (more on demand)

HERE = 1.0  # an object whose near edge is this close to the agent's centre is within reach
FAR = 4.0  # beyond this an object's direction is "far"
PART_GAP = 0.3  # a seen object this close to a near object's edge is one of its parts


def extent_class(extent: float) -> str:
    return next((name for bound, name in EXTENT_CLASSES if extent < bound), EXTENT_TOP)


def weight_class(weight: float) -> str:
    return next((name for bound, name in WEIGHT_CLASSES if weight < bound), WEIGHT_TOP)


def tenth(v: float) -> str:
    """A colour channel in tenths (0-9): it tells a hazel (251) from a thorn bush (341)."""
    return str(min(9, max(0, int(v * 10))))


def values_of(modality: str, gestalts: Sequence[str]) -> list[tuple[str, str]]:
    """(feature group, value) of every detector of a modality; colour has three groups."""
    if modality == "gestalt":
        return [("gestalt", g) for g in gestalts]
    if modality == "colour":
        return [(c, d) for c in COLOUR_CHANNELS for d in TENTHS]
    if modality == "extent":
        return [("extent", n) for _, n in EXTENT_CLASSES] + [("extent", EXTENT_TOP)]
    if modality == "weight":
        return [("weight", n) for _, n in WEIGHT_CLASSES] + [("weight", WEIGHT_TOP)]
    raise ValueError(f"unknown modality {modality!r}; known: {', '.join(MODALITIES)}")


def modality_of(group: str) -> str:
    """The modality a feature group belongs to (red, green, blue are colour)."""
    return "colour" if group in COLOUR_CHANNELS else group


def detector(group: str, value: str) -> str:
    """The DataSource (and sensor node) name of an attention detector."""
    return f"att.{group}.{value}"


def terrain_detector(code: int) -> str:
    return f"terrain.{code}"


@dataclass(frozen=True)
class Seen:
    """An object in the field: where it is (relative to the agent) and what it looks like."""

    key: tuple[int, float, float]  # gestalt id and rounded absolute position: its identity
    gestalt: int
    dx: float
    dy: float
    dist: float
    bearing: float
    extent: float
    colour: tuple[float, float, float]
    weight: float
    where: str  # "here" (within reach), one of 8 sectors, or sector + "far"

    def features(self, gestalts: Sequence[str], modalities: Sequence[str]) -> dict[str, str]:
        """Feature group -> value, for the modalities the agent has."""
        out: dict[str, str] = {}
        if "gestalt" in modalities:
            gid = self.gestalt
            out["gestalt"] = gestalts[gid - 1] if 0 < gid <= len(gestalts) else "thing"
        if "colour" in modalities:
            for c, v in zip(COLOUR_CHANNELS, self.colour, strict=True):
                out[c] = tenth(v)
        if "extent" in modalities:
            out["extent"] = extent_class(self.extent)
        if "weight" in modalities:
            out["weight"] = weight_class(self.weight)
        return out


def where(dx: float, dy: float, dist: float, extent: float = 0.0) -> str:
    """Within reach (the object's near edge within HERE of the agent's centre), else one of
    8 sectors (E, NE, ..., SE), with "far" beyond FAR."""
    if dist - extent / 2 <= HERE:
        return "here"
    sector = ("E", "NE", "N", "NW", "W", "SW", "S", "SE")[
        round(math.atan2(dy, dx) / (math.pi / 4)) % 8
    ]
    return sector if dist <= FAR else sector + "far"


def _object(values: Mapping[str, float], prefix: str, gid: int, x: float, y: float) -> Seen:
    dx, dy = values.get(f"{prefix}.dx", 0.0), values.get(f"{prefix}.dy", 0.0)
    dist = values.get(f"{prefix}.dist", math.hypot(dx, dy))
    ext = values.get(f"{prefix}.extent", 0.0)
    return Seen(
        key=(gid, round(x + dx, 2), round(y + dy, 2)),
        gestalt=gid,
        dx=dx,
        dy=dy,
        dist=dist,
        bearing=values.get(f"{prefix}.bearing", 0.0),
        extent=ext,
        colour=tuple(values.get(f"{prefix}.{c}", 0.0) for c in COLOUR_CHANNELS),  # type: ignore[arg-type]
        weight=values.get(f"{prefix}.weight", 0.0),
        where=where(dx, dy, dist, ext),
    )


def field(values: Mapping[str, float], gestalts: Sequence[str], near_slots: int) -> list[Seen]:
    """The objects the agent attends to, nearest first: the near objects and the parts seen
    on them (a part is within reach when its whole is)."""
    x, y = values.get("body.x", 0.0), values.get("body.y", 0.0)
    roots: list[Seen] = []
    for i in range(near_slots):
        if values.get(f"near.{i}.present", 0.0) > 0.5:
            gid = int(round(values[f"near.{i}.gestalt"]))
            roots.append(_object(values, f"near.{i}", gid, x, y))
    out = list(roots)
    for k, g in enumerate(gestalts):
        p = f"seen.{g}"
        if values.get(f"{p}.present", 0.0) <= 0.5:
            continue
        dx, dy = values[f"{p}.dx"], values[f"{p}.dy"]
        if any(abs(r.dx - dx) < 1e-6 and abs(r.dy - dy) < 1e-6 for r in roots):
            continue  # a near object itself
        whole = next(
            (r for r in roots if math.hypot(r.dx - dx, r.dy - dy) <= r.extent / 2 + PART_GAP),
            None,
        )
        if whole is None:
            continue  # farther away than the near objects: out of the field
        s = _object(values, p, k + 1, x, y)
        out.append(
            Seen(
                s.key,
                s.gestalt,
                s.dx,
                s.dy,
                s.dist,
                s.bearing,
                s.extent,
                s.colour,
                s.weight,
                whole.where,
            )
        )
    out.sort(key=lambda s: (s.dist, s.key))
    return out


def attention(
    seen: Seen | None, gestalts: Sequence[str], modalities: Sequence[str]
) -> dict[str, float]:
    """The detector DataSources (and the raw position) while ``seen`` is attended; with None,
    nothing is attended and every detector reads 0."""
    out: dict[str, float] = {}
    feats = seen.features(gestalts, modalities) if seen is not None else {}
    for m in modalities:
        for group, value in values_of(m, gestalts):
            out[detector(group, value)] = (
                0.0 if seen is None else (1.0 if feats.get(group) == value else -1.0)
            )
    if seen is None:
        out.update({f"att.{f}": 0.0 for f in RAW_ATTENTION})
    else:
        out.update(
            {
                "att.present": 1.0,
                "att.dx": seen.dx,
                "att.dy": seen.dy,
                "att.dist": seen.dist,
                "att.bearing": seen.bearing,
            }
        )
    return out


def terrain(code: int, codes: Sequence[int]) -> dict[str, float]:
    """The terrain detectors: +1 for the ground under the agent, -1 for the others."""
    return {terrain_detector(c): 1.0 if c == code else -1.0 for c in codes}


def datasources(gestalts: Sequence[str], modalities: Sequence[str] = MODALITIES) -> list[str]:
    """Every DataSource the low-level processing writes for an agent with ``modalities`` in a
    world with ``gestalts``: the detectors, the attended object's position, the terrain
    detectors of the default terrain types and the motor program's signals."""
    names = list(attention(None, gestalts, modalities))
    names += [terrain_detector(c) for c in TERRAIN_CODES]
    names += ["motor.go", "motor.turn"]
    return names


__all__ = [
    "MODALITIES",
    "Seen",
    "attention",
    "datasources",
    "detector",
    "extent_class",
    "field",
    "terrain",
    "terrain_detector",
    "values_of",
    "weight_class",
    "where",
]
