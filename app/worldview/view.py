"""What the world canvas shows, computed without viser: images, instance arrays, hit-testing.

The world is drawn top-down in the app's shared scene, shifted by ``ORIGIN`` so it never
overlaps the node-net editor's canvas (the editor draws nets around the scene origin).
Scene x = ORIGIN[0] + world x, scene y = ORIGIN[1] + world y; z is up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.editor.screen import ground_point as scene_ground_point
from app.editor.view import polygon
from app.glb import precompensate
from core.world import World

ORIGIN = np.array([-1000.0, 0.0])
# Object shapes by Gestalt (first seen, first served): corners and rotation of a flat polygon.
# Software WebGL (SwiftShader) pays per triangle on every re-render, and most objects are a
# few pixels wide, so the disc is a 12-gon and the agent body too (round at any zoom used).
DISC_CORNERS = 12
GESTALT_SHAPES: tuple[tuple[int, float], ...] = (
    (DISC_CORNERS, 0.0),  # disc
    (3, np.pi / 2),  # triangle
    (4, np.pi / 4),  # square
    (4, 0.0),  # diamond
    (5, np.pi / 2),  # pentagon
    (6, 0.0),  # hexagon
    (8, np.pi / 8),  # octagon
)
BAR_NAMES = ("food", "water", "integrity")
BAR_COLOURS = np.array([[235, 150, 40], [60, 140, 235], [70, 200, 90]], np.uint8)
# Motivated agents' extra bars: urges competence, certainty, affiliation; then the modulators
# activation, resolution, selection threshold, securing level.
EXTRA_COLOURS = np.array(
    [
        [200, 110, 220],
        [230, 220, 80],
        [90, 220, 220],
        [240, 90, 90],
        [150, 150, 255],
        [255, 170, 200],
        [170, 230, 120],
    ],
    np.uint8,
)
BAR_W, BAR_H, BAR_GAP = 1.0, 0.11, 0.14
AGENT_COLOURS = {
    "grid": (250, 250, 250),
    "wheels": (250, 220, 120),
    "dead": (90, 90, 90),
}
Z_TERRAIN, Z_OBJECT, Z_AGENT, Z_BAR = 0.0, 0.02, 0.08, 0.1
# Level of detail (docs/worldview.md): shapes, agents with a nose and every agent's bars
# from DETAIL_PPU screen pixels per world unit on (a cell of 1 unit is 16 px); below
# DETAIL_PPU_OFF, dots, arrowhead agents and only the selected agents' bars, drawn at least
# MIN_BAR_PX wide. Between the two the level stays as it was, so a zoom near the threshold
# does not flip it back and forth.
DETAIL_PPU, DETAIL_PPU_OFF, MIN_BAR_PX = 16.0, 13.0, 60.0


def detailed(wpp: float, was: bool = True) -> bool:
    """Whether a view of ``wpp`` world units per pixel is drawn in detail (``was``: the
    level so far)."""
    if not np.isfinite(wpp) or wpp <= 0:
        return True
    return 1.0 / wpp >= (DETAIL_PPU_OFF if was else DETAIL_PPU)


def selected_bar_scale(wpp: float, detail: bool) -> float:
    """How much the selected agent's bars are enlarged: at full-map zoom (no detail) they
    are drawn at least MIN_BAR_PX pixels wide, so they and their label can be read."""
    if detail or not np.isfinite(wpp) or wpp <= 0:
        return 1.0
    return float(max(1.0, MIN_BAR_PX * wpp / BAR_W))


def agent_mesh() -> tuple[np.ndarray, np.ndarray]:
    """A unit disc with a pointed nose along +x (heading 0 = east)."""
    v, f = polygon(DISC_CORNERS, 0.0)
    nose = np.array([[1.7, 0.0, 0.001], [0.5, 0.6, 0.001], [0.5, -0.6, 0.001]], np.float32)
    n = len(v)
    return np.r_[v, nose], np.r_[f, [[n, n + 1, n + 2]]].astype(np.uint32)


def dart_mesh() -> tuple[np.ndarray, np.ndarray]:
    """An arrowhead along +x, about a unit disc's size: an agent at full-map zoom (2
    triangles instead of 11, and the heading still shows)."""
    v = np.array([[1.5, 0, 0], [-0.9, 0.95, 0], [-0.35, 0, 0], [-0.9, -0.95, 0]], np.float32)
    return v, np.array([[0, 1, 2], [0, 2, 3]], np.uint32)


def ring_mesh(inner: float = 0.8, corners: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """A unit ring (selection halo)."""
    a = np.linspace(0, 2 * np.pi, corners, endpoint=False)
    outer = np.c_[np.cos(a), np.sin(a), np.zeros(corners)]
    v = np.r_[outer, inner * outer].astype(np.float32)
    f = []
    for i in range(corners):
        j = (i + 1) % corners
        f += [[i, j, corners + i], [j, corners + j, corners + i]]
    return v, np.array(f, np.uint32)


def bar_mesh() -> tuple[np.ndarray, np.ndarray]:
    """A unit rectangle from x = 0 to 1, y = −½ to ½: scaled in x it grows to the right."""
    v = np.array([[0, -0.5, 0], [1, -0.5, 0], [1, 0.5, 0], [0, 0.5, 0]], np.float32)
    return v, np.array([[0, 1, 2], [0, 2, 3]], np.uint32)


def z_rotation(angles: np.ndarray) -> np.ndarray:
    """wxyz quaternions for rotations about +z."""
    h = np.asarray(angles, float) / 2
    z = np.zeros_like(h)
    return np.c_[np.cos(h), z, z, np.sin(h)]


def to_scene(xy: np.ndarray, z: float) -> np.ndarray:
    xy = np.asarray(xy, float).reshape(-1, 2)
    return np.c_[xy + ORIGIN, np.full(len(xy), z)].astype(np.float32)


def from_scene(x: float, y: float) -> tuple[float, float]:
    return float(x - ORIGIN[0]), float(y - ORIGIN[1])


def ground_point(
    origin: tuple[float, ...], direction: tuple[float, ...]
) -> tuple[float, float] | None:
    """Where a camera ray meets the z = 0 plane, in world coordinates."""
    p = scene_ground_point(origin, direction)
    return None if p is None else from_scene(*p)


# ---------------------------------------------------------------------------- terrain
def _palette(world: World) -> np.ndarray:
    """The terrain types' colours as uint8 RGB, by terrain code."""
    return np.round(np.array([ty.colour for ty in world.terrain.types]) * 255).astype(np.uint8)


