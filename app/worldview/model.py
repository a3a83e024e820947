"""The world being shown and edited: a core World plus the nets of its agents (no viser).

The agents run in a core.agents ``Simulation`` (the minds the world file names, one world
step per round for all of them) and are saved inside the world file with their nets. Only the
world view's controller thread calls into a WorldSession. Every edit goes through core.world's
public, validated methods (move_object, set_object_amount, set_object_kind, move_agent,
paint_brush, ...); see docs/world.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from core.agents import MODULATORS, URGES, Agent
from core.agents.simulation import Member, Simulation, mind
from core.nodenet import Nodenet
from core.world import World, WorldAdapter, WorldError

from .nets import NONE, NetCatalogue

EXTRA_BARS = (*URGES[3:], *MODULATORS)  # scene bars of motivated agents after the demands
# Older saves kept a sidecar naming each agent's net; world files now carry the nets, and a
# sidecar is read only for a world file without any.
NETS_SUFFIX = ".nets.json"


@dataclass
class AgentNet:
    """An agent's net and its adapter (None for an agent without a net); ``agent`` is the
    core.agents Agent (motivation, memory, plans) for motivated agents, else None."""

    name: str
    net: Nodenet | None
    adapter: WorldAdapter | None
    agent: Agent | None = None


class WorldSession:
    """A world, its agents' nets, lock-step ticking and the editing operations of the view."""

    def __init__(
        self, world: World, catalogue: NetCatalogue | None = None, sim: Simulation | None = None
    ) -> None:
        self.world = world
        self.catalogue = catalogue or NetCatalogue()
        self.sim = sim if sim is not None else Simulation(world)
        self.nets: dict[int, AgentNet] = {aid: _agent_net(m) for aid, m in self.sim.members.items()}
        self.path: Path | None = None
        self.terrain_version = 0  # bumped on every terrain change: the view resends the image
        self.objects_version = 0  # bumped on edits (amounts change by themselves every tick)

    # ---------------------------------------------------------------- running
    def tick(self, n: int = 1) -> None:
        """Lock-step rounds (core.agents.Simulation): every agent senses, thinks and acts,
        then the world steps once, so every agent's tick count equals the world's."""
        self.sim.tick(n)

    def motivation(self, aid: int) -> dict[str, Any] | None:
        """A motivated agent's urges, modulators, motive and plan (None for other agents)."""
        a = self.nets.get(aid)
        if a is None or a.agent is None:
            return None
        ag, m = a.agent, a.agent.motivation
        plan = getattr(ag, "plan", None)
        return {
            "urges": {u: float(m.urges[u]) for u in URGES},
            "modulators": {k: float(m.modulators[k]) for k in MODULATORS},
            "motive": m.motive,
            "pleasure": float(m.pleasure),
            "plan": None
            if plan is None
            else f"{getattr(plan.plan, 'kind', 'plan')} for {plan.goal or '-'}",
            "plan_space": None if plan is None else plan.nodespace,
            "log": ag.log,
        }

    def motivation_bars(self, ids: np.ndarray) -> np.ndarray | None:
        """(N, 7) extra scene bars per agent in ``ids`` order: urges competence, certainty,
        affiliation and the four modulators; NaN rows for agents without motivation."""
        if not any(a.agent is not None for a in self.nets.values()):
            return None
        out = np.full((len(ids), len(EXTRA_BARS)), np.nan)
        for k, aid in enumerate(ids):
            a = self.nets.get(int(aid))
            if a is not None and a.agent is not None:
                m = a.agent.motivation
                out[k] = [m.urges[u] for u in URGES[3:]] + [m.modulators[x] for x in MODULATORS]
        return out

    def net_steps(self, aid: int) -> int:
        a = self.nets.get(aid)
        return 0 if a is None or a.net is None else int(a.net.step_count)

    # ---------------------------------------------------------------- terrain
    def paint(self, x: float, y: float, terrain: str, brush: int = 1) -> int:
        """Paint the cells within ``brush`` cells (a square of side 2·brush−1) around (x, y)
        with ``World.paint_brush``; returns the number of cells changed."""
        changed = self.world.paint_brush(x, y, terrain, int(brush))
        if changed:
            self.terrain_version += 1
        return changed

    # ---------------------------------------------------------------- objects
    def add_object(self, kind: str, x: float, y: float) -> int:
        oid = self.world.add_object(kind, x, y)
        self.objects_version += 1
        return oid

    def remove_object(self, oid: int) -> None:
        self.world.remove_object(oid)
        self.objects_version += 1

    def move_object(self, oid: int, x: float, y: float) -> None:
        """Move an object (with its parts) so its centre is at absolute (x, y)."""
        self.world.move_object(oid, x, y)
        self.objects_version += 1

    def set_object(self, oid: int, x: float, y: float, amount: float) -> None:
        """Set an object's absolute position and uses left; a refused value changes neither."""
        w = self.world
        with w.lock:
            info = self.object_info(oid)
            w.set_object_amount(oid, amount)
            try:
                if (x, y) != (info["x"], info["y"]):
                    w.move_object(oid, x, y)
            except WorldError:
                w.set_object_amount(oid, info["amount"])
                raise
        self.objects_version += 1

    def set_kind(self, oid: int, kind: str) -> None:
        """Turn an object into another kind in place (same id and position, the new kind's
        parts and full amount); a refused kind or position changes nothing."""
        self.world.set_object_kind(oid, kind)
        self.objects_version += 1

    def object_info(self, oid: int) -> dict[str, Any]:
        w = self.world
        with w.lock:
            ob = w.objects
            r = w.object_row(oid)
            k = ob.kinds[int(ob.kind[r])]
            p = int(ob.parent[r])
            return {
                "id": oid,
                "kind": k.name,
                "gestalt": k.gestalt,
                "x": float(ob.pos[r, 0]),
                "y": float(ob.pos[r, 1]),
                "amount": float(ob.amount[r]),
                "capacity": float(k.capacity),
                "radius": float(k.radius),
                "parent": None if p < 0 else int(ob.ids[p]),
            }

    # ---------------------------------------------------------------- agents
    def add_agent(self, x: float, y: float, net_name: str = NONE, locomotion: str = "grid") -> int:
        net = self.catalogue.make(net_name)  # before placing: an unknown net changes nothing
        aid = self.world.add_agent(x, y, locomotion=locomotion)
        self._bind(aid, net_name, net)
        return aid

    def _bind(self, aid: int, net_name: str, net: Nodenet | None) -> None:
        if net is None:
            self.sim.discard(aid)
            self.nets[aid] = AgentNet(net_name, None, None)
            return
        kind = "motivated" if self.catalogue.motivated(net_name) else "net"
        self.nets[aid] = AgentNet(net_name, net, None)  # named at once; the controller follows
        member = self.sim.add(aid, mind(kind, net, name=net_name, seed=aid), net)
        self.nets[aid] = _agent_net(member)

    def move_agent(self, aid: int, x: float, y: float) -> None:
        """Move a living agent to (x, y) with ``World.move_agent`` (grid agents snap to the
        cell centre); its running action is dropped, its net and memory are untouched."""
        self.world.move_agent(aid, x, y)
        a = self.nets.get(aid)
        if a is not None and a.agent is not None:
            # The dropped action will never report back; recognise the new place afresh.
            a.agent.pending, a.agent.sit = None, None

    def set_net(self, aid: int, net_name: str) -> None:
        """Give an agent a fresh net of the catalogue."""
        self.world.body(aid)  # unknown agents raise WorldError
        self._bind(aid, net_name, self.catalogue.make(net_name))

    def remove_agent(self, aid: int) -> None:
        self.sim.remove_agent(aid)
        self.nets.pop(aid, None)

    def agent_ids(self) -> list[int]:
        return [int(i) for i in self.world.agents.ids]

    # ---------------------------------------------------------------- files
    def save(self, path: Path) -> Path:
        """The world file with every agent's net (content and state) and controller state,
        written atomically: loading it continues the run."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        self.sim.save(path)
        self.path = path
        return path

    @classmethod
    def load(cls, path: Path, catalogue: NetCatalogue | None = None) -> WorldSession:
        """Load a world file with its agents' nets (refused with WorldFileError, naming the
        file and JSON path). A world file without nets may have an older sidecar naming a
        catalogue net per agent: those agents get fresh copies of the named nets, and a name
        the catalogue no longer has leaves the agent without a net."""
        sim = Simulation.load(path)
        s = cls(sim.world, catalogue, sim)
        s.path = Path(path)
        if s.nets:
            return s
        names: dict[str, str] = {}
        try:
            data = json.loads(sidecar(path).read_text())
            if isinstance(data, dict) and isinstance(data.get("agents"), dict):
                names = {str(k): str(v) for k, v in data["agents"].items()}
        except (OSError, ValueError):
            pass
        for aid in s.agent_ids():
            name = names.get(str(aid), NONE)
            try:
                s._bind(aid, name, s.catalogue.make(name))
            except Exception:  # noqa: BLE001 - a stale or broken net must not block the world
                s._bind(aid, NONE, None)
        return s


def _agent_net(m: Member) -> AgentNet:
    agent = m.motivated
    adapter = agent.port if agent is not None else m.controller
    assert adapter is None or isinstance(adapter, WorldAdapter)
    return AgentNet(m.mind.name or m.mind.source or m.mind.kind, m.net, adapter, agent)


def sidecar(path: Path) -> Path:
    """Where an older save kept the agents' net names (read by ``WorldSession.load``)."""
    p = Path(path)
    return p.with_name(p.stem + NETS_SUFFIX)
