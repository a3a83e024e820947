"""Automatic layered layout of a node space that follows the link types (GUI-free).

The paper's figures draw hierarchies with sub/sur links vertical (the whole above its parts)
and por/ret chains horizontal (earlier left of later). This module places items that way:

* **rows** come from sub/sur links: ``a -sub-> b`` (or ``b -sur-> a``) puts ``b`` one row
  below ``a`` (longest-path layering; cycles are broken where a depth-first search meets them);
* inside a row, **por/ret** links order the items left to right (``a -por-> b`` or
  ``b -ret-> a``: ``a`` left of ``b``), other links only pull linked items together;
* a connected group without sub/sur links is laid out **left to right** along its por/ret and
  gen links (a feed-forward net reads from inputs on the left to outputs on the right);
* cat/exp, sym/ref and other links put their ends **side by side** in the same row;
* the order inside each row minimises crossings (barycentre sweeps, constrained by the
  por/ret order), and parents are centred over their parts;
* separate groups sit side by side, unlinked items in a grid after them.

Items are node uids and child node-space uids (a link into a child node space at any depth
counts as a link to its box). ``layout_nodespace`` computes positions for a node space of a
live net; ``layered_positions`` is the pure algorithm on names and typed edges.
"""

from __future__ import annotations

import heapq
import math
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .net import Nodenet

# link type -> (axis, reversed): "down": source above target; "right": source left of target
DOWN = {"sub": False, "sur": True}
RIGHT = {"por": False, "ret": True, "gen": False}
SWEEPS = 6


@dataclass
class Placement:
    """Positions for the nodes and child node spaces of one node space."""

    nodes: list[str]
    node_positions: list[tuple[float, float]]
    spaces: list[str]
    space_positions: list[tuple[float, float]]


def _orient(edges: Iterable[tuple[str, str, str]], table: dict[str, bool]) -> list[tuple[str, str]]:
    out = []
    for s, t, kind in edges:
        if kind in table and s != t:
            out.append((t, s) if table[kind] else (s, t))
    return out


