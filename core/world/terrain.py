"""Terrain: a grid of cells, each holding a terrain-type code (locomotion factor, hazard, ...)."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import WorldError
from .png import read_png

CODE_CHARS = "0123456789abcdefghijklmnopqrstuvwxyz"
NAME_RE = re.compile(r"^[a-z][a-z0-9_]*$")


@dataclass(frozen=True)
class TerrainType:
    """One kind of ground.

    locomotion scales speed (1 = full speed); hazard is integrity lost per world tick while an
    agent's centre is on it; impassable types block all movement; agents may drink from cells of
    drinkable types within reach.
    """

    name: str
    locomotion: float = 1.0
    hazard: float = 0.0
    passable: bool = True
    drinkable: bool = False
    colour: tuple[float, float, float] = (0.5, 0.5, 0.5)


# The default island ground types (after micropsi2's island and Dörner's Psi island).
DEFAULT_TERRAIN_TYPES: tuple[TerrainType, ...] = (
    TerrainType("grass", 1.0, 0.0, True, False, (0.42, 0.66, 0.27)),
    TerrainType("sand", 0.8, 0.0, True, False, (0.91, 0.84, 0.57)),
    TerrainType("swamp", 0.5, 0.0005, True, False, (0.36, 0.42, 0.26)),
    TerrainType("shallow_water", 0.3, 0.0, True, True, (0.47, 0.67, 0.86)),
    TerrainType("deep_water", 0.0, 0.0, False, True, (0.14, 0.30, 0.60)),
    TerrainType("rock", 0.6, 0.0, True, False, (0.56, 0.53, 0.50)),
    TerrainType("cliff", 0.0, 0.0, False, False, (0.30, 0.27, 0.25)),
    TerrainType("sulfur", 0.8, 0.01, True, False, (0.86, 0.80, 0.22)),
)


def check_types(types: Sequence[TerrainType]) -> None:
    """Raise WorldError unless the terrain types are usable (named, unique, sane numbers)."""
    if not 1 <= len(types) <= len(CODE_CHARS):
        raise WorldError(f"a terrain needs 1 to {len(CODE_CHARS)} types, got {len(types)}")
    seen: set[str] = set()
    for i, t in enumerate(types):
        if not NAME_RE.match(t.name):
            raise WorldError(f"terrain type {i}: bad name {t.name!r} (use [a-z][a-z0-9_]*)")
        if t.name in seen:
            raise WorldError(f"terrain type {i}: duplicate name {t.name!r}")
        seen.add(t.name)
        if not (np.isfinite(t.locomotion) and 0.0 <= t.locomotion <= 1.0):
            raise WorldError(f"terrain type {t.name!r}: locomotion must be in [0, 1]")
        if t.passable and t.locomotion <= 0.0:
            raise WorldError(f"terrain type {t.name!r}: passable types need locomotion > 0")
        if not (np.isfinite(t.hazard) and t.hazard >= 0.0):
            raise WorldError(f"terrain type {t.name!r}: hazard must be finite and >= 0")


class Terrain:
    """A rows x cols grid of terrain codes; cell (r, c) covers x in [c, c+1)*cell_size and
    y in [r, r+1)*cell_size, so row 0 is the southern edge and y grows northwards."""

    def __init__(
        self,
        codes: np.ndarray,
        types: Sequence[TerrainType] = DEFAULT_TERRAIN_TYPES,
        cell_size: float = 1.0,
    ) -> None:
        check_types(types)
        arr = np.asarray(codes)
        if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 1:
            raise WorldError(f"terrain codes must be a non-empty 2D array, got shape {arr.shape}")
        if not np.issubdtype(arr.dtype, np.integer):
            raise WorldError(f"terrain codes must be integers, got dtype {arr.dtype}")
        bad = (arr < 0) | (arr >= len(types))
        if bad.any():
            r, c = np.argwhere(bad)[0]
            raise WorldError(
                f"terrain cell (row {r}, col {c}) has code {arr[r, c]}, "
                f"but only codes 0..{len(types) - 1} are defined"
            )
        if not (np.isfinite(cell_size) and cell_size > 0):
            raise WorldError(f"cell_size must be a positive number, got {cell_size}")
        self.types: tuple[TerrainType, ...] = tuple(types)
        self.codes: np.ndarray = arr.astype(np.int16)
        self.cell_size = float(cell_size)
        self.locomotion = np.array([t.locomotion for t in types])
        self.hazard = np.array([t.hazard for t in types])
        self.passable = np.array([t.passable for t in types])
        self.drinkable = np.array([t.drinkable for t in types])

    @property
    def rows(self) -> int:
        """The number of cell rows."""
        return self.codes.shape[0]

    @property
    def cols(self) -> int:
        """The number of cell columns."""
        return self.codes.shape[1]

    @property
    def width(self) -> float:
        """The map's width in world units."""
        return self.cols * self.cell_size

    @property
    def height(self) -> float:
        """The map's height in world units."""
        return self.rows * self.cell_size

    def code_of(self, name: str) -> int:
        """The code of the terrain type called name."""
        for i, t in enumerate(self.types):
            if t.name == name:
                return i
        known = ", ".join(t.name for t in self.types)
        raise WorldError(f"unknown terrain type {name!r} (known: {known})")

    def cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, inside) of points xy (..., 2); rows/cols are clipped to the map."""
        xy = np.asarray(xy, dtype=float)
        col = np.floor(xy[..., 0] / self.cell_size).astype(np.int64)
        row = np.floor(xy[..., 1] / self.cell_size).astype(np.int64)
        inside = (col >= 0) & (col < self.cols) & (row >= 0) & (row < self.rows)
        return np.clip(row, 0, self.rows - 1), np.clip(col, 0, self.cols - 1), inside

    def codes_at(self, xy: np.ndarray) -> np.ndarray:
        """Terrain codes under points xy (..., 2); points off the map get -1."""
        row, col, inside = self.cells(xy)
        return np.where(inside, self.codes[row, col], -1)

    def codes_on_map(self, xy: np.ndarray) -> np.ndarray:
        """Terrain codes under points (n, 2) known to be on the map (e.g. living agents):
        a faster codes_at; points on the far edge count to the last cell."""
        col = np.minimum((xy[:, 0] // self.cell_size).astype(np.intp), self.cols - 1)
        row = np.minimum((xy[:, 1] // self.cell_size).astype(np.intp), self.rows - 1)
        return self.codes[np.maximum(row, 0), np.maximum(col, 0)]

    def code_at(self, x: float, y: float) -> int:
        """Terrain code at one point (-1 off the map); a scalar fast path of codes_at."""
        col, row = math.floor(x / self.cell_size), math.floor(y / self.cell_size)
        if 0 <= row < self.rows and 0 <= col < self.cols:
            return int(self.codes[row, col])
        return -1

    def cell_centre(self, row: int, col: int) -> tuple[float, float]:
        """The world coordinates of a cell's centre."""
        return ((col + 0.5) * self.cell_size, (row + 0.5) * self.cell_size)

    def impassable_mask(self) -> np.ndarray:
        """True for every cell no agent can enter."""
        return ~self.passable[self.codes]

    def to_rows(self) -> list[str]:
        """The map as strings of code characters, northernmost row first (as it looks)."""
        table = np.array(list(CODE_CHARS))
        return ["".join(table[line]) for line in self.codes[::-1]]

    @classmethod
    def from_rows(
        cls, rows: Sequence[str], types: Sequence[TerrainType], cell_size: float = 1.0
    ) -> Terrain:
        """Inverse of to_rows; raises WorldError naming the row and column of a bad character."""
        if not rows:
            raise WorldError("terrain has no rows")
        width = len(rows[0])
        lookup = {ch: i for i, ch in enumerate(CODE_CHARS[: len(types)])}
        codes = np.zeros((len(rows), width), dtype=np.int16)
        for i, line in enumerate(rows):
            if len(line) != width:
                raise WorldError(f"row {i} has {len(line)} cells, row 0 has {width}")
            for j, ch in enumerate(line):
                if ch not in lookup:
                    raise WorldError(
                        f"row {i}, column {j}: {ch!r} is not a terrain code "
                        f"(valid: {CODE_CHARS[: len(types)]!r})"
                    )
                codes[i, j] = lookup[ch]
        return cls(codes[::-1].copy(), types, cell_size)

    @classmethod
    def from_image(
        cls,
        path: str | Path,
        types: Sequence[TerrainType] = DEFAULT_TERRAIN_TYPES,
        cell_size: float = 1.0,
    ) -> Terrain:
        """Load a map image. Palette and grey images: pixel value = terrain code. RGB(A) images:
        each pixel's colour must equal a type's colour (rounded to 8 bit). Top of image = north."""
        pixels, _ = read_png(path)
        if pixels.ndim == 2:
            codes = pixels.astype(np.int16)
            bad = codes >= len(types)
            if bad.any():
                r, c = np.argwhere(bad)[0]
                raise WorldError(
                    f"{path}: pixel (x {c}, y {r}) has value {codes[r, c]}, but only terrain "
                    f"codes 0..{len(types) - 1} exist"
                )
        else:
            rgb = pixels[..., :3].astype(np.int32)
            palette = np.array([[round(v * 255) for v in t.colour] for t in types])
            match = (rgb[:, :, None, :] == palette[None, None, :, :]).all(axis=-1)
            found = match.any(axis=-1)
            if not found.all():
                r, c = np.argwhere(~found)[0]
                raise WorldError(
                    f"{path}: pixel (x {c}, y {r}) has colour {tuple(int(v) for v in rgb[r, c])}, "
                    "which is no terrain type's colour"
                )
            codes = match.argmax(axis=-1).astype(np.int16)
        return cls(codes[::-1].copy(), types, cell_size)

    def colour_image(self) -> np.ndarray:
        """An RGB uint8 image of the map (north on top), e.g. for a viewer or write_png."""
        palette = np.array([[round(v * 255) for v in t.colour] for t in self.types], np.uint8)
        return palette[self.codes[::-1]]