def terrain_texture(world: World) -> tuple[np.ndarray, float, float]:
    """The terrain as one texel per cell (row 0 = the south edge), in the colours that the
    canvas shows as the terrain palette (see glb.py), and its size in world units."""
    t = world.terrain
    texels = precompensate(_palette(world))[t.codes]
    return np.ascontiguousarray(texels), float(t.width), float(t.height)


def ground_colours(world: World, xy: np.ndarray) -> np.ndarray:
    """The terrain colour (uint8) under each world point ``xy`` (N, 2)."""
    t = world.terrain
    palette = _palette(world)
    cell = np.floor(np.asarray(xy, float).reshape(-1, 2) / t.cell_size).astype(int)
    c = np.clip(cell[:, 0], 0, t.cols - 1)
    r = np.clip(cell[:, 1], 0, t.rows - 1)
    return palette[t.codes[r, c]]


# ---------------------------------------------------------------------------- objects
@dataclass
class ObjectGroup:
    """The objects of one Gestalt: one batched mesh."""

    gestalt: str
    shape: tuple[int, float]
    ids: np.ndarray
    positions: np.ndarray  # (N, 3) scene
    scales: np.ndarray  # (N,)
    colours: np.ndarray  # (N, 3) uint8
    opacities: np.ndarray  # (N,)
    ground: np.ndarray  # (N, 3) uint8: the terrain colour under each object

    def blended(self) -> np.ndarray:
        """The colours as drawn with their opacities over the terrain (an opaque stand-in
        for a faint object: what opacity 0.25 would show)."""
        a = self.opacities[:, None]
        return np.round(a * self.colours + (1 - a) * self.ground).astype(np.uint8)


