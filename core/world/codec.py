"""The world's state as the file model (schema.py) and back: ``world_to_model`` and
``world_from_model``. It does not import world.py (the world uses it for ``reset``); the caller
passes the class to build. File-level work (text, paths, nets named by path) is persistence.py.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .actions import ACTIONS, GRID_MOVES, WHEELS, ActionResult, PendingAction
from .agents import GRID, LOCOMOTION_NAMES, Probe
from .config import fastest_motion
from .errors import WorldError, WorldFileError
from .objects import Effect, ObjectKind, Part
from .schema import (
    AgentModel,
    EffectModel,
    KindModel,
    ObjectModel,
    PendingModel,
    ProbeModel,
    ResultModel,
    TerrainModel,
    TerrainTypeModel,
    WorldFileModel,
)
from .terrain import Terrain, TerrainType

if TYPE_CHECKING:
    from .world import World


def _effect_model(e: Effect | None) -> EffectModel | None:
    return None if e is None else EffectModel(food=e.food, water=e.water, integrity=e.integrity)


def kind_to_model(k: ObjectKind) -> KindModel:
    return KindModel(
        name=k.name,
        gestalt=k.gestalt,
        radius=k.radius,
        colour=k.colour,
        weight=k.weight,
        solid=k.solid,
        capacity=k.capacity,
        regrow=k.regrow,
        eat=_effect_model(k.eat),
        drink=_effect_model(k.drink),
        contact_damage=k.contact_damage,
        parts=[{"kind": p.kind, "dx": p.dx, "dy": p.dy} for p in k.parts],
        light=k.light,
    )


def kind_from_model(m: KindModel) -> ObjectKind:
    def eff(e: EffectModel | None) -> Effect | None:
        return None if e is None else Effect(e.food, e.water, e.integrity)

    return ObjectKind(
        name=m.name,
        gestalt=m.gestalt,
        radius=m.radius,
        colour=tuple(m.colour),
        weight=m.weight,
        solid=m.solid,
        capacity=m.capacity,
        regrow=m.regrow,
        eat=eff(m.eat),
        drink=eff(m.drink),
        contact_damage=m.contact_damage,
        parts=tuple(Part(p.kind, p.dx, p.dy) for p in m.parts),
        light=m.light,
    )


def world_to_model(world: World) -> WorldFileModel:
    """Describe the whole state of a world (enough to continue the run after loading)."""
    with world.lock:
        t = world.terrain
        terrain = TerrainModel(
            cell_size=t.cell_size,
            types=[
                TerrainTypeModel(
                    name=x.name,
                    locomotion=x.locomotion,
                    hazard=x.hazard,
                    passable=x.passable,
                    drinkable=x.drinkable,
                    colour=x.colour,
                )
                for x in t.types
            ],
            rows=t.to_rows(),
        )
        ob = world.objects
        objects = []
        for r in range(len(ob)):
            parent = int(ob.parent[r])
            objects.append(
                ObjectModel(
                    id=int(ob.ids[r]),
                    kind=ob.kinds[ob.kind[r]].name,
                    parent=int(ob.ids[parent]) if parent >= 0 else None,
                    x=float(ob.rel[r, 0]),
                    y=float(ob.rel[r, 1]),
                    amount=float(ob.amount[r]),
                )
            )
        ag = world.agents
        agents = []
        for r in range(len(ag)):
            aid = int(ag.ids[r])
            body = world.physics.bodies.get(aid)
            pending = ag.pending[r]
            probe = ag.probe[r]
            agents.append(
                AgentModel(
                    id=aid,
                    name=ag.names[r],
                    locomotion="grid" if ag.mode[r] == GRID else "wheels",
                    x=float(ag.pos[r, 0]),
                    y=float(ag.pos[r, 1]),
                    heading=float(ag.heading[r]),
                    food=float(ag.levels[r, 0]),
                    water=float(ag.levels[r, 1]),
                    integrity=float(ag.levels[r, 2]),
                    alive=bool(ag.alive[r]),
                    wheels=(float(ag.wheels[r, 0]), float(ag.wheels[r, 1])),
                    drive=(float(ag.drive[r, 0]), float(ag.drive[r, 1])),
                    velocity=world.physics.velocity(aid) if body is not None else (0.0, 0.0),
                    damage=float(ag.damage[r]),
                    moved=float(ag.moved[r]),
                    signal=float(ag.signal[r]),
                    focus=ag.focus[r] if ag.focus[r] > 0 else None,
                    probe=None
                    if probe is None
                    else ProbeModel(object=probe.oid, amount=probe.amount, parts=probe.parts),
                    pending=None
                    if pending is None
                    else PendingModel(
                        name=pending.name,
                        remaining=pending.remaining,
                        started=pending.started,
                        target=pending.target,
                        dest=pending.dest,
                    ),
                    results=[
                        ResultModel(
                            action=x.action,
                            outcome=x.outcome,
                            tick=x.tick,
                            reason=x.reason,
                            seq=x.seq,
                        )
                        for x in ag.results[r].values()
                    ],
                    age=int(ag.age[r]),
                    mind=world.minds.get(aid),
                )
            )
        return WorldFileModel(
            name=world.name,
            seed=world.seed,
            tick=world.tick,
            rng_state=world.rng.bit_generator.state,
            result_seq=world.machine.seq,
            next_object_id=world.next_object_id,
            next_agent_id=world.next_agent_id,
            config=world.config,
            terrain=terrain,
            kinds=[kind_to_model(k) for k in ob.kinds],
            objects=objects,
            agents=agents,
        )


def world_from_model(
    m: WorldFileModel, path: str = "<world>", cls: type[World] | None = None
) -> World:
    """Build a world (of class ``cls``; the caller passes ``World``) from a validated model;
    WorldFileError names the JSON path of a problem."""
    assert cls is not None, "pass the World class (core.world.persistence does)"
    where = "$.terrain"
    try:
        types = [
            TerrainType(x.name, x.locomotion, x.hazard, x.passable, x.drinkable, tuple(x.colour))
            for x in m.terrain.types
        ]
        terrain = Terrain.from_rows(m.terrain.rows, types, m.terrain.cell_size)
        where = "$.kinds"
        world = cls(terrain, [kind_from_model(k) for k in m.kinds], m.config, m.seed, m.name)
        for i, o in enumerate(m.objects):
            where = f"$.objects[{i}]"
            if o.parent is not None and o.parent not in world.objects.row_of:
                raise WorldError(f"parent {o.parent} is not an earlier object")
            world.add_object(
                o.kind, o.x, o.y, parent=o.parent, amount=o.amount, with_parts=False, oid=o.id
            )
        for i, a in enumerate(m.agents):
            where = f"$.agents[{i}]"
            _add_agent(world, a)
        where = "$"
        world.tick = m.tick
        world.machine.seq = m.result_seq
        world.next_object_id = max(world.next_object_id, m.next_object_id)
        world.next_agent_id = max(world.next_agent_id, m.next_agent_id)
        if m.rng_state is not None:
            where = "$.rng_state"
            try:
                world.rng.bit_generator.state = m.rng_state.model_dump()
            except (TypeError, ValueError, KeyError, OverflowError) as exc:
                raise WorldError(
                    f"not a valid {type(world.rng.bit_generator).__name__} state ({exc})"
                ) from None
    except WorldError as exc:
        raise WorldFileError(path, where, str(exc)) from None
    return world


def _check_move(world: World, a: AgentModel) -> None:
    """A pending grid move must end on the map on ground the agent can stand on, one cell
    along its direction, and its velocity must bring the agent there when it completes."""
    p = a.pending
    assert p is not None
    t = world.terrain
    if a.locomotion != "grid":
        raise WorldError(f"a wheeled agent cannot be doing a grid move ({p.name})")
    if p.dest is None:
        raise WorldError(f"pending {p.name} needs its destination")
    dest = np.array(p.dest, float)
    problem = world.ground_problem(dest, world.contact_slack())
    if problem:
        raise WorldError(f"pending {p.name} to ({dest[0]}, {dest[1]}): {problem}")
    way = dest - np.array([a.x, a.y])
    direction = np.array(GRID_MOVES[p.name], float)
    along = float(way @ direction)
    tol = 1e-6 * t.cell_size
    if (
        abs(way[0] * direction[1] - way[1] * direction[0]) > tol
        or not -tol <= along <= t.cell_size + tol
    ):
        raise WorldError(
            f"pending {p.name} to ({dest[0]}, {dest[1]}) is not one cell along its direction "
            f"from the agent at ({a.x}, {a.y})"
        )
    arrive = np.array([a.x, a.y]) + np.array(a.velocity) * p.remaining
    if np.abs(arrive - dest).max() > tol:
        raise WorldError(
            f"pending {p.name}: velocity {tuple(a.velocity)} for {p.remaining} ticks does not "
            f"reach its destination ({dest[0]}, {dest[1]})"
        )


def _add_agent(world: World, a: AgentModel) -> None:
    t = world.terrain
    if a.alive:
        # A living body must be able to stand exactly where it was saved (map, terrain,
        # overlap; with the slack of bodies already in contact).
        world.add_agent(
            a.x,
            a.y,
            a.locomotion,
            a.heading,
            a.name,
            aid=a.id,
            slack=world.contact_slack(),
            snap=False,
        )
    else:
        if not (0 <= a.x <= t.width and 0 <= a.y <= t.height):
            raise WorldError(f"a dead agent at ({a.x}, {a.y}) is off the map")
        if a.pending is not None:
            raise WorldError("a dead agent has no pending action")
        if a.id in world.agents.row_of:
            raise WorldError(f"agent id {a.id} is taken")
        world.agents.append(
            a.id,
            a.name,
            LOCOMOTION_NAMES[a.locomotion],
            (a.x, a.y),
            a.heading,
            (a.food, a.water, a.integrity),
            alive=False,
        )
        world.next_agent_id = max(world.next_agent_id, a.id + 1)
    ag = world.agents
    r = ag.row_of[a.id]
    ag.pos[r] = (a.x, a.y)  # exactly as saved (add_agent snaps grid agents to cell centres)
    ag.levels[r] = (a.food, a.water, a.integrity)
    if a.locomotion == "grid" and any(a.wheels):
        raise WorldError("a grid agent cannot have wheel speeds")
    ag.wheels[r] = a.wheels
    ag.drive[r] = a.drive
    ag.damage[r] = a.damage
    ag.moved[r] = a.moved
    ag.age[r] = a.age
    ag.signal[r] = a.signal if a.alive else 0.0
    if a.mind is not None:
        if isinstance(a.mind.net, str):
            raise WorldError(
                f"the net {a.mind.net!r} is named by path; load the world from its file "
                "(load_world) so that the path can be resolved"
            )
        world.minds[a.id] = a.mind
    if a.focus is not None and a.focus not in world.objects.row_of:
        raise WorldError(f"focus {a.focus} is not an object")
    ag.focus[r] = a.focus if a.focus is not None else -1
    if a.probe is not None:
        ag.probe[r] = Probe(a.probe.object, a.probe.amount, a.probe.parts)
    moving = a.pending is not None and a.pending.name in GRID_MOVES
    if a.locomotion == "grid" and not moving and any(a.velocity):
        raise WorldError("a grid agent moves only during a grid move: its velocity must be 0")
    fastest = fastest_motion(world.config, t.cell_size)
    if a.alive and a.locomotion == "wheels" and math.hypot(*a.velocity) > fastest * (1 + 1e-9):
        # the first physics step moves a body by its saved velocity: never faster than it can
        raise WorldError(
            f"velocity {tuple(a.velocity)} is faster than an agent moves ({fastest:g} a tick)"
        )
    if a.pending is not None:
        p = a.pending
        if p.name not in ACTIONS:
            raise WorldError(f"pending action {p.name!r} is not an action")
        if moving:
            _check_move(world, a)
        elif p.dest is not None:
            raise WorldError(f"pending {p.name} cannot have a destination")
        ag.pending[r] = PendingAction(p.name, p.remaining, p.started, p.target, p.dest)
        if p.dest is not None:
            ag.dest[r] = p.dest
    for res in a.results:
        if res.action not in ACTIONS and res.action not in WHEELS:
            continue  # results of unknown requests are kept only in memory
        ag.results[r][res.action] = ActionResult(
            res.action, res.outcome, res.tick, res.reason, res.seq
        )
    body = world.physics.bodies.get(a.id)
    if body is not None:
        # what the physics was doing: a grid move's velocity (checked), a wheeled body's own
        world.physics.place(a.id, (a.x, a.y), a.heading)
        body.velocity = a.velocity
        if a.locomotion == "wheels":
            body.drive = a.drive
            body.angular_velocity = a.drive[1]
