"""World adapters: bind a node net's sensors and actuators to an agent's DataSources and
DataTargets (paper §2.1)."""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import Protocol

from .actions import ACTIONS, DATATARGETS, SIGNAL, WHEELS
from .world import World

log = logging.getLogger("core.world.adapter")

THRESHOLD = 0.5


class NetIO(Protocol):
    """The part of core.nodenet.Nodenet an adapter uses."""

    def datasource_names(self) -> list[str]: ...

    def datatarget_names(self) -> list[str]: ...

    def set_datasources(self, values: dict[str, float]) -> None: ...

    def datatargets(self) -> dict[str, float]: ...


class WorldAdapter:
    """Couples one net to one agent, through the world's agent contract only (observe,
    results, act, set_wheels, spec). It is a ``Controller``: per round ``sense``, ``think``
    (the net steps ``net_steps`` times) and ``act``.

    act(): reads net.datatargets(); every action DataTarget >= threshold becomes a request
    (strongest first; a tie keeps the order of ACTIONS), wheel_left/right set wheel speeds,
    signal the social signal the agent emits.
    sense(): writes body state, percepts and actuator feedback with net.set_datasources:
    feedback is +1 / -1 once for each result that arrived since the last sense(), else 0.
    Unknown names are logged once and read as 0; a request with an unknown name fails.
    """

    def __init__(
        self,
        world: World,
        agent_id: int,
        net: NetIO,
        threshold: float = THRESHOLD,
        near_slots: int = 3,
        net_steps: int = 1,
    ) -> None:
        world.results(agent_id)  # raises WorldError for an unknown agent
        if not (math.isfinite(threshold) and threshold > 0):
            raise ValueError(f"threshold must be a positive number, got {threshold}")
        if isinstance(net_steps, bool) or not isinstance(net_steps, int) or net_steps < 1:
            raise ValueError(f"net_steps must be an integer >= 1, got {net_steps!r}")
        self.world = world
        self.agent_id = agent_id
        self.net = net
        self.threshold = float(threshold)
        self.near_slots = near_slots
        self.net_steps = net_steps
        self.ticks = 0  # world ticks lived through (rounds in lock-step)
        self._names = list(world.spec(near_slots).datasources)
        self._seen: dict[str, int] = {}
        self._warned: set[str] = set()

    def datasource_names(self) -> list[str]:
        """Every DataSource this adapter provides."""
        return list(self._names)

    def datatarget_names(self) -> list[str]:
        """Every DataTarget this adapter understands."""
        return list(DATATARGETS)

    def _warn_once(self, key: str, message: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            log.warning("agent %s: %s", self.agent_id, message)

    def act(self) -> None:
        """Turn the net's DataTargets into requests on the agent's body."""
        targets = self.net.datatargets()
        values: dict[str, float] = {}
        for name, value in targets.items():
            if not math.isfinite(value):
                self._warn_once(f"nan:{name}", f"DataTarget {name!r} is {value}; read as 0")
                value = 0.0
            values[name] = value
        left, right = values.get("wheel_left", 0.0), values.get("wheel_right", 0.0)
        if any(n in targets for n in WHEELS):
            self.world.set_wheels(self.agent_id, left, right)
        if SIGNAL in targets:
            self.world.set_signal(self.agent_id, values[SIGNAL])
        order = {name: i for i, name in enumerate(ACTIONS)}
        wanted = [
            n for n, v in values.items() if v >= self.threshold and n not in WHEELS and n != SIGNAL
        ]
        wanted.sort(key=lambda n: (-values[n], order.get(n, len(order)), n))
        for name in values:
            if name not in DATATARGETS:
                self._warn_once(f"dt:{name}", f"unknown DataTarget {name!r}")
        for name in wanted:
            self.world.act(self.agent_id, name)

    def think(self, elapsed: int = 1) -> None:
        """Step the net ``net_steps`` times; ``elapsed`` world ticks have passed since the last
        round (1 in lock-step; more when an agent on its own clock fell behind)."""
        for _ in range(self.net_steps):
            self.net.step()  # type: ignore[attr-defined]
        self.ticks += elapsed

    def feedback_state(self) -> dict[str, int]:
        """The sequence number of the newest result already fed back, per action (saved with
        the world so a reloaded run does not feed old results back again)."""
        return dict(self._seen)

    def set_feedback_state(self, seen: dict[str, int]) -> None:
        """Restore ``feedback_state()`` (a reloaded run feeds no old result back)."""
        self._seen = {str(k): int(v) for k, v in seen.items()}

    def sense(self) -> dict[str, float]:
        """Write the agent's DataSources into the net; returns what was written."""
        values = self.world.observe(self.agent_id, self.near_slots)
        for name in DATATARGETS:
            values[name] = 0.0
        for name, res in self.world.results(self.agent_id).items():
            if res.seq > self._seen.get(name, 0):
                self._seen[name] = res.seq
                values[name] = float(res.outcome)
        for name in self.net.datasource_names():
            if name not in values:
                self._warn_once(f"ds:{name}", f"unknown DataSource {name!r}; it reads 0")
                values[name] = 0.0
        self.net.set_datasources(values)
        return values


class Mailbox:
    """A net's I/O kept in memory (a ``NetIO``): it keeps the readings an adapter writes and
    hands the adapter the DataTargets put in ``targets``. For controllers whose net lives
    elsewhere (another process, a Ray actor) or that decide in Python (motivated agents)."""

    def __init__(self, datasources: Sequence[str], datatargets: Sequence[str]) -> None:
        self._ds = list(datasources)
        self._dt = list(datatargets)
        self.readings: dict[str, float] = {}
        # A net at rest reports 0 on every DataTarget; so does an agent that has gone away.
        self.idle = dict.fromkeys(datatargets, 0.0)
        self.targets: dict[str, float] = dict(self.idle)

    def datasource_names(self) -> list[str]:
        """The DataSources the net reads."""
        return list(self._ds)

    def datatarget_names(self) -> list[str]:
        """The DataTargets the net writes."""
        return list(self._dt)

    def set_datasources(self, values: dict[str, float]) -> None:
        """Keep the readings the net reads (the adapter calls this when sensing)."""
        # Only what the net reads travels back to it.
        self.readings = {k: values[k] for k in self._ds if k in values}

    def datatargets(self) -> dict[str, float]:
        """The DataTargets put in ``targets`` (all 0 for an idle net)."""
        return dict(self.targets)
