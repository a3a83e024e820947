"""The legend of node types (shape and colour) and link types (colour) as an image (Pillow).

viser's GUI markdown cannot draw coloured shapes, so the panel shows this picture; it is drawn
from the same style tables the canvas uses (``view.TYPE_STYLE``, ``view.LINK_COLORS``).
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .view import (
    LINK_COLORS,
    NATIVE_STYLE,
    NODESPACE_COLOR,
    SHAPES,
    TYPE_STYLE,
    activation_colors,
)

ROW = 22
BG = (255, 255, 255)
INK = (40, 40, 50)


def _shape(d: ImageDraw.ImageDraw, shape: str, cx: float, cy: float, r: float, fill: tuple) -> None:
    corners, rot = SHAPES[shape]
    ang = rot + np.linspace(0, 2 * np.pi, corners, endpoint=False)
    # image y grows downwards: mirror so the triangles point as on the canvas
    pts = [(cx + r * np.cos(a), cy - r * np.sin(a)) for a in ang]
    d.polygon(pts, fill=fill)


def legend_image(node_types: list[str] | None = None) -> np.ndarray:
    """An (H, W, 3) uint8 picture: node types left, link types and activation right."""
    font = ImageFont.load_default(size=12)
    nodes = [(t, *TYPE_STYLE[t]) for t in TYPE_STYLE]
    extra = [t for t in (node_types or []) if t not in TYPE_STYLE]
    if extra:
        nodes.append(("native / kernel", *NATIVE_STYLE))
    nodes.append(("node space", "square", NODESPACE_COLOR))
    links = list(LINK_COLORS.items())
    rows = max(len(nodes), len(links) + 3)  # links, then the colour map
    w, h = 300, rows * ROW + 10
    img = Image.new("RGB", (w, h), BG)
    d = ImageDraw.Draw(img)
    idle = tuple(int(c) for c in activation_colors(np.zeros(1))[0])
    for k, (name, shape, color) in enumerate(nodes):
        cy = 5 + k * ROW + ROW / 2
        _shape(d, shape, 14, cy, 8.5, tuple(color))
        if name != "node space":
            d.ellipse((14 - 4, cy - 4, 14 + 4, cy + 4), fill=idle)
        d.text((30, cy), name, fill=INK, font=font, anchor="lm")
    x0 = 160
    for k, (name, color) in enumerate(links):
        cy = 5 + k * ROW + ROW / 2
        d.line((x0, cy, x0 + 26, cy), fill=tuple(color), width=3)
        d.polygon([(x0 + 32, cy), (x0 + 25, cy - 4), (x0 + 25, cy + 4)], fill=tuple(color))
        d.text((x0 + 40, cy), name, fill=INK, font=font, anchor="lm")
    # the activation colour map, −1 … +1, drawn inside each node
    d.text(
        (x0, 5 + (len(links) + 0.5) * ROW), "activation (fill)", fill=INK, font=font, anchor="lm"
    )
    cy = 5 + (len(links) + 1.1) * ROW
    ramp = activation_colors(np.linspace(-1, 1, 100))
    for i, c in enumerate(ramp):
        d.line((x0 + i, cy, x0 + i, cy + 10), fill=tuple(int(v) for v in c))
    d.text((x0, cy + 14), "-1", fill=INK, font=font, anchor="lt")
    d.text((x0 + 50, cy + 14), "0", fill=INK, font=font, anchor="mt")
    d.text((x0 + 100, cy + 14), "+1", fill=INK, font=font, anchor="rt")
    return np.asarray(img, np.uint8)
