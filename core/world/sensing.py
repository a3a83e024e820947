"""What an agent perceives: body state and objects within its sensing range, by modality."""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from .actions import DATATARGETS
from .agents import WHEELED, heading_in_pi
from .objects import WHOLE

if TYPE_CHECKING:
    from .agents import Agents
    from .config import WorldConfig
    from .objects import Objects
    from .world import World

BODY_FIELDS = (
    "food",
    "water",
    "integrity",
    "alive",
    "x",
    "y",
    "heading",
    "speed",
    "terrain",
    "locomotion",
    "hazard",
    "damage",
    "busy",
    "age",
    "wheeled",
)
DEMAND_FIELDS = ("food", "water", "integrity")
OBJECT_FIELDS = (
    "present",
    "gestalt",
    "dx",
    "dy",
    "dist",
    "bearing",
    "extent",
    "red",
    "green",
    "blue",
    "weight",
)
SEEN_FIELDS = ("present", "dx", "dy", "dist", "bearing", "extent", "red", "green", "blue", "weight")
FOCUS_FIELDS = (*OBJECT_FIELDS, "depth", "probed", "amount", "parts")
LIGHT_FIELDS = ("left", "right")
# Two light sensors on the body's rim, this far left and right of the heading (radians).
LIGHT_SENSOR_ANGLE = math.pi / 4


_KIND_COLUMNS = [1, 6, 7, 8, 9, 10]


def datasource_names(gestalts: Sequence[str], near_slots: int) -> list[str]:
    """Every DataSource name of an agent in a world with these gestalts."""
    return list(_names(tuple(gestalts), near_slots))


@lru_cache(maxsize=64)
def _names(gestalts: tuple[str, ...], near_slots: int) -> tuple[str, ...]:
    names = [f"body.{f}" for f in BODY_FIELDS]
    names += [f"demand.{f}" for f in DEMAND_FIELDS]
    names += [f"near.{i}.{f}" for i in range(near_slots) for f in OBJECT_FIELDS]
    names += [f"seen.{g}.{f}" for g in gestalts for f in SEEN_FIELDS]
    names += [f"focus.{f}" for f in FOCUS_FIELDS]
    names += [f"light.{f}" for f in LIGHT_FIELDS]
    names += ["agents.near", "signal.heard"]
    names += list(DATATARGETS)  # actuator feedback
    return tuple(names)


@lru_cache(maxsize=64)
def _keys(
    gestalts: tuple[str, ...], near_slots: int
) -> tuple[
    dict[str, float], tuple[tuple[str, ...], ...], tuple[tuple[str, ...], ...], tuple[str, ...]
]:
    """Precomputed key names: (zeroed template, keys per near slot, keys per gestalt, focus)."""
    template = dict.fromkeys(_names(gestalts, near_slots), 0.0)
    for name in DATATARGETS:
        del template[name]
    near = tuple(tuple(f"near.{i}.{f}" for f in OBJECT_FIELDS) for i in range(near_slots))
    seen = tuple(tuple(f"seen.{g}.{f}" for f in SEEN_FIELDS) for g in gestalts)
    focus = tuple(f"focus.{f}" for f in OBJECT_FIELDS)
    return template, near, seen, focus


def _wrap(angle: float | np.ndarray) -> float | np.ndarray:
    """Angle in radians -> [-1, 1) in units of pi."""
    return ((np.asarray(angle) / math.pi + 1.0) % 2.0) - 1.0


