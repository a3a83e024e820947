"""The agent's perceptual field (paper §4): the objects it sees, recognised once in its net and
tracked while they stay in view, their percept nodes, and the situation they make up.

``Field.perceive`` turns one round's readings into a situation node of protocol memory:
objects new to the field are recognised by hypothesis-based perception
(core.agents.recognition), objects gone from it lose their percept nodes, objects still in it
move their percepts with the agent, and the arrangement is recognised in (or added to) memory.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from core.nodenet import Nodenet
from core.world import WorldSpec

from . import senses
from .memory import ProtocolMemory, Situation
from .recognition import Recogniser
from .state import Tracked


def percept_name(concept: str, s: senses.Seen) -> str:
    """A percept node's name: its concept and where it stands relative to the agent."""
    return f"{concept} at {s.dx:+.1f},{s.dy:+.1f}"


class Field:
    """What the agent perceives now: ``tracked`` (field key -> recognised object and its
    percept node), ``ground_code`` (the terrain last perceived under the agent) and
    ``situation`` (the last perceived arrangement)."""

    def __init__(self, net: Nodenet, recogniser: Recogniser, memory: ProtocolMemory):
        self.net = net
        self.recogniser = recogniser
        self.memory = memory
        self.tracked: dict[tuple[int, float, float], Tracked] = {}
        self.ground_code: int | None = None
        self.situation: Situation | None = None

    def perceive(
        self,
        values: dict[str, float],
        expected: Mapping[str, float],
        spec: WorldSpec,
        tested: int,
    ) -> str:
        """Perceive the field: objects new to it are recognised in the net (``expected``:
        situation uid -> activation, what memory predicts here), the ground if it changed;
        the percepts space shows the field; returns the situation node (recognised in
        protocol memory comparing ``tested`` objects, or new)."""
        fld = senses.field(values, spec.gestalts, spec.near_slots)
        keys = {s.key for s in fld}
        new = [s for s in fld if s.key not in self.tracked]
        code = int(round(values["body.terrain"]))
        ask_ground = code if code != self.ground_code else None
        recs = []
        if new or ask_ground is not None:
            recs, _ = self.recogniser.perceive(new, ask_ground, expected)
            self.ground_code = code
        # the percepts change after the tests, with the memory's changes: the net's
        # structure changes once per perception
        gone = [k for k in self.tracked if k not in keys]
        if gone:
            self.net.delete_nodes(
                [self.tracked[k].percept for k in gone if self.tracked[k].percept]
            )
            for k in gone:
                del self.tracked[k]
        made = [(s, r) for s, r in zip(new, recs, strict=True) if r.concept is not None]
        self._move([s for s in fld if s.key in self.tracked])
        for (s, r), p in zip(made, self._create(made), strict=True):
            self.tracked[s.key] = Tracked(r.concept, r.name, p)  # type: ignore[arg-type]
        objects, offsets = [], {}
        for s in fld:
            t = self.tracked.get(s.key)
            if t is None:
                continue
            objects.append(f"{t.name}@{s.where}")
            offsets.setdefault(t.name, (round(s.dx, 2), round(s.dy, 2)))
        place = (int(math.floor(values["body.x"])), int(math.floor(values["body.y"])))
        sit = Situation(place, code, tuple(objects))
        self.situation = sit
        uid, _known = self.memory.recognise(sit, tested, offsets)
        return uid

    def _create(self, made: list[tuple[senses.Seen, Any]]) -> list[str]:
        """A percept node per recognised object in the percepts space (an instance cat-linked
        to its object concept, st = its offset; placed where it is relative to the agent)."""
        if not made:
            return []
        net = self.net
        ns = self.recogniser.perception.percept_space
        uids = net.create_nodes(
            "concept",
            ns,
            count=len(made),
            names=[percept_name(r.name, s) for s, r in made],
            positions=[(100.0 * s.dx, 100.0 * s.dy) for s, _ in made],
        )
        n = len(made)
        concepts = [r.concept for _, r in made]
        st = [(s.dx, s.dy, 0.0, 0.0) for s, _ in made]
        net.create_links(
            list(uids) + concepts,
            ["cat"] * n + ["exp"] * n,
            concepts + list(uids),
            ["gen"] * (2 * n),
            [1.0] * (2 * n),
            st + st,
        )
        return list(uids)

    def _move(self, kept: list[senses.Seen]) -> None:
        """The agent moved: the percepts of the objects still in the field follow (name,
        place and the st of their cat link give the new offset)."""
        net = self.net
        moved = []
        for s in kept:
            t = self.tracked[s.key]
            name = percept_name(t.name, s)
            if t.percept and net.node(t.percept).name != name:
                net.rename_node(t.percept, name)
                for cat in net.outgoing_links(t.percept, "cat"):
                    net.set_link_st(cat.id, (s.dx, s.dy, 0.0, 0.0))
                moved.append((t.percept, (100.0 * s.dx, 100.0 * s.dy)))
        if moved:
            net.move_nodes([u for u, _ in moved], [p for _, p in moved])

    def clear(self) -> None:
        """Forget the field (a new body): percept nodes deleted, nothing tracked or perceived."""
        gone = [t.percept for t in self.tracked.values() if t.percept]
        if gone:
            self.net.delete_nodes(gone)
        self.tracked = {}
        self.ground_code = None
        self.situation = None


__all__ = ["Field", "percept_name"]
