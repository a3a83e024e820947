"""What the canvas shows, computed without viser: layout, shapes, colours and hit-testing.

Positions are net coordinates, used directly as world x/y of a top-down view (z is up).
Node size follows the spacing of the node space so nets laid out in pixels and in units
both look right.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from core.nodenet import Nodenet
from core.nodenet.net_values import ValueRows

# ---------------------------------------------------------------------------- styles
# Shapes: the number of polygon corners and a rotation; one batched mesh each.
SHAPES: dict[str, tuple[int, float]] = {
    "disc": (10, 0.0),
    "hexagon": (6, 0.0),
    "triangle": (3, np.pi / 2),
    "triangle_down": (3, -np.pi / 2),
    "diamond": (4, 0.0),
    "square": (4, np.pi / 4),
    "octagon": (8, np.pi / 8),
    "pentagon": (5, np.pi / 2),
}
TYPE_STYLE: dict[str, tuple[str, tuple[int, int, int]]] = {
    "register": ("disc", (90, 140, 220)),
    "concept": ("hexagon", (60, 170, 160)),
    "sensor": ("triangle", (230, 150, 40)),
    "actuator": ("triangle_down", (200, 90, 200)),
    "activator": ("diamond", (220, 200, 60)),
    "associator": ("square", (160, 110, 70)),
    "recon": ("pentagon", (230, 90, 90)),
}
NATIVE_STYLE: tuple[str, tuple[int, int, int]] = ("octagon", (120, 200, 90))
NODESPACE_COLOR = (110, 120, 150)
PORTAL_COLOR = (70, 75, 95)
PORTAL_SIZE = 0.8  # half side of a portal square, in node radii
NS_SIZE = 1.9  # half side of a node space's box, in node radii (room for its preview)
PREVIEW_DOTS = 200  # at most this many nodes of a child node space drawn inside its box
PREVIEW_NAMES = 3  # first names listed under a node space's box
LINK_COLORS: dict[str, tuple[int, int, int]] = {
    "gen": (150, 150, 150),
    "por": (40, 170, 60),
    "ret": (20, 110, 40),
    "sub": (50, 110, 230),
    "sur": (100, 180, 250),
    "cat": (240, 140, 30),
    "exp": (170, 100, 40),
    "sym": (160, 80, 220),
    "ref": (230, 110, 200),
}
OTHER_LINK = (90, 170, 170)
SCRIPT_STATE_COLORS: dict[str, tuple[int, int, int]] = {
    "inactive": (120, 120, 120),
    "off": (120, 120, 120),
    "requested": (240, 200, 40),
    "pending": (240, 200, 40),
    "requesting": (245, 140, 40),
    "waiting": (80, 160, 250),
    "active": (80, 160, 250),
    "confirmed": (40, 200, 80),
    "accomplished": (40, 200, 80),
    "intended": (190, 140, 240),
    "success": (40, 200, 80),
    "failed": (230, 50, 50),
    "failure": (230, 50, 50),
}


def style_for(net: Nodenet, type_name: str) -> tuple[str, tuple[int, int, int]]:
    if type_name in TYPE_STYLE:
        return TYPE_STYLE[type_name]
    t = net.types.get(type_name)
    if t is not None and t.kind in ("native", "kernel"):
        return NATIVE_STYLE
    return ("disc", (150, 150, 150))


def polygon(corners: int, rot: float) -> tuple[np.ndarray, np.ndarray]:
    """A flat unit-radius polygon as vertices and faces (corners - 2 triangles).

    Software-GL rasterisers (SwiftShader) pay per scanline of each triangle on every
    frame, so of the fans and zigzag strips from each corner the one whose triangles span
    the fewest rows in total is used (a 10-gon's fan spans 6.9 radii, its best strip 5.3).
    """
    ang = rot + np.linspace(0, 2 * np.pi, corners, endpoint=False)
    v = np.c_[np.cos(ang), np.sin(ang), np.zeros(corners)]
    best: tuple[float, list[list[int]]] | None = None
    for c in range(corners):
        fan = [[c, (c + i) % corners, (c + i + 1) % corners] for i in range(1, corners - 1)]
        order = [c]
        for k in range(1, corners // 2 + 1):  # c, c+1, c-1, c+2, c-2, ...
            order += [j for j in ((c + k) % corners, (c - k) % corners) if j not in order]
        strip = [order[i : i + 3] for i in range(corners - 2)]
        for tris in (fan, strip):
            rows = float(sum(np.ptp(v[t, 1]) for t in tris))
            if best is None or rows < best[0] - 1e-9:
                best = (rows, tris)
    assert best is not None
    return v.astype(np.float32), np.array(best[1], np.uint32).reshape(-1, 3)


def activation_colors(a: np.ndarray) -> np.ndarray:
    """Diverging colour map: red (−1) – dark slate (0) – bright yellow-green (+1), uint8.

    The end colours are mid-range so viser's lighting and tone mapping cannot flatten them;
    |a| > 1 saturates.
    """
    a = np.clip(np.nan_to_num(np.asarray(a, dtype=float)), -1.0, 1.0)[:, None]
    zero = np.array([55.0, 60.0, 75.0])
    pos = np.array([215.0, 235.0, 60.0])
    neg = np.array([225.0, 45.0, 45.0])
    c = np.where(a >= 0, zero + a * (pos - zero), zero + (-a) * (neg - zero))
    return c.astype(np.uint8)


# ---------------------------------------------------------------------------- layout
@dataclass
class Layout:
    """Everything drawn for one node space, in index order shared with the colour arrays."""

    nodespace: str
    version: int
    r: float  # node radius
    uids: list[str] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    types: list[str] = field(default_factory=list)
    shapes: list[str] = field(default_factory=list)
    type_colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.uint8))
    pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    # ports: gate k belongs to node gate_node[k]
    gate_node: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    gate_name: list[str] = field(default_factory=list)
    gate_off: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    slot_node: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    slot_name: list[str] = field(default_factory=list)
    slot_off: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    # links inside this node space
    link_ids: list[int] = field(default_factory=list)
    link_gate: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    link_slot: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    link_type: list[str] = field(default_factory=list)
    link_weight: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # child node spaces
    ns_uids: list[str] = field(default_factory=list)
    ns_names: list[str] = field(default_factory=list)
    ns_pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    # portals: placeholders above the node space for other node spaces that links lead to
    portal_uids: list[str] = field(default_factory=list)
    portal_names: list[str] = field(default_factory=list)
    portal_pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    # links crossing the border: between a port here and a child space or a portal
    x_ids: list[int] = field(default_factory=list)
    x_out: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))  # source is here
    x_port: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # gate/slot index
    x_end: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # the far end's point
    x_end_r: np.ndarray = field(default_factory=lambda: np.zeros(0))  # its half size
    x_space: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # child or -1
    x_type: list[str] = field(default_factory=list)
    x_weight: np.ndarray = field(default_factory=lambda: np.zeros(0))
    # what a child node space holds: direct node and node-space counts, first names, and
    # its nodes as dots inside its box (offsets from the box centre, type colours)
    ns_counts: list[tuple[int, int]] = field(default_factory=list)
    ns_first: list[list[str]] = field(default_factory=list)
    ns_dot_space: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    ns_dot_off: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    ns_dot_colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), np.uint8))
    # links through each portal: (into this node space, out of it)
    portal_counts: list[tuple[int, int]] = field(default_factory=list)
    # where the nodes' values live in the engine (read as arrays every step)
    rows: ValueRows | None = None

    @property
    def index(self) -> dict[str, int]:
        return {u: i for i, u in enumerate(self.uids)}

    def gate_pos(self, pos: np.ndarray | None = None) -> np.ndarray:
        p = self.pos if pos is None else pos
        return p[self.gate_node] + self.gate_off

    def slot_pos(self, pos: np.ndarray | None = None) -> np.ndarray:
        p = self.pos if pos is None else pos
        return p[self.slot_node] + self.slot_off

    @property
    def port(self) -> float:
        """Half the side of a port square."""
        return 0.13 * self.r

    def segments(self, pos: np.ndarray | None = None) -> np.ndarray:
        """(E, 2, 2) link segments from gate port to slot port."""
        g = self.gate_pos(pos)[self.link_gate]
        s = self.slot_pos(pos)[self.link_slot]
        return np.stack([g, s], axis=1)

    def xsegments(self, pos: np.ndarray | None = None) -> np.ndarray:
        """(X, 2, 2) segments of the border-crossing links, in link direction."""
        if not len(self.x_ids):
            return np.zeros((0, 2, 2))
        o = self.x_out
        here = np.zeros((len(o), 2))
        if o.any():
            here[o] = self.gate_pos(pos)[self.x_port[o]]
        if (~o).any():
            here[~o] = self.slot_pos(pos)[self.x_port[~o]]
        a = np.where(self.x_out[:, None], here, self.x_end)
        b = np.where(self.x_out[:, None], self.x_end, here)
        return np.stack([a, b], axis=1)

    def with_spaces(self, ns_pos: np.ndarray) -> Layout:
        """A copy with the child node spaces at ``ns_pos`` (a drag preview): their squares,
        labels and the border-crossing links ending at them follow."""
        ns_pos = np.asarray(ns_pos, float).reshape(-1, 2)
        if ns_pos.shape != self.ns_pos.shape:
            raise ValueError(f"expected {len(self.ns_pos)} node space positions")
        x_end = self.x_end.copy()
        m = self.x_space >= 0
        x_end[m] = ns_pos[self.x_space[m]]
        return replace(self, ns_pos=ns_pos, x_end=x_end)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        pts = np.r_[self.pos, self.ns_pos, self.portal_pos]
        if not len(pts):
            return np.array([-5.0, -5.0]), np.array([5.0, 5.0])
        pad = (NS_SIZE + 1.0 if len(self.ns_pos) else 2.0) * self.r
        return pts.min(axis=0) - pad, pts.max(axis=0) + pad

    def ns_dots(self, ns_pos: np.ndarray | None = None) -> np.ndarray:
        """World positions of the preview dots inside the child node spaces' boxes."""
        p = self.ns_pos if ns_pos is None else ns_pos
        return p[self.ns_dot_space] + self.ns_dot_off


def node_radius(pos: np.ndarray) -> float:
    """A node radius of a fifth of the typical nearest-neighbour distance."""
    if len(pos) < 2:
        return 0.5
    sample = pos if len(pos) <= 400 else pos[np.linspace(0, len(pos) - 1, 400).astype(int)]
    d = np.sqrt(((sample[:, None, :] - pos[None, :, :]) ** 2).sum(-1))
    d[d == 0] = np.inf
    nn = np.min(d, axis=1)
    nn = nn[np.isfinite(nn)]
    if not len(nn):
        return 0.5
    return float(np.clip(0.2 * np.median(nn), 1e-3, 1e6))


def _port_offsets(n: int, r: float, y: float) -> np.ndarray:
    pitch = 0.3 * r
    xs = (np.arange(n) - (n - 1) / 2) * pitch
    return np.c_[xs, np.full(n, y)]


def build_layout(net: Nodenet, nodespace: str, r: float | None = None) -> Layout:
    """Lay out ``nodespace``: its nodes, their ports, the links among them, child spaces."""
    with net.lock:
        uids = net.nodes(nodespace)
        infos = [net.node(u) for u in uids]
        pos = np.array([i.position for i in infos], float).reshape(-1, 2)
        children = net.nodespaces(nodespace)
        ns_infos = [net.nodespace(c) for c in children]
        ns_pos = np.array([i.position for i in ns_infos], float).reshape(-1, 2)
        if r is None:
            r = node_radius(np.r_[pos, ns_pos])
        lay = Layout(nodespace=nodespace, version=net.version, r=r)
        lay.uids = uids
        lay.names = [i.name for i in infos]
        lay.types = [i.type for i in infos]
        styles = [style_for(net, t) for t in lay.types]
        lay.shapes = [s for s, _ in styles]
        lay.type_colors = np.array([c for _, c in styles], np.uint8).reshape(-1, 3)
        lay.pos = pos
        g_node, g_name, g_off, s_node, s_name, s_off = [], [], [], [], [], []
        gate_ix: dict[tuple[str, str], int] = {}
        slot_ix: dict[tuple[str, str], int] = {}
        for k, info in enumerate(infos):
            t = net.types[info.type]
            for j, (g, off) in enumerate(
                zip(t.gates, _port_offsets(len(t.gates), r, -1.18 * r), strict=True)
            ):
                gate_ix[(info.uid, g)] = len(g_name)
                g_node.append(k)
                g_name.append(g)
                g_off.append(off)
                del j
            for s, off in zip(t.slots, _port_offsets(len(t.slots), r, 1.18 * r), strict=True):
                slot_ix[(info.uid, s)] = len(s_name)
                s_node.append(k)
                s_name.append(s)
                s_off.append(off)
        lay.gate_node = np.asarray(g_node, np.int64)
        lay.gate_name = g_name
        lay.gate_off = np.asarray(g_off, float).reshape(-1, 2)
        lay.slot_node = np.asarray(s_node, np.int64)
        lay.slot_name = s_name
        lay.slot_off = np.asarray(s_off, float).reshape(-1, 2)
        ids, lg, ls, lt, lw = [], [], [], [], []
        inside = set(uids)
        for u in uids:
            for li in net.outgoing_links(u):
                if li.target in inside:
                    ids.append(li.id)
                    lg.append(gate_ix[(li.source, li.gate)])
                    ls.append(slot_ix[(li.target, li.slot)])
                    lt.append(li.gate)
                    lw.append(li.weight)
        lay.link_ids, lay.link_type = ids, lt
        lay.link_gate = np.asarray(lg, np.int64)
        lay.link_slot = np.asarray(ls, np.int64)
        lay.link_weight = np.asarray(lw, float)
        lay.ns_uids = children
        lay.ns_names = [i.name for i in ns_infos]
        lay.ns_pos = ns_pos
        lay.rows = net.value_rows(uids)
        _previews(net, lay)
        _border_links(net, lay, gate_ix, slot_ix)
    return lay


def _previews(net: Nodenet, lay: Layout) -> None:
    """What each child node space holds: counts, first names and its nodes as dots placed
    like the nodes inside it, scaled into its box."""
    counts, first, dot_space, dot_off, dot_col = [], [], [], [], []
    half = 0.8 * NS_SIZE * lay.r
    for k, c in enumerate(lay.ns_uids):
        inner = net.nodes(c)
        counts.append((len(inner), len(net.nodespaces(c))))
        infos = [net.node(u) for u in inner[:PREVIEW_DOTS]]
        first.append([i.name for i in infos[:PREVIEW_NAMES]])
        if not infos:
            continue
        p = np.array([i.position for i in infos], float)
        lo, hi = p.min(axis=0), p.max(axis=0)
        span = float(max(hi[0] - lo[0], hi[1] - lo[1])) or 1.0
        off = (p - (lo + hi) / 2) / span * 2 * half if len(p) > 1 else np.zeros((1, 2))
        dot_off.append(off)
        dot_space.extend([k] * len(infos))
        dot_col.extend(style_for(net, i.type)[1] for i in infos)
    lay.ns_counts, lay.ns_first = counts, first
    lay.ns_dot_space = np.asarray(dot_space, np.int64)
    lay.ns_dot_off = np.concatenate(dot_off) if dot_off else np.zeros((0, 2))
    lay.ns_dot_colors = np.asarray(dot_col, np.uint8).reshape(-1, 3)


def _border_links(
    net: Nodenet,
    lay: Layout,
    gate_ix: dict[tuple[str, str], int],
    slot_ix: dict[tuple[str, str], int],
) -> None:
    """Links between this node space and others: to the child space holding the far end,
    else to a portal (one per other node space) drawn in a row above the node space."""
    inside = set(lay.uids)
    child_ix = {c: k for k, c in enumerate(lay.ns_uids)}
    ns_of: dict[str, str] = {}
    portal_ix: dict[str, int] = {}
    rows: list[tuple[int, bool, int, tuple[str, int], str, float]] = []

    def far_end(uid: str) -> tuple[str, int]:
        ns = ns_of.get(uid)
        if ns is None:
            ns = ns_of[uid] = net.node(uid).nodespace
        path = net.nodespace_path(ns)
        if lay.nodespace in path[:-1]:  # inside a child space (at any depth)
            return "space", child_ix[path[path.index(lay.nodespace) + 1]]
        if ns not in portal_ix:
            portal_ix[ns] = len(portal_ix)
        return "portal", portal_ix[ns]

    for u in lay.uids:
        for li in net.outgoing_links(u):
            if li.target not in inside:
                rows.append(
                    (li.id, True, gate_ix[(u, li.gate)], far_end(li.target), li.gate, li.weight)
                )
        for li in net.incoming_links(u):
            if li.source not in inside:
                rows.append(
                    (li.id, False, slot_ix[(u, li.slot)], far_end(li.source), li.gate, li.weight)
                )
    lay.portal_uids = list(portal_ix)
    pc = [[0, 0] for _ in portal_ix]
    for row in rows:
        if row[3][0] == "portal":
            pc[row[3][1]][1 if row[1] else 0] += 1
    lay.portal_counts = [(a, b) for a, b in pc]
    lay.portal_names = [net.nodespace(p).name for p in lay.portal_uids]
    r = lay.r
    if lay.portal_uids:
        pts = np.r_[lay.pos, lay.ns_pos]
        lo, hi = (pts.min(axis=0), pts.max(axis=0)) if len(pts) else (np.zeros(2), np.zeros(2))
        n = len(lay.portal_uids)
        xs = np.linspace(lo[0], hi[0], n + 2)[1:-1] if n > 1 or hi[0] > lo[0] else np.full(n, lo[0])
        lay.portal_pos = np.c_[xs, np.full(n, hi[1] + 5.0 * r)]
    lay.x_ids = [row[0] for row in rows]
    lay.x_out = np.array([row[1] for row in rows], bool)
    lay.x_port = np.array([row[2] for row in rows], np.int64)
    ends, sizes, spaces = [], [], []
    for row in rows:
        kind, k = row[3]
        if kind == "space":
            ends.append(lay.ns_pos[k])
            sizes.append(NS_SIZE * r)
            spaces.append(k)
        else:
            ends.append(lay.portal_pos[k])
            sizes.append(PORTAL_SIZE * r)
            spaces.append(-1)
    lay.x_end = np.asarray(ends, float).reshape(-1, 2)
    lay.x_end_r = np.asarray(sizes, float)
    lay.x_space = np.asarray(spaces, np.int64)
    lay.x_type = [row[4] for row in rows]
    lay.x_weight = np.array([row[5] for row in rows], float)


def type_colors(types: list[str]) -> np.ndarray:
    """The colour of each link (gate) type, (n, 3) uint8."""
    return np.array([LINK_COLORS.get(t, OTHER_LINK) for t in types], np.uint8).reshape(-1, 3)


def arrowheads(lay: Layout, pos: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Arrowhead positions (E, 2) just before the slot port and their angles (E,)."""
    return heads(lay.segments(pos), np.full(len(lay.link_ids), 2.2 * lay.port))


def heads(seg: np.ndarray, back: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Arrowheads ``back`` before each segment's end: positions (E, 2) and angles (E,)."""
    d = seg[:, 1] - seg[:, 0]
    ang = np.arctan2(d[:, 1], d[:, 0])
    length = np.maximum(np.linalg.norm(d, axis=1), 1e-9)
    b = np.minimum(back, 0.5 * length)
    tip = seg[:, 1] - d / length[:, None] * b[:, None]
    return tip, ang


def xheads(lay: Layout, pos: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Arrowheads of the border-crossing links: at the far end's edge or at the slot port."""
    back = np.where(lay.x_out, lay.x_end_r + 1.2 * lay.port, 2.2 * lay.port)
    return heads(lay.xsegments(pos), back)


def dot_segments(lay: Layout, pos: np.ndarray, body: float) -> tuple[np.ndarray, np.ndarray]:
    """The links as drawn when nodes are dots (no ports): (E + X, 2, 2) segments from node
    centre towards node centre (border-crossing links: towards their box or portal), each
    end cut back to the edge of what it touches, and which of them are long enough to show.

    The parts under a dot are never seen, and a software-GL browser pays per pixel row of
    every triangle on every frame: at the fitted zoom of a dense space this is a fifth to a
    half of each link.
    """
    gn, sn = lay.gate_node[lay.link_gate], lay.slot_node[lay.link_slot]
    a, b = pos[gn], pos[sn]
    ta = tb = np.full(len(a), body)
    if len(lay.x_ids):
        o = lay.x_out
        node = np.zeros(len(o), np.int64)
        node[o] = lay.gate_node[lay.x_port[o]]
        node[~o] = lay.slot_node[lay.x_port[~o]]
        here, far = pos[node], lay.x_end
        a = np.r_[a, np.where(o[:, None], here, far)]
        b = np.r_[b, np.where(o[:, None], far, here)]
        ta = np.r_[ta, np.where(o, body, lay.x_end_r)]
        tb = np.r_[tb, np.where(o, lay.x_end_r, body)]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    u = d / np.maximum(length, 1e-12)[:, None]
    seg = np.stack([a + u * ta[:, None], b - u * tb[:, None]], axis=1)
    return seg, length > ta + tb


# ---------------------------------------------------------------------------- hit-testing
@dataclass(frozen=True)
class Hit:
    kind: str  # "gate" | "slot" | "node" | "nodespace" | "portal" | "link" | "none"
    uid: str | None = None
    port: str | None = None
    link: int | None = None


def hit_test(lay: Layout, p: tuple[float, float], pos: np.ndarray | None = None) -> Hit:
    """What is under the world point ``p``: ports first (they are small), then nodes, spaces, links."""
    q = np.asarray(p, float)
    P = lay.pos if pos is None else pos
    tol = 1.6 * lay.port
    if len(lay.gate_name):
        d = np.abs(lay.gate_pos(P) - q).max(axis=1)
        k = int(np.argmin(d))
        if d[k] <= tol:
            return Hit("gate", lay.uids[lay.gate_node[k]], lay.gate_name[k])
    if len(lay.slot_name):
        d = np.abs(lay.slot_pos(P) - q).max(axis=1)
        k = int(np.argmin(d))
        if d[k] <= tol:
            return Hit("slot", lay.uids[lay.slot_node[k]], lay.slot_name[k])
    if len(lay.uids):
        d = np.linalg.norm(P - q, axis=1)
        k = int(np.argmin(d))
        if d[k] <= lay.r:
            return Hit("node", lay.uids[k])
    if len(lay.ns_uids):
        d = np.abs(lay.ns_pos - q).max(axis=1)
        k = int(np.argmin(d))
        if d[k] <= NS_SIZE * lay.r:
            return Hit("nodespace", lay.ns_uids[k])
    if len(lay.portal_uids):
        d = np.abs(lay.portal_pos - q).max(axis=1)
        k = int(np.argmin(d))
        if d[k] <= PORTAL_SIZE * lay.r:
            return Hit("portal", lay.portal_uids[k])
    if len(lay.link_ids):
        seg = lay.segments(P)
        a, b = seg[:, 0], seg[:, 1]
        ab = b - a
        t = np.clip(((q - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12), 0, 1)
        d = np.linalg.norm(a + t[:, None] * ab - q, axis=1)
        k = int(np.argmin(d))
        if d[k] <= 0.25 * lay.r:
            return Hit("link", link=lay.link_ids[k])
    return Hit("none")


def link_mesh(
    seg: np.ndarray,
    width: np.ndarray,
    tip: np.ndarray,
    size: float,
    negative: np.ndarray,
    z: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One plain mesh for links, few triangles each (software GL pays per triangle): a
    wedge ``width`` wide at the source narrowing to ``tip``, and at ``tip`` a triangle
    pointing along the link, or a bar across it for negative weights. ``size`` 0 (no
    arrowheads at this zoom): the wedges alone, one triangle per link.

    Returns (vertices (V, 3) float32, faces (F, 3) uint32).
    """
    if len(seg) == 0:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint32)
    if size <= 0:  # no zero-sized heads: software GL still sets up every triangle
        negative = np.zeros(len(seg), bool)
    d = seg[:, 1] - seg[:, 0]
    u = d / np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]
    n = np.c_[-u[:, 1], u[:, 0]]
    hw = (0.5 * width)[:, None]
    a, s = seg[:, 0], size
    parts_v, parts_f = [], []
    base = 0
    for m, shape in ((~negative, "arrow"), (negative, "bar")):
        k = int(m.sum())
        if not k:
            continue
        am, tm, um, nm, hm = a[m], tip[m], u[m], n[m], hw[m]
        wedge = [am - nm * hm, tm + 0.2 * s * um, am + nm * hm]
        if s <= 0:
            head, local = [], [[0, 1, 2]]
        elif shape == "arrow":
            head = [
                tm + s * um,
                tm + s * (-0.5 * um + 0.866 * nm),
                tm + s * (-0.5 * um - 0.866 * nm),
            ]
            local = [[0, 1, 2], [3, 4, 5]]
        else:
            head = [tm + s * (-0.25 * um - nm), tm + s * (0.25 * um - nm)]
            head += [tm + s * (0.25 * um + nm), tm + s * (-0.25 * um + nm)]
            local = [[0, 1, 2], [3, 4, 5], [3, 5, 6]]
        v = np.stack(wedge + head, axis=1)  # (k, corners, 2)
        c = v.shape[1]
        parts_v.append(np.concatenate([v, np.full((k, c, 1), z)], axis=2).reshape(-1, 3))
        off = base + c * np.arange(k, dtype=np.int64)[:, None, None]
        parts_f.append((np.asarray(local)[None] + off).reshape(-1, 3))
        base += c * k
    return (
        np.concatenate(parts_v).astype(np.float32),
        np.concatenate(parts_f).astype(np.uint32),
    )
