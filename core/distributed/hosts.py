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

from core.nodenet.persist import dumps as dumps_net
from core.nodenet.persist import loads_net, net_to_model
from core.nodenet.state import NetState
from core.world import Mailbox, World, WorldAdapter, WorldSpec
from core.world.growth import GrowthState, grow
from core.world.persistence import parse_world_text, world_from_model

__all__ = ["AgentHost", "Binding", "GrowthHost", "Mailbox", "RemoteGrowth", "WorldHost"]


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

    def sense_after(
        self, aid: int, after: int, timeout: float = 0.05
    ) -> tuple[int, dict[str, float] | None]:
        """For an agent on its own clock: wait (up to ``timeout`` s) for a tick after
        ``after``; returns (tick, readings), readings None when no new tick came."""
        tick = self.world.wait_tick(after, timeout)
        if tick <= after:
            return tick, None
        with self.world.lock:
            self.adapters[aid].sense()
            return self.world.tick, self.mailboxes[aid].readings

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


@dataclass(frozen=True, eq=False)
class HostState(NetState):
    """A net agent's NetState plus the world ticks it has lived through (a restart needs both)."""

    ticks: int = 0

    def __getitem__(self, key: str) -> Any:
        return self.ticks if key == "ticks" else super().__getitem__(key)


class AgentHost:
    """One agent's mind: it reads sensor values and answers with actuator requests.

    ``kind`` "net": a node net stepped ``net_steps`` times per round; "motivated": a
    core.agents Agent (motivation, memory, planning) on the net, which needs ``world_spec``,
    its body's ``agent_id``, its ``seed`` and optionally a saved ``state``. ``ticks`` counts the
    world ticks it has lived through.
    """

    def __init__(
        self,
        net_text: str,
        net_steps: int = 1,
        snapshot: Mapping | None = None,
        kind: str = "net",
        agent_id: int = 0,
        seed: int = 0,
        world_spec: WorldSpec | None = None,
        state: Mapping | None = None,
    ) -> None:
        self.kind = kind
        self.net_steps = int(net_steps)
        self._stop = threading.Event()
        self.ticks = 0
        self.agent: Any = None
        if kind == "motivated":
            from core.agents import Agent
            from core.agents.state import restore_agent_state

            if snapshot is not None:  # a motivated mind's snapshot is its whole net and state
                net_text, state = snapshot["net"], snapshot["agent"]
                self.ticks = int(snapshot["ticks"])
            assert world_spec is not None, "a motivated agent needs its world's spec"
            self.net = loads_net(net_text)[0]
            self.agent = Agent(
                self.net, None, agent_id, seed, spec=world_spec, near_slots=world_spec.near_slots
            )
            if state is not None:
                restore_agent_state(self.agent, dict(state))
        else:
            self.net = loads_net(net_text)[0]
            if snapshot is not None:
                self.net.restore(snapshot)
                self.ticks = int(getattr(snapshot, "ticks", 0))

    def think(
        self, readings: Mapping[str, float], snapshot: bool = False, elapsed: int = 1
    ) -> tuple[dict[str, float], dict | None]:
        """Take the readings, think one round (``elapsed`` world ticks after the last),
        return the DataTargets (and, if asked, a snapshot taken after this round)."""
        if self.agent is not None:
            targets = self.agent.think(elapsed, readings)
        else:
            self.net.set_datasources(readings)
            self.net.step(self.net_steps)
            targets = self.net.datatargets()
        self.ticks += elapsed
        return targets, (self.snapshot() if snapshot else None)

    def snapshot(self) -> Mapping[str, Any]:
        """What a restarted actor needs to go on: a net agent's ``HostState``; a motivated
        agent's whole net and controller state."""
        if self.agent is None:
            return HostState(**self.net.snapshot(), ticks=self.ticks)
        from core.agents.state import agent_state

        text = dumps_net(net_to_model(self.net, (), include_state=True))
        return {
            "net": text,
            "agent": agent_state(self.agent),
            "step": self.net.step_count,
            "ticks": self.ticks,
        }

    def step_count(self) -> int:
        return self.net.step_count

    def tick_count(self) -> int:
        """World ticks this agent has lived through (its rounds in lock-step)."""
        return self.ticks

    def run(
        self, world: Any, aid: int, rate: float | None, until: int, since: int | None = None
    ) -> int:
        """The agent's own loop in asynchronous mode: sense, think, act, at most ``rate`` times
        a second (None: as often as the world ticks) and at most once per world tick, until the
        agent has seen tick ``until``. ``world`` is the world actor's handle; ``since`` the
        tick this agent's life began (default: now). Returns the number of rounds run."""
        import ray

        period = 0.0 if rate is None else 1.0 / rate
        loops = 0
        self._stop.clear()
        seen = ray.get(world.tick.remote()) if since is None else since
        while not self._stop.is_set():
            tick, readings = ray.get(world.sense_after.remote(aid, seen))
            if readings is None:
                continue
            targets, _ = self.think(readings, elapsed=tick - seen)
            seen = tick
            ray.get(world.act.remote(aid, targets))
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
