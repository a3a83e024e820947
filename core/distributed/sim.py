"""Distributed simulation: a world actor, a plant-growth actor and one actor per agent net.

``DistributedLockstep`` reproduces ``core.world.Lockstep`` exactly (same seed, same world file,
same nets → the same trajectories bit for bit). ``AsyncSimulation`` lets the world tick on its
own clock while each agent senses, thinks and acts on its own, as in the paper (§2.2).
Both survive the death of an agent actor: the failure is reported, the body idles and the
world goes on, and ``restart_agent`` brings the net back from its last snapshot.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from core.nodenet.net import Nodenet
from core.nodenet.persist import dumps as dumps_net
from core.nodenet.persist import loads_net, net_to_model
from core.world import ACTIONS as WORLD_ACTIONS
from core.world import World, WorldSpec
from core.world.persistence import dumps as dumps_world
from core.world.schema import MindModel

from .cluster import ensure_ray
from .hosts import Binding

log = logging.getLogger("core.distributed")


@dataclass(frozen=True)
class AgentSpec:
    """One agent of a distributed run: its body's id in the world, its net as file text and
    what drives the body: ``kind`` "net" (the net's I/O names bind it to the body) or
    "motivated" (a core.agents Agent: it needs the world's ``world_spec``, its ``seed`` and
    perhaps a saved ``state``). ``net_steps`` overrides the run's net steps per round."""

    agent_id: int
    net_text: str
    datasources: tuple[str, ...]
    datatargets: tuple[str, ...]
    threshold: float = 0.5
    near_slots: int = 3
    kind: str = "net"
    seed: int = 0
    state: dict | None = None
    world_spec: WorldSpec | None = None
    net_steps: int | None = None

    @classmethod
    def from_net(
        cls, agent_id: int, net: Nodenet, threshold: float = 0.5, near_slots: int = 3
    ) -> AgentSpec:
        """From a live net (its current activation state travels with it)."""
        text = dumps_net(net_to_model(net, (), include_state=True))
        return cls(
            agent_id,
            text,
            tuple(net.datasource_names()),
            tuple(net.datatarget_names()),
            threshold,
            near_slots,
        )

    @classmethod
    def from_mind(cls, world: World, agent_id: int, mind: MindModel) -> AgentSpec:
        """From the mind a world file names for body ``agent_id`` (its net by content)."""
        if isinstance(mind.net, str):
            raise ValueError(f"agent {agent_id}: its net is named by path; load the world file")
        text = json.dumps(mind.net)
        if mind.kind == "motivated":
            spec = world.spec(mind.near_slots)
            return cls(
                agent_id,
                text,
                spec.datasources,
                WORLD_ACTIONS,
                mind.threshold,
                mind.near_slots,
                kind="motivated",
                seed=mind.seed,
                state=mind.state,
                world_spec=spec,
            )
        net = loads_net(text)[0]
        return cls(
            agent_id,
            text,
            tuple(net.datasource_names()),
            tuple(net.datatarget_names()),
            mind.threshold,
            mind.near_slots,
            state=mind.state,
            net_steps=mind.net_steps,
        )

    def host_args(self, net_steps: int) -> dict[str, Any]:
        """The keyword arguments of this agent's ``AgentHost``."""
        return {
            "net_text": self.net_text,
            "net_steps": self.net_steps or net_steps,
            "kind": self.kind,
            "agent_id": self.agent_id,
            "seed": self.seed,
            "world_spec": self.world_spec,
            "state": self.state,
        }

    def binding(self) -> Binding:
        return Binding(
            self.agent_id, self.datasources, self.datatargets, self.threshold, self.near_slots
        )


@dataclass
class AgentFailure:
    """An agent actor that died: when (world tick), and why."""

    agent_id: int
    tick: int
    error: str
    restarted_at: int | None = None


@dataclass
class _Agent:
    spec: AgentSpec
    actor: Any
    snapshot: dict | None = None
    snapshot_tick: int = 0
    down: bool = False
    run_ref: Any = None


@dataclass
class _Base:
    world_text: str
    agents: Sequence[AgentSpec]
    net_steps: int = 1
    growth_actor: bool = True
    snapshot_every: int = 10
    address: str | None = None
    failures: list[AgentFailure] = field(default_factory=list)

    def _start(self, pipelined: bool) -> None:
        from .actors import actor_classes

        self.ray = ensure_ray(self.address)
        world_cls, self._agent_cls, growth_cls = actor_classes()
        self.growth = growth_cls.remote() if self.growth_actor else None
        self.world = world_cls.remote(self.world_text, self.growth, pipelined)
        self.ray.get([self.world.bind.remote(s.binding()) for s in self.agents])
        self._agents: dict[int, _Agent] = {
            s.agent_id: _Agent(s, self._agent_cls.remote(**s.host_args(self.net_steps)))
            for s in self.agents
        }

    def _fail(self, aid: int, exc: BaseException, tick: int) -> None:
        agent = self._agents[aid]
        agent.down = True
        first = str(exc).strip().splitlines()
        reason = f"{type(exc).__name__}: {first[0] if first else ''}"
        self.failures.append(AgentFailure(aid, tick, reason))
        log.warning("agent %d failed at tick %d (%s); the world goes on", aid, tick, reason)

    def kill_agent(self, aid: int) -> None:
        """Kill an agent's actor (for fault drills): as if its process had died."""
        self.ray.kill(self._agents[aid].actor, no_restart=True)

    def agent_actor(self, aid: int) -> Any:
        return self._agents[aid].actor

    def down(self) -> list[int]:
        """Agents whose actor has died and has not been restarted."""
        return [aid for aid, a in self._agents.items() if a.down]

    def _respawn(self, aid: int) -> _Agent:
        agent = self._agents[aid]
        args = agent.spec.host_args(self.net_steps)
        agent.actor = self._agent_cls.remote(snapshot=agent.snapshot, **args)
        agent.down = False
        for f in reversed(self.failures):
            if f.agent_id == aid and f.restarted_at is None:
                f.restarted_at = self.ray.get(self.world.tick.remote())
                break
        log.info("agent %d restarted from its snapshot of tick %d", aid, agent.snapshot_tick)
        return agent

    def net_snapshot(self, aid: int) -> dict:
        """The live net state of an agent (raises if its actor is dead)."""
        return self.ray.get(self._agents[aid].actor.snapshot.remote())

    def report(self, full: bool = True) -> dict[str, Any]:
        return self.ray.get(self.world.report.remote(full))

    def tick_counts(self) -> dict[int, int]:
        """Each living agent actor's count of world ticks it has lived through."""
        return {
            aid: self.ray.get(a.actor.tick_count.remote())
            for aid, a in self._agents.items()
            if not a.down
        }

    def close(self) -> None:
        """Kill this run's actors (the Ray connection stays for the next run)."""
        handles = [a.actor for a in self._agents.values()] + [self.world]
        if self.growth is not None:
            handles.append(self.growth)
        for h in handles:
            try:
                self.ray.kill(h, no_restart=True)
            except Exception:  # already gone
                pass

    def __enter__(self):
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class DistributedLockstep(_Base):
    """Lock-step over actors; per tick: the world senses every agent, all nets think in
    parallel, the world applies their requests and steps (growth in its actor).

    ``snapshot_every`` ticks each net also returns a snapshot, kept here (outside the agent's
    process) for ``restart_agent``.
    """

    def __init__(self, world_text: str, agents: Sequence[AgentSpec], **kwargs: Any) -> None:
        super().__init__(world_text, list(agents), **kwargs)
        if self.net_steps < 1:
            raise ValueError("net_steps must be >= 1")
        self._start(pipelined=False)
        self.tick_count = self.ray.get(self.world.tick.remote())
        self.trace: list[dict[str, Any]] = []

    def tick(self, n: int = 1, full: bool = False) -> list[dict[str, Any]]:
        """Run n ticks; returns each tick's world report (bodies; with ``full`` the whole
        numeric state and action results)."""
        ray = self.ray
        reports = []
        for _ in range(n):
            readings = ray.get(self.world.sense_all.remote())
            want_snap = (self.tick_count + 1) % self.snapshot_every == 0
            refs = {
                aid: a.actor.think.remote(readings[aid], want_snap)
                for aid, a in self._agents.items()
                if not a.down
            }
            targets: dict[int, dict[str, float] | None] = {}
            for aid, ref in refs.items():
                try:
                    targets[aid], snap = ray.get(ref)
                except (ray.exceptions.RayActorError, ray.exceptions.RayTaskError) as exc:
                    self._fail(aid, exc, self.tick_count)
                    targets[aid] = None  # the body idles; the world goes on
                    continue
                if snap is not None:
                    self._agents[aid].snapshot = snap
                    self._agents[aid].snapshot_tick = self.tick_count + 1
            report = ray.get(self.world.act_step.remote(targets, full))
            self.tick_count = report["tick"]
            reports.append(report)
        return reports

    def restart_agent(self, aid: int) -> int:
        """Start a new actor for a dead agent from its last snapshot (or its initial net when
        none was taken); returns the net's step count after the restore."""
        agent = self._respawn(aid)
        return self.ray.get(agent.actor.step_count.remote())


class AsyncSimulation(_Base):
    """The world ticks on its own clock (``rate`` ticks/s) and each agent runs its own
    sense-think-act loop (``agent_rate`` loops/s) against the world actor; plant growth is
    pipelined (one tick of latency). Runs until the world reaches ``ticks``.

    Not reproducible by design: how many net steps fall into a world tick depends on timing.
    """

    def __init__(
        self,
        world_text: str,
        agents: Sequence[AgentSpec],
        rate: float | None = 50.0,
        agent_rate: float | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(world_text, list(agents), **kwargs)
        self.rate = rate
        self.agent_rate = agent_rate
        self._start(pipelined=True)
        self.since = self.until = 0

    def start(self, ticks: int) -> None:
        """Start the world clock and every agent's loop; returns at once."""
        self.since = self.ray.get(self.world.tick.remote())
        self.until = self.since + ticks
        self.ray.get(self.world.start_clock.remote(self.rate, self.until))
        for aid in self._agents:
            self._launch(aid)

    def _launch(self, aid: int) -> None:
        a = self._agents[aid]
        since = self.since if a.snapshot is None else None  # a restarted mind goes on from now
        a.run_ref = a.actor.run.remote(self.world, aid, self.agent_rate, self.until, since)

    def world_tick(self) -> int:
        return self.ray.get(self.world.tick.remote())

    def poll(self) -> list[AgentFailure]:
        """Notice agents whose actor died (reported, body idled) and take due snapshots;
        returns the failures found now."""
        ray = self.ray
        new: list[AgentFailure] = []
        tick = self.world_tick()
        for aid, a in self._agents.items():
            if a.down or a.run_ref is None:
                continue
            ready, _ = ray.wait([a.run_ref], timeout=0)
            if ready:
                try:
                    ray.get(a.run_ref)
                except (ray.exceptions.RayActorError, ray.exceptions.RayTaskError) as exc:
                    self._fail(aid, exc, tick)
                    new.append(self.failures[-1])
                    ray.get(self.world.idle.remote(aid))
                a.run_ref = None
                continue
            if tick - a.snapshot_tick >= self.snapshot_every:
                try:
                    a.snapshot = ray.get(a.actor.snapshot.remote(), timeout=10)
                    a.snapshot_tick = tick
                except (ray.exceptions.RayActorError, ray.exceptions.GetTimeoutError):
                    pass  # the next poll finds out through run_ref
        return new

    def restart_agent(self, aid: int) -> int:
        """New actor from the last snapshot, back in the loop; returns its net's step count."""
        agent = self._respawn(aid)
        steps = self.ray.get(agent.actor.step_count.remote())
        self._launch(aid)
        return steps

    def stop(self) -> int:
        """Stop the world clock and every agent loop; returns the world's tick."""
        tick = self.ray.get(self.world.stop_clock.remote())
        for a in self._agents.values():
            if not a.down:
                try:
                    self.ray.get(a.actor.stop.remote(), timeout=10)
                    if a.run_ref is not None:
                        self.ray.get(a.run_ref, timeout=10)
                except Exception:  # a dying agent at shutdown is not news
                    pass
            a.run_ref = None
        return tick

    def wait(self, timeout: float = 60.0, poll_every: float = 0.2) -> int:
        """Poll until the world clock has stopped (tick ``ticks`` reached); returns the tick."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.poll()
            if not self.ray.get(self.world.clock_running.remote()):
                break
            time.sleep(poll_every)
        for a in self._agents.values():
            if a.run_ref is not None and not a.down:
                try:
                    self.ray.get(a.run_ref, timeout=max(1.0, end - time.monotonic()))
                except Exception as exc:
                    self._fail(a.spec.agent_id, exc, self.world_tick())
                a.run_ref = None
        return self.ray.get(self.world.stop_clock.remote())


def world_text(world: World) -> str:
    """The text a world travels in (a world file)."""
    return dumps_world(world)


def agent_specs(text: str) -> list[AgentSpec]:
    """The agents a world's text names (its minds), in agent-id order: how a world file's
    population travels to Ray, nets by content."""
    from .hosts import world_from_text

    world = world_from_text(text)
    return [AgentSpec.from_mind(world, aid, world.minds[aid]) for aid in sorted(world.minds)]
