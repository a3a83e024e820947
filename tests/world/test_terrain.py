"""Terrain types, map text, images, painting."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from core.world import DEFAULT_TERRAIN_TYPES, Terrain, TerrainType, WorldError
from core.world.png import read_png, write_png

from .helpers import CODE, flat, make_world


def test_rows_are_written_north_first_and_read_back() -> None:
    codes = flat(3, 4)
    codes[2, 0] = CODE["rock"]  # north-west corner (row 2 = largest y)
    t = Terrain(codes)
    assert t.to_rows() == ["5000", "0000", "0000"]
    assert np.array_equal(Terrain.from_rows(t.to_rows(), DEFAULT_TERRAIN_TYPES).codes, codes)
    assert t.codes_at(np.array([[0.5, 2.5], [3.9, 0.0], [-0.1, 1.0]])).tolist() == [5, 0, -1]


@pytest.mark.parametrize(
    ("types", "message"),
    [
        ([TerrainType("grass"), TerrainType("grass")], "duplicate name"),
        ([TerrainType("Grass")], "bad name"),
        ([TerrainType("mud", locomotion=0.0)], "passable types need locomotion > 0"),
        ([TerrainType("mud", hazard=float("nan"))], "hazard"),
        ([TerrainType("mud", locomotion=1.5)], "locomotion must be in"),
    ],
)
def test_bad_terrain_types_are_refused(types: list[TerrainType], message: str) -> None:
    with pytest.raises(WorldError, match=message):
        Terrain(np.zeros((2, 2), int), types)


def test_bad_codes_and_names_are_refused() -> None:
    with pytest.raises(WorldError, match=r"\(row 1, col 0\) has code 9"):
        Terrain(np.array([[0, 0], [9, 0]]))
    with pytest.raises(WorldError, match="unknown terrain type 'lava'"):
        Terrain(flat()).code_of("lava")
    with pytest.raises(WorldError, match="integers"):
        Terrain(np.zeros((2, 2)))


def test_map_from_palette_and_rgb_images(tmp_path: Path) -> None:
    codes = np.array([[0, 1, 2], [3, 4, 7]])  # image rows: top = north
    palette = np.array([[round(v * 255) for v in t.colour] for t in DEFAULT_TERRAIN_TYPES])
    write_png(tmp_path / "p.png", codes.astype(np.uint8), palette)
    t = Terrain.from_image(tmp_path / "p.png")
    assert np.array_equal(t.codes, codes[::-1])
    write_png(tmp_path / "rgb.png", palette[codes].astype(np.uint8))
    assert np.array_equal(Terrain.from_image(tmp_path / "rgb.png").codes, codes[::-1])
    assert np.array_equal(t.colour_image(), palette[codes])


def test_bad_images_are_refused_naming_the_pixel(tmp_path: Path) -> None:
    write_png(tmp_path / "g.png", np.array([[0, 200]], np.uint8))
    with pytest.raises(WorldError, match=r"pixel \(x 1, y 0\) has value 200"):
        Terrain.from_image(tmp_path / "g.png")
    write_png(tmp_path / "c.png", np.array([[[1, 2, 3]]], np.uint8))
    with pytest.raises(WorldError, match=r"colour \(1, 2, 3\)"):
        Terrain.from_image(tmp_path / "c.png")
    (tmp_path / "x.png").write_bytes(b"GIF89a")
    with pytest.raises(WorldError, match="not a PNG"):
        read_png(tmp_path / "x.png")


def _png_with_filters(pixels: np.ndarray, filters: list[int]) -> bytes:
    """Encode grey pixels with the given PNG filter type per row (the decoder must undo it)."""
    prev = np.zeros(pixels.shape[1], np.int32)
    raw = b""
    for row, f in zip(pixels.astype(np.int32), filters, strict=True):
        out = []
        for i, x in enumerate(row):
            left = int(row[i - 1]) if i else 0
            up, ul = int(prev[i]), int(prev[i - 1]) if i else 0
            if f == 0:
                pred = 0
            elif f == 1:
                pred = left
            elif f == 2:
                pred = up
            elif f == 3:
                pred = (left + up) // 2
            else:
                p = left + up - ul
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                pred = left if pa <= pb and pa <= pc else (up if pb <= pc else ul)
            out.append((int(x) - pred) & 0xFF)
        raw += bytes([f]) + bytes(out)
        prev = row

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body))
            + kind
            + body
            + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
        )

    h, w = pixels.shape
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


@settings(max_examples=30, deadline=None)
@given(arrays(np.uint8, st.tuples(st.integers(1, 6), st.integers(1, 6))), st.data())
def test_png_reader_undoes_every_filter(tmp_path_factory, pixels: np.ndarray, data) -> None:
    filters = data.draw(st.lists(st.integers(0, 4), min_size=len(pixels), max_size=len(pixels)))
    path = tmp_path_factory.mktemp("png") / "f.png"
    path.write_bytes(_png_with_filters(pixels, filters))
    decoded, palette = read_png(path)
    assert palette is None and np.array_equal(decoded, pixels)


def test_painting_terrain_changes_physics_but_never_traps_an_agent() -> None:
    world = make_world()
    aid = world.add_agent(5.0, 5.0, locomotion="wheels")
    with pytest.raises(WorldError, match="would trap agent"):
        world.paint_terrain(5, 5, "cliff")
    assert world.terrain.codes[5, 5] == CODE["grass"]
    world.paint_terrain(5, 7, "cliff")  # x in [7, 8)
    world.set_wheels(aid, 1.0, 1.0)
    world.step(20)
    assert world.body(aid).x == pytest.approx(7.0 - 0.35, abs=0.006)
    with pytest.raises(WorldError, match="unknown terrain type"):
        world.paint_terrain(1, 1, "lava")