def object_groups(world: World) -> list[ObjectGroup]:
    """One group per Gestalt (including empty ones, so handles stay stable)."""
    v = world.objects_view()
    n = len(v["id"])
    depth = np.zeros(n, int)
    for i, p in enumerate(v["parent"]):
        if p >= 0:
            depth[i] = depth[p] + 1
    col = np.clip(np.round(np.asarray(v["colour"]).reshape(n, 3) * 255), 0, 255).astype(np.uint8)
    # Used-up resources (an eaten nut) are not perceivable: drawn faint, not hidden.
    opac = np.where(v["perceivable"], 1.0, 0.25).astype(np.float32)
    out = []
    for g, name in enumerate(world.gestalts):
        m = np.flatnonzero(v["gestalt"] == g + 1)
        pos = to_scene(v["pos"][m], Z_OBJECT)
        pos[:, 2] += 0.01 * depth[m]  # parts above their parents
        out.append(
            ObjectGroup(
                name,
                GESTALT_SHAPES[g % len(GESTALT_SHAPES)],
                v["id"][m].copy(),
                pos,
                np.asarray(v["radius"])[m].astype(np.float32),
                col[m],
                opac[m],
                ground_colours(world, v["pos"][m]),
            )
        )
    return out


# ---------------------------------------------------------------------------- agents
@dataclass
class AgentFrame:
    """Everything drawn for the agents at one tick."""

    tick: int
    ids: np.ndarray
    positions: np.ndarray  # (N, 3) scene
    wxyzs: np.ndarray  # (N, 4)
    colours: np.ndarray  # (N, 3) uint8
    bar_positions: np.ndarray  # (N*B, 3) left ends of the bars
    bar_scales: np.ndarray  # (N*B, 3)
    bar_colours: np.ndarray  # (N*B, 3)
    back_positions: np.ndarray  # (N*B, 3) the full-length backgrounds
    world_pos: np.ndarray  # (N, 2) world coordinates
    levels: np.ndarray  # (N, 3)
    bar_agent: np.ndarray  # (N*B,) the id of the agent each bar belongs to
    bar_scale: float = 1.0  # the bars' enlargement (agent_frame)


def agent_frame(
    world: World, extra_bars: np.ndarray | None = None, bar_scale: float = 1.0
) -> AgentFrame:
    """Agents with heading, and bars above each: the demands (1 − level: food, water,
    integrity, the urges of a body) and then any ``extra_bars`` (N, k) values in [0, 1]
    (motivated agents: cognitive and social urges, modulators). NaN values draw no bar, so
    agents without motivation show only their three demands. ``bar_scale`` enlarges the
    bars and their spacing (the selected agent's bars at full-map zoom)."""
    v = world.agents_view()
    n = len(v["id"])
    r = world.config.agent_radius
    pos = to_scene(v["pos"], Z_AGENT)
    col = np.array(
        [
            AGENT_COLOURS["dead" if not a else ("wheels" if m else "grid")]
            for a, m in zip(v["alive"], v["locomotion"], strict=True)
        ],
        np.uint8,
    ).reshape(n, 3)
    demands = np.clip(1.0 - v["levels"], 0.0, 1.0).reshape(n, 3)
    vals = demands if extra_bars is None or n == 0 else np.c_[demands, extra_bars]
    b = vals.shape[1]
    k = np.tile(np.arange(b), n)
    flat = vals.reshape(-1)
    keep = np.isfinite(flat)
    # Bars stack upwards from the agent: the extra bars first in thinner rows (the first
    # extra topmost), then the three demands with food on top.
    ne = b - 3
    s = float(bar_scale)
    thin = 0.6 * BAR_GAP * s
    lift = np.where(k < 3, ne * thin + (2 - k) * BAR_GAP * s, (b - 1 - k) * thin)
    height = np.where(k < 3, BAR_H, 0.6 * BAR_H) * s
    base = (
        np.repeat(v["pos"], b, axis=0) + np.c_[np.full(n * b, -BAR_W * s / 2), r + 0.2 * s + lift]
    )
    owner = np.repeat(v["id"], b)
    base, flat, k, height, owner = base[keep], flat[keep], k[keep], height[keep], owner[keep]
    m = len(flat)
    bar_pos = to_scene(base, Z_BAR + 0.005)
    back = to_scene(base, Z_BAR)
    lens = np.clip(flat, 0.0, 1.0) * BAR_W * s
    scales = np.c_[np.maximum(lens, 1e-3), height, np.ones(m)].astype(np.float32)
    palette = np.r_[BAR_COLOURS, EXTRA_COLOURS[: max(0, b - 3)]].astype(np.uint8)
    return AgentFrame(
        tick=int(world.tick),
        ids=v["id"].copy(),
        positions=pos,
        wxyzs=z_rotation(v["heading"]).astype(np.float32),
        colours=col,
        bar_positions=bar_pos,
        bar_scales=scales,
        bar_colours=palette[k] if m else np.zeros((0, 3), np.uint8),
        back_positions=back,
        world_pos=v["pos"].copy(),
        levels=v["levels"].copy(),
        bar_agent=owner.astype(np.int64),
        bar_scale=s,
    )


