"""The world's side of a distributed run as plain classes (no Ray here).

``WorldHost`` owns a world and one ``WorldAdapter`` per agent (and may host a group of the
agents' minds itself), ``GrowthHost`` runs plant growth; the minds are in minds.py.
``core.distributed.actors`` wraps each in a Ray actor; keeping them Ray-free lets the
in-process path and the tests share the exact code.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from core.world import Mailbox, World, WorldAdapter
from core.world.codec import world_to_model
from core.world.growth import GrowthState, grow
from core.world.persistence import parse_world_text, world_from_model
from core.world.runner import step_on_schedule

from .minds import AgentGroup, AgentHost, HostState

__all__ = [
    "AgentHost",
    "Binding",
    "GrowthHost",
    "HostState",
    "Mailbox",
    "RemoteGrowth",
    "WorldHost",
]


def world_from_text(text: str) -> World:
    """A world from the text of a world file (how worlds travel to actors)."""
    return world_from_model(parse_world_text(text))


@dataclass(frozen=True)
class Binding:
    """How a net is bound to an agent body: the adapter's settings, the net's I/O names and
    the actuator feedback already given (``seen``: a resumed run does not give it again)."""

    agent_id: int
    datasources: tuple[str, ...]
    datatargets: tuple[str, ...]
    threshold: float = 0.5
    near_slots: int = 3
    seen: Mapping[str, int] = field(default_factory=dict)


def body_row(world: World, aid: int) -> tuple[float, ...]:
    """(x, y, heading, food, water, integrity, alive) of one agent."""
    b = world.body(aid)
    return (b.x, b.y, b.heading, b.food, b.water, b.integrity, float(b.alive))


class WorldHost:
    """A world with its agents' adapters; the agents' minds live in group actors this host
    asks every tick, or in a group kept here (``layout``).

    Lock-step: ``advance`` is one whole tick (minds think, requests, world step, next
    sense); ``advance_many`` runs a window of ticks in one call, so the coordinator is not
    involved between them. Asynchronous: ``start_clock`` steps the world on its own clock
    while agents call ``sense`` and ``act`` whenever they like.
    """

    def __init__(self, world_text: str, growth: Any | None = None) -> None:
        self.world = world_from_text(world_text)
        if growth is not None:
            self.world.growth = growth
        self.bindings: dict[int, Binding] = {}
        self.adapters: dict[int, WorldAdapter] = {}
        self.mailboxes: dict[int, Mailbox] = {}
        self.groups: list[tuple[Any, list[int]]] = []  # (group actor, its agents' ids)
        self.hosted: AgentGroup | None = None
        self.generation = 0
        self._last_readings: dict[int, dict[str, float]] = {}
        self._seen_before: dict[int, dict[str, int]] | None = None  # lock-step only
        self._clock: threading.Thread | None = None
        self._stop = threading.Event()
        self.clock_error: str | None = None

    def bind(self, b: Binding) -> None:
        """Attach an agent's body to this world: a ``WorldAdapter`` over a ``Mailbox`` for it."""
        box = Mailbox(b.datasources, b.datatargets)
        with self.world.lock:
            adapter = WorldAdapter(
                self.world, b.agent_id, box, threshold=b.threshold, near_slots=b.near_slots
            )
            adapter.set_feedback_state(dict(b.seen))
            self.bindings[b.agent_id] = b
            self.adapters[b.agent_id] = adapter
            self.mailboxes[b.agent_id] = box

    def layout(
        self,
        groups: Sequence[tuple[Any, Sequence[int]]] = (),
        hosted: Sequence[Mapping[str, Any]] = (),
        generation: int = 0,
    ) -> int:
        """Where the minds are: ``groups``, (a group actor's handle, its agents' ids) each,
        asked by this host every tick; ``hosted``, ``AgentHost`` arguments of the minds kept
        here. ``generation`` counts the run's restores (a group ignores the calls of an
        earlier one). Senses for the first tick; returns the tick."""
        self.groups = [(h, list(aids)) for h, aids in groups]
        self.hosted = AgentGroup(hosted) if hosted else None
        self.generation = generation
        self.sense_groups()
        return self.world.tick

    def node(self) -> str:
        """The id of the Ray node this actor runs on."""
        import ray

        return ray.get_runtime_context().get_node_id()

    def ping(self) -> bool:
        """True: the actor is alive and answering."""
        return True

    # ------------------------------------------------------------- lock-step
    def sense_all(self) -> dict[int, dict[str, float]]:
        """Every bound agent's readings, in binding order (as ``Lockstep`` senses)."""
        with self.world.lock:
            out = {}
            for aid, adapter in self.adapters.items():
                adapter.sense()
                out[aid] = self.mailboxes[aid].readings
            return out

    def sense_groups(self) -> None:
        """Sense every agent (binding order) for the next tick; the feedback given up to the
        last tick is kept for a checkpoint of that tick."""
        self._seen_before = {aid: a.feedback_state() for aid, a in self.adapters.items()}
        self._last_readings = self.sense_all()

    def regroup(self, groups: Sequence[tuple[Any, Sequence[int]]]) -> int:
        """A new set of remote groups (a mind restarted in an actor of its own). The last
        readings stay: sensing again would use up feedback."""
        self.groups = [(h, list(aids)) for h, aids in groups]
        return self.world.tick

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

    def advance(self, full: bool = False, snapshot: bool = False) -> tuple[dict, dict]:
        """One lock-step tick: every mind thinks on the last readings (the remote groups in
        parallel with the ones hosted here), every agent's DataTargets are applied in binding
        order, the world steps and senses for the next tick. Returns (report, info): info
        holds the errors of minds that failed now and, with ``snapshot``, this tick's
        checkpoint (``checkpoint``) and every mind's state (``minds``)."""
        readings = self._last_readings
        refs = []
        if self.groups:
            for handle, aids in self.groups:
                mine = {a: readings[a] for a in aids if a in readings}
                refs.append(
                    handle.think.options(num_returns=2).remote(mine, snapshot, self.generation)
                )
        targets: dict[int, Any] = {}
        info: dict[str, Any] = {"errors": {}, "minds": {} if snapshot else None}
        parts = []
        if self.hosted is not None:
            hosted = {a: r for a, r in readings.items() if a in self.hosted.hosts}
            parts.append(self.hosted.think(hosted, snapshot))
        if refs:
            import ray

            got = ray.get([ref for pair in refs for ref in pair])
            parts.extend(zip(got[0::2], got[1::2], strict=True))
        for mine, part in parts:
            targets.update(mine)
            info["errors"].update(part["errors"])
            if snapshot:
                info["minds"].update(part["minds"] or {})
        report = self.act_step(targets, full)
        self.sense_groups()
        if snapshot:
            info["checkpoint"] = self.checkpoint()
        return report, info

    def advance_many(self, full: bool, snapshots: Sequence[bool]) -> list[tuple[dict, dict]]:
        """``len(snapshots)`` ticks in one call: each tick's (report, info) as ``advance``."""
        return [self.advance(full, snapshot) for snapshot in snapshots]

    def checkpoint(self) -> dict[str, Any]:
        """The world's part of a checkpoint: its file content (as JSON data) and the actuator
        feedback each adapter has given up to this tick (in lock-step the next tick's sense
        has run already: what it gave is left out, a resumed run gives it again)."""
        with self.world.lock:
            seen = self._seen_before
            if seen is None:
                seen = {aid: a.feedback_state() for aid, a in self.adapters.items()}
            return {"world": world_to_model(self.world).model_dump(mode="json"), "seen": seen}

    def restore(
        self,
        world_text: str,
        bindings: Sequence[Binding],
        groups: Sequence[tuple[Any, Sequence[int]]],
        growth: Any | None = None,
        pipelined: bool = False,
        hosted: Sequence[Mapping[str, Any]] = (),
        generation: int = 0,
    ) -> int:
        """Go back to a checkpoint: the world from its text, the adapters with the feedback
        they had given, the minds as ``layout`` takes them (a new ``generation``), growth
        from ``growth`` (a new actor's handle; None keeps the current one); returns the tick."""
        self.stop_clock()
        old_growth = self.world.growth
        self.world = world_from_text(world_text)
        self.world.growth = RemoteGrowth(growth, pipelined) if growth is not None else old_growth
        self.adapters, self.mailboxes, self.bindings = {}, {}, {}
        for b in bindings:
            self.bind(b)
        return self.layout(groups, hosted, generation)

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

    # the hosted minds, for the coordinator (same calls as a group actor's)
    def hosted_snapshot(self, aid: int) -> Mapping[str, Any]:
        """A snapshot of the net of agent ``aid`` hosted in this actor."""
        assert self.hosted is not None
        return self.hosted.snapshot(aid)

    def hosted_step_count(self, aid: int) -> int:
        """The step count of the net of agent ``aid`` hosted in this actor."""
        assert self.hosted is not None
        return self.hosted.step_count(aid)

    def hosted_minds(self) -> dict[int, dict[str, Any]]:
        """Every hosted mind's update (for a checkpoint); empty when no mind lives here."""
        return self.hosted.minds() if self.hosted is not None else {}

    def hosted_tick_counts(self) -> dict[int, int]:
        """World ticks each hosted mind has lived through."""
        return self.hosted.tick_counts() if self.hosted is not None else {}

    # ---------------------------------------------------------- asynchronous
    def sense(self, aid: int) -> dict[str, float]:
        """Sense for agent ``aid`` now and return its readings (asynchronous runs)."""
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

    def set_growth(self, growth: Any, pipelined: bool = True) -> None:
        """Plant growth from another actor (a new one after the old one died)."""
        with self.world.lock:
            self.world.growth = RemoteGrowth(growth, pipelined)

    def start_clock(self, rate: float | None, until: int | None = None) -> None:
        """Step the world in a thread at ``rate`` ticks/s (None: as fast as it goes) until tick
        ``until`` (None: until ``stop_clock``)."""
        if self._clock is not None and self._clock.is_alive():
            return
        self._stop.clear()
        self.clock_error = None
        self._clock = threading.Thread(
            target=self._run_clock, args=(rate, until), name="world-clock", daemon=True
        )
        self._clock.start()

    def _run_clock(self, rate: float | None, until: int | None) -> None:
        try:
            step_on_schedule(self.world, self._stop, 0.0 if rate is None else 1.0 / rate, until)
        except Exception as exc:  # kept for the coordinator: a dying clock must not go unseen
            self.clock_error = f"{type(exc).__name__}: {exc}"

    def stop_clock(self) -> int:
        """Stop the world's own clock; returns the tick it stopped at."""
        self._stop.set()
        if self._clock is not None:
            self._clock.join(10.0)
        return self.world.tick

    def clock_state(self) -> tuple[int, bool, str | None]:
        """(tick, clock running, the error that stopped it) in one call."""
        running = self._clock is not None and self._clock.is_alive()
        return self.world.tick, running, self.clock_error

    def clock_running(self) -> bool:
        """Whether the world's own clock thread is running."""
        return self._clock is not None and self._clock.is_alive()

    def tick(self) -> int:
        """The world's current tick."""
        return self.world.tick

    def world_text(self) -> str:
        """The world file's text as it is now (agents, objects, generator state)."""
        from core.world.persistence import dumps

        with self.world.lock:
            return dumps(self.world)


class GrowthHost:
    """Plant growth on its own: a pure step of (amount, capacity, rate) arrays."""

    def __init__(self) -> None:
        self.calls = 0

    def step(self, amount: np.ndarray, capacity: np.ndarray, rate: np.ndarray) -> np.ndarray:
        """One growth step of the (amount, capacity, rate) arrays; returns the new amounts."""
        self.calls += 1
        return grow(GrowthState(amount, capacity, rate)).amount

    def call_count(self) -> int:
        """How many growth steps this actor has computed."""
        return self.calls

    def ping(self) -> bool:
        """True: the actor is alive and answering."""
        return True

    def node(self) -> str:
        """The id of the Ray node this actor runs on."""
        import ray

        return ray.get_runtime_context().get_node_id()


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
        """The next growth state, computed by the actor (see the class for ``pipelined``)."""
        import ray

        if not self.pipelined:
            amount = ray.get(self.actor.step.remote(state.amount, state.capacity, state.rate))
            # Arrays from the object store are read-only views; the world writes into its own.
            return GrowthState(np.array(amount), state.capacity, state.rate)
        amount = state.amount
        if self._pending is not None:
            ref, sent = self._pending
            self._pending = None  # a lost actor is not waited for twice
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
