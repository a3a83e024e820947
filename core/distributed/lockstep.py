"""``DistributedLockstep``: ``core.world.Lockstep`` over Ray actors, bit for bit.

Per tick the minds think (in groups: one actor and one call per group, in parallel; or in
the world's own actor), the world applies their requests in agent order and steps (plant
growth in its own actor) and senses for the next tick. The world's actor runs the ticks
itself, asking the groups, and the coordinator submits a window of ticks as one call: it is
not involved between ticks, only when a window's results come back.

Every ``snapshot_every`` ticks the run takes a ``Checkpoint`` (a world file with every mind
in it), kept here, outside the actors. When any actor dies (or the world raises) the dead
actors are restarted, every actor goes back to the last checkpoint and the run continues
from there: the same trajectory as an uninterrupted run from that checkpoint. Each actor has
``max_restarts`` restarts; a group out of restarts stays down (its bodies idle, the world
goes on), the world or growth out of restarts ends the run (``RunFailed``).
"""

from __future__ import annotations

import logging
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

from .actors import actor_classes, group_class, lockstep_world_class, placed
from .cluster import ensure_ray
from .specs import ActorFailure, AgentSpec, Checkpoint, RunFailed

log = logging.getLogger("core.distributed")


@dataclass
class _Group:
    """A remote group of minds: its agents, its actor, its restarts."""

    index: int
    aids: list[int]
    actor: Any = None
    restarts: int = 0
    down: bool = False


def _one_line(exc: BaseException) -> str:
    cause = getattr(exc, "cause", None)  # a RayTaskError's original exception
    err = cause if isinstance(cause, BaseException) else exc
    lines = [ln.strip() for ln in str(err).strip().splitlines() if ln.strip()]
    return f"{type(err).__name__}: {lines[0] if lines else ''}"[:300]


