"""A zoomed-out net's links and node dots drawn into one image, shown as one textured quad.

When nodes are dots, links are thousands of 1-2 px wedges. In a software-GL browser every
thin triangle costs far more than its pixels (each pixel row shades a 2×2 quad, and every
triangle is set up): 3,000 wedges as one unlit mesh still cost about as much per frame as
the whole near-empty page. The canvas redraws everything whenever a colour changes (every
step of a running net), but the links and the type-coloured node dots of a dots-level net
change only with the layout or the zoom level. So they are drawn here once, on the server
(Pillow, supersampled for smooth edges), into an image of about one texel per screen pixel,
and the browser draws one quad that samples one texel per pixel, whatever the number of
links and nodes; only the activity dots inside the node dots, recoloured every step, stay a
point cloud.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw

MAX_TEXELS = 2048  # per side (zoomed in further than this, texels grow beyond a pixel)
SUPERSAMPLE = 2  # subpixels per texel per side: edge texels show their coverage as alpha


@dataclass(frozen=True)
class LinkImage:
    """An RGBA image of triangles and discs and where it lies: texel row 0 starts at
    ``origin``'s y."""

    rgba: np.ndarray  # (rows, columns, 4) uint8, colours not premultiplied
    origin: tuple[float, float]  # world xy of the image's corner at texel (0, 0)
    size: tuple[float, float]  # world width and height the image covers
    texel: float  # world units per texel


def triangles_image(
    tri: np.ndarray,
    colors: np.ndarray,
    texel: float,
    discs: np.ndarray | None = None,
    radius: float = 0.0,
    disc_colors: np.ndarray | None = None,
    max_texels: int = MAX_TEXELS,
    ss: int = SUPERSAMPLE,
) -> LinkImage:
    """Filled triangles ``tri`` (N, 3, 2) in world units, ``colors`` (N, 3) uint8 each (later
    ones on top), then discs of ``radius`` around ``discs`` (M, 2) in ``disc_colors``
    (M, 3) on top of them, drawn at ``texel`` world units per texel (coarser if the image
    would have more than ``max_texels`` on a side), with a margin of at least two texels,
    on a grid of whole texels."""
    tri = np.asarray(tri, float).reshape(-1, 3, 2)
    centres = np.zeros((0, 2)) if discs is None else np.asarray(discs, float).reshape(-1, 2)
    pts = np.r_[tri.reshape(-1, 2), centres - radius, centres + radius]
    if not len(pts) or not np.isfinite(pts).all() or texel <= 0:
        raise ValueError("triangles_image needs a finite triangle or disc and texel > 0")
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    texel = max(float(texel), float((hi - lo).max()) / (max_texels - 4))
    lo = (np.floor(lo / texel) - 2) * texel  # on the texel grid: the same grid at every redraw
    cols, rows = (math.ceil(float(e) / texel) + 2 for e in hi + 2 * texel - lo)
    cols, rows = min(cols, max_texels), min(rows, max_texels)
    # Opaque triangles on transparent black: the RGB channels are premultiplied by the
    # coverage (0 or 1 per subpixel), so a box average of each channel is the texel's
    # coverage and its premultiplied colour.
    big = Image.new("RGBA", (cols * ss, rows * ss), (0, 0, 0, 0))
    draw = ImageDraw.Draw(big)
    # Pillow fills every pixel a polygon touches (pixel i covering [i, i + 1)): a shape
    # comes out up to a subpixel wider than it is, which thin links can take.
    px = (tri - lo) * (ss / texel)
    rgb8 = np.asarray(colors, np.uint8).reshape(-1, 3).tolist()
    for t, c in zip(px.tolist(), rgb8, strict=True):
        draw.polygon([tuple(p) for p in t], fill=(c[0], c[1], c[2], 255))
    if len(centres):
        cs = (centres - lo) * (ss / texel)
        rr = radius * ss / texel
        dc = np.asarray(disc_colors, np.uint8).reshape(-1, 3).tolist()
        for (x, y), c in zip(cs.tolist(), dc, strict=True):
            draw.ellipse((x - rr, y - rr, x + rr, y + rr), fill=(c[0], c[1], c[2], 255))
    r, g, b, a = big.split()
    rgb = np.asarray(Image.merge("RGB", (r, g, b)).reduce(ss), np.float32)
    alpha = np.asarray(a.reduce(ss))
    out = np.empty((rows, cols, 4), np.uint8)
    unpremultiply = 255.0 / np.maximum(alpha, 1).astype(np.float32)
    out[..., :3] = np.minimum(rgb * unpremultiply[..., None] + 0.5, 255.0)
    out[..., 3] = alpha
    return LinkImage(out, (float(lo[0]), float(lo[1])), (cols * texel, rows * texel), texel)
