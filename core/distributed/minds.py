"""The agents' side of a distributed run (no Ray here): ``AgentHost`` is one agent's mind,
``AgentGroup`` hosts several of them so that one call per tick serves them all.

A mind reads sensor values and answers with actuator requests; its body and the world's
adapter for it live in the world's host (hosts.py). ``core.distributed.actors`` wraps these
classes in Ray actors; the world's host can also keep a group in its own process.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from core.nodenet.persist import dumps as dumps_net
from core.nodenet.persist import loads_net, net_to_model
from core.nodenet.state import NetState
from core.world import WorldSpec

from .ship import NativeBundle, registry_of

__all__ = ["AgentGroup", "AgentHost", "HostState"]


@dataclass(frozen=True, eq=False)
class HostState(NetState):
    """A net agent's NetState plus the world ticks it has lived through (a restart needs both)."""

    ticks: int = 0

    def __getitem__(self, key: str) -> Any:
        return self.ticks if key == "ticks" else super().__getitem__(key)


def _one_line(exc: BaseException) -> str:
    lines = [ln for ln in str(exc).strip().splitlines() if ln.strip()]
    return f"{type(exc).__name__}: {lines[-1] if lines else ''}"[:300]


class AgentHost:
    """One agent's mind: it reads sensor values and answers with actuator requests.

    ``kind`` "net": a node net stepped ``net_steps`` times per round; "motivated": a
    core.agents Agent (motivation, memory, planning) on the net, which needs ``world_spec``,
    its body's ``agent_id`` and its ``seed``. ``state`` is the controller state a world file
    keeps in the mind (a net's tick count; a motivated agent's whole state); ``snapshot`` a
    ``snapshot()`` to go on from instead. ``natives`` are the native modules the net's types
    come from. ``ticks`` counts the world ticks it has lived through.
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
        natives: NativeBundle | None = None,
    ) -> None:
        self.kind = kind
        self.agent_id = agent_id
        self.net_steps = int(net_steps)
        self._stop = threading.Event()
        self.ticks = 0
        self.agent: Any = None
        registry = registry_of(natives)
        if kind == "motivated":
            from core.agents import Agent
            from core.agents.state import restore_agent_state

            if snapshot is not None:  # a motivated mind's snapshot is its whole net and state
                net_text, state = snapshot["net"], snapshot["agent"]
            assert world_spec is not None, "a motivated agent needs its world's spec"
            self.net, self.monitors = loads_net(net_text, registry=registry)
            self.agent = Agent(
                self.net, None, agent_id, seed, spec=world_spec, near_slots=world_spec.near_slots
            )
            if state is not None:
                restore_agent_state(self.agent, dict(state))
            self.ticks = int(snapshot["ticks"]) if snapshot is not None else self.agent.ticks
        else:
            self.net, self.monitors = loads_net(net_text, registry=registry)
            if snapshot is not None:
                self.net.restore(snapshot)
                self.ticks = int(getattr(snapshot, "ticks", 0))
            elif state is not None:
                self.ticks = int(state.get("ticks", 0))

    def think(
        self, readings: Mapping[str, float], snapshot: bool = False, elapsed: int = 1
    ) -> tuple[dict[str, float], Any]:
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

        text = dumps_net(net_to_model(self.net, self.monitors, include_state=True))
        return {
            "net": text,
            "agent": agent_state(self.agent),
            "step": self.net.step_count,
            "ticks": self.ticks,
        }

    def mind_update(self) -> dict[str, Any]:
        """The net (content and activation state) and controller state a world file keeps in
        this agent's mind; the feedback already seen is the world's side (``WorldHost``)."""
        net = net_to_model(self.net, self.monitors, include_state=True).model_dump(mode="json")
        if self.agent is None:
            return {"net": net, "state": {"ticks": self.ticks}}
        from core.agents.state import agent_state

        return {"net": net, "state": agent_state(self.agent)}

    def step_count(self) -> int:
        """The hosted net's step count."""
        return self.net.step_count

    def tick_count(self) -> int:
        """World ticks this agent has lived through (its rounds in lock-step)."""
        return self.ticks

    def run(
        self, world: Any, aid: int, rate: float | None, until: int, since: int | None = None
    ) -> dict[str, Any]:
        """The agent's own loop in asynchronous mode: sense, think, act, at most ``rate`` times
        a second (None: as often as the world ticks) and at most once per world tick, until the
        agent has seen tick ``until``. ``world`` is the world actor's handle; ``since`` the
        tick this agent's life began (default: now). Returns the rounds run and whether the
        world went away (its actor died: the coordinator restarts it and this loop)."""
        import ray

        period = 0.0 if rate is None else 1.0 / rate
        loops = 0
        self._stop.clear()
        try:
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
        except ray.exceptions.RayActorError:
            return {"loops": loops, "world_lost": True}
        return {"loops": loops, "world_lost": False}

    def stop(self) -> None:
        """Stop the agent's own loop (asynchronous runs)."""
        self._stop.set()