def split(aids: Sequence[int], groups: int) -> list[list[int]]:
    """``aids`` in ``groups`` contiguous groups of nearly equal size (agent order kept)."""
    n = len(aids)
    return [list(aids[i * n // groups : (i + 1) * n // groups]) for i in range(groups)]


class DistributedLockstep:
    """Lock-step over actors; the same trajectories as ``core.world.Lockstep`` (and
    ``core.agents.Simulation``) under the same world text and nets.

    ``groups``: how many actors host the minds (None: one per CPU of the cluster, at most
    one per agent, and a single one is the world's own actor; 0: all minds in the world's
    actor). ``resources``: custom Ray resources every actor asks for (pins the run to the
    nodes that have them). ``window``: ticks per call to the world's actor.
    """

    def __init__(
        self,
        world_text: str,
        agents: Sequence[AgentSpec],
        *,
        net_steps: int = 1,
        growth_actor: bool = True,
        snapshot_every: int = 50,
        address: str | None = None,
        groups: int | None = None,
        max_restarts: int = 3,
        resources: dict[str, float] | None = None,
        window: int = 16,
    ) -> None:
        if net_steps < 1:
            raise ValueError("net_steps must be >= 1")
        if snapshot_every < 1 or window < 1 or max_restarts < 0:
            raise ValueError("snapshot_every and window must be >= 1, max_restarts >= 0")
        self.agents = list(agents)
        self.net_steps = net_steps
        self.growth_actor = growth_actor
        self.snapshot_every = snapshot_every
        self.max_restarts = max_restarts
        self.resources = dict(resources or {})
        self.window = window
        self.ray = ensure_ray(address)
        self._specs = {s.agent_id: s for s in self.agents}
        self.failures: list[ActorFailure] = []
        self.restarts: Counter[str] = Counter()
        self.failed_minds: dict[int, str] = {}  # minds that raised: their bodies idle
        self._groups, self._hosted = self._plan(groups)
        self._ckpt = Checkpoint.start(world_text, self.agents, net_steps)
        self.world: Any = None
        self.growth: Any = None
        self.generation = 0  # counts the restores; calls of an earlier one are ignored
        self._full = False
        self._boot()
        self.tick_count = self.ray.get(self.world.tick.remote())
        self._ckpt.tick = self.tick_count

    # ------------------------------------------------------------------ setup
    def _plan(self, groups: int | None) -> tuple[list[_Group], list[int]]:
        aids = [s.agent_id for s in self.agents]
        if groups is None:
            cpus = int(self.ray.cluster_resources().get("CPU", 1))
            groups = min(len(aids), max(1, cpus))
            if groups == 1:  # one group of its own would only add a call per tick
                groups = 0
        if groups < 0:
            raise ValueError("groups must be >= 0")
        if groups == 0:
            return [], aids
        return [_Group(i, g) for i, g in enumerate(split(aids, min(groups, len(aids))))], []

    def _entries(self, aids: Sequence[int], ckpt: Checkpoint) -> list[dict[str, Any]]:
        """AgentHost arguments of ``aids`` as ``ckpt`` left them (minds that failed stay out)."""
        out = []
        for aid in aids:
            if aid in self.failed_minds:
                continue
            spec = self._specs[aid].resumed(ckpt.minds[aid])
            out.append(spec.host_args(self.net_steps))
        return out

    def _bindings(self, ckpt: Checkpoint) -> list[Any]:
        return [
            self._specs[s.agent_id].resumed(ckpt.minds[s.agent_id]).binding() for s in self.agents
        ]

    def _live(self) -> list[_Group]:
        return [g for g in self._groups if not g.down]

    def _layout(self) -> list[tuple[Any, list[int]]]:
        return [(g.actor, g.aids) for g in self._live()]

    def _boot(self) -> None:
        """Create every actor from the last checkpoint (the start, at first)."""
        _, _, growth_cls = actor_classes()
        ckpt = self._ckpt
        if self.growth_actor:
            self.growth = placed(growth_cls, self.resources).remote()
        self.world = placed(lockstep_world_class(), self.resources).remote(
            ckpt.text(), self.growth, False
        )
        self.ray.get([self.world.bind.remote(b) for b in self._bindings(ckpt)])
        for g in self._live():
            g.actor = self._new_group(g, ckpt)
        hosted = self._entries(self._hosted, ckpt)
        self.ray.get(self.world.layout.remote(self._layout(), hosted, self.generation))

    def _new_group(self, g: _Group, ckpt: Checkpoint) -> Any:
        cls = placed(group_class(), self.resources, spread=True)
        return cls.remote(self._entries(g.aids, ckpt), self.generation)

    # ------------------------------------------------------------------ ticks
    def tick(self, n: int = 1, full: bool = False) -> list[dict[str, Any]]:
        """Run n ticks; returns each tick's world report (bodies; with ``full`` the whole
        numeric state and action results). After a failure the run resumes from the last
        checkpoint: the reports are those of the resumed run."""
        self._full = full
        start = self.tick_count
        target = start + n
        out: list[dict[str, Any]] = []
        while self.tick_count < target:
            # one window in flight while the last one's results are read
            windows = [self._submit(self.tick_count, min(self.window, target - self.tick_count))]
            failed = None
            while windows and failed is None:
                first, k, _ = windows[0]
                if first + k < target and len(windows) == 1:
                    windows.append(self._submit(first + k, min(self.window, target - first - k)))
                failed = self._collect(windows.pop(0), out)
            if failed is not None:
                self._drain(windows)
                self._recover(failed)
                out = [r for r in out if r["tick"] <= self.tick_count]
        return [r for r in out if r["tick"] > start]

    def _submit(self, after: int, k: int) -> tuple[int, int, Any]:
        """The ``k`` ticks after tick ``after`` as one call to the world's actor (which asks
        the groups itself, tick by tick): (after, k, its result)."""
        snaps = [(after + j + 1) % self.snapshot_every == 0 for j in range(k)]
        return after, k, self.world.advance_many.remote(self._full, snaps)

    def _collect(self, window: tuple[int, int, Any], out: list[dict[str, Any]]) -> Any:
        """Take a window's results tick by tick; returns the error when the call failed."""
        ray = self.ray
        try:
            results = ray.get(window[2])
        except ray.exceptions.RayError as exc:
            return exc
        for report, info in results:
            tick = report["tick"]
            for aid, error in info["errors"].items():
                self._mind_failed(int(aid), tick, error)
            if "checkpoint" in info:
                self._checkpoint(tick, info["checkpoint"], info["minds"])
            self.tick_count = tick
            out.append(report)
        return None

    def _drain(self, windows: list[tuple[int, int, Any]]) -> None:
        """Wait out the windows submitted after a failed one (their errors are expected)."""
        ray = self.ray
        refs = [w[2] for w in windows]
        ready, _ = ray.wait(refs, num_returns=len(refs), timeout=30)
        for ref in ready:
            try:
                ray.get(ref)
            except ray.exceptions.RayError:
                pass

    def _mind_failed(self, aid: int, tick: int, error: str) -> None:
        self.failed_minds[aid] = error
        self.failures.append(ActorFailure(aid, tick, error, actor=f"agent {aid}"))
        log.warning("agent %d: its mind failed at tick %d (%s); its body idles", aid, tick, error)

    def _checkpoint(self, tick: int, world: dict[str, Any], minds: dict[int, Any]) -> None:
        """Complete the checkpoint of ``tick``: each mind's feedback seen is the world's."""
        merged = dict(self._ckpt.minds)  # minds that failed keep their last checkpoint
        for aid, update in minds.items():
            seen = world["seen"].get(aid, {})
            state = dict(update["state"])
            # where a world file keeps it: a motivated agent's state has the key, a net's not
            state = {**state, "seen": seen} if "seen" in state else {"seen": seen, **state}
            merged[int(aid)] = {**merged[int(aid)], "net": update["net"], "state": state}
        self._ckpt = Checkpoint(tick, world["world"], merged)

    # --------------------------------------------------------------- failures
    def _probe(self) -> list[str | int]:
        """The actors that are dead or do not answer: "world", "growth", group indices."""
        ray = self.ray
        handles: dict[str | int, Any] = {"world": self.world}
        if self.growth is not None:
            handles["growth"] = self.growth
        for g in self._live():
            handles[g.index] = g.actor
        refs = {key: h.ping.remote() for key, h in handles.items()}
        ready, _ = ray.wait(list(refs.values()), num_returns=len(refs), timeout=30)
        dead: list[str | int] = []
        for key, ref in refs.items():
            if ref not in ready:
                dead.append(key)
                continue
            try:
                ray.get(ref)
            except ray.exceptions.RayError:
                dead.append(key)
        return dead

    def _recover(self, exc: BaseException) -> None:
        """Restart what died, send every actor back to the last checkpoint, go on from it."""
        dead = self._probe()
        reason = _one_line(exc)
        failed_at = self.tick_count
        if not dead:  # the world raised (a lost growth reply, a bug): restart it too
            dead = ["world"]
        new: list[tuple[ActorFailure, _Group | None]] = []
        for key in dead:
            if key in ("world", "growth"):
                self.restarts[str(key)] += 1
                new.append((ActorFailure(None, failed_at, reason, actor=str(key)), None))
                if self.restarts[str(key)] > self.max_restarts:
                    self.failures.extend(f for f, _ in new)
                    raise RunFailed(
                        f"the {key} actor failed {self.restarts[str(key)]} times "
                        f"(max_restarts={self.max_restarts}); last at tick {failed_at}: {reason}"
                    )
                continue
            g = self._groups[int(key)]
            restart = g.restarts < self.max_restarts
            if restart:
                g.restarts += 1
                self.restarts[f"group {g.index}"] += 1
            else:
                g.down = True
            for aid in g.aids:
                new.append((ActorFailure(aid, failed_at, reason, actor=f"group {g.index}"), g))
            log.warning(
                "group %d (agents %s) failed at tick %d (%s); %s",
                g.index,
                g.aids,
                failed_at,
                reason,
                "restarting" if restart else "out of restarts: its bodies idle",
            )
        self._rollback(dead)
        for f, g in new:
            if g is None or not g.down:
                f.restarted_at = f.resumed_from = self._ckpt.tick
            self.failures.append(f)
        log.warning("resumed from the checkpoint of tick %d", self._ckpt.tick)

    def _kill(self, handle: Any) -> None:
        try:
            self.ray.kill(handle, no_restart=True)
        except Exception:  # already gone
            pass

    def _rollback(self, dead: list[str | int]) -> None:
        """Every actor back to the last checkpoint; dead ones replaced first. Calls sent
        before (still queued at a group) belong to the old generation and are ignored."""
        ray = self.ray
        _, _, growth_cls = actor_classes()
        ckpt = self._ckpt
        self.generation += 1
        new_growth = None
        if "growth" in dead:
            self._kill(self.growth)
            self.growth = new_growth = placed(growth_cls, self.resources).remote()
        waits = []
        for g in self._groups:
            if g.index in dead:
                self._kill(g.actor)
                g.actor = None if g.down else self._new_group(g, ckpt)
            elif not g.down:
                waits.append(g.actor.restore.remote(self._entries(g.aids, ckpt), self.generation))
        hosted = self._entries(self._hosted, ckpt)
        text = ckpt.text()
        if "world" in dead:
            self._kill(self.world)
            self.world = placed(lockstep_world_class(), self.resources).remote(
                text, self.growth, False
            )
            ray.get([self.world.bind.remote(b) for b in self._bindings(ckpt)])
            waits.append(self.world.layout.remote(self._layout(), hosted, self.generation))
        else:
            waits.append(
                self.world.restore.remote(
                    text,
                    self._bindings(ckpt),
                    self._layout(),
                    new_growth,
                    False,
                    hosted,
                    self.generation,
                )
            )
        ray.get(waits)
        self.tick_count = ckpt.tick

    # --------------------------------------------------------------- by hand
    def _group_of(self, aid: int) -> _Group | None:
        for g in self._groups:
            if aid in g.aids:
                return g
        return None

    def agent_actor(self, aid: int) -> Any:
        """The actor hosting agent ``aid``'s mind (its group's, or the world's)."""
        g = self._group_of(aid)
        return self.world if g is None else g.actor

    def kill_agent(self, aid: int) -> None:
        """Kill the actor hosting an agent's mind (for fault drills): as if its process died."""
        self._kill(self.agent_actor(aid))

    def kill(self, which: str | int) -> None:
        """Kill "world", "growth" or the actor of agent ``which`` (for fault drills)."""
        if which == "world":
            self._kill(self.world)
        elif which == "growth":
            self._kill(self.growth)
        else:
            self.kill_agent(int(which))

    def down(self) -> list[int]:
        """Agents whose mind is gone (group out of restarts, or the mind raised)."""
        gone = {a for g in self._groups if g.down for a in g.aids} | set(self.failed_minds)
        return sorted(gone)

    def restart_agent(self, aid: int) -> int:
        """Bring a down agent's mind back from the last checkpoint (the start when none was
        taken yet) in an actor of its own; it joins at the current tick (its net has lost
        the ticks since). Returns the net's step count after the restore."""
        g = self._group_of(aid)
        if g is None or not g.down:
            raise ValueError(f"agent {aid} is not down")
        g.down, g.restarts = False, 0
        self.failed_minds.pop(aid, None)
        g.actor = self._new_group(g, self._ckpt)
        self.ray.get(self.world.regroup.remote(self._layout()))
        for f in reversed(self.failures):
            if f.agent_id == aid and f.restarted_at is None:
                f.restarted_at = self.tick_count
                break
        log.info("agent %d restarted from its checkpoint of tick %d", aid, self._ckpt.tick)
        return self.ray.get(g.actor.step_count.remote(aid))

    # ------------------------------------------------------------ inspection
    def checkpoint(self) -> Checkpoint:
        """The last complete checkpoint (the start before the first)."""
        return self._ckpt

    def take_checkpoint(self) -> Checkpoint:
        """A checkpoint of the current tick, now (``text()`` saves the run as a world file)."""
        ray = self.ray
        world = ray.get(self.world.checkpoint.remote())
        minds = dict(ray.get(self.world.hosted_minds.remote()))
        for g in self._live():
            minds.update(ray.get(g.actor.minds.remote()))
        self._checkpoint(self.tick_count, world, minds)
        return self._ckpt

    def net_snapshot(self, aid: int) -> Any:
        """The live net state of an agent (raises if its actor is dead)."""
        g = self._group_of(aid)
        if g is None:
            return self.ray.get(self.world.hosted_snapshot.remote(aid))
        return self.ray.get(g.actor.snapshot.remote(aid))

    def report(self, full: bool = True) -> dict[str, Any]:
        """The world actor's report: tick and every body (``full``: with levels and pending
        actions)."""
        return self.ray.get(self.world.report.remote(full))

    def tick_counts(self) -> dict[int, int]:
        """Each living mind's count of world ticks it has lived through."""
        out = dict(self.ray.get(self.world.hosted_tick_counts.remote()))
        for g in self._live():
            out.update(self.ray.get(g.actor.tick_counts.remote()))
        return {aid: out[aid] for aid in self._specs if aid in out}

    def run_report(self) -> dict[str, Any]:
        """What the run went through: tick, failures, restarts per actor, agents down."""
        return {
            "tick": self.tick_count,
            "checkpoint": self._ckpt.tick,
            "failures": [asdict(f) for f in self.failures],
            "restarts": dict(self.restarts),
            "down": self.down(),
        }

    def placement(self) -> dict[str, str]:
        """The node each actor runs on ("world", "growth", "group N")."""
        ray = self.ray
        out = {"world": ray.get(self.world.node.remote())}
        if self.growth is not None:
            out["growth"] = ray.get(self.growth.node.remote())
        for g in self._live():
            out[f"group {g.index}"] = ray.get(g.actor.node.remote())
        return out

    def close(self) -> None:
        """Kill this run's actors (the Ray connection stays for the next run)."""
        handles = [g.actor for g in self._groups if g.actor is not None] + [self.world]
        if self.growth is not None:
            handles.append(self.growth)
        for h in handles:
            self._kill(h)

    def __enter__(self) -> DistributedLockstep:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