# ---------------------------------------------------------------------------- hits
@dataclass(frozen=True)
class Hit:
    kind: str  # "agent" | "object" | "ground" | "outside"
    id: int | None = None


def hit_test(
    world: World,
    x: float,
    y: float,
    slack: float = 0.15,
    min_agent: float = 0.0,
    min_object: float = 0.0,
) -> Hit:
    """What is under world point (x, y): an agent first, then the smallest object.

    ``min_agent`` and ``min_object`` are the smallest radii drawn (world units; the
    minimum on-screen sizes at the current zoom): what is drawn larger is hit larger."""
    t = world.terrain
    if not (0 <= x <= t.width and 0 <= y <= t.height):
        return Hit("outside")
    p = np.array([x, y])
    a = world.agents_view()
    if len(a["id"]):
        d = np.hypot(*(a["pos"] - p).T)
        i = int(np.argmin(d))
        if d[i] <= max(world.config.agent_radius, min_agent) + slack:
            return Hit("agent", int(a["id"][i]))
    o = world.objects_view()
    if len(o["id"]):
        d = np.hypot(*(o["pos"] - p).T)
        inside = np.flatnonzero(d <= np.maximum(o["radius"], min_object) + slack)
        if len(inside):
            best = inside[np.argmin(o["radius"][inside] + 1e-3 * d[inside])]
            return Hit("object", int(o["id"][best]))
    return Hit("ground")


def fit_view(width: float, height: float, fov: float, aspect: float = 1.2) -> tuple[float, float]:
    """Camera height (top-down) to show a width × height area, and a shift of the look-at
    point so the area sits left of the control panel (as the editor does)."""
    ext_y = max(height, width / aspect) * 1.1
    h = 0.5 * ext_y / np.tan(fov / 2)
    return float(h), float(0.16 * ext_y * 16 / 9)


def minimap_image(world: World, selected: int | None = None, size: int = 240) -> np.ndarray:
    """A small north-up picture of the world: terrain, objects as dots, agents as squares
    (the selected one magenta) — for the floating mini-map shown beside the editor."""
    t = world.terrain
    k = max(1, size // max(t.rows, t.cols))
    img = np.repeat(np.repeat(_palette(world)[t.codes], k, axis=0), k, axis=1)
    ppu = k / t.cell_size
    o = world.objects_view()
    if len(o["id"]):
        col = np.clip(np.round(np.asarray(o["colour"]) * 255), 0, 255).astype(np.uint8)
        px = np.clip((o["pos"] * ppu).astype(int), 0, [img.shape[1] - 1, img.shape[0] - 1])
        img[px[:, 1], px[:, 0]] = col
    a = world.agents_view()
    h, w = img.shape[:2]
    for aid, p, alive in zip(a["id"], a["pos"], a["alive"], strict=True):
        c = (255, 60, 200) if aid == selected else ((255, 255, 255) if alive else (90, 90, 90))
        x, y = int(p[0] * ppu), int(p[1] * ppu)
        r = max(1, k // 2)
        img[max(0, y - r) : min(h, y + r + 1), max(0, x - r) : min(w, x + r + 1)] = c
    return np.ascontiguousarray(np.flipud(img))  # GUI images are drawn top row first
