"""The three kinds of distributed component as plain classes (no Ray here).

``WorldHost`` owns a world and one ``WorldAdapter`` per agent, ``AgentHost`` owns one agent's
node net, ``GrowthHost`` runs plant growth. ``core.distributed.actors`` wraps each in a Ray
actor; keeping them Ray-free lets the in-process path and the tests share the exact code.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from core.nodenet.net import Nodenet
from core.nodenet.persist import loads_net
from core.world import World, WorldAdapter
from core.world.growth import GrowthState, grow
from core.world.persistence import parse_world_text, world_from_model


def world_from_text(text: str) -> World:
    """A world from the text of a world file (how worlds travel to actors)."""
    return world_from_model(parse_world_text(text))


@dataclass(frozen=True)
class Binding:
    """How a net is bound to an agent body: the adapter's settings and the net's I/O names."""

    agent_id: int
    datasources: tuple[str, ...]
    datatargets: tuple[str, ...]
    threshold: float = 0.5
    near_slots: int = 3


class Mailbox:
    """Stands in for a net inside the world process (the adapter's ``NetIO``): it keeps the
    readings the adapter writes and hands the adapter the DataTargets that arrived last."""

    def __init__(self, datasources: tuple[str, ...], datatargets: tuple[str, ...]) -> None:
        self._ds = list(datasources)
        self._dt = list(datatargets)
        self.readings: dict[str, float] = {}
        # A net at rest reports 0 on every DataTarget; so does an agent that has gone away.
        self.idle = dict.fromkeys(datatargets, 0.0)
        self.targets: dict[str, float] = dict(self.idle)

    def datasource_names(self) -> list[str]:
        return list(self._ds)

    def datatarget_names(self) -> list[str]:
        return list(self._dt)

    def set_datasources(self, values: dict[str, float]) -> None:
        # Only what the net reads travels back to it.
        self.readings = {k: values[k] for k in self._ds if k in values}

    def datatargets(self) -> dict[str, float]:
        return dict(self.targets)


def body_row(world: World, aid: int) -> tuple[float, ...]:
    """(x, y, heading, food, water, integrity, alive) of one agent."""
    b = world.body(aid)
    return (b.x, b.y, b.heading, b.food, b.water, b.integrity, float(b.alive))


class WorldHost:
    """A world with its agents' adapters; the agents' nets live elsewhere.

    Lock-step: ``sense_all`` → (nets think) → ``act_step``. Asynchronous: ``start_clock`` steps
    the world on its own clock while agents call ``sense`` and ``act`` whenever they like.
    """

    def __init__(self, world_text: str, growth: Any | None = None) -> None:
        self.world = world_from_text(world_text)
        if growth is not None:
            self.world.growth = growth
        self.adapters: dict[int, WorldAdapter] = {}
        self.mailboxes: dict[int, Mailbox] = {}
        self._clock: threading.Thread | None = None
        self._stop = threading.Event()
        self.clock_error: str | None = None

    def bind(self, b: Binding) -> None:
        box = Mailbox(b.datasources, b.datatargets)
        with self.world.lock:
            self.adapters[b.agent_id] = WorldAdapter(
                self.world, b.agent_id, box, threshold=b.threshold, near_slots=b.near_slots
            )
            self.mailboxes[b.agent_id] = box

    # ------------------------------------------------------------- lock-step
    def sense_all(self) -> dict[int, dict[str, float]]:
        """Every bound agent's readings, in binding order (as ``Lockstep`` senses)."""
        with self.world.lock:
            out = {}
            for aid, adapter in self.adapters.items():
                adapter.sense()
                out[aid] = self.mailboxes[aid].readings
            return out

    def act_step(
        self, targets: Mapping[int, Mapping[str, float] | None], full: bool = False
    ) -> dict[str, Any]:
        """Apply each agent's DataTargets (None or missing: idle), then step the world once."""
        with self.world.lock:
            for aid, adapter in self.adapters.items():
                box = self.mailboxes[aid]
                got = targets.get(aid)
                box.targets = dict(got) if got is not None else dict(box.idle)
                adapter.act()
            self.world.step()
            return self.report(full)

    def report(self, full: bool = False) -> dict[str, Any]:
        """The tick and each agent's body; with ``full`` also the world's numeric state and
        every agent's latest action results (for exact comparisons)."""
        with self.world.lock:
            out: dict[str, Any] = {
                "tick": self.world.tick,
                "bodies": {aid: body_row(self.world, aid) for aid in self.world.agents.row_of},
            }
            if full:
                out["state"] = self.world.state_arrays()
                out["results"] = {aid: self.world.results(aid) for aid in self.world.agents.row_of}
            return out

    # ---------------------------------------------------------- asynchronous
    def sense(self, aid: int) -> dict[str, float]:
        with self.world.lock:
            self.adapters[aid].sense()
            return self.mailboxes[aid].readings

    def act(self, aid: int, targets: Mapping[str, float]) -> int:
        """Turn DataTargets into requests; the world's next tick starts them. Returns the tick."""
        with self.world.lock:
            self.mailboxes[aid].targets = dict(targets)
            self.adapters[aid].act()
            return self.world.tick

    def idle(self, aid: int) -> None:
        """Stop an agent's wheels and requests (its controller went away)."""
        self.act(aid, self.mailboxes[aid].idle)

    def start_clock(self, rate: float | None, until: int | None = None) -> None:
        """Step the world in a thread at ``rate`` ticks/s (None: as fast as it goes) until tick
        ``until`` (None: until ``stop_clock``)."""
        if self._clock is not None and self._clock.is_alive():
            return
        self._stop.clear()
        self._clock = threading.Thread(
            target=self._run_clock, args=(rate, until), name="world-clock", daemon=True
        )
        self._clock.start()

    def _run_clock(self, rate: float | None, until: int | None) -> None:
        period = 0.0 if rate is None else 1.0 / rate
        due = time.monotonic()
        try:
            while not self._stop.is_set() and (until is None or self.world.tick < until):
                self.world.step()
                due += period
                # Sleep to a schedule, not a fixed pause, so the rate holds when ticks vary.
                delay = due - time.monotonic()
                if delay > 0:
                    self._stop.wait(delay)
                else:
                    due = time.monotonic()
        except Exception as exc:  # kept for the coordinator: a dying clock must not go unseen
            self.clock_error = f"{type(exc).__name__}: {exc}"

    def stop_clock(self) -> int:
        self._stop.set()
        if self._clock is not None:
            self._clock.join(10.0)
        return self.world.tick

    def clock_running(self) -> bool:
        return self._clock is not None and self._clock.is_alive()

    def tick(self) -> int:
        return self.world.tick

    def world_text(self) -> str:
        from core.world.persistence import dumps

        with self.world.lock:
            return dumps(self.world)


class AgentHost:
    """One agent's node net: it reads sensor values and answers with actuator requests."""

    def __init__(self, net_text: str, net_steps: int = 1, snapshot: Mapping | None = None) -> None:
        self.net: Nodenet = loads_net(net_text)[0]
        self.net_steps = int(net_steps)
        self._stop = threading.Event()
        if snapshot is not None:
            self.net.restore(snapshot)

    def think(
        self, readings: Mapping[str, float], snapshot: bool = False
    ) -> tuple[dict[str, float], dict | None]:
        """Write the readings, step the net, return its DataTargets (and, if asked, a snapshot
        taken after this tick's steps)."""
        self.net.set_datasources(readings)
        self.net.step(self.net_steps)
        return self.net.datatargets(), (self.net.snapshot() if snapshot else None)

    def snapshot(self) -> dict:
        return self.net.snapshot()

    def step_count(self) -> int:
        return self.net.step_count

    def run(self, world: Any, aid: int, rate: float | None, until: int) -> int:
        """The agent's own loop in asynchronous mode: sense, think, act at ``rate`` per second
        (None: as fast as the world answers) until the world reaches tick ``until``. ``world``
        is the world actor's handle. Returns the number of loops run."""
        import ray

        period = 0.0 if rate is None else 1.0 / rate
        loops = 0
        self._stop.clear()
        while not self._stop.is_set():
            readings = ray.get(world.sense.remote(aid))
            targets, _ = self.think(readings)
            tick = ray.get(world.act.remote(aid, targets))
            loops += 1
            if tick >= until:
                break
            if period:
                self._stop.wait(period)
        return loops

    def stop(self) -> None:
        self._stop.set()


class GrowthHost:
    """Plant growth on its own: a pure step of (amount, capacity, rate) arrays."""

    def __init__(self) -> None:
        self.calls = 0

    def step(self, amount: np.ndarray, capacity: np.ndarray, rate: np.ndarray) -> np.ndarray:
        self.calls += 1
        return grow(GrowthState(amount, capacity, rate)).amount

    def call_count(self) -> int:
        return self.calls


class RemoteGrowth:
    """The world's ``growth`` component backed by a growth actor.

    ``pipelined=False`` (lock-step): each tick waits for the actor, so the result is exactly
    the in-process one. ``pipelined=True`` (asynchronous runs): the tick sends this tick's state
    and applies the growth computed for the previous tick as a change of amount, so the world
    never waits for the growth component (one tick of latency, as in a distributed simulation).
    """

    def __init__(self, actor: Any, pipelined: bool = False) -> None:
        self.actor = actor
        self.pipelined = pipelined
        self._pending: tuple[Any, np.ndarray] | None = None

    def step(self, state: GrowthState) -> GrowthState:
        import ray

        if not self.pipelined:
            amount = ray.get(self.actor.step.remote(state.amount, state.capacity, state.rate))
            # Arrays from the object store are read-only views; the world writes into its own.
            return GrowthState(np.array(amount), state.capacity, state.rate)
        amount = state.amount
        if self._pending is not None:
            ref, sent = self._pending
            grown = ray.get(ref)
            if grown.shape == amount.shape:  # objects added or removed since: skip that tick
                amount = np.where(
                    state.capacity > 0,
                    np.minimum(state.capacity, amount + (grown - sent)),
                    amount,
                )
        self._pending = (
            self.actor.step.remote(state.amount, state.capacity, state.rate),
            state.amount,
        )
        return GrowthState(amount, state.capacity, state.rate)