class AgentGroup:
    """Several agents' minds in one process, answered with one call per tick.

    ``entries`` are ``AgentHost`` keyword arguments, each with its ``agent_id``. An agent
    whose mind raises is reported once (``think``'s info) and left out from then on: its
    body idles. Ray-free, so the world's host can keep a group in its own process.
    """

    def __init__(self, entries: Sequence[Mapping[str, Any]] = (), generation: int = 0) -> None:
        self.hosts: dict[int, AgentHost] = {}
        self.failed: dict[int, str] = {}
        self.restore(entries, generation)

    def restore(self, entries: Sequence[Mapping[str, Any]], generation: int = 0) -> None:
        """Build the minds afresh (from a checkpoint's minds or the start); calls of an
        earlier ``generation`` (sent before a restore) are ignored from now on."""
        self.hosts = {int(e["agent_id"]): AgentHost(**e) for e in entries}
        self.failed = {}
        self.generation = generation

    def think(
        self,
        readings: Mapping[int, Mapping[str, float]] | None,
        snapshot: bool = False,
        generation: int | None = None,
    ) -> tuple[dict[int, dict[str, float]], dict[str, Any]]:
        """One round for every agent that has readings: (DataTargets per agent, info) where
        info holds the ``errors`` of agents that failed now and, with ``snapshot``, every
        agent's ``minds`` (``AgentHost.mind_update``) after this round."""
        if generation is not None and generation < self.generation:
            return {}, {"errors": {}, "minds": None}  # from before the last restore
        targets: dict[int, dict[str, float]] = {}
        errors: dict[int, str] = {}
        for aid, host in self.hosts.items():
            if aid in self.failed or readings is None or aid not in readings:
                continue
            try:
                targets[aid], _ = host.think(readings[aid])
            except Exception as exc:  # one mind's bug must not take its group down
                self.failed[aid] = errors[aid] = _one_line(exc)
        minds = None
        if snapshot:
            minds = {
                aid: h.mind_update() for aid, h in self.hosts.items() if aid not in self.failed
            }
        return targets, {"errors": errors, "minds": minds}

    def minds(self) -> dict[int, dict[str, Any]]:
        """Every working agent's ``AgentHost.mind_update`` (for a checkpoint taken now)."""
        return {aid: h.mind_update() for aid, h in self.hosts.items() if aid not in self.failed}

    def snapshot(self, aid: int) -> Mapping[str, Any]:
        """A snapshot of agent ``aid``'s net."""
        return self.hosts[aid].snapshot()

    def step_count(self, aid: int) -> int:
        """The step count of agent ``aid``'s net."""
        return self.hosts[aid].step_count()

    def tick_counts(self) -> dict[int, int]:
        """World ticks each working agent of the group has lived through."""
        return {aid: h.tick_count() for aid, h in self.hosts.items() if aid not in self.failed}

    def ping(self) -> bool:
        """True: the actor is alive and answering."""
        return True