def _acyclic(items: Sequence[str], arcs: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """``arcs`` without the ones that close a cycle (back edges of a DFS in item order)."""
    succ: dict[str, list[str]] = defaultdict(list)
    for a, b in arcs:
        succ[a].append(b)
    state: dict[str, int] = {}
    back: set[tuple[str, str]] = set()
    for root in items:
        if root in state:
            continue
        stack = [(root, iter(succ[root]))]
        state[root] = 1
        while stack:
            v, it = stack[-1]
            w = next(it, None)
            if w is None:
                state[v] = 2
                stack.pop()
            elif state.get(w) == 1:
                back.add((v, w))
            elif w not in state:
                state[w] = 1
                stack.append((w, iter(succ[w])))
    return [a for a in arcs if a not in back]


def _longest_path(items: Sequence[str], arcs: list[tuple[str, str]]) -> dict[str, int]:
    """Layer of each item: one more than its deepest predecessor (arcs must be acyclic)."""
    pred: dict[str, list[str]] = defaultdict(list)
    succ: dict[str, list[str]] = defaultdict(list)
    indeg = dict.fromkeys(items, 0)
    for a, b in set(arcs):
        pred[b].append(a)
        succ[a].append(b)
        indeg[b] += 1
    layer = dict.fromkeys(items, 0)
    ready = [v for v in items if indeg[v] == 0]
    while ready:
        v = ready.pop()
        for w in succ[v]:
            layer[w] = max(layer[w], layer[v] + 1)
            indeg[w] -= 1
            if indeg[w] == 0:
                ready.append(w)
    return layer


def _components(items: Sequence[str], edges: list[tuple[str, str, str]]) -> list[list[str]]:
    parent = {v: v for v in items}

    def find(v: str) -> str:
        while parent[v] != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for s, t, _ in edges:
        parent[find(s)] = find(t)
    groups: dict[str, list[str]] = defaultdict(list)
    for v in items:
        groups[find(v)].append(v)
    return list(groups.values())


def _order_rows(
    rows: list[list[str]],
    layer: dict[str, int],
    nbrs: dict[str, set[str]],
    before: list[tuple[str, str]],
) -> list[list[str]]:
    """Order each row to reduce crossings (barycentre sweeps), keeping ``before`` pairs."""
    pos = {v: float(i) for row in rows for i, v in enumerate(row)}
    in_row: dict[int, list[tuple[str, str]]] = defaultdict(list)
    for a, b in before:
        if layer[a] == layer[b]:
            in_row[layer[a]].append((a, b))

    def reorder(k: int, ref: int | None) -> None:
        row = rows[k]
        key: dict[str, float] = {}
        for v in row:
            if ref is None:
                near = [pos[w] for w in nbrs[v] if layer[w] != k]
            else:
                near = [pos[w] for w in nbrs[v] if layer[w] == ref]
            key[v] = sum(near) / len(near) if near else pos[v]
        rows[k] = _constrained_sort(row, key, in_row[k])
        for i, v in enumerate(rows[k]):
            pos[v] = float(i)

    n = len(rows)
    for k in range(n):
        reorder(k, None)
    for sweep in range(SWEEPS):
        order = range(1, n) if sweep % 2 == 0 else range(n - 2, -1, -1)
        for k in order:
            reorder(k, k - 1 if sweep % 2 == 0 else k + 1)
    return rows


def _constrained_sort(
    row: list[str], key: dict[str, float], before: list[tuple[str, str]]
) -> list[str]:
    """``row`` sorted by ``key``, except that each ``(a, b)`` keeps ``a`` before ``b``."""
    succ: dict[str, list[str]] = defaultdict(list)
    indeg = dict.fromkeys(row, 0)
    for a, b in before:
        succ[a].append(b)
        indeg[b] += 1
    rank = {v: i for i, v in enumerate(row)}
    heap = [(key[v], rank[v], v) for v in row if indeg[v] == 0]
    heapq.heapify(heap)
    out: list[str] = []
    done: set[str] = set()
    while len(out) < len(row):
        if not heap:  # a cycle of constraints: release its lowest-keyed member
            v = min((v for v in row if v not in done), key=lambda v: (key[v], rank[v]))
            indeg[v] = 0
            heap.append((key[v], rank[v], v))
        _, _, v = heapq.heappop(heap)
        if v in done:
            continue
        done.add(v)
        out.append(v)
        for w in succ[v]:
            indeg[w] -= 1
            if indeg[w] == 0 and w not in done:
                heapq.heappush(heap, (key[w], rank[w], w))
    return out


def _spread(
    rows: list[list[str]], layer: dict[str, int], nbrs: dict[str, set[str]]
) -> dict[str, float]:
    """Cross-axis coordinates (unit spacing): rows centred, then each item pulled towards
    its neighbours in the next row up and (for parents) down, keeping order and spacing."""
    x = {v: i - (len(row) - 1) / 2 for row in rows for i, v in enumerate(row)}

    def _wants(row: list[str], ref: int) -> dict[str, float]:
        """Mean position of each item's neighbours in row ``ref``; items without any
        stay one step from the item before (or after) them."""
        want: dict[str, float] = {}
        for v in row:
            near = [x[w] for w in nbrs[v] if layer[w] == ref]
            if near:
                want[v] = sum(near) / len(near)
        if not want:
            return {v: x[v] for v in row}
        first = next(i for i, v in enumerate(row) if v in want)
        for i in range(first - 1, -1, -1):
            want[row[i]] = want[row[i + 1]] - 1.0
        for i in range(first + 1, len(row)):
            if row[i] not in want:
                want[row[i]] = want[row[i - 1]] + 1.0
        return want

    def settle(row: list[str], want: dict[str, float]) -> None:
        if not row:
            return
        xs = [want[v] for v in row]
        for i in range(1, len(xs)):  # keep order and unit spacing
            xs[i] = max(xs[i], xs[i - 1] + 1.0)
        shift = sum(want[v] - xi for v, xi in zip(row, xs, strict=True)) / len(row)
        for v, xi in zip(row, xs, strict=True):
            x[v] = xi + shift
        for i in range(1, len(row)):  # the shift keeps spacing; rounding must too
            x[row[i]] = max(x[row[i]], x[row[i - 1]] + 1.0)

    for k in range(1, len(rows)):  # top down: towards the row above
        settle(rows[k], _wants(rows[k], k - 1))
    for k in range(len(rows) - 2, -1, -1):  # bottom up: parents over their parts
        settle(rows[k], _wants(rows[k], k + 1))
    for k in range(1, len(rows)):  # and down again: parts under their moved parents
        settle(rows[k], _wants(rows[k], k - 1))
    return x


def _group(
    items: list[str], edges: list[tuple[str, str, str]]
) -> tuple[dict[str, tuple[float, float]], float, float]:
    """Unit-spaced positions of one connected group; its width and height."""
    down = _acyclic(items, _orient(edges, DOWN))
    right = _acyclic(items, _orient(edges, RIGHT))
    nbrs: dict[str, set[str]] = defaultdict(set)
    for s, t, _ in edges:
        if s != t:
            nbrs[s].add(t)
            nbrs[t].add(s)
    vertical = bool(down) or not right  # side links only: one row
    if vertical:
        layer = _longest_path(items, down)
        has = {v for a in down for v in a}
        # items without sub/sur links join the row of the nearest item that has them
        # (one row below when it feeds that item through gen, as sensors feed concepts;
        # one row above when it is fed by it, as actuators are)
        feeds = {(s, t) for s, t, k in edges if k == "gen"}
        queue = [v for v in items if v in has]
        seen = set(queue)
        while queue:
            nxt = []
            for v in queue:
                for w in sorted(nbrs[v]):
                    if w not in seen:
                        seen.add(w)
                        step = 1 if (w, v) in feeds else -1 if (v, w) in feeds else 0
                        layer[w] = layer[v] + step
                        nxt.append(w)
            queue = nxt
        low = min(layer.values())
        layer = {v: k - low for v, k in layer.items()}
        before = right
    else:
        layer = _longest_path(items, right)
        before = []
    n = max(layer.values()) + 1
    rows: list[list[str]] = [[] for _ in range(n)]
    for v in items:
        rows[layer[v]].append(v)
    rows = _order_rows(rows, layer, nbrs, before)
    cross = _spread(rows, layer, nbrs)
    lo = min(cross.values())
    width = max(cross.values()) - lo
    if vertical:  # rows top to bottom, order left to right
        return {v: (cross[v] - lo, -float(layer[v])) for v in items}, width, float(n - 1)
    return {v: (float(layer[v]), -(cross[v] - lo)) for v in items}, float(n - 1), width


def layered_positions(
    items: Sequence[str], edges: Sequence[tuple[str, str, str]], spacing: float = 1.0
) -> dict[str, tuple[float, float]]:
    """Positions of ``items`` (top-left item at about (0, 0), +y up) from typed ``edges``
    ``(source, target, link type)``; neighbouring items are ``spacing`` apart."""
    items = list(dict.fromkeys(items))
    known = set(items)
    edges = [e for e in edges if e[0] in known and e[1] in known]
    groups = _components(items, edges)
    linked = [g for g in groups if len(g) > 1]
    single = [g[0] for g in groups if len(g) == 1]
    linked.sort(key=lambda g: (-len(g), items.index(g[0])))
    placed = []
    for g in linked:
        gs = set(g)
        placed.append(_group(g, [e for e in edges if e[0] in gs]))
    if single:
        cols = max(1, math.ceil(math.sqrt(len(single))))
        grid = {v: (float(i % cols), -float(i // cols)) for i, v in enumerate(single)}
        placed.append((grid, float(min(cols, len(single)) - 1), float((len(single) - 1) // cols)))
    # shelves: groups left to right, a new shelf below when a shelf gets too wide
    area = sum((w + 1.5) * (h + 1.5) for _, w, h in placed)
    limit = max([w for _, w, _ in placed] + [1.2 * math.sqrt(area)])
    out: dict[str, tuple[float, float]] = {}
    x0 = y0 = shelf = 0.0
    for pos, w, h in placed:
        if x0 > 0 and x0 + w > limit:
            x0, y0, shelf = 0.0, y0 - shelf - 1.5, 0.0
        for v, (x, y) in pos.items():
            out[v] = ((x0 + x) * spacing, (y0 + y) * spacing)
        x0 += w + 1.5
        shelf = max(shelf, h)
    return out


def typical_spacing(pos: np.ndarray, default: float = 1.0) -> float:
    """The median nearest-neighbour distance of ``pos`` (the net's own scale), or ``default``."""
    pos = np.asarray(pos, float).reshape(-1, 2)
    if len(pos) < 2:
        return default
    d = np.sqrt(((pos[:, None, :] - pos[None, :, :]) ** 2).sum(-1))
    d[d == 0] = np.inf
    nn = d.min(axis=1)
    nn = nn[np.isfinite(nn)]
    if not len(nn):
        return default
    return float(np.median(nn))


def layout_nodespace(
    net: Nodenet,
    nodespace: str,
    nodes: Sequence[str] | None = None,
    spaces: Sequence[str] | None = None,
    spacing: float | None = None,
) -> Placement:
    """Positions for the nodes and child node spaces of ``nodespace`` (or only the given
    ones, e.g. a selection), keeping the centre of what is laid out where it was.

    ``spacing`` defaults to the net's own scale: the median nearest-neighbour distance of
    the items, or of the whole node space when the items overlap.
    """
    with net.lock:
        all_nodes = net.nodes(nodespace)
        all_spaces = net.nodespaces(nodespace)
        sel_n = list(all_nodes if nodes is None and spaces is None else nodes or [])
        sel_s = list(all_spaces if nodes is None and spaces is None else spaces or [])
        for u in sel_n:
            if u not in all_nodes:
                raise ValueError(f"node {u!r} is not in node space {nodespace!r}")
        for u in sel_s:
            if u not in all_spaces:
                raise ValueError(f"node space {u!r} is not a child of {nodespace!r}")
        old = np.array(
            [net.node(u).position for u in sel_n] + [net.nodespace(u).position for u in sel_s],
            float,
        ).reshape(-1, 2)
        if spacing is None:
            every = np.array(
                [net.node(u).position for u in all_nodes]
                + [net.nodespace(u).position for u in all_spaces],
                float,
            ).reshape(-1, 2)
            whole = np.array([net.node(u).position for u in net.nodes()], float)
            spacing = (
                typical_spacing(old, 0.0)
                or typical_spacing(every, 0.0)
                or typical_spacing(whole, 0.0)
                or 1.0
            )
        child_of: dict[str, str] = {}
        for c in sel_s:
            child_of[c] = c
        here = set(sel_n)

        def item(uid: str) -> str | None:
            if uid in here:
                return uid
            path = net.nodespace_path(net.node(uid).nodespace)
            if nodespace in path[:-1]:
                return child_of.get(path[path.index(nodespace) + 1])
            return None

        edges: list[tuple[str, str, str]] = []
        for u in sel_n:
            for li in net.outgoing_links(u):
                t = item(li.target)
                if t is not None:
                    edges.append((u, t, li.gate))
            for li in net.incoming_links(u):
                s = item(li.source)
                if s is not None and s not in here:
                    edges.append((s, u, li.gate))
    items = sel_n + sel_s
    pos = layered_positions(items, edges, spacing)
    new = np.array([pos[v] for v in items], float).reshape(-1, 2)
    if len(new):
        centre = (old.min(axis=0) + old.max(axis=0)) / 2
        new += centre - (new.min(axis=0) + new.max(axis=0)) / 2
        new = np.round(new, 6)
    pn = [(float(x), float(y)) for x, y in new[: len(sel_n)]]
    ps = [(float(x), float(y)) for x, y in new[len(sel_n) :]]
    return Placement(sel_n, pn, sel_s, ps)


def crossings(pos: dict[str, tuple[float, float]], edges: Iterable[tuple[str, str]]) -> int:
    """How many pairs of straight edges cross (sharing no end), for tests and benchmarks."""
    segs = [(pos[a], pos[b], a, b) for a, b in edges]
    n = 0

    def ccw(p: tuple[float, float], q: tuple[float, float], r: tuple[float, float]) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    for i in range(len(segs)):
        p1, p2, a1, b1 = segs[i]
        for j in range(i + 1, len(segs)):
            q1, q2, a2, b2 = segs[j]
            if {a1, b1} & {a2, b2}:
                continue
            d1, d2 = ccw(p1, p2, q1), ccw(p1, p2, q2)
            d3, d4 = ccw(q1, q2, p1), ccw(q1, q2, p2)
            if d1 * d2 < 0 and d3 * d4 < 0:
                n += 1
    return n


def lay_out_net(net: Nodenet) -> None:
    """Lay out every node space of ``net`` in place (what the shipped example builders and
    ``micropsi layout`` do)."""
    for ns in net.nodespaces():
        _place(net, layout_nodespace(net, ns))


def _place(net: Nodenet, pl: Placement) -> None:
    for uid, pos in zip(pl.nodes, pl.node_positions, strict=True):
        net.move_node(uid, pos)
    for uid, pos in zip(pl.spaces, pl.space_positions, strict=True):
        net.move_nodespace(uid, pos)


def overlapping(net: Nodenet, nodespace: str) -> bool:
    """Whether the nodes and child node spaces of ``nodespace`` need a layout: at least two
    of them, and at least half of them at exactly the position of another one (a file
    without positions puts every node at the origin). Nets drawn by hand are left alone."""
    with net.lock:
        pts = [net.node(u).position for u in net.nodes(nodespace)]
        pts += [net.nodespace(u).position for u in net.nodespaces(nodespace)]
    if len(pts) < 2:
        return False
    _, inverse, counts = np.unique(
        np.asarray(pts, float).reshape(-1, 2), axis=0, return_inverse=True, return_counts=True
    )
    shared = int((counts[inverse.reshape(-1)] > 1).sum())
    return 2 * shared >= len(pts)


def lay_out_overlapping(net: Nodenet) -> list[str]:
    """Lay out, in place, every node space of ``net`` whose items overlap (``overlapping``);
    returns those node spaces (outermost first). What the editor does when it opens a net."""
    done: list[str] = []
    for ns in net.nodespaces():
        if overlapping(net, ns):
            _place(net, layout_nodespace(net, ns))
            done.append(ns)
    return done


def relaid_out_text(path: str, prepare: Callable[[Nodenet], None] | None = None) -> tuple[str, int]:
    """The net file at ``path`` with every node space laid out: only the ``position`` entries
    of nodes and node spaces change (the rest of the file is kept as it is). The net is read
    with the project's loader (``prepare`` registers native node types), so a bad file is
    refused before anything is computed. Returns the new text and the number of positions."""
    import json
    from pathlib import Path

    from .persist import load_net_file

    net, _ = load_net_file(path, prepare)
    raw = json.loads(Path(path).read_text(encoding="utf-8"))
    new: dict[str, tuple[float, float]] = {}
    spaces: dict[str, tuple[float, float]] = {}
    for ns in net.nodespaces():
        pl = layout_nodespace(net, ns)
        new.update(zip(pl.nodes, pl.node_positions, strict=True))
        spaces.update(zip(pl.spaces, pl.space_positions, strict=True))
    for n in raw["nodes"]:
        n["position"] = list(new[n["uid"]])
    for sp in raw["nodespaces"]:
        if sp["uid"] in spaces:
            sp["position"] = list(spaces[sp["uid"]])
    return json.dumps(raw, indent=1) + "\n", len(new) + len(spaces)
