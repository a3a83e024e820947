"""A tiny PNG reader and writer (8-bit, non-interlaced) so terrain maps need no image library."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from .errors import WorldError

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}  # colour type -> samples per pixel


def read_png(path: str | Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Read an 8-bit PNG; return (pixels, palette).

    pixels has shape (rows, cols) for grey and palette images, (rows, cols, channels) otherwise;
    row 0 is the top of the image. palette is an (n, 3) uint8 array for palette images, else None.
    """
    data = Path(path).read_bytes()
    if not data.startswith(_SIGNATURE):
        raise WorldError(f"{path}: not a PNG file")
    pos = len(_SIGNATURE)
    header: tuple[int, ...] | None = None
    palette: np.ndarray | None = None
    idat = bytearray()
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if len(body) != length:
            raise WorldError(f"{path}: truncated {kind!r} chunk")
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"PLTE":
            palette = np.frombuffer(body, dtype=np.uint8).reshape(-1, 3).copy()
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    if header is None:
        raise WorldError(f"{path}: no IHDR chunk")
    width, height, depth, ctype, _, _, interlace = header
    if depth != 8 or ctype not in _CHANNELS or interlace != 0:
        raise WorldError(
            f"{path}: unsupported PNG (bit depth {depth}, colour type {ctype}, interlace "
            f"{interlace}); only 8-bit non-interlaced images are read"
        )
    if ctype == 3 and palette is None:
        raise WorldError(f"{path}: palette image without PLTE chunk")
    channels = _CHANNELS[ctype]
    try:
        raw = zlib.decompress(bytes(idat))
    except zlib.error as exc:
        raise WorldError(f"{path}: corrupt image data ({exc})") from None
    stride = width * channels
    if len(raw) != height * (stride + 1):
        raise WorldError(f"{path}: image data has the wrong size for {width}x{height}")
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int32)
    for row in range(height):
        start = row * (stride + 1)
        ftype = raw[start]
        line = np.frombuffer(raw, dtype=np.uint8, count=stride, offset=start + 1).astype(np.int32)
        line = _unfilter(ftype, line, prev, channels, path)
        out[row] = line
        prev = line
    pixels = out.reshape(height, width) if channels == 1 else out.reshape(height, width, channels)
    return pixels, palette


def _unfilter(ftype: int, line: np.ndarray, prev: np.ndarray, bpp: int, path: object) -> np.ndarray:
    if ftype == 0:
        return line
    if ftype == 2:
        return (line + prev) & 0xFF
    if ftype not in (1, 3, 4):
        raise WorldError(f"{path}: unknown PNG filter type {ftype}")
    # Sub, Average and Paeth depend on the already decoded bytes to the left: sequential.
    res = line.copy()
    for i in range(len(res)):
        left = int(res[i - bpp]) if i >= bpp else 0
        up = int(prev[i])
        if ftype == 1:
            res[i] = (res[i] + left) & 0xFF
        elif ftype == 3:
            res[i] = (res[i] + (left + up) // 2) & 0xFF
        else:
            up_left = int(prev[i - bpp]) if i >= bpp else 0
            p = left + up - up_left
            pa, pb, pc = abs(p - left), abs(p - up), abs(p - up_left)
            pred = left if pa <= pb and pa <= pc else (up if pb <= pc else up_left)
            res[i] = (res[i] + pred) & 0xFF
    return res


def write_png(path: str | Path, pixels: np.ndarray, palette: np.ndarray | None = None) -> None:
    """Write uint8 pixels (rows, cols) grey/palette or (rows, cols, 3|4) RGB(A); row 0 on top."""
    pixels = np.asarray(pixels, dtype=np.uint8)
    if pixels.ndim == 2:
        ctype = 3 if palette is not None else 0
    elif pixels.ndim == 3 and pixels.shape[2] in (3, 4):
        ctype = 2 if pixels.shape[2] == 3 else 6
    else:
        raise WorldError(f"cannot write an image of shape {pixels.shape}")
    height, width = pixels.shape[:2]
    rows = pixels.reshape(height, -1)
    raw = b"".join(b"\x00" + rows[r].tobytes() for r in range(height))

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    out = _SIGNATURE + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, ctype, 0, 0, 0))
    if palette is not None:
        out += chunk(b"PLTE", np.asarray(palette, dtype=np.uint8).reshape(-1, 3).tobytes())
    out += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    Path(path).write_bytes(out)
