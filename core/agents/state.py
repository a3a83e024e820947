"""A motivated agent's state besides its net: what it is doing (an action, a plan), what it
has done (the life log) and, for saved runs, all of it as plain data (``agent_state`` /
``restore_agent_state``, the ``state`` of a motivated mind in a world file)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from core.errors import ProjectError
from core.files import json_path

from .memory import Situation
from .motivation import Motivation
from .planner import Plan, Step

if TYPE_CHECKING:
    from .agent import Agent


@dataclass
class Pending:
    action: str
    sit: str
    levels: tuple[float, float, float]
    percept: Situation | None = None  # what was perceived when it started
    ticks: int = 0
    moved: float = 0.0


@dataclass(frozen=True)
class Tracked:
    """An object of the field recognised once and tracked while it stays there: its object
    concept, the concept's name and its percept node."""

    concept: str
    name: str
    percept: str


@dataclass
class RunningPlan:
    plan: Plan
    nodespace: str
    top: str
    source: str
    index: int = 0
    goal: str | None = None  # the urge it serves


@dataclass
class LifeLog:
    ticks: int = 0
    plans: int = 0
    plans_done: int = 0
    plans_aborted: int = 0
    plans_switched: int = 0  # given up for a stronger rival motive
    automatisms: int = 0
    trials: int = 0
    explorations: int = 0
    consumed: dict[str, int] = field(default_factory=dict)


# ------------------------------------------------------------------ saved form
class StateError(ProjectError, ValueError):
    """A saved state that does not fit: ``where`` is the JSON path inside the state."""

    def __init__(self, where: str, problem: str) -> None:
        super().__init__(where, problem)
        self.where, self.problem = where, problem

    def _message(self) -> str:
        return f"at {self.where}: {self.problem}"


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class NetStateModel(_Model):
    """A plain net's controller state: the feedback it was given and its tick count."""

    seen: dict[str, Annotated[int, Field(ge=0)]] = {}
    ticks: Annotated[int, Field(ge=0)] = 0


def parse_state(model: type[BaseModel], state: dict[str, Any]) -> Any:
    """Validate a saved state; StateError names the JSON path of the first problem."""
    try:
        return model.model_validate(state)
    except ValidationError as exc:
        err = exc.errors()[0]
        raise StateError(json_path(err["loc"]), err["msg"]) from None


class PendingModel(_Model):
    action: str
    sit: str
    levels: tuple[float, float, float]
    percept: str | None = None  # Situation.name()
    ticks: Annotated[int, Field(ge=0)] = 0
    moved: Annotated[float, Field(ge=0.0)] = 0.0


class PlanModel(_Model):
    steps: list[tuple[str, str, str | None]]  # (situation uid, action, expected uid)
    kind: str
    expanded: Annotated[int, Field(ge=0)] = 0
    nodespace: str
    top: str
    source: str
    index: Annotated[int, Field(ge=0)] = 0
    goal: str | None = None


class MotivationModel(_Model):
    levels: dict[str, float]
    urges: dict[str, float]
    change: dict[str, float]
    modulators: dict[str, float]
    pleasure: float
    motive: str | None
    strengths: dict[str, float]
    overrides: dict[str, float] = {}


class AgentStateModel(_Model):
    """Everything a motivated agent knows besides its net, as a world file saves it."""

    alive: bool = True
    rng: dict[str, Any]
    motivation: MotivationModel
    log: dict[str, Any]
    pending: PendingModel | None = None
    plan: PlanModel | None = None
    sit: str | None = None
    percept: str | None = None
    depleted: list[tuple[int, int, str, int]] = []  # (place x, place y, action, tick)
    harmed_by: str | None = None
    reversed: bool = False
    heading: str | None = None
    prev: dict[str, float] = {}  # last action DataTarget values (actions start on a rise)
    trace: list[tuple[str, str, str, str]] = []  # recent steps' por links by their ends
    seen: dict[str, int] = {}  # newest result fed back, per action
    # perception: the tracked field (gestalt id, x, y, concept, name, percept node) and the
    # ground code perceived last; a running wheeled move (action, goal x, goal y, ticks,
    # best distance, ticks without progress)
    tracked: list[tuple[int, float, float, str, str, str]] = []
    ground_code: int | None = None
    motor: tuple[str, float, float, int, float, int] | None = None
    recognised: dict[str, int] = {}  # the recogniser's counters


