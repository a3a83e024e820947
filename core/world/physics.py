"""Rigid-body physics on pymunk: agents are bodies; solid objects and impassable cells are
static shapes that block them."""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk.batch as batch

from .terrain import Terrain

_POSE = batch.BodyFields.BODY_ID | batch.BodyFields.ANGLE | batch.BodyFields.POSITION
_POSE_LAYOUT = batch.get_body_layout(_POSE)


def _drive(body: pymunk.Body, gravity: object, damping: float, dt: float) -> None:
    # Runs before the contact solver, so the solver can cancel the part of the commanded
    # velocity that pushes into an obstacle. Setting body.velocity from outside instead would
    # overwrite the solver's answer every tick and let agents sink into walls.
    speed, omega = body.drive
    angle = body.angle
    body.velocity = (speed * math.cos(angle), speed * math.sin(angle))
    body.angular_velocity = omega


def _outline(terrain: Terrain) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Walls between passable and impassable cells (and the map border), merged into long
    straight segments. Outlines have no inner seams for a sliding agent to catch on, as
    boxes per cell would have."""
    cs = terrain.cell_size
    solid = np.pad(terrain.impassable_mask(), 1, constant_values=True)
    walls: list[tuple[tuple[float, float], tuple[float, float]]] = []
    # Horizontal walls lie between padded rows i and i + 1 (y = i * cs).
    horizontal = solid[:-1, 1:-1] != solid[1:, 1:-1]
    for i, line in enumerate(horizontal):
        for start, stop in _runs(line):
            walls.append(((start * cs, i * cs), (stop * cs, i * cs)))
    vertical = solid[1:-1, :-1] != solid[1:-1, 1:]
    for j, line in enumerate(vertical.T):
        for start, stop in _runs(line):
            walls.append(((j * cs, start * cs), (j * cs, stop * cs)))
    return walls


def _runs(line: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.concatenate([[0], line.astype(np.int8), [0]])))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


class Physics:
    """The pymunk space of one world. Agents are addressed by agent id."""

    def __init__(self, terrain: Terrain) -> None:
        self.space = pymunk.Space()
        # Chipmunk's default slop (0.1) is a third of an agent here.
        self.space.collision_slop = 0.005
        self._terrain_shapes: list[pymunk.Shape] = []
        self._object_shapes: dict[int, pymunk.Shape] = {}
        self.bodies: dict[int, pymunk.Body] = {}
        self._buffer = batch.Buffer()
        self._native_rows: np.ndarray | None = None
        self.set_terrain(terrain)

    def set_terrain(self, terrain: Terrain) -> None:
        """(Re)build the static shapes of impassable cells and the map border."""
        if self._terrain_shapes:
            self.space.remove(*self._terrain_shapes)
        static = self.space.static_body
        shapes: list[pymunk.Shape] = [
            pymunk.Segment(static, a, b, 0.0) for a, b in _outline(terrain)
        ]
        for s in shapes:
            s.friction = 0.0
            s.elasticity = 0.0
        self.space.add(*shapes)
        self._terrain_shapes = shapes

    def add_object(self, oid: int, pos: np.ndarray, radius: float) -> None:
        shape = pymunk.Circle(self.space.static_body, radius, offset=(float(pos[0]), float(pos[1])))
        shape.friction = 0.0
        self.space.add(shape)
        self._object_shapes[oid] = shape

    def remove_object(self, oid: int) -> None:
        shape = self._object_shapes.pop(oid, None)
        if shape is not None:
            self.space.remove(shape)

    def add_agent(
        self,
        aid: int,
        pos: np.ndarray,
        angle: float,
        radius: float,
        kinematic: bool,
        velocity: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        """Grid agents are kinematic (moved exactly along their path); wheeled agents dynamic."""
        if kinematic:
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        else:
            # Infinite moment and frictionless shapes: contacts never spin an agent.
            body = pymunk.Body(1.0, math.inf)
            body.drive = (0.0, 0.0)
            body.velocity_func = _drive
        body.position = (float(pos[0]), float(pos[1]))
        body.angle = float(angle)
        body.velocity = velocity
        shape = pymunk.Circle(body, radius)
        shape.friction = 0.0
        shape.elasticity = 0.0
        self.space.add(body, shape)
        self.bodies[aid] = body
        self._native_rows = None

    def remove_agent(self, aid: int) -> None:
        body = self.bodies.pop(aid, None)
        if body is not None:
            self.space.remove(body, *body.shapes)
            self._native_rows = None

    def set_drive(self, aid: int, speed: float, omega: float, changed: bool) -> None:
        """Command a wheeled agent; when the command changed, it also acts in this very tick."""
        body = self.bodies[aid]
        body.drive = (speed, omega)
        if changed:
            angle = body.angle
            body.velocity = (speed * math.cos(angle), speed * math.sin(angle))
            body.angular_velocity = omega

    def set_velocity(self, aid: int, velocity: tuple[float, float]) -> None:
        self.bodies[aid].velocity = velocity

    def place(self, aid: int, pos: tuple[float, float], angle: float | None = None) -> None:
        body = self.bodies[aid]
        body.position = pos
        if angle is not None:
            body.angle = angle
        self.space.reindex_shapes_for_body(body)

    def step(self, substeps: int = 1) -> None:
        """One world tick: ``substeps`` equal physics steps (WorldConfig.substeps), so that no
        step moves a body more than a fraction of its radius and nothing tunnels."""
        dt = 1.0 / substeps
        for _ in range(substeps):
            self.space.step(dt)

    def read_poses(self, row_of: dict[int, int], pos: np.ndarray, angle: np.ndarray) -> None:
        """Copy positions and angles of all agent bodies into pos/angle (rows of row_of)."""
        buf = self._buffer
        buf.clear()
        batch.get_space_bodies(self.space, _POSE, buf)
        if self._native_rows is None:
            # Native order changes only when bodies are added or removed.
            ids = np.frombuffer(buf.int_buf(), dtype=np.uintp)
            by_body = {b.id: row_of[aid] for aid, b in self.bodies.items()}
            self._native_rows = np.array([by_body.get(int(i), -1) for i in ids], np.int64)
        floats = np.frombuffer(buf.float_buf(), dtype=np.float64)
        stride = _POSE_LAYOUT.float_stride
        recs = floats.reshape(-1, stride)
        rows = self._native_rows
        sel = rows >= 0
        a_off = _POSE_LAYOUT[batch.BodyFields.ANGLE][0]
        p_off = _POSE_LAYOUT[batch.BodyFields.POSITION][0]
        angle[rows[sel]] = recs[sel, a_off]
        pos[rows[sel]] = recs[sel, p_off : p_off + 2]

    def reindex_rows(self) -> None:
        """Call after agent rows moved (an agent was removed)."""
        self._native_rows = None

    def velocity(self, aid: int) -> tuple[float, float]:
        v = self.bodies[aid].velocity
        return (float(v[0]), float(v[1]))
