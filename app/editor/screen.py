"""Screen terms of the editor's top-down camera, computed without viser: the level of detail
at a zoom (what is drawn, and sizes that keep a minimum on screen) and the projection
between the camera's screen and the ground plane (clicks, box selection).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .view import Layout

# ---------------------------------------------------------------------------- level of detail
MIN_BODY_PX = 4.0  # node bodies are never drawn smaller than this radius on screen
MIN_LINK_PX = 1.2  # nor links thinner
MIN_PORT_PX = 2.0  # nor ports (when drawn) smaller than this half side
PORTS_PX = 9.0  # ports and their values from this node radius on screen
HEADS_PX = 4.0  # arrowheads from here (below: plain wedges)
DOTS_PX = 5.0  # below this node radius on screen, bodies are dots (one vertex each)
NODE_LABELS_PX = 5.0  # node names from here (selected nodes are always labelled)
WEIGHT_LABELS_PX = 12.0  # link weights from here


@dataclass(frozen=True)
class Detail:
    """What the canvas draws at one zoom: sizes in world units that keep a minimum size on
    screen, and which details are shown (``detail``)."""

    wpp: float  # world units per CSS pixel
    body: float  # drawn node radius
    port: float  # drawn half side of a port
    ports: bool
    heads: bool
    node_labels: bool
    weight_labels: bool
    link_min: float  # the thinnest link, in world units
    dots: bool = False  # bodies drawn as dots in the type's colour (too small for shapes)

    @property
    def level(self) -> tuple[bool, bool, bool, bool, bool, float, float]:
        """What changes the drawing (sizes rounded so that small zooms redraw nothing)."""
        return (
            self.dots,
            self.ports,
            self.heads,
            self.node_labels,
            self.weight_labels,
            round(float(np.log2(self.body)), 1),
            round(float(np.log2(self.wpp)) * 4) / 4,
        )


def world_per_px(height: float, fov: float, image_height: int) -> float:
    """World units per CSS pixel on the ground plane of a top-down camera ``height`` above
    it with vertical field of view ``fov`` (radians) in an ``image_height`` px tall canvas."""
    return float(2 * abs(height) * np.tan(fov / 2) / max(1, image_height))


def detail(lay: Layout, wpp: float | None) -> Detail:
    """The level of detail for ``lay`` at ``wpp`` world units per pixel (None: everything,
    at the layout's own sizes)."""
    r = lay.r
    if wpp is None or not np.isfinite(wpp) or wpp <= 0:
        return Detail(r / 20, r, lay.port, True, True, True, True, 0.0)
    r_px = r / wpp
    return Detail(
        wpp=wpp,
        body=max(r, MIN_BODY_PX * wpp),
        port=max(lay.port, MIN_PORT_PX * wpp),
        ports=r_px >= PORTS_PX,
        heads=r_px >= HEADS_PX,
        node_labels=r_px >= NODE_LABELS_PX,
        weight_labels=r_px >= WEIGHT_LABELS_PX,
        link_min=MIN_LINK_PX * wpp,
        dots=r_px < DOTS_PX,
    )


# ---------------------------------------------------------------------------- camera and ground
def ground_point(
    origin: tuple[float, ...], direction: tuple[float, ...]
) -> tuple[float, float] | None:
    """Where a camera ray meets the z = 0 plane."""
    o, d = np.asarray(origin, float), np.asarray(direction, float)
    if abs(d[2]) < 1e-12:
        return None
    t = -o[2] / d[2]
    if t < 0:
        return None
    x = o + t * d
    return float(x[0]), float(x[1])


def _quat_to_matrix(wxyz: tuple[float, ...]) -> np.ndarray:
    w, x, y, z = np.asarray(wxyz, float) / np.linalg.norm(wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def project(
    points: np.ndarray,
    wxyz: tuple[float, ...],
    position: tuple[float, ...],
    fov: float,
    aspect: float,
) -> np.ndarray:
    """World xy points (z = 0) to normalised OpenCV screen coordinates of a viser camera."""
    P = np.c_[np.asarray(points, float).reshape(-1, 2), np.zeros(len(points))]
    R = _quat_to_matrix(wxyz)  # camera-to-world, OpenCV camera axes (+z forward, +y down)
    c = (P - np.asarray(position, float)) @ R
    z = np.where(np.abs(c[:, 2]) < 1e-12, 1e-12, c[:, 2])
    uv = c[:, :2] / z[:, None] / np.tan(fov / 2)
    uv[:, 0] /= aspect
    return (1 + uv) / 2


def in_rect(uv: np.ndarray, lo: tuple[float, float], hi: tuple[float, float]) -> np.ndarray:
    lo_a = np.minimum(lo, hi)
    hi_a = np.maximum(lo, hi)
    return np.all((uv >= lo_a) & (uv <= hi_a), axis=1)
