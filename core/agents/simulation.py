"""A world with its agents running: the minds a world file names (core.world.schema.MindModel)
built into controllers, stepped in lock-step (the world once per round), and saved back into
the world file with their nets and state.

``Simulation.load(path)`` is how the CLI (``python -m core world run``), the world view and
distributed runs open a world with living agents (docs/world.md, "Agents and their nets").
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from core.files import atomic_write_text
from core.nodenet import Nodenet, NodenetError
from core.nodenet.persist import MonitorModel, loads_net, net_to_model
from core.world import Controller, Lockstep, World, WorldAdapter, WorldError, WorldFileError
from core.world.persistence import dumps, load_world_model, parse_world_text, world_from_model
from core.world.schema import MindModel

from .agent import Agent
from .state import NetStateModel, StateError, agent_state, parse_state, restore_agent_state


class SensedOnly:
    """A net as its adapter sees it, passing on only the DataSources the net reads.

    ``WorldAdapter.sense()`` hands every DataSource (over a hundred on the island) to
    ``set_datasources``, which checks each; forwarding only the names the net's sensors use
    makes a tick of 100 agents about three times cheaper and changes no value the net sees
    (an agent's net in another process gets the same filtered readings).
    """

    def __init__(self, net: Nodenet) -> None:
        self.net = net
        self._names: list[str] = []
        self._version: Any = None

    def _used(self) -> list[str]:
        v = getattr(self.net, "version", None)
        if v != self._version or v is None:
            self._names, self._version = list(self.net.datasource_names()), v
        return self._names

    def datasource_names(self) -> list[str]:
        return self._used()

    def datatarget_names(self) -> list[str]:
        return self.net.datatarget_names()

    def set_datasources(self, values: dict[str, float]) -> None:
        self.net.set_datasources({k: values[k] for k in self._used() if k in values})

    def datatargets(self) -> dict[str, float]:
        return self.net.datatargets()

    def step(self) -> None:
        self.net.step()


@dataclass
class Member:
    """One agent of a simulation: its controller, its net and how the world file names it."""

    mind: MindModel
    controller: Controller
    net: Nodenet
    monitors: list[MonitorModel]

    @property
    def motivated(self) -> Agent | None:
        return self.controller if isinstance(self.controller, Agent) else None


Prepare = Callable[[Nodenet], None] | None  # e.g. NativeModules.install: node types to know


def net_of_mind(
    mind: MindModel, where: str = "$", path: str = "<world>", prepare: Prepare = None
) -> Nodenet:
    """Build the net a mind carries (its content, loaded through the project's net loader);
    WorldFileError names the world file, the JSON path and the net's source."""
    net, _ = _load_net(mind, where, path, prepare)
    return net


def _load_net(
    mind: MindModel, where: str, path: str, prepare: Prepare = None
) -> tuple[Nodenet, list[MonitorModel]]:
    if isinstance(mind.net, str):
        raise WorldFileError(
            path, f"{where}.net", f"net {mind.net!r} is named by path; load the world file itself"
        )
    origin = f"net from {mind.source}" if mind.source else "net"
    try:
        return loads_net(json.dumps(mind.net), origin, prepare)
    except NodenetError as exc:
        inner = getattr(exc, "where", "$")
        problem = getattr(exc, "problem", str(exc))
        sub = inner[1:] if inner.startswith("$") else f" ({inner})"
        raise WorldFileError(path, f"{where}.net{sub}", f"{problem} ({origin})") from None


def build_member(
    world: World,
    aid: int,
    mind: MindModel,
    where: str,
    path: str,
    prepare: Prepare = None,
    net: Nodenet | None = None,
) -> Member:
    """The controller of body ``aid`` for ``mind`` (its saved state put back); ``net``, when
    given, is the live net whose content the mind carries (it is not built again)."""
    monitors: list[MonitorModel] = []
    if net is None:
        net, monitors = _load_net(mind, where, path, prepare)
    try:
        if mind.kind == "motivated":
            agent = Agent(
                net,
                world,
                aid,
                seed=mind.seed,
                near_slots=mind.near_slots,
                threshold=mind.threshold,
            )
            if mind.state is not None:
                restore_agent_state(agent, mind.state)
            return Member(mind, agent, net, monitors)
        adapter = WorldAdapter(
            world,
            aid,
            SensedOnly(net),
            threshold=mind.threshold,
            near_slots=mind.near_slots,
            net_steps=mind.net_steps,
        )
        state = parse_state(NetStateModel, mind.state or {})
        adapter.set_feedback_state(state.seen)
        adapter.ticks = state.ticks
        return Member(mind, adapter, net, monitors)
    except StateError as exc:
        sub = exc.where[1:] if exc.where.startswith("$") else ""
        raise WorldFileError(path, f"{where}.state{sub}", exc.problem) from None


class Simulation:
    """A world and the controllers of its agents, run in lock-step.

    Per round (``tick``) every agent senses, thinks and acts, then the world steps once, so
    every agent's tick count equals the world's. ``save`` writes the world with every agent's
    net (content and activation state) and controller state, so loading it continues the run.
    """

    def __init__(self, world: World, path: str = "<world>", prepare: Prepare = None) -> None:
        self.world = world
        self.path = path
        self.prepare = prepare
        self.members: dict[int, Member] = {}
        ids = [int(i) for i in world.agents.ids]
        for k, aid in enumerate(ids):
            mind = world.minds.get(aid)
            if mind is not None:
                where = f"$.agents[{k}].mind"
                self.members[aid] = build_member(world, aid, mind, where, path, prepare)

    # ------------------------------------------------------------------ opening
    @classmethod
    def load(cls, path: str | os.PathLike[str], prepare: Prepare = None) -> Simulation:
        """Open a world file with its agents' nets (paths resolved against the file's folder;
        ``prepare`` runs on each empty net, e.g. to install native-module node types). Every
        problem raises WorldFileError naming the file and the JSON path."""
        name = str(path)
        return cls(world_from_model(load_world_model(path), name), name, prepare)

    @classmethod
    def loads(cls, text: str, path: str = "<text>", prepare: Prepare = None) -> Simulation:
        """From world-file text whose nets are carried by content (as ``dumps`` writes them)."""
        m = parse_world_text(text, path)
        for i, a in enumerate(m.agents):
            if a.mind is not None and isinstance(a.mind.net, str):
                raise WorldFileError(
                    path, f"$.agents[{i}].mind.net", "a net named by path needs the world's file"
                )
        return cls(world_from_model(m, path), path, prepare)

    # ------------------------------------------------------------------ running
    def controllers(self) -> list[Controller]:
        """The controllers in agent-id order (the order every runner uses)."""
        return [self.members[a].controller for a in sorted(self.members)]

    def tick(self, n: int = 1) -> None:
        """``n`` lock-step rounds: everybody senses, thinks, acts; the world steps once."""
        Lockstep(self.world, self.controllers()).tick(n)

    def reset(self, seed: int | None = None) -> None:
        """Back to the start of the run (``World.reset``), every agent rebuilt from the mind it
        had then. With ``seed`` the run is seeded anew: the world's generator from ``seed``, and
        each agent's own (its net's and a motivated agent's) from ``(seed, agent id)``."""
        self.world.reset(seed)
        fresh = Simulation(self.world, self.path, self.prepare)
        self.members = fresh.members
        if seed is None:
            return
        for aid, m in self.members.items():
            net_seq, own_seq = np.random.SeedSequence([int(seed), aid]).spawn(2)
            m.net.rng = np.random.default_rng(net_seq)
            if isinstance(m.controller, Agent):
                m.controller.rng = np.random.default_rng(own_seq)

    def __iter__(self) -> Iterator[tuple[int, Member]]:
        return iter(sorted(self.members.items()))

    # ------------------------------------------------------------------ members
    def add(self, aid: int, mind: MindModel, net: Nodenet | None = None) -> Member:
        """Give body ``aid`` the controller of ``mind`` (replacing any it had); ``net``: the
        live net ``mind`` was made from (``mind(kind, net)``), used as it is."""
        with self.world.lock:
            k = self.world._row(aid)  # noqa: SLF001 - raises WorldError for unknown agents
            where = f"$.agents[{k}].mind"
            member = build_member(self.world, aid, mind, where, self.path, self.prepare, net)
            self.members[aid] = member
            self.world.minds[aid] = mind
            return member

    def discard(self, aid: int) -> None:
        """Body ``aid`` has no controller any more (it stays in the world, idle)."""
        self.members.pop(aid, None)
        self.world.minds.pop(aid, None)

    def remove_agent(self, aid: int) -> None:
        """Remove body ``aid`` from the world with its controller."""
        self.world.remove_agent(aid)
        self.members.pop(aid, None)

    # ------------------------------------------------------------------ saving
    def sync(self) -> None:
        """Write every controller's net and state into the world's minds (what ``dumps``
        saves): nets by content, with their activation state."""
        for aid, m in self.members.items():
            if aid not in self.world.agents.row_of:
                continue
            content = net_to_model(m.net, m.monitors, include_state=True).model_dump(mode="json")
            c = m.controller
            if isinstance(c, Agent):
                state = agent_state(c)
            elif isinstance(c, WorldAdapter):
                state = {"seen": c.feedback_state(), "ticks": c.ticks}
            else:  # pragma: no cover - members are built by build_member
                raise WorldError(f"agent {aid}: cannot save a {type(c).__name__}")
            m.mind = m.mind.model_copy(update={"net": content, "state": state})
            self.world.minds[aid] = m.mind

    def dumps(self) -> str:
        """The world file text, agents' nets and state included."""
        with self.world.lock:
            self.sync()
            return dumps(self.world)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save atomically (one file: the nets travel inside it)."""
        atomic_write_text(path, self.dumps())
        self.path = str(path)


def mind(
    kind: str,
    net: Nodenet | str | Path,
    *,
    name: str = "",
    seed: int = 0,
    net_steps: int = 1,
    threshold: float = 0.5,
    near_slots: int = 3,
) -> MindModel:
    """A mind for ``Simulation.add``: a net (a Nodenet, carried by content with its state) and
    how it drives the body (kind ``net`` or ``motivated``)."""
    if isinstance(net, Nodenet):
        content: str | dict[str, Any] = net_to_model(net, (), include_state=True).model_dump(
            mode="json"
        )
        source = None
    else:
        content, source = json.loads(Path(net).read_text(encoding="utf-8")), str(net)
    return MindModel(
        kind=kind,  # type: ignore[arg-type]
        net=content,
        source=source,
        name=name,
        seed=seed,
        net_steps=net_steps,
        threshold=threshold,
        near_slots=near_slots,
    )


__all__ = ["Member", "SensedOnly", "Simulation", "build_member", "mind", "net_of_mind"]
