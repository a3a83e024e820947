"""``DistributedLockstep``: ``core.world.Lockstep`` over Ray actors, bit for bit.

Per tick the world actor senses every agent, the minds think (in groups: one actor and one
call per group), the world applies their requests in agent order and steps (plant growth in
its own actor), all in one call: ``advance``. The coordinator submits a window of ticks at
once; Ray passes each tick's readings and requests between the actors directly, so a tick
costs the world's call and, with remote groups, one group call, not three round trips.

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

from .actors import actor_classes, group_class, placed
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
    one per agent; 0: all minds in the world's actor, one call per tick in all).
    ``resources``: custom Ray resources every actor asks for (pins the run to the nodes
    that have them). ``window``: ticks submitted ahead.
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
        self._boot()
        self.tick_count = self.ray.get(self.world.tick.remote())
        self._ckpt.tick = self.tick_count

    # ------------------------------------------------------------------ setup
    def _plan(self, groups: int | None) -> tuple[list[_Group], list[int]]:
        aids = [s.agent_id for s in self.agents]
        if groups is None:
            cpus = int(self.ray.cluster_resources().get("CPU", 1))
            groups = min(len(aids), max(1, cpus))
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

    def _readings(self, ref: Any) -> list[Any]:
        """The per-group readings refs of a world call returning ``max(1, R)`` objects."""
        live = self._live()
        if not live:
            return []
        return [ref] if len(live) == 1 else list(ref)

    def _boot(self) -> None:
        """Create every actor from the last checkpoint (the start, at first)."""
        world_cls, _, growth_cls = actor_classes()
        ckpt = self._ckpt
        if self.growth_actor:
            self.growth = placed(growth_cls, self.resources).remote()
        self.world = placed(world_cls, self.resources).remote(ckpt.text(), self.growth, False)
        self.ray.get([self.world.bind.remote(b) for b in self._bindings(ckpt)])
        for g in self._live():
            g.actor = placed(group_class(), self.resources, spread=True).remote(
                self._entries(g.aids, ckpt)
            )
        live = self._live()
        ref = self.world.layout.options(num_returns=max(1, len(live))).remote(
            [g.aids for g in live], self._entries(self._hosted, ckpt)
        )
        self._pending = self._readings(ref)
        self._prev = ref if len(live) <= 1 else ref[0]

    # ------------------------------------------------------------------ ticks
    def tick(self, n: int = 1, full: bool = False) -> list[dict[str, Any]]:
        """Run n ticks; returns each tick's world report (bodies; with ``full`` the whole
        numeric state and action results). After a failure the run resumes from the last
        checkpoint: the reports are those of the resumed run."""
        start = self.tick_count
        target = start + n
        out: list[dict[str, Any]] = []
        while self.tick_count < target:
            batch = self._submit(min(self.window, target - self.tick_count), full)
            failed = self._collect(batch, out)
            if failed is not None:
                self._recover(failed)
                out = [r for r in out if r["tick"] <= self.tick_count]
        return [r for r in out if r["tick"] > start]

    def _submit(self, k: int, full: bool) -> list[tuple[int, bool, Any, Any, list[Any]]]:
        live = self._live()
        batch = []
        readings = self._pending
        for j in range(k):
            tick = self.tick_count + j + 1
            snap = tick % self.snapshot_every == 0
            targets, infos = [], []
            for g, r in zip(live, readings, strict=True):
                t, i = g.actor.think.options(num_returns=2).remote(r, snap)
                targets.append(t)
                infos.append(i)
            outs = self.world.advance.options(num_returns=2 + len(live)).remote(
                full, snap, self._prev, *targets
            )
            report, winfo, *readings = outs
            self._prev = report
            batch.append((tick, snap, report, winfo, infos))
        self._pending = readings
        return batch

    def _collect(self, batch: list, out: list[dict[str, Any]]) -> BaseException | None:
        """Take the batch's results tick by tick; the first failure is returned."""
        ray = self.ray
        for tick, snap, report_ref, winfo_ref, info_refs in batch:
            try:
                report = ray.get(report_ref)
                winfo = ray.get(winfo_ref)
                infos = ray.get(info_refs)
            except ray.exceptions.RayError as exc:
                self._drain(batch)
                return exc
            for info in [winfo, *infos]:
                for aid, error in info["errors"].items():
                    self._mind_failed(int(aid), tick, error)
            if snap:
                minds: dict[int, dict[str, Any]] = {}
                for info in [winfo, *infos]:
                    minds.update(info["minds"] or {})
                self._checkpoint(tick, winfo["checkpoint"], minds)
            self.tick_count = report["tick"]
            out.append(report)
        return None

    def _drain(self, batch: list) -> None:
        """Take the errors of a failed batch's other results (those ticks are replayed), so
        that Ray does not report them as unhandled."""
        ray = self.ray
        refs = [r for _, _, report, winfo, infos in batch for r in (report, winfo, *infos)]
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
        """Every actor back to the last checkpoint; dead ones replaced first."""
        ray = self.ray
        world_cls, _, growth_cls = actor_classes()
        ckpt = self._ckpt
        text = ckpt.text()
        new_growth = None
        if "growth" in dead:
            self._kill(self.growth)
            self.growth = new_growth = placed(growth_cls, self.resources).remote()
        for g in self._groups:
            if g.index in dead:
                self._kill(g.actor)
                g.actor = None
                if not g.down:
                    g.actor = placed(group_class(), self.resources, spread=True).remote(
                        self._entries(g.aids, ckpt)
                    )
            elif not g.down:
                g.actor.restore.remote(self._entries(g.aids, ckpt))
        live = self._live()
        hosted = self._entries(self._hosted, ckpt)
        if "world" in dead:
            self._kill(self.world)
            self.world = placed(world_cls, self.resources).remote(text, self.growth, False)
            ray.get([self.world.bind.remote(b) for b in self._bindings(ckpt)])
            ref = self.world.layout.options(num_returns=max(1, len(live))).remote(
                [g.aids for g in live], hosted
            )
        else:
            ref = self.world.restore.options(num_returns=max(1, len(live))).remote(
                text, self._bindings(ckpt), [g.aids for g in live], new_growth, False, hosted
            )
        self._pending = self._readings(ref)
        self._prev = ref if len(live) <= 1 else ref[0]
        ray.get(self._prev)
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
        g.actor = placed(group_class(), self.resources, spread=True).remote(
            self._entries(g.aids, self._ckpt)
        )
        live = self._live()
        ref = self.world.regroup.options(num_returns=max(1, len(live))).remote(
            [x.aids for x in live]
        )
        self._pending = self._readings(ref)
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
