"""Flat-coloured triangles as one unlit glTF mesh (viser's ``add_glb``).

viser's own meshes are lit (``standard``, ``toon3``, ``toon5``); a glTF material with
``KHR_materials_unlit`` becomes three.js's plain ``MeshBasicMaterial``, the cheapest fragment
shader there is. For thin triangles in a software-GL browser the shader is most of their
cost (each pixel row of a 1-2 px wide link shades a 2×2 quad, four samples each): 3,000 link
wedges cost 42 instead of 74 ms of GPU-process CPU per frame (medians of six interleaved
3 s windows, against 39 ms for the page without them). Colours are per vertex, so every link
type is one draw call.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import trimesh
from trimesh.exchange.gltf import export_glb

UNLIT = "KHR_materials_unlit"


def srgb_decode(c: np.ndarray) -> np.ndarray:
    """sRGB values in [0, 1] as linear ones (the sRGB transfer function, inverted)."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def srgb_to_linear(rgb: np.ndarray) -> np.ndarray:
    """uint8 sRGB colours as uint8 linear ones (glTF vertex colours are linear; three.js
    shows them as the sRGB colour they came from, to within one or two levels)."""
    return np.round(255.0 * srgb_decode(np.asarray(rgb, float) / 255.0)).astype(np.uint8)


def _unlit(tree: dict[str, Any]) -> None:
    """Give every primitive one unlit, double-sided white material (the vertex colours show)."""
    tree["materials"] = [
        {
            "pbrMetallicRoughness": {
                "baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                "metallicFactor": 0.0,
                "roughnessFactor": 1.0,
            },
            "doubleSided": True,
            "extensions": {UNLIT: {}},
        }
    ]
    for mesh in tree.get("meshes", []):
        for prim in mesh["primitives"]:
            prim["material"] = 0
    tree["extensionsUsed"] = sorted({*tree.get("extensionsUsed", []), UNLIT})


def unlit_glb(vertices: np.ndarray, faces: np.ndarray, colors: np.ndarray) -> bytes:
    """A GLB of one unlit mesh: ``vertices`` (V, 3), ``faces`` (F, 3), sRGB ``colors``
    (V, 3) uint8 per vertex. Coordinates are kept as they are (viser's scene frame)."""
    v = np.asarray(vertices, np.float32).reshape(-1, 3)
    rgba = np.c_[srgb_to_linear(np.asarray(colors).reshape(-1, 3)), np.full(len(v), 255)]
    mesh = trimesh.Trimesh(
        v, np.asarray(faces, np.int64).reshape(-1, 3), vertex_colors=rgba, process=False
    )
    return export_glb(mesh, include_normals=False, tree_postprocessor=_unlit)
