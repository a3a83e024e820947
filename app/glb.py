"""Unlit, textured glTF quads and the colours viser's canvas shows for them, shared by the
world view (the terrain, opaque) and the editor (the links of a zoomed-out net, see-through).

viser's ``add_image`` draws a *transparent* quad with a linearly filtered, mipmapped
texture: with software WebGL every covered pixel is blended and sampled trilinearly, which
made the terrain the largest part of a world frame (docs/worldview.md). A glTF quad with an
unlit (KHR_materials_unlit) material and a nearest-filtered texture of one texel per cell
is opaque and samples one texel per pixel, and its cells stay sharp at any zoom without
upscaling the image.

viser's canvas tone-maps such materials (three.js ACES filmic, exposure 1; viser's own
image quad and point clouds are not tone-mapped), so the texture holds the colours that
come out as the terrain palette after that mapping (``precompensate``). Colours brighter
than the mapping can reach (about 226 of 255 per channel) come out at their closest.
"""

from __future__ import annotations

import io
import json
import struct
from functools import lru_cache
from typing import Literal

import numpy as np
from PIL import Image
from scipy.optimize import least_squares

# three.js's ACESFilmicToneMapping (sRGB -> AP1 with the RRT saturation, and back), rows
# as applied to a column vector.
_ACES_IN = np.array(
    [[0.59719, 0.35458, 0.04823], [0.07600, 0.90834, 0.01566], [0.02840, 0.13383, 0.83777]]
)
_ACES_OUT = np.array(
    [[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]]
)


def srgb_decode(c: np.ndarray) -> np.ndarray:
    """sRGB values in [0, 1] as linear ones (the sRGB transfer function, inverted)."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _encode(lin: np.ndarray) -> np.ndarray:
    lin = np.maximum(lin, 0.0)
    return np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)


def tone_mapped(srgb: np.ndarray) -> np.ndarray:
    """What the canvas shows (0-255 floats) for a texture colour ``srgb`` (0-255), (..., 3)."""
    c = srgb_decode(np.asarray(srgb, float) / 255.0) / 0.6
    c = c @ _ACES_IN.T
    c = (c * (c + 0.0245786) - 0.000090537) / (c * (0.983729 * c + 0.4329510) + 0.238081)
    return _encode(np.clip(c @ _ACES_OUT.T, 0.0, 1.0)) * 255.0


@lru_cache(maxsize=256)
def _inverse(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    target = np.array(rgb, float)
    fit = least_squares(lambda x: tone_mapped(x) - target, target, bounds=(0.0, 255.0))
    x = np.clip(np.round(fit.x), 0, 255)
    return int(x[0]), int(x[1]), int(x[2])


def precompensate(colours: np.ndarray) -> np.ndarray:
    """uint8 texture colours that the canvas shows as ``colours`` (uint8, (..., 3))."""
    c = np.asarray(colours, np.uint8)
    flat = c.reshape(-1, 3)
    uniq, inv = np.unique(flat, axis=0, return_inverse=True)
    out = np.array([_inverse(tuple(int(v) for v in u)) for u in uniq], np.uint8).reshape(-1, 3)
    return out[inv.reshape(-1)].reshape(c.shape)


def png_bytes(image: np.ndarray, compress_level: int = 6) -> bytes:
    """``image`` as a PNG file (``compress_level`` 1 is about twice as fast as the default,
    for images made anew at every zoom level)."""
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image, np.uint8)).save(
        buf, format="PNG", compress_level=compress_level
    )
    return buf.getvalue()


def quad_glb(
    image: np.ndarray,
    width: float,
    height: float,
    alpha: Literal["OPAQUE", "BLEND"] = "OPAQUE",
    compress_level: int = 6,
) -> bytes:
    """A glTF binary: one width × height quad in the xy plane from the origin, textured with
    ``image`` (rows from y = 0 up), unlit, nearest-filtered, double-sided; opaque, or with
    ``alpha="BLEND"`` blended by the alpha of an RGBA ``image``."""
    pos = np.array([[0, 0, 0], [width, 0, 0], [width, height, 0], [0, height, 0]], np.float32)
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float32)  # glTF v = 0 is image row 0
    idx = np.array([0, 1, 2, 0, 2, 3], np.uint16)
    chunks = [pos.tobytes(), uv.tobytes(), idx.tobytes(), png_bytes(image, compress_level)]
    views, blob = [], b""
    for data in chunks:
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        blob += data + b"\0" * (-len(data) % 4)
    nearest, clamp = 9728, 33071
    doc = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [
            {
                "primitives": [
                    {"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}
                ]
            }
        ],
        "materials": [
            {
                "pbrMetallicRoughness": {
                    "baseColorTexture": {"index": 0},
                    "metallicFactor": 0.0,
                    "roughnessFactor": 1.0,
                },
                "extensions": {"KHR_materials_unlit": {}},
                "doubleSided": True,
                "alphaMode": alpha,
            }
        ],
        "textures": [{"sampler": 0, "source": 0}],
        "samplers": [{"magFilter": nearest, "minFilter": nearest, "wrapS": clamp, "wrapT": clamp}],
        "images": [{"bufferView": 3, "mimeType": "image/png"}],
        "accessors": [
            {
                "bufferView": 0,
                "componentType": 5126,
                "count": 4,
                "type": "VEC3",
                "min": pos.min(axis=0).tolist(),
                "max": pos.max(axis=0).tolist(),
            },
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + 8 + len(blob)
    return (
        struct.pack("<III", 0x46546C67, 2, total)  # "glTF", version 2
        + struct.pack("<II", len(js), 0x4E4F534A)  # JSON chunk
        + js
        + struct.pack("<II", len(blob), 0x004E4942)  # BIN chunk
        + blob
    )
