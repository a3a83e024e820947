"""``AsyncSimulation``: the world ticks on its own clock while each agent senses, thinks and
acts on its own (paper §2.2), one actor per agent; plant growth is pipelined.

Faults: ``poll`` finds dead actors. An agent's actor is restarted from its last snapshot and
put back into its loop (``max_restarts`` times; then its body idles); a dead world actor is
replaced from the world's last snapshot and every agent's loop goes on against the new one;
a dead growth actor is replaced and the world's clock restarted. Every failure is recorded
in ``failures`` with the tick it was restarted at.
"""

from __future__ import annotations

import json
import logging
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import Any

from .actors import actor_classes, placed
from .cluster import ensure_ray
from .specs import ActorFailure, AgentSpec, RunFailed

log = logging.getLogger("core.distributed")


@dataclass
class _Agent:
    spec: AgentSpec
    actor: Any
    snapshot: Any = None
    snapshot_tick: int = 0
    down: bool = False
    run_ref: Any = None
    restarts: int = 0


def _one_line(exc: BaseException) -> str:
    first = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {first[0] if first else ''}"[:300]


class AsyncSimulation:
    """The world ticks on its own clock (``rate`` ticks/s) and each agent actor runs its own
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
        *,
        net_steps: int = 1,
        growth_actor: bool = True,
        snapshot_every: int = 10,
        address: str | None = None,
        max_restarts: int = 3,
        resources: dict[str, float] | None = None,
    ) -> None:
        self.world_text = world_text
        self.agents = list(agents)
        self.rate = rate
        self.agent_rate = agent_rate
        self.net_steps = net_steps
        self.growth_actor = growth_actor
        self.snapshot_every = snapshot_every
        self.max_restarts = max_restarts
        self.resources = dict(resources or {})
        self.failures: list[ActorFailure] = []
        self.restarts: Counter[str] = Counter()
        self.ray = ensure_ray(address)
        world_cls, self._agent_cls, growth_cls = actor_classes()
        self._growth_cls, self._world_cls = growth_cls, world_cls
        self.growth = placed(growth_cls, self.resources).remote() if growth_actor else None
        self._world_snapshot: dict[str, Any] | None = None
        self._world_snapshot_tick = 0
        self.world = self._new_world(world_text, {})
        self._agents: dict[int, _Agent] = {
            s.agent_id: _Agent(s, self._spawn(s, None)) for s in self.agents
        }
        self.since = self.until = 0

    def _spawn(self, spec: AgentSpec, snapshot: Any) -> Any:
        cls = placed(self._agent_cls, self.resources, spread=True)
        return cls.remote(snapshot=snapshot, **spec.host_args(self.net_steps))

    def _new_world(self, text: str, seen: dict[int, dict[str, int]]) -> Any:
        world = placed(self._world_cls, self.resources).remote(text, self.growth, True)
        bindings = [s.binding() for s in self.agents]
        bindings = [replace(b, seen=seen.get(b.agent_id, b.seen)) for b in bindings]
        self.ray.get([world.bind.remote(b) for b in bindings])
        return world

    # --------------------------------------------------------------- running
    def start(self, ticks: int) -> None:
        """Start the world clock and every agent's loop; returns at once."""
        self.since = self.ray.get(self.world.tick.remote())
        self.until = self.since + ticks
        self.ray.get(self.world.start_clock.remote(self.rate, self.until))
        for aid in self._agents:
            self._launch(aid)

    def _launch(self, aid: int, since: int | None = None) -> None:
        a = self._agents[aid]
        if since is None and a.snapshot is None and a.restarts == 0:
            since = self.since  # a restarted mind goes on from now
        a.run_ref = a.actor.run.remote(self.world, aid, self.agent_rate, self.until, since)

    def world_tick(self) -> int:
        """The world actor's current tick."""
        return self.ray.get(self.world.tick.remote())

    def poll(self) -> list[ActorFailure]:
        """Find dead actors and restart them (see the module docstring), take due snapshots;
        returns the failures found now."""
        ray = self.ray
        new: list[ActorFailure] = []
        try:
            tick, running, clock_error = ray.get(self.world.clock_state.remote(), timeout=30)
        except (ray.exceptions.RayError, ray.exceptions.GetTimeoutError) as exc:
            new.append(self._world_lost(exc))
            return new
        if not running and clock_error and tick < self.until:
            new.append(self._clock_stopped(tick, clock_error))
        for aid, a in self._agents.items():
            if a.down or a.run_ref is None:
                continue
            ready, _ = ray.wait([a.run_ref], timeout=0)
            if ready:
                a.run_ref = None
                try:
                    result = ray.get(ready[0])
                except ray.exceptions.RayError as exc:
                    new.append(self._agent_lost(aid, exc, tick))
                    continue
                if result.get("world_lost"):
                    self._launch(aid)  # the world came back (or is coming): go on against it
                continue
            if tick - a.snapshot_tick >= self.snapshot_every:
                try:
                    a.snapshot = ray.get(a.actor.snapshot.remote(), timeout=10)
                    a.snapshot_tick = tick
                except (ray.exceptions.RayError, ray.exceptions.GetTimeoutError):
                    pass  # the next poll finds out through run_ref
        if tick - self._world_snapshot_tick >= self.snapshot_every:
            try:
                self._world_snapshot = ray.get(self.world.checkpoint.remote(), timeout=10)
                self._world_snapshot_tick = tick
            except (ray.exceptions.RayError, ray.exceptions.GetTimeoutError):
                pass  # the next poll restarts the world
        return new

    def _agent_lost(self, aid: int, exc: BaseException, tick: int) -> ActorFailure:
        a = self._agents[aid]
        failure = ActorFailure(aid, tick, _one_line(exc), actor=f"agent {aid}")
        self.failures.append(failure)
        try:
            self.ray.get(self.world.idle.remote(aid))
        except self.ray.exceptions.RayError:
            pass  # the world is gone too: the next poll restarts it
        if a.restarts < self.max_restarts:
            a.restarts += 1
            self.restarts[f"agent {aid}"] += 1
            self._respawn(aid)
            log.warning("agent %d failed at tick %d (%s); restarted", aid, tick, failure.error)
        else:
            a.down = True
            log.warning("agent %d failed at tick %d (%s); its body idles", aid, tick, failure.error)
        return failure

    def _world_lost(self, exc: BaseException) -> ActorFailure:
        """A new world actor from the last world snapshot; every loop goes on against it."""
        self.restarts["world"] += 1
        tick = self._world_snapshot_tick
        failure = ActorFailure(None, tick, _one_line(exc), actor="world")
        self.failures.append(failure)
        if self.restarts["world"] > self.max_restarts:
            raise RunFailed(
                f"the world actor failed {self.restarts['world']} times: {failure.error}"
            )
        try:
            self.ray.kill(self.world, no_restart=True)
        except Exception:  # already gone
            pass
        snap = self._world_snapshot
        text = json.dumps(snap["world"]) if snap else self.world_text
        seen = {int(k): v for k, v in (snap["seen"] if snap else {}).items()}
        self.world = self._new_world(text, seen)
        self.ray.get(self.world.start_clock.remote(self.rate, self.until))
        failure.restarted_at = self.world_tick()
        for aid, a in self._agents.items():
            if a.down:
                continue
            if a.run_ref is not None:
                try:  # its loop ends by itself on the lost world
                    self.ray.get(a.run_ref, timeout=10)
                except Exception:  # a dying agent: found by the next poll
                    continue
            self._launch(aid, since=None)
        log.warning("the world actor failed (%s); restarted from tick %d", failure.error, tick)
        return failure

    def _clock_stopped(self, tick: int, error: str) -> ActorFailure:
        """The world's clock died (its growth actor went away): new growth, clock again."""
        failure = ActorFailure(None, tick, error, actor="growth")
        self.failures.append(failure)
        self.restarts["growth"] += 1
        if self.restarts["growth"] > self.max_restarts:
            raise RunFailed(f"the growth actor failed {self.restarts['growth']} times: {error}")
        if self.growth is not None:
            try:
                self.ray.kill(self.growth, no_restart=True)
            except Exception:  # already gone
                pass
            self.growth = placed(self._growth_cls, self.resources).remote()
            self.ray.get(self.world.set_growth.remote(self.growth, True))
        self.ray.get(self.world.start_clock.remote(self.rate, self.until))
        failure.restarted_at = tick
        log.warning("the world's clock stopped at tick %d (%s); restarted", tick, error)
        return failure

    def _respawn(self, aid: int) -> _Agent:
        agent = self._agents[aid]
        try:
            self.ray.kill(agent.actor, no_restart=True)
        except Exception:  # already gone
            pass
        agent.actor = self._spawn(agent.spec, agent.snapshot)
        agent.down = False
        for f in reversed(self.failures):
            if f.agent_id == aid and f.restarted_at is None:
                f.restarted_at = self.world_tick()
                break
        self._launch(aid)
        log.info("agent %d restarted from its snapshot of tick %d", aid, agent.snapshot_tick)
        return agent

    def restart_agent(self, aid: int) -> int:
        """New actor from the last snapshot, back in the loop; returns its net's step count."""
        agent = self._respawn(aid)
        return self.ray.get(agent.actor.step_count.remote())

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
        """Poll until the world clock has reached ``ticks``; returns the tick."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.poll()
            tick, running, _ = self.ray.get(self.world.clock_state.remote())
            if not running and tick >= self.until:
                break
            time.sleep(poll_every)
        for aid, a in self._agents.items():
            if a.run_ref is not None and not a.down:
                try:
                    self.ray.get(a.run_ref, timeout=max(1.0, end - time.monotonic()))
                except Exception as exc:
                    self._agent_lost(aid, exc, self.world_tick())
                a.run_ref = None
        return self.ray.get(self.world.stop_clock.remote())

    # ------------------------------------------------------------ inspection
    def kill_agent(self, aid: int) -> None:
        """Kill an agent's actor (for fault drills): as if its process had died."""
        self.ray.kill(self._agents[aid].actor, no_restart=True)

    def kill(self, which: str | int) -> None:
        """Kill "world", "growth" or agent ``which``'s actor (for fault drills)."""
        if which == "world":
            self.ray.kill(self.world, no_restart=True)
        elif which == "growth":
            self.ray.kill(self.growth, no_restart=True)
        else:
            self.kill_agent(int(which))

    def agent_actor(self, aid: int) -> Any:
        """The Ray actor handle of agent ``aid`` (for fault-injection tests and tools)."""
        return self._agents[aid].actor

    def down(self) -> list[int]:
        """Agents whose actor has died and has not been restarted."""
        return [aid for aid, a in self._agents.items() if a.down]

    def net_snapshot(self, aid: int) -> Any:
        """A snapshot of agent ``aid``'s net, fetched from its actor."""
        return self.ray.get(self._agents[aid].actor.snapshot.remote())

    def report(self, full: bool = True) -> dict[str, Any]:
        """The world actor's report: tick and every body (``full``: with levels and pending
        actions)."""
        return self.ray.get(self.world.report.remote(full))

    def tick_counts(self) -> dict[int, int]:
        """Each living agent actor's count of world ticks it has lived through."""
        return {
            aid: self.ray.get(a.actor.tick_count.remote())
            for aid, a in self._agents.items()
            if not a.down
        }

    def run_report(self) -> dict[str, Any]:
        """Failures, restarts and per-agent tick counts of the run so far (plain data)."""
        return {
            "failures": [asdict(f) for f in self.failures],
            "restarts": dict(self.restarts),
            "down": self.down(),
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

    def __enter__(self) -> AsyncSimulation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
