"""What a distributed run is made of: its agents (``AgentSpec``, everything by content), its
checkpoints (``Checkpoint``: a world file) and its failures (``ActorFailure``)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from core.errors import ProjectError
from core.nodenet.net import Nodenet
from core.nodenet.persist import dumps as dumps_net
from core.nodenet.persist import loads_net, net_to_model
from core.world import ACTIONS as WORLD_ACTIONS
from core.world import World, WorldSpec
from core.world.persistence import dumps as dumps_world
from core.world.schema import MindModel

from .hosts import Binding
from .ship import NativeBundle, registry_of


class RunFailed(ProjectError, RuntimeError):
    """A distributed run cannot go on (an actor failed more often than its restarts allow);
    the message is one line."""


@dataclass(frozen=True)
class AgentSpec:
    """One agent of a distributed run: its body's id in the world, its net as file text and
    what drives the body: ``kind`` "net" (the net's I/O names bind it to the body) or
    "motivated" (a core.agents Agent: it needs the world's ``world_spec``, its ``seed`` and
    perhaps a saved ``state``). ``net_steps`` overrides the run's net steps per round;
    ``natives`` carries the native modules the net's node types come from."""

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
    natives: NativeBundle | None = field(default=None, compare=False)

    @classmethod
    def from_net(
        cls,
        agent_id: int,
        net: Nodenet,
        threshold: float = 0.5,
        near_slots: int = 3,
        natives: NativeBundle | None = None,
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
            natives=natives,
        )

    @classmethod
    def from_mind(
        cls, world: World, agent_id: int, mind: MindModel, natives: NativeBundle | None = None
    ) -> AgentSpec:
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
                natives=natives,
            )
        net = loads_net(text, registry=registry_of(natives))[0]
        return cls(
            agent_id,
            text,
            tuple(net.datasource_names()),
            tuple(net.datatarget_names()),
            mind.threshold,
            mind.near_slots,
            seed=mind.seed,
            state=mind.state,
            net_steps=mind.net_steps,
            natives=natives,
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
            "natives": self.natives,
        }

    def binding(self) -> Binding:
        """The world-side binding of this agent: its DataSources, DataTargets and feedback state."""
        seen = dict((self.state or {}).get("seen") or {})
        return Binding(
            self.agent_id, self.datasources, self.datatargets, self.threshold, self.near_slots, seen
        )

    def mind(self, net_steps: int) -> dict[str, Any]:
        """This agent as a world file's mind (JSON data)."""
        return {
            "kind": self.kind,
            "net": json.loads(self.net_text),
            "seed": self.seed,
            "net_steps": self.net_steps or net_steps,
            "threshold": self.threshold,
            "near_slots": self.near_slots,
            "state": self.state,
        }

    def resumed(self, mind: Mapping[str, Any]) -> AgentSpec:
        """This agent as a checkpoint's ``mind`` left it (net content with its state)."""
        return dataclasses.replace(
            self, net_text=json.dumps(mind["net"]), state=dict(mind.get("state") or {})
        )


@dataclass
class Checkpoint:
    """A lock-step run at the end of tick ``tick``: the world's file content (``world``, JSON
    data) and each agent's mind (``minds``: net content with its activation state and the
    controller state). ``text()`` is a world file that both ``core.agents.Simulation.loads``
    and ``DistributedLockstep`` continue from."""

    tick: int
    world: dict[str, Any]
    minds: dict[int, dict[str, Any]]

    @classmethod
    def start(cls, world_text: str, specs: list[AgentSpec], net_steps: int) -> Checkpoint:
        """The checkpoint at the start of a run: the world's text and every spec's mind."""
        world = json.loads(world_text)
        return cls(int(world.get("tick", 0)), world, {s.agent_id: s.mind(net_steps) for s in specs})

    def text(self) -> str:
        """The world file: the world with every agent's mind put into its body's entry."""
        world = dict(self.world)
        agents = []
        for entry in world.get("agents", []):
            mind = self.minds.get(int(entry["id"]))
            if mind is not None:
                old = entry.get("mind") or {}
                merged = {**old, **mind, "source": old.get("source"), "name": old.get("name", "")}
                entry = {**entry, "mind": MindModel.model_validate(merged).model_dump(mode="json")}
            agents.append(entry)
        world["agents"] = agents
        return json.dumps(world, indent=1) + "\n"


@dataclass
class ActorFailure:
    """An actor of a run that failed: which (``actor``: "world", "growth", "group N" or
    "agent N" for a mind that raised), the agent it cost (None for the world and growth),
    the world tick, why; when it was restarted (``restarted_at``, a world tick) and from
    which checkpoint the run resumed (``resumed_from``). ``AgentFailure`` is its old name."""

    agent_id: int | None
    tick: int
    error: str
    restarted_at: int | None = None
    actor: str = "agent"
    resumed_from: int | None = None

    def line(self) -> str:
        """One line for a run's report."""
        who = self.actor if self.agent_id is None else f"{self.actor} (agent {self.agent_id})"
        if self.restarted_at is None:
            then = "not restarted"
        elif self.resumed_from is None:
            then = f"restarted at tick {self.restarted_at}"
        else:
            then = f"restarted; resumed from the checkpoint of tick {self.resumed_from}"
        return f"tick {self.tick}: {who} failed ({self.error}); {then}"


AgentFailure = ActorFailure


def world_text(world: World) -> str:
    """The text a world travels in (a world file)."""
    return dumps_world(world)


def agent_specs(text: str, natives: NativeBundle | None = None) -> list[AgentSpec]:
    """The agents a world's text names (its minds), in agent-id order: how a world file's
    population travels to Ray, nets by content (and their native modules as ``natives``)."""
    from .hosts import world_from_text

    world = world_from_text(text)
    return [
        AgentSpec.from_mind(world, aid, world.minds[aid], natives) for aid in sorted(world.minds)
    ]
