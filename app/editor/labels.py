"""Which labels the canvas shows at a zoom, and where, so that none overlaps another (no viser).

Labels are drawn at screen size (viser's ``font_size_mode="screen"``: a 12 px em at
``font_screen_scale`` 1), so whether two labels overlap depends on the zoom only, not on where
the camera looks. ``place`` takes candidates in priority order and keeps each one whose box
(estimated conservatively from the text) overlaps no box kept before it; a candidate that does
not fit gets one more try with its short text, then is hidden. The full text is shown for the
selection (the highest priority).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EM_PX = 12.0  # viser's screen-mode em at font_screen_scale 1
CHAR_EM = 0.66  # an upper bound of the mean advance of the fonts viser's labels use
LINE_EM = 1.25
PAD_EM = 0.25  # viser pads the background by 0.2 line heights
GAP_PX = 2.0  # kept free between two labels

ANCHOR_X = {"left": 0.0, "center": -0.5, "right": -1.0}
ANCHOR_Y = {"top": -1.0, "center": -0.5, "bottom": 0.0}  # y up


@dataclass(frozen=True)
class Candidate:
    """A label that may be shown: its key, texts, anchor point (world) and anchor."""

    key: str
    text: str
    pos: tuple[float, float, float]
    anchor: str = "center-center"
    scale: float = 1.0
    short: str | None = None  # tried when ``text`` does not fit


def text_size_px(text: str, scale: float = 1.0) -> tuple[float, float]:
    """Width and height in CSS px of a label's padded box (an estimate from above)."""
    lines = text.split("\n")
    em = EM_PX * scale
    w = max(len(s) for s in lines) * CHAR_EM * em + PAD_EM * em
    h = len(lines) * LINE_EM * em + PAD_EM * em
    return w, h


def box(c: Candidate, text: str, wpp: float) -> tuple[float, float, float, float]:
    """The label's box (x0, y0, x1, y1) in world units at ``wpp`` world units per px."""
    w, h = text_size_px(text, c.scale)
    w, h = (w + GAP_PX) * wpp, (h + GAP_PX) * wpp
    ay, ax = c.anchor.split("-") if "-" in c.anchor else (c.anchor, c.anchor)
    x0 = c.pos[0] + ANCHOR_X.get(ax, -0.5) * w
    y0 = c.pos[1] + ANCHOR_Y.get(ay, -0.5) * h
    return x0, y0, x0 + w, y0 + h


def place(
    cands: list[Candidate], wpp: float, blocked: np.ndarray | None = None
) -> dict[str, tuple[str, tuple[float, float, float], str, float]]:
    """key -> (text, position, anchor, scale) of the candidates that fit, in priority order.

    ``blocked`` (k, 4) boxes (x0, y0, x1, y1) in world units are kept free too.
    """
    kept = np.zeros((0, 4)) if blocked is None else np.asarray(blocked, float).reshape(-1, 4)
    n_kept = len(kept)
    arr = np.zeros((max(16, len(cands) + n_kept), 4))  # the kept boxes, filled in order
    arr[:n_kept] = kept
    out: dict[str, tuple[str, tuple[float, float, float], str, float]] = {}
    for c in cands:
        for text in (c.text, c.short):
            if not text:
                continue
            b = box(c, text, wpp)
            k = arr[:n_kept]
            hit = (k[:, 0] < b[2]) & (b[0] < k[:, 2]) & (k[:, 1] < b[3]) & (b[1] < k[:, 3])
            if not hit.any():
                arr[n_kept] = b
                n_kept += 1
                out[c.key] = (text, c.pos, c.anchor, c.scale)
                break
    return out


def shorten(text: str, n: int = 12) -> str:
    """``text`` cut to ``n`` characters with an ellipsis (the first line only)."""
    first = text.split("\n")[0]
    return first if len(first) <= n else first[: n - 1] + "…"


def overlaps(boxes: np.ndarray) -> list[tuple[int, int]]:
    """Index pairs of boxes (x0, y0, x1, y1) that overlap (for tests and checks)."""
    b = np.asarray(boxes, float).reshape(-1, 4)
    out = []
    for i in range(len(b)):
        for j in range(i + 1, len(b)):
            if b[i, 0] < b[j, 2] and b[j, 0] < b[i, 2] and b[i, 1] < b[j, 3] and b[j, 1] < b[i, 3]:
                out.append((i, j))
    return out
