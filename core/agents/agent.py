"""Agents: one node net coupled to one body in core.world (paper §1, §2, §4, §4.3).

A motivated ``Agent`` is a controller (core.world.Controller): per round it senses (the world's
DataSources and actuator feedback, through a ``WorldAdapter``), thinks (the motivational system
updates; when an action has finished it perceives: the objects of its field are recognised in
its net by hypothesis-based perception (core.agents.recognition) and make up a situation in
protocol memory, which it learns from; an idle agent decides on a plan, a trial or
exploration, core.agents.deciding; the net steps through core.nodenet.runtime.Runner, and plans run in it as
request/confirm scripts) and acts (at most one discrete action, on the rising edge of its
DataTarget; on wheels a move is a motor program, core.agents.motor; and the social signal its
net emits). It never steps the world: ``core.world.Lockstep`` does, once per round for all
agents; ``tick()`` is one such round for an agent alone in its world.

``think`` needs only the readings and the world's ``WorldSpec``, so the same agent can run in
another process (core.distributed) with the world's adapter on the world's side.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from core.nodenet import Nodenet
from core.nodenet.persist import save_net
from core.nodenet.runtime import Runner
from core.nodenet.scripts import Script, build_net, request, script_state
from core.world import ACTIONS as WORLD_ACTIONS
from core.world import (
    DATATARGETS,
    GRID_MOVES,
    THRESHOLD,
    WHEELS,
    Mailbox,
    World,
    WorldAdapter,
    WorldError,
    WorldSpec,
)

from .build import ensure_motor
from .deciding import Deciding
from .layout import ensure_layout
from .memory import ACTIONS, CONSUMPTIVE, MOVES, ProtocolMemory
from .motivation import MODULATORS, PHYSICAL, URGES, Motivation
from .motor import Motor
from .percepts import Field
from .planner import Plan
from .recognition import Recogniser
from .state import LifeLog, Pending, RunningPlan

EVENT = 0.005  # a level change (corrected for the body's own decay) that counts as an effect
DECAY_EVERY = 20
# request/confirm wait per plan step, in net steps: a move takes up to 14 ticks on the grid and
# more on wheels, and perception adds net steps within a tick; the agent itself gives up a plan
# that goes wrong, so this only catches an action that never reports
PLAN_WAIT = 5000
EFFECT_SCALE = 4.0  # reinforcement per unit of level change (0.2 water -> 0.8)


def port(
    world: World, agent_id: int, near_slots: int = 3, threshold: float = THRESHOLD
) -> WorldAdapter:
    """The world's side of a motivated agent: an adapter that hands it every DataSource and
    turns the one action it chose into a request. The same binding serves an agent in this
    process and one in another (core.distributed.hosts.WorldHost)."""
    names = world.spec(near_slots).datasources
    box = Mailbox(names, DATATARGETS)
    return WorldAdapter(world, agent_id, box, threshold=threshold, near_slots=near_slots)


def place_agent(world: World, seed: int) -> int:
    """Add an agent at a random free cell drawn from a generator seeded with ``seed`` (the
    world's own generator is left alone)."""
    x, y = world.random_free_position(rng=np.random.default_rng(seed))
    return world.add_agent(x, y)


class Agent(Deciding):
    """A motivated agent: ``net`` (its memory and control structure) and a body.

    With a ``world`` the agent is bound to body ``agent_id`` there (a new body at a random free
    cell when None). Without one it is a mind only, for a body elsewhere: give ``spec`` (the
    world's ``WorldSpec``) and ``agent_id``, and call ``think(readings=...)``.

    ``sense()``, ``think()``, ``act()`` are one round (``core.world.Lockstep`` runs them for
    many agents and steps the world once); ``tick()`` is a round for an agent alone in its
    world, ``run(n)`` until death or n ticks; ``second_life(world)`` gives the net a new body.
    ``field`` (core.agents.percepts.Field) is what it perceives now.
    """

    def __init__(
        self,
        net: Nodenet,
        world: World | None = None,
        agent_id: int | None = None,
        seed: int = 0,
        spec: WorldSpec | None = None,
        near_slots: int = 3,
        threshold: float = THRESHOLD,
    ):
        if not isinstance(net, Nodenet):
            raise TypeError(f"net must be a Nodenet, got {type(net).__name__}")
        if world is None and (spec is None or agent_id is None):
            raise ValueError("an agent without a world needs its body's agent_id and a spec")
        self.net = net
        self.seed = int(seed)
        self.runner = Runner(net, history=0)
        if world is not None:
            spec = world.spec(near_slots)
        assert spec is not None
        gestalts = spec.gestalts
        self.ids = ensure_layout(net, gestalts)
        self.recogniser = Recogniser(net, self.runner, self.ids, gestalts)
        self.memory = ProtocolMemory(net, self.ids, self.recogniser.things)
        self.field = Field(net, self.recogniser, self.memory)
        self.motivation = Motivation()
        self.rng = np.random.default_rng(seed)
        if not (math.isfinite(threshold) and threshold > 0):
            raise ValueError(f"threshold must be a positive number, got {threshold}")
        self.threshold = float(threshold)
        self.near_slots = int(near_slots)
        self._ensure_motor()
        if world is not None:
            self._attach(world, agent_id)
        else:
            assert spec is not None and agent_id is not None
            self._begin(None, agent_id, spec)

    # ---------------------------------------------------------------- setup
    def _ensure_motor(self) -> None:
        """Command registers -> actuators for single actions, and the modulator actuators."""
        self.cmd: dict[str, str] = ensure_motor(self.net, self.ids)

    def _attach(self, world: World, agent_id: int | None) -> None:
        aid = world.add_agent() if agent_id is None else agent_id
        self._begin(world, aid, world.spec(self.near_slots))

    def _begin(self, world: World | None, agent_id: int, spec: WorldSpec) -> None:
        """A new life: a body (``agent_id``), fresh per-life state, the net and memory kept."""
        self.world = world
        self.agent_id = agent_id
        self.spec = spec
        self.recogniser.meet(spec.gestalts)
        self.port = (
            port(world, agent_id, spec.near_slots, self.threshold) if world is not None else None
        )
        self.extra: dict[str, float] = dict(self.motivation.datasources())
        self._written: dict[str, float] = {}
        self._names_at = -1
        self._names: list[str] = []
        self._serving: dict[str, tuple[int, int, dict[str, str]]] = {}
        self._readings: dict[str, float] = {}
        self._out: dict[str, float] = {}
        self._prev: dict[str, float] = {}  # last DataTarget values (actions start on a rise)
        self.started: str | None = None  # action chosen in the last round
        self.pending: Pending | None = None
        self.plan: RunningPlan | None = None
        self.sit: str | None = None
        self.alive = True
        self.log = LifeLog()
        self.depleted: dict[tuple[tuple[int, int], str], int] = {}  # (place, action) -> tick
        self.harmed_by: str | None = None
        self._reversed = False
        self._heading: str | None = None
        self.motor = Motor()
        self.wheeled = False

    @property
    def ticks(self) -> int:
        """World ticks this agent has lived through in its current body."""
        return self.log.ticks

    def second_life(self, world: World | None = None, seed: int | None = None) -> None:
        """Respawn: a new body (in ``world``, or at a random free cell of the current world)
        driven by the same net, which keeps all its memory. Motivation starts afresh."""
        if world is None and self.world is None:
            raise WorldError("an agent without a world cannot be given a new body here")
        self._end_plan(success=None)
        if world is None:
            world = self.world
            assert world is not None
            world.remove_agent(self.agent_id)
            aid = world.add_agent()
        else:
            aid = place_agent(world, seed) if seed is not None else world.add_agent()
        self.motivation = Motivation(
            levels={**Motivation().levels, "competence": self.motivation.levels["competence"]}
        )
        self.memory.trace.clear()
        self.recogniser.stats.clear()  # perception counts are per life, like the life log
        self.field.clear()
        self._begin(world, aid, world.spec(self.near_slots))

    # ---------------------------------------------------------------- stepping
    def run(self, ticks: int) -> int:
        """Tick until the body dies or ``ticks`` have passed; returns ticks survived."""
        if ticks < 0:
            raise ValueError("ticks must be >= 0")
        for _ in range(ticks):
            if not self.tick():
                break
        return self.log.ticks

    def tick(self) -> bool:
        """One round for an agent alone in its world: sense, think, act, and the world steps
        once. False once the body is dead. With other living agents in the world this is
        refused: step them together with ``core.world.Lockstep`` (one world step per round)."""
        if not self.alive:
            return False
        world = self._world()
        view = world.agents_view()
        if any(int(i) != self.agent_id for i in view["id"][view["alive"]]):
            raise WorldError(
                f"agent {self.agent_id} shares its world with other living agents; run them "
                "together with core.world.Lockstep(world, agents) so the world steps once a round"
            )
        self.sense()
        self.think()
        if not self.alive:
            return False
        self.act()
        world.step()
        return True

    def _world(self) -> World:
        if self.world is None:
            raise WorldError(f"agent {self.agent_id} has no world here (it is a mind only)")
        return self.world

    def sense(self) -> dict[str, float]:
        """Read the world: every DataSource and the feedback of finished actions."""
        assert self.port is not None, "an agent without a world gets readings in think()"
        self.port.sense()
        # What the port's mailbox keeps is exactly what a mind in another process receives.
        self._readings = dict(self.port.net.readings)  # type: ignore[attr-defined]
        return self._readings

    def act(self) -> None:
        """Request the action chosen by ``think`` (if any) for the next world step."""
        if self.port is None:
            raise WorldError(f"agent {self.agent_id} has no world to act in")
        if self.alive:
            box = self.port.net
            box.targets = dict(self._out)  # type: ignore[attr-defined]
            self.port.act()

    def think(
        self, elapsed: int = 1, readings: Mapping[str, float] | None = None
    ) -> dict[str, float]:
        """One tick of the mind on the readings of ``sense`` (or ``readings``): motivation,
        perception and learning when an action has finished, deciding, the net's step.
        Returns the DataTargets for the world: the action started now (at most one), the
        wheels of a wheeled body and the social signal. ``elapsed``: world ticks since the
        last round (1 in lock-step)."""
        if readings is not None:
            self._readings = dict(readings)
        self._out = {}
        if not self.alive:
            return {}
        values = dict(self._readings)
        if values.get("body.alive", 0.0) < 0.5:
            self.alive = False
            self._end_plan(success=None)
            return {}
        self.wheeled = values.get("body.wheeled", 0.0) > 0.5
        body = {n: values[f"body.{n}"] for n in PHYSICAL}
        mot = self.motivation
        mot.update(body, heard=values.get("signal.heard", 0.0))
        self.extra.update(mot.datasources())
        if self.motor.action is not None:  # a wheeled move: the motor program reports
            res = self.motor.update(values)
            if res is not None and self.pending is not None:
                values[self.pending.action] = float(res)  # read for one tick, like the world's
        self.extra.update(self.motor.signals(values))
        values.update(self.extra)
        # only what changed since the last tick: the net keeps DataSource values. Actuator
        # feedback comes after perception: its net steps would otherwise show a plan step
        # its action's result for several steps (and the next step with the same action
        # would take it for its own)
        last = self._written
        changed = {
            k: v
            for k in (*self._read_names(), *self.extra)
            if (v := values.get(k)) is not None and last.get(k) != v
        }
        feedback = {k: changed.pop(k) for k in DATATARGETS if k in changed}
        self.net.set_datasources(changed)
        last.update(changed)
        if self.pending is not None:
            self.pending.ticks += elapsed
            self.pending.moved += values["body.speed"]
            a = self.pending.action
            if values.get(a, 0.0) != 0.0:
                self._on_result(a, values[a] > 0, values)
        if self.sit is None:
            self.sit = self._perceive(values, {})
        if feedback:
            self.net.set_datasources(feedback)
            last.update(feedback)
        if self.plan is not None:
            st = script_state(self.net, self.plan.top)
            if st == "failed" and self.pending is None:
                self._end_plan(success=False)
        if self.pending is None and self.plan is None:
            self._decide(values)
        self.runner.step()
        mot.set_overrides(self._mod_targets())
        self._out = self._choose()
        if self.started is not None and self.pending is None:
            lv = (body["food"], body["water"], body["integrity"])
            self.pending = Pending(self.started, self.sit, lv, self.field.situation)
            if self.wheeled and self.started in GRID_MOVES:
                self._out.pop(self.started, None)  # the motor program makes the move
                self.motor.start(self.started, values["body.x"], values["body.y"])
        targets = self.net.datatargets()
        if self.wheeled:
            for w in WHEELS:
                v = targets.get(w, 0.0)
                self._out[w] = v if math.isfinite(v) else 0.0
        sig = targets.get("signal", 0.0)
        self._out["signal"] = sig if math.isfinite(sig) else 0.0
        before = self.log.ticks
        self.log.ticks += elapsed
        due = self.log.ticks // DECAY_EVERY - before // DECAY_EVERY
        if due:
            self.memory.decay(DECAY_EVERY * due)
        return dict(self._out)

    def _read_names(self) -> list[str]:
        """The world's DataSources the net reads (its sensors' and actuators' names), cached
        while the number of nodes stays the same: only those travel into the net (the agent's
        own DataSources, motivation and motor, always do)."""
        n = self.net.node_count
        if self._names_at != n:
            self._names_at = n
            world = set(self.spec.datasources)
            self._names = [k for k in self.net.datasource_names() if k in world]
        return self._names

    def _choose(self) -> dict[str, float]:
        """The discrete action to start: the strongest action DataTarget that rose to the
        threshold this step (one at a time), so a plan step still requesting while its
        confirmation travels through the net does not start the action twice."""
        targets = self.net.datatargets()
        self.started = None
        order = {a: i for i, a in enumerate(WORLD_ACTIONS)}
        rising = []
        for name in WORLD_ACTIONS:
            v = targets.get(name, 0.0)
            v = v if math.isfinite(v) else 0.0
            if v >= self.threshold and self._prev.get(name, 0.0) < self.threshold:
                rising.append((-v, order[name], name))
            self._prev[name] = v
        if not rising:
            return {}
        value, _, name = min(rising)
        self.started = name
        return {name: -value}

    def _mod_targets(self) -> dict[str, float]:
        t = self.net.datatargets()
        return {m: t.get(f"mod.{m}", 0.0) for m in MODULATORS}

    def _tested(self) -> int:
        """How many of a situation's objects its recognition compares: 1 to 3, rising with
        the resolution level."""
        return 1 + int(round(2 * self.motivation.modulators["resolution"]))

    def _perceive(self, values: dict[str, float], expected: Mapping[str, float]) -> str:
        """Perceive the field (core.agents.percepts): the situation node it makes up."""
        return self.field.perceive(values, expected, self.spec, self._tested())

    # ---------------------------------------------------------------- learning
    def _on_result(self, action: str, ok: bool, values: dict[str, float]) -> None:
        p = self.pending
        assert p is not None
        self.pending = None
        mem, mot = self.memory, self.motivation
        expected = self._expected(p.sit, action)
        new = self._perceive(values, expected)
        if action not in ACTIONS:  # orientation (focus, probe): no protocol entry
            mot.note_expectation(ok)
            self.sit = new
            return
        do = mem.schema(p.sit, action)
        mot.note_expectation(new in mem.succ[do])
        was, now_s = mem.situation[p.sit].place, mem.situation[new].place
        st = (float(now_s[0] - was[0]), float(now_s[1] - was[1]), 0.0, float(p.ticks))
        mem.record(p.sit, action, new, st)
        cfg = self.spec.config
        now = (values["body.food"], values["body.water"], values["body.integrity"])
        drift = (
            cfg.food_decay * p.ticks + cfg.move_food_cost * p.moved,
            cfg.water_decay * p.ticks + cfg.move_water_cost * p.moved,
            cfg.integrity_decay * p.ticks,
        )
        effect = False
        self.harmed_by = None
        changes: dict[str, float] = {}
        for k, u in enumerate(PHYSICAL):
            change = now[k] - p.levels[k] + drift[k]
            if now[k] >= 1.0 and change > 0:
                change = max(change, EVENT * 2)  # capped at full: still a satisfaction
            if abs(change) > EVENT:
                changes[u] = change
                mem.learn_effect(do, u, change)
                mem.reinforce(EFFECT_SCALE * change)
                effect = effect or change > 0
                if change < 0:
                    self.harmed_by = action
        if action in CONSUMPTIVE:
            if p.percept is not None:
                # what was within reach takes the credit (or blame), wherever it was
                mem.learn_affordance(p.percept.here(), action, changes)
            if effect:
                self.log.consumed[action] = self.log.consumed.get(action, 0) + 1
            else:
                # nothing came of it here for now (a nut eaten): leave this place alone
                self.depleted[(mem.situation[p.sit].place, action)] = self.log.ticks
        if action in MOVES and (not ok or self.harmed_by):
            self._heading = None
        self.sit = new
        rp = self.plan
        if rp is not None:
            step = rp.plan.steps[rp.index]
            if step.expect is None:
                mot.note_outcome(effect)
                self._end_plan(success=effect)
            elif not ok or self.memory.situation[step.expect].place != mem.situation[new].place:
                # the place decides: objects may have changed (a nut eaten) since
                wrong = mem.succ[do].get(step.expect)
                if wrong is not None and step.expect != new:
                    mem.forget([wrong])  # experience contradicted this step: drop it
                mot.note_outcome(False)
                self._end_plan(success=False)
            else:
                rp.index += 1
                # the motive is re-weighed at every step: a rival that has become stronger by
                # more than the selection threshold (thirst on the way to a herb) takes over
                if mot.select(self._expectancies(), self.rng) != rp.goal:
                    self.log.plans_switched += 1
                    self._end_plan(success=None)
        elif action in CONSUMPTIVE:
            mot.note_outcome(effect)

    def _expected(self, sit: str | None, action: str) -> dict[str, float]:
        """What memory predicts after ``action`` in ``sit``: the situations it led to, by the
        strength of the step (a plan step's expected situation at full strength)."""
        out: dict[str, float] = {}
        do = self.memory.do_of.get((sit, action)) if sit is not None else None
        if do is not None:
            links = self.memory.succ[do]
            if links:
                ws = self.net.get_link_weights(list(links.values()))
                out = {s: float(w) for s, w in zip(links, ws, strict=True)}
        rp = self.plan
        if rp is not None and rp.index < len(rp.plan.steps):
            exp = rp.plan.steps[rp.index].expect
            if exp is not None:
                out[exp] = 1.0
        return out

    def _pulse(self, action: str) -> None:
        """One action through the net: its command register drives its actuator for a step.
        Not while that DataTarget is still high (a plan's last step lingers for a step or
        two): the adapter starts actions on a rising edge, so a pulse then would be lost,
        and pulses on every later tick would keep it high for good."""
        if self._prev.get(action, 0.0) >= self.threshold:
            return
        self.net.set_gate_output(self.cmd[action], "gen", 1.0)

    # ---------------------------------------------------------------- plans as scripts
    def _start_plan(self, plan: Plan, goal: str | None) -> None:
        """Map the plan onto request/confirm nodes (core.nodenet.scripts) and request it."""
        names = [f"s{i}" for i in range(len(plan.steps))]
        script = Script(
            top="plan",
            contains={"plan": names},
            succ=list(zip(names, names[1:], strict=False)),
            actions={n: [st.action] for n, st in zip(names, plan.steps, strict=True)},
        )
        ns = self.net.create_nodespace(self.net.root, "plan")
        sn = build_net(script, self.net, kind="recon", nodespace=ns, wait=PLAN_WAIT, prefix="plan.")
        request(self.net, sn.source)
        self.plan = RunningPlan(plan, ns, sn.uid("plan"), sn.source, goal=goal)
        self.log.plans += 1
        if plan.kind == "automatism":
            self.log.automatisms += 1

    def _end_plan(self, success: bool | None) -> None:
        rp = self.plan
        if rp is None:
            return
        self.plan = None
        if success:
            self.log.plans_done += 1
        elif success is False:
            self.log.plans_aborted += 1
        self.net.delete_nodespace(rp.nodespace)

    # ---------------------------------------------------------------- state
    def emotional_configuration(self) -> dict[str, float]:
        """The modulators' current values (activation, resolution, selection threshold, securing)."""
        return self.motivation.emotional_configuration()

    def state(self) -> dict[str, Any]:
        """A summary besides the net (save that with persist.save_net; the whole state for a
        saved run is ``core.agents.state.agent_state``)."""
        v = self._readings or (
            self.world.observe(self.agent_id, self.spec.near_slots) if self.world else {}
        )
        return {
            "agent_id": self.agent_id,
            "alive": self.alive,
            "ticks": self.log.ticks,
            "body": {k: v.get(f"body.{k}", 0.0) for k in ("x", "y", "food", "water", "integrity")},
            "motivation": self.motivation.to_dict(),
            "memory": self.memory.stats(),
            "rng": self.rng.bit_generator.state,
        }

    def save(self, path: str | Path) -> None:
        """Save the agent's net (with its memory) to ``path`` (atomic)."""
        save_net(self.net, path)

    def result(self) -> dict[str, Any]:
        """A plain dict of the life so far: ticks, alive, plan and perception counts, memory,
        levels."""
        lg = self.log
        return {
            "steps": lg.ticks,
            "alive": self.alive,
            "plans": lg.plans,
            "plans_done": lg.plans_done,
            "plans_aborted": lg.plans_aborted,
            "plans_switched": lg.plans_switched,
            "automatisms": lg.automatisms,
            "trials": lg.trials,
            "explorations": lg.explorations,
            "consumed": dict(lg.consumed),
            "memory": self.memory.stats(),
            "perception": self.perception_stats(),
            "levels": {u: self.motivation.levels[u] for u in URGES},
        }

    def perception_stats(self) -> dict[str, int]:
        """Recognitions by how (expected, searched, new, merged), hypotheses tested, net
        steps perception took, grounds perceived, and the schemas known."""
        st = self.recogniser.stats
        out = {k: int(st.get(k, 0)) for k in ("expected", "searched", "new", "merged")}
        out.update(
            hypotheses=int(st.get("hypotheses", 0)),
            steps=int(st.get("steps", 0)),
            grounds=int(st.get("grounds", 0)),
            schemas=len(self.recogniser.of_concept),
        )
        return out


__all__ = ["Agent", "place_agent", "port"]