def sense(world: World, row: int, near_slots: int) -> dict[str, float]:
    """The DataSource values of the agent at row (without actuator feedback)."""
    ag, ob, cfg, terrain = world.agents, world.objects, world.config, world.terrain
    template, near_keys, seen_keys, focus_keys = _keys(ob.gestalts, near_slots)
    out = template.copy()
    pos = ag.pos[row]
    x, y = pos.tolist()
    heading = float(ag.heading[row])
    alive = bool(ag.alive[row])
    code = terrain.code_at(x, y)
    food, water, integrity = ag.levels[row].tolist()
    out.update(
        {
            "body.food": food,
            "body.water": water,
            "body.integrity": integrity,
            "body.alive": float(alive),
            "body.x": x,
            "body.y": y,
            "body.heading": heading_in_pi(heading),
            "body.speed": float(ag.moved[row]),
            "body.terrain": float(code),
            "body.locomotion": float(terrain.locomotion[code]),
            "body.hazard": float(terrain.hazard[code]),
            "body.damage": float(ag.damage[row]),
            "body.busy": float(ag.pending[row] is not None),
            "body.age": float(ag.age[row]),
            "body.wheeled": float(ag.mode[row] == WHEELED),
            "demand.food": 1.0 - food,
            "demand.water": 1.0 - water,
            "demand.integrity": 1.0 - integrity,
        }
    )
    if not alive:
        return out
    out["agents.near"], out["signal.heard"] = _neighbours(ag, row, cfg.sensing_range)
    if len(ob) == 0:
        return out
    lamps = ob.light_rows()
    if len(lamps):
        out["light.left"], out["light.right"] = _brightness(ob, lamps, pos, heading, cfg)

    near = ob.within(pos, cfg.sensing_range * (1 + 1e-9))
    cap = ob.capacity[near]
    near = near[(ob.parent[near] < 0) | (cap == 0) | (ob.amount[near] >= WHOLE)]
    delta = ob.pos[near] - pos
    dist = np.hypot(delta[:, 0], delta[:, 1])
    keep = dist <= cfg.sensing_range  # the exact test (the tree query had a little slack)
    near, delta, dist = near[keep], delta[keep], dist[keep]
    local = np.lexsort((ob.ids[near], dist))  # nearest first, ties by id
    order = near[local]
    delta, dist = delta[local], dist[local]
    bearing = _wrap(np.arctan2(delta[:, 1], delta[:, 0]) - heading)
    feats = np.empty((len(order), len(OBJECT_FIELDS)))
    feats[:, 0] = 1.0
    feats[:, 2] = delta[:, 0]
    feats[:, 3] = delta[:, 1]
    feats[:, 4] = dist
    feats[:, 5] = bearing
    # gestalt, extent, red, green, blue, weight: one lookup in the per-kind table
    feats[:, _KIND_COLUMNS] = ob.kind_features()[ob.kind[order]]
    rows = feats.tolist()
    parents = ob.parent[order].tolist()
    slot = 0
    first: dict[int, list[float]] = {}
    for f, parent in zip(rows, parents, strict=True):
        if parent < 0 and slot < near_slots:
            out.update(zip(near_keys[slot], f, strict=True))
            slot += 1
        # The nearest object of each gestalt is its first in distance order.
        first.setdefault(int(f[1]), f)
    for g, f in first.items():
        # present, dx, dy, dist, bearing, extent, red, green, blue, weight: all but the gestalt
        out.update(zip(seen_keys[g - 1], (f[0], *f[2:]), strict=True))
    focus_row = ob.row_of.get(ag.focus[row], -1)
    where = np.flatnonzero(order == focus_row) if focus_row >= 0 else ()
    if len(where):
        j = int(where[0])
        out.update(zip(focus_keys, rows[j], strict=True))
        depth, r = 0, focus_row
        while ob.parent[r] >= 0:
            depth, r = depth + 1, int(ob.parent[r])
        out["focus.depth"] = float(depth)
        probe = ag.probe[row]
        if probe is not None and probe.oid == ag.focus[row]:
            out["focus.probed"] = 1.0
            out["focus.amount"] = probe.amount
            out["focus.parts"] = float(probe.parts)
    return out


def _neighbours(ag: Agents, row: int, sensing_range: float) -> tuple[float, float]:
    """(number, summed signals) of the other living agents whose centre is within sensing
    range (the agent itself is alive)."""
    if len(ag) == 1:
        return 0.0, 0.0
    p = ag.pos
    x, y = p[row]
    d = np.hypot(p[:, 0] - x, p[:, 1] - y)
    near = (d <= sensing_range) & ag.alive
    near[row] = False
    return float(np.count_nonzero(near)), float(ag.signal[near].sum())


def _brightness(
    ob: Objects, lamps: np.ndarray, pos: np.ndarray, heading: float, cfg: WorldConfig
) -> tuple[float, float]:
    """Brightness at the two light sensors: the sum over light sources of
    gain · intensity / (d + 1)², d the distance from the sensor to the source's centre and
    gain = (1 + cos θ) / 2, θ the angle between the sensor's direction (LIGHT_SENSOR_ANGLE left
    or right of the heading) and the source: a light straight along a sensor counts fully,
    one right behind it not at all (no shadows)."""
    angles = heading + np.array([LIGHT_SENSOR_ANGLE, -LIGHT_SENSOR_ANGLE])
    axes = np.column_stack([np.cos(angles), np.sin(angles)])  # (2, 2)
    sensors = pos + cfg.agent_radius * axes
    delta = ob.pos[None, lamps, :] - sensors[:, None, :]  # (2, n, 2)
    d = np.hypot(delta[..., 0], delta[..., 1])
    cos = np.einsum("snk,sk->sn", delta, axes) / np.maximum(d, 1e-12)
    gain = 0.5 * (1.0 + cos)
    b = (gain * ob.k_light[ob.kind[lamps]] / (d + 1.0) ** 2).sum(axis=1)
    return float(b[0]), float(b[1])
