"""PNG terrain maps read and written with Pillow, as numpy arrays (row 0 = top of the image)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from .errors import WorldError

# Pillow modes we hand on unchanged; 1-bit images become 0/1 grey values.
_MODES = {"L", "P", "RGB", "RGBA", "LA"}


def read_png(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Read a PNG; return (pixels, palette).

    pixels is uint8 with shape (rows, cols) for grey, 1-bit and palette images (palette images:
    the palette index), (rows, cols, channels) otherwise; row 0 is the top of the image.
    palette is an (n, 3) uint8 array for palette images, else None. 16-bit images are refused.
    """
    try:
        with Image.open(path, formats=["PNG"]) as img:
            mode = img.mode
            if mode == "1":
                return np.asarray(img, dtype=np.uint8), None
            if mode not in _MODES:
                raise WorldError(
                    f"{path}: unsupported PNG (mode {mode}); 1-, 2-, 4- and 8-bit grey, palette, "
                    "RGB and RGBA images are read"
                )
            pixels = np.array(img, dtype=np.uint8)
            palette = None
            if mode == "P":
                raw = img.getpalette() or []
                palette = np.asarray(raw, dtype=np.uint8).reshape(-1, 3)
    except UnidentifiedImageError:
        raise WorldError(f"{path}: not a PNG file") from None
    except Image.DecompressionBombError as exc:
        raise WorldError(f"{path}: image too large ({exc})") from None
    except (OSError, SyntaxError, ValueError) as exc:  # missing, truncated or corrupt
        raise WorldError(f"{path}: cannot read PNG ({exc})") from None
    return pixels, palette


def write_png(path: str | Path, pixels: np.ndarray, palette: np.ndarray | None = None) -> None:
    """Write uint8 pixels (rows, cols) grey/palette or (rows, cols, 3|4) RGB(A); row 0 on top.

    The file is replaced atomically (written next to it, then renamed).
    """
    pixels = np.ascontiguousarray(pixels, dtype=np.uint8)
    if not (pixels.ndim == 2 or (pixels.ndim == 3 and pixels.shape[2] in (3, 4))):
        raise WorldError(f"cannot write an image of shape {pixels.shape}")
    img = Image.fromarray(pixels)  # L, RGB or RGBA from the shape
    if palette is not None and pixels.ndim == 2:
        img.putpalette(np.asarray(palette, dtype=np.uint8).reshape(-1, 3).ravel().tolist())
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    try:
        img.save(tmp, format="PNG", optimize=True)
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)