def agent_state(agent: Agent) -> dict[str, Any]:
    """The state of a motivated agent besides its net, as plain JSON-able data."""
    net, mot, p, rp = agent.net, agent.motivation, agent.pending, agent.plan
    trace = []
    for lid in agent.memory.trace:
        li = net.link_info(lid)
        trace.append((li.source, li.gate, li.target, li.slot))
    m = AgentStateModel(
        alive=agent.alive,
        rng=agent.rng.bit_generator.state,
        motivation=MotivationModel(
            levels=mot.levels,
            urges=mot.urges,
            change=mot.change,
            modulators=mot.modulators,
            pleasure=mot.pleasure,
            motive=mot.motive,
            strengths=mot.strengths,
            overrides=mot.overrides,
        ),
        log=asdict(agent.log),
        pending=None
        if p is None
        else PendingModel(
            action=p.action,
            sit=p.sit,
            levels=p.levels,
            percept=None if p.percept is None else p.percept.name(),
            ticks=p.ticks,
            moved=p.moved,
        ),
        plan=None
        if rp is None
        else PlanModel(
            steps=[(s.sit, s.action, s.expect) for s in rp.plan.steps],
            kind=rp.plan.kind,
            expanded=rp.plan.expanded,
            nodespace=rp.nodespace,
            top=rp.top,
            source=rp.source,
            index=rp.index,
            goal=rp.goal,
        ),
        sit=agent.sit,
        percept=None if agent.field.situation is None else agent.field.situation.name(),
        depleted=[(x, y, a, t) for ((x, y), a), t in agent.depleted.items()],
        harmed_by=agent.harmed_by,
        reversed=agent._reversed,  # noqa: SLF001 - the agent's own state, saved by its module
        heading=agent._heading,  # noqa: SLF001
        prev=agent._prev,  # noqa: SLF001
        trace=trace,
        seen=agent.port.feedback_state() if agent.port is not None else {},
        tracked=[
            (k[0], k[1], k[2], t.concept, t.name, t.percept) for k, t in agent.field.tracked.items()
        ],
        ground_code=agent.field.ground_code,
        motor=None
        if agent.motor.action is None
        else (
            agent.motor.action,
            *agent.motor.goal,
            agent.motor.ticks,
            min(agent.motor.best, 1e9),
            agent.motor.stuck,
        ),
        recognised=dict(agent.recogniser.stats),
    )
    return m.model_dump(mode="json")


def restore_agent_state(agent: Agent, state: dict[str, Any]) -> None:
    """Put a saved state (``agent_state``) back into an agent built on the saved net. Raises
    StateError naming the field of a bad or mismatched state; the agent is unchanged then."""
    m = parse_state(AgentStateModel, state)
    net = agent.net
    trace = []
    for k, (src, gate, dst, slot) in enumerate(m.trace):
        lid = net.find_link(src, gate, dst, slot)
        if lid is None:
            raise StateError(f"$.trace[{k}]", f"the net has no link {src}:{gate} -> {dst}:{slot}")
        trace.append(lid)
    uids = [m.sit, *(() if m.pending is None else (m.pending.sit,))]
    if m.plan is not None:
        uids += [m.plan.top, m.plan.source]
        if not net.has_nodespace(m.plan.nodespace):
            raise StateError("$.plan.nodespace", f"the net has no node space {m.plan.nodespace}")
        if m.plan.index >= len(m.plan.steps):
            raise StateError("$.plan.index", "past the plan's last step")
    uids += [t[3] for t in m.tracked] + [t[5] for t in m.tracked if t[5]]
    for uid in uids:
        if uid is not None and not net.has_node(uid):
            raise StateError(
                "$", f"the saved state names node {uid!r}, which the net does not have"
            )
    rng = np.random.default_rng()
    try:
        rng.bit_generator.state = m.rng
    except (TypeError, ValueError, KeyError) as exc:
        raise StateError("$.rng", f"not a generator state ({exc})") from None
    try:
        log = LifeLog(**m.log)
    except TypeError as exc:
        raise StateError("$.log", str(exc)) from None
    mm = m.motivation
    agent.alive = m.alive
    agent.rng = rng
    agent.motivation = Motivation(
        levels=dict(mm.levels),
        urges=dict(mm.urges),
        change=dict(mm.change),
        modulators=dict(mm.modulators),
        pleasure=mm.pleasure,
        motive=mm.motive,
        strengths=dict(mm.strengths),
        overrides=dict(mm.overrides),
    )
    agent.extra = dict(agent.motivation.datasources())
    agent.log = log
    p = m.pending
    agent.pending = (
        None
        if p is None
        else Pending(
            p.action,
            p.sit,
            p.levels,
            None if p.percept is None else Situation.parse(p.percept),
            p.ticks,
            p.moved,
        )
    )
    rp = m.plan
    agent.plan = (
        None
        if rp is None
        else RunningPlan(
            Plan(tuple(Step(*s) for s in rp.steps), rp.kind, rp.expanded),
            rp.nodespace,
            rp.top,
            rp.source,
            rp.index,
            rp.goal,
        )
    )
    agent.sit = m.sit
    agent.field.situation = None if m.percept is None else Situation.parse(m.percept)
    agent.depleted = {((x, y), a): t for x, y, a, t in m.depleted}
    agent.harmed_by = m.harmed_by
    agent._reversed = m.reversed  # noqa: SLF001
    agent._heading = m.heading  # noqa: SLF001
    agent._prev = dict(m.prev)  # noqa: SLF001
    agent.memory.trace = trace
    if agent.port is not None:
        agent.port.set_feedback_state(m.seen)
    agent.field.tracked = {(g, x, y): Tracked(c, n, p) for g, x, y, c, n, p in m.tracked}
    agent.field.ground_code = m.ground_code
    mo = agent.motor
    if m.motor is None:
        mo.action = None
    else:
        mo.action, gx, gy, mo.ticks, mo.best, mo.stuck = m.motor
        mo.goal = (gx, gy)
    agent.recogniser.stats.clear()
    agent.recogniser.stats.update(m.recognised)
