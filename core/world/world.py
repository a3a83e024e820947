"""The world: terrain, objects, agents, physics and plant growth, stepped in discrete ticks.

``World`` holds the state and the agent contract (reset, act, set_wheels, set_signal, step,
observe, results, spec); editing lives in editing.py, the action state machine in machine.py and
perception in sensing.py.
"""

from __future__ import annotations

import logging
import threading
import warnings
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

from core.validation import MAX_MAGNITUDE, seed_error

from .actions import DATATARGETS, FAILURE, WHEELS, ActionResult
from .agents import GRID, LEVEL_NAMES, WHEELED, Agents, BodyState
from .codec import world_from_model, world_to_model
from .config import WorldConfig, physics_problem, substeps
from .contract import WorldSpec
from .editing import WorldEditing, finite
from .errors import WorldError
from .growth import GrowthState, PlantGrowth
from .machine import ActionMachine
from .objects import ObjectKind, Objects
from .physics import Physics
from .sensing import datasource_names, sense
from .terrain import Terrain

log = logging.getLogger("core.world")


class World(WorldEditing):
    """A MicroPsi terrain world (paper §2.2).

    The world owns one seeded numpy Generator (all its randomness) and steps once per tick,
    whatever the number of agents. Agents use it only through the agent contract:
    ``reset(seed)``, ``act(agent, action)`` / ``set_wheels`` / ``set_signal``, ``step()``,
    ``observe(agent)``,
    ``results(agent)`` and ``spec()``; actions start with the next step and their results
    arrive later. All public methods are thread-safe.
    """

    def __init__(
        self,
        terrain: Terrain,
        kinds: Sequence[ObjectKind],
        config: WorldConfig | None = None,
        seed: int = 0,
        name: str = "world",
    ) -> None:
        self.name = name
        problem = seed_error(seed)
        if problem:
            raise WorldError(f"seed {problem}")
        self.seed = int(seed)
        if max(terrain.width, terrain.height) > MAX_MAGNITUDE:
            raise WorldError(
                f"a map {max(terrain.width, terrain.height):g} units across is larger than "
                f"{MAX_MAGNITUDE:g} (positions beyond it cannot be saved)"
            )
        self.terrain = terrain
        self.config = config or WorldConfig()
        self.objects = Objects(kinds)
        self.agents = Agents()
        self.rng = np.random.default_rng(self.seed)
        self.tick = 0
        self.physics = Physics(terrain)
        self.growth = PlantGrowth()
        self.events: deque[tuple[int, ActionResult]] = deque(maxlen=1000)
        self.lock = threading.RLock()
        self._ticked = threading.Condition(self.lock)
        self.machine = ActionMachine(self)
        # What drives each body, as the world file names it (schema.MindModel): the world only
        # carries it, so that saving a world keeps its agents' nets (core.agents runs them).
        self.minds: dict[int, Any] = {}
        self._start: Any = None  # the state before the first step, for reset()
        self.next_object_id = 1
        self.next_agent_id = 1

    # ------------------------------------------------------------ the contract
    def reset(self, seed: int | None = None) -> None:
        """Start the run again: the world returns to the state it was in when the run began
        (the first ``act``, ``set_wheels`` or ``step`` since it was made, loaded or reset;
        edits made before that are part of the start), and with ``seed`` its generator (and
        ``seed``) start afresh from that seed. Before the run began only the seeding happens.
        Objects holding the world (adapters, agents) keep working with it."""
        with self.lock:
            if self._start is not None:
                fresh = world_from_model(self._start, f"<start of {self.name}>", type(self))
                # The lock, the tick condition and a replaced growth component (a Ray actor)
                # belong to this object, not to its state.
                for key, value in vars(fresh).items():
                    if key not in ("lock", "_ticked", "growth"):
                        setattr(self, key, value)
                self.machine.w = self
                self._start = None
            if seed is not None:
                problem = seed_error(int(seed) if isinstance(seed, np.integer) else seed)
                if problem:
                    raise WorldError(f"seed {problem}")
                self.seed = int(seed)
                self.rng = np.random.default_rng(self.seed)

    @property
    def config(self) -> WorldConfig:
        """The world's settings; setting them checks that the physics can simulate them with
        this terrain (``physics_problem``) and sets the physics steps per tick."""
        return self._config

    @config.setter
    def config(self, value: WorldConfig) -> None:
        if not isinstance(value, WorldConfig):
            raise WorldError(f"config must be a WorldConfig, got {type(value).__name__}")
        problem = physics_problem(value, self.terrain.cell_size)
        if problem:
            raise WorldError(problem)
        self._config = value
        self.substeps = substeps(value, self.terrain.cell_size)

    def act(self, aid: int, action: str) -> ActionResult | None:
        """Ask for a discrete action (a name of ``ACTIONS``); the next step starts it. Returns
        a failure result at once for an unknown agent or action name (also logged), else
        None: the result comes later in ``results(aid)``."""
        with self.lock:
            self._begin_run()
            return self.machine.request(aid, action)

    def set_wheels(self, aid: int, left: float, right: float) -> None:
        """Set a wheeled agent's wheel speeds (each clipped to [-1, 1] of the maximum speed);
        they stay until changed. Wheel speeds on a grid agent are refused with a failure
        result on wheel_left/wheel_right."""
        with self.lock:
            row = self._row(aid)
            if not finite(left, right):
                raise WorldError(f"wheel speeds must be finite, got ({left}, {right})")
            self._begin_run()
            if self.agents.mode[row] != WHEELED and (left or right):
                for name in WHEELS:
                    self.machine.reject(aid, name, "this agent moves on the grid, not on wheels")
                return
            self.agents.wheels[row] = np.clip([left, right], -1.0, 1.0)

    def set_signal(self, aid: int, value: float) -> None:
        """Set the social signal agent ``aid`` emits (clipped to [-1, 1]; positive is
        friendly); it stays until changed and other living agents within sensing range hear
        it (``signal.heard``). A dead agent emits nothing."""
        with self.lock:
            row = self._row(aid)
            if not finite(value):
                raise WorldError(f"a signal must be finite, got {value}")
            self._begin_run()
            if self.agents.alive[row]:
                self.agents.signal[row] = float(np.clip(value, -1.0, 1.0))

    def step(self, n: int = 1) -> None:
        """Advance the simulation by n ticks."""
        for _ in range(n):
            with self.lock:
                self._step()
                self._ticked.notify_all()

    def observe(self, aid: int, near_slots: int = 3) -> dict[str, float]:
        """The DataSource values of an agent's senses and body (docs/world.md); actuator
        feedback is built from ``results`` by whoever reads them (``WorldAdapter``)."""
        with self.lock:
            return sense(self, self._row(aid), near_slots)

    def results(self, aid: int) -> dict[str, ActionResult]:
        """The latest result of each action name of an agent."""
        with self.lock:
            return dict(self.agents.results[self._row(aid)])

    def spec(self, near_slots: int = 3) -> WorldSpec:
        """The names an agent of this world can sense and act on, its gestalts and config."""
        names = datasource_names(self.gestalts, near_slots)
        return WorldSpec(self.gestalts, tuple(names), DATATARGETS, self.config, near_slots)

    def wait_tick(self, after: int, timeout: float | None = None) -> int:
        """Block until the world's tick is greater than ``after`` (or ``timeout`` seconds
        passed); returns the tick. For agents on their own clocks."""
        with self._ticked:
            self._ticked.wait_for(lambda: self.tick > after, timeout)
            return self.tick

    # ------------------------------------------------------------ old names
    def request(self, aid: int, action: str) -> ActionResult | None:
        """Deprecated name of ``act``."""
        warnings.warn("World.request is deprecated; use World.act", DeprecationWarning, 2)
        return self.act(aid, action)

    def sense(self, aid: int, near_slots: int = 3) -> dict[str, float]:
        """Deprecated name of ``observe``."""
        warnings.warn("World.sense is deprecated; use World.observe", DeprecationWarning, 2)
        return self.observe(aid, near_slots)

    # ------------------------------------------------------------------ views
    @property
    def gestalts(self) -> tuple[str, ...]:
        """Gestalt names; the Gestalt id agents sense is the index here plus one (0 = none)."""
        return self.objects.gestalts

    def body(self, aid: int) -> BodyState:
        """A snapshot of one agent's body (for tools and tests; agents read ``observe``)."""
        with self.lock:
            row = self._row(aid)
            ag = self.agents
            pending = ag.pending[row]
            return BodyState(
                id=aid,
                name=ag.names[row],
                locomotion="grid" if ag.mode[row] == GRID else "wheels",
                x=float(ag.pos[row, 0]),
                y=float(ag.pos[row, 1]),
                heading=float(ag.heading[row]),
                food=float(ag.levels[row, 0]),
                water=float(ag.levels[row, 1]),
                integrity=float(ag.levels[row, 2]),
                alive=bool(ag.alive[row]),
                damage=float(ag.damage[row]),
                pending=pending.name if pending else None,
                age=int(ag.age[row]),
                signal=float(ag.signal[row]),
            )

    def terrain_codes(self) -> np.ndarray:
        """2D int array of terrain codes; [row, col], row 0 = south (y = 0)."""
        return self.terrain.codes.copy()

    def objects_view(self) -> dict[str, np.ndarray]:
        """Arrays over all objects (one row each) for rendering."""
        with self.lock:
            ob = self.objects
            return {
                "id": ob.ids.copy(),
                "kind": ob.kind.copy(),
                "parent": ob.parent.copy(),
                "pos": ob.pos.copy(),
                "gestalt": ob.gestalt,
                "colour": ob.k_colour[ob.kind],
                "radius": ob.radius,
                "amount": ob.amount.copy(),
                "perceivable": ob.perceivable(),
            }

    def agents_view(self) -> dict[str, np.ndarray]:
        """Arrays over all agents: id, pos, heading, alive, locomotion (0 grid, 1 wheels),
        levels (food, water, integrity), age (ticks lived)."""
        with self.lock:
            ag = self.agents
            return {
                "id": ag.ids.copy(),
                "pos": ag.pos.copy(),
                "heading": ag.heading.copy(),
                "alive": ag.alive.copy(),
                "locomotion": ag.mode.copy(),
                "levels": ag.levels.copy(),
                "age": ag.age.copy(),
            }

    def state_arrays(self) -> dict[str, Any]:
        """The numeric state, for comparing runs bit for bit."""
        with self.lock:
            ag, ob = self.agents, self.objects
            return {
                "tick": self.tick,
                "agent_pos": ag.pos.copy(),
                "heading": ag.heading.copy(),
                "levels": ag.levels.copy(),
                "alive": ag.alive.copy(),
                "object_amount": ob.amount.copy(),
                "object_pos": ob.pos.copy(),
                "rng": self.rng.bit_generator.state,
            }

    def growth_state(self) -> GrowthState:
        """The input of the plant-growth component for this tick."""
        ob = self.objects
        return GrowthState(ob.amount.copy(), ob.capacity, ob.regrow)

    # ------------------------------------------------------------------ the tick
    def _begin_run(self) -> None:
        """Remember the start of the run (for ``reset``) at its first act, wheels, signal or
        step."""
        if self._start is None:
            self._start = world_to_model(self)

    def _step(self) -> None:
        self._begin_run()
        self.tick += 1
        ag = self.agents
        before = ag.pos.copy()
        self.machine.begin_tick()
        self.physics.step(self.substeps)
        self.physics.read_poses(ag.row_of, ag.pos, ag.heading)
        ag.moved = np.hypot(*(ag.pos - before).T) if len(ag) else np.zeros(0)
        self.machine.end_tick()
        self._update_bodies()
        self._grow()

    def _update_bodies(self) -> None:
        ag, cfg, t, ob = self.agents, self.config, self.terrain, self.objects
        rows = np.flatnonzero(ag.alive)
        if len(rows) == 0:
            return
        pos = ag.pos[rows]
        moved = ag.moved[rows]
        damage = t.hazard[t.codes_on_map(pos)]
        if len(ob):
            hurts = ob.hurting_rows()
            hurts = hurts[ob.perceivable_rows(hurts)]
            if len(hurts):
                d = np.hypot(*(pos[:, None, :] - ob.pos[None, hurts, :]).transpose(2, 0, 1))
                touching = d <= ob.radius[hurts] + cfg.agent_radius + cfg.touch_margin
                damage = damage + touching @ ob.k_contact[ob.kind[hurts]]
        ag.damage[rows] = damage
        ag.age[rows] += 1
        levels = ag.levels[rows]
        levels[:, 0] -= cfg.food_decay + cfg.move_food_cost * moved
        levels[:, 1] -= cfg.water_decay + cfg.move_water_cost * moved
        levels[:, 2] -= cfg.integrity_decay + damage
        ag.levels[rows] = np.maximum(levels, 0.0)
        for row in rows[(levels <= 0.0).any(axis=1)]:
            self._die(int(row))

    def _die(self, row: int) -> None:
        ag = self.agents
        ag.alive[row] = False
        ag.wheels[row] = 0.0
        ag.drive[row] = 0.0
        ag.signal[row] = 0.0
        ag.dest[row] = np.nan
        pending = ag.pending[row]
        ag.pending[row] = None
        if pending is not None:
            self.machine.finish(row, pending.name, FAILURE, "the agent died")
        aid = int(ag.ids[row])
        exhausted = [n for n, v in zip(LEVEL_NAMES, ag.levels[row], strict=True) if v <= 0]
        log.info("tick %d: agent %d died (%s exhausted)", self.tick, aid, ", ".join(exhausted))
        # A dead body leaves the physics so it no longer blocks anyone.
        self.physics.remove_agent(aid)

    def _grow(self) -> None:
        if len(self.objects):
            self.objects.amount = self.growth.step(self.growth_state()).amount
