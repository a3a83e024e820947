"""PNG maps through Pillow: what is read back equals what was written, for every mode the
terrain loader takes; images Pillow writes in other bit depths read as the same codes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from PIL import Image

from core.world import WorldError
from core.world.png import read_png, write_png


@settings(max_examples=25, deadline=None)
@given(
    arrays(np.uint8, st.tuples(st.integers(1, 9), st.integers(1, 9), st.sampled_from([1, 3, 4]))),
    st.booleans(),
)
def test_write_then_read_gives_the_same_pixels(tmp_path_factory, pixels, with_palette) -> None:
    path = tmp_path_factory.mktemp("png") / "x.png"
    if pixels.shape[2] == 1:  # grey, or palette indices
        pixels = pixels[:, :, 0]
        palette = np.arange(256 * 3, dtype=np.uint8).reshape(256, 3) if with_palette else None
    else:
        palette = None
    write_png(path, pixels, palette)
    got, got_palette = read_png(path)
    assert got.dtype == np.uint8 and np.array_equal(got, pixels)
    if palette is None:
        assert got_palette is None
    else:
        assert np.array_equal(got_palette[: len(palette)], palette)


def test_low_bit_depth_images_read_as_codes(tmp_path: Path) -> None:
    codes = np.array([[0, 1, 2], [3, 1, 0]], np.uint8)
    img = Image.fromarray(codes)
    img.putpalette([0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0, 255])
    img.save(tmp_path / "p4.png", bits=2)  # a 2-bit palette file, as small editors write them
    got, palette = read_png(tmp_path / "p4.png")
    assert np.array_equal(got, codes) and palette[:4].tolist() == [
        [0, 0, 0], [255, 0, 0], [0, 255, 0], [0, 0, 255],
    ]  # fmt: skip
    Image.fromarray(np.array([[True, False]])).save(tmp_path / "b.png")  # 1-bit
    assert read_png(tmp_path / "b.png")[0].tolist() == [[1, 0]]


def test_unreadable_files_are_refused_naming_the_file(tmp_path: Path) -> None:
    Image.fromarray(np.array([[1, 2]], np.uint16)).save(tmp_path / "16.png")
    with pytest.raises(WorldError, match=r"16\.png: unsupported PNG \(mode I;16"):
        read_png(tmp_path / "16.png")
    write_png(tmp_path / "ok.png", np.zeros((40, 40, 3), np.uint8) + 7)
    (tmp_path / "cut.png").write_bytes((tmp_path / "ok.png").read_bytes()[:60])
    with pytest.raises(WorldError, match=r"cut\.png: cannot read PNG"):
        read_png(tmp_path / "cut.png")
    with pytest.raises(WorldError, match=r"nothing\.png: cannot read PNG"):
        read_png(tmp_path / "nothing.png")
    with pytest.raises(WorldError, match=r"shape \(2, 2, 2\)"):
        write_png(tmp_path / "bad.png", np.zeros((2, 2, 2)))
    assert not (tmp_path / "bad.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["16.png", "cut.png", "ok.png"]
