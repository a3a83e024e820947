"""What an agent perceives: body state and objects within its sensing range, by modality."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .actions import DATATARGETS

if TYPE_CHECKING:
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
SEEN_FIELDS = ("present", "dx", "dy", "dist", "bearing")
FOCUS_FIELDS = (*OBJECT_FIELDS, "depth", "probed", "amount", "parts")


def datasource_names(gestalts: Sequence[str], near_slots: int) -> list[str]:
    """Every DataSource name of an agent in a world with these gestalts."""
    names = [f"body.{f}" for f in BODY_FIELDS]
    names += [f"demand.{f}" for f in DEMAND_FIELDS]
    names += [f"near.{i}.{f}" for i in range(near_slots) for f in OBJECT_FIELDS]
    names += [f"seen.{g}.{f}" for g in gestalts for f in SEEN_FIELDS]
    names += [f"focus.{f}" for f in FOCUS_FIELDS]
    names += list(DATATARGETS)  # actuator feedback
    return names


def _wrap(angle: float | np.ndarray) -> float | np.ndarray:
    """Angle in radians -> [-1, 1) in units of pi."""
    return ((np.asarray(angle) / math.pi + 1.0) % 2.0) - 1.0


def sense(world: World, row: int, near_slots: int) -> dict[str, float]:
    """The DataSource values of the agent at row (without actuator feedback)."""
    ag, ob, cfg, terrain = world.agents, world.objects, world.config, world.terrain
    out: dict[str, float] = dict.fromkeys(datasource_names(ob.gestalts, near_slots), 0.0)
    for name in DATATARGETS:
        del out[name]
    pos = ag.pos[row]
    heading = float(ag.heading[row])
    alive = bool(ag.alive[row])
    code = int(terrain.codes_at(pos))
    levels = ag.levels[row]
    body = {
        "food": levels[0],
        "water": levels[1],
        "integrity": levels[2],
        "alive": float(alive),
        "x": pos[0],
        "y": pos[1],
        "heading": float(_wrap(heading)),
        "speed": ag.moved[row],
        "terrain": code,
        "locomotion": terrain.locomotion[code],
        "hazard": terrain.hazard[code],
        "damage": ag.damage[row],
        "busy": float(ag.pending[row] is not None),
    }
    for key, value in body.items():
        out[f"body.{key}"] = float(value)
    for i, key in enumerate(DEMAND_FIELDS):
        out[f"demand.{key}"] = float(1.0 - levels[i])
    if not alive or len(ob) == 0:
        return out

    delta = ob.pos - pos
    dist = np.hypot(delta[:, 0], delta[:, 1])
    visible = ob.perceivable() & (dist <= cfg.sensing_range)
    idx = np.flatnonzero(visible)
    order = idx[np.lexsort((ob.ids[idx], dist[idx]))]  # nearest first, ties by id
    bearing = _wrap(np.arctan2(delta[order, 1], delta[order, 0]) - heading)
    kinds = ob.kind[order]
    colour = ob.k_colour[kinds]
    feats = np.column_stack(
        [
            np.ones(len(order)),
            ob.k_gestalt[kinds],
            delta[order, 0],
            delta[order, 1],
            dist[order],
            bearing,
            2.0 * ob.k_radius[kinds],
            colour,
            ob.k_weight[kinds],
        ]
    )
    roots = np.flatnonzero(ob.parent[order] < 0)[:near_slots]
    for slot, j in enumerate(roots):
        for f, value in zip(OBJECT_FIELDS, feats[j], strict=True):
            out[f"near.{slot}.{f}"] = float(value)
    # Nearest object of each gestalt: first occurrence in distance order.
    gest, first = np.unique(feats[:, 1].astype(np.int64), return_index=True)
    for g, j in zip(gest, first, strict=True):
        prefix = f"seen.{ob.gestalts[g - 1]}."
        out[prefix + "present"] = 1.0
        out[prefix + "dx"] = float(feats[j, 2])
        out[prefix + "dy"] = float(feats[j, 3])
        out[prefix + "dist"] = float(feats[j, 4])
        out[prefix + "bearing"] = float(feats[j, 5])
    focus_row = ob.row_of.get(ag.focus[row], -1)
    if focus_row >= 0 and visible[focus_row]:
        j = int(np.flatnonzero(order == focus_row)[0])
        for f, value in zip(OBJECT_FIELDS, feats[j], strict=True):
            out[f"focus.{f}"] = float(value)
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
