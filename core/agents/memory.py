"""Protocol memory as node structure (paper §4.3) and learned situation/action/demand links (§2).

Node spaces (core.agents.layout): ``protocol`` holds situation concepts
``sit|<place>|<ground>|<object>@<where>,...`` and schema concepts ``do|<situation uid>|<action>``
(a situation with the action performed in it); ``affordances`` holds ``aff|<thing>|<action>``
(doing the action where the thing is within reach).

A situation is a spatial arrangement of recognised objects (core.agents.recognition): it
sub-links (with sur reciprocals) the ground concept it was on, the link's ``st`` = (x, y, 0, 0)
the place, and each object concept it contained, ``st`` = (dx, dy, 0, 0) the object's offset
from the agent (eq. 7). ``sit --por--> do --por--> sit'`` (with ret reciprocals) is one
experienced step, the second link's ``st`` = (dx, dy, 0, ticks) of the step; ``do --sub-->
act.<a>``; ``need.<u> --gen--> do`` is a learned effect (weight > 0 satisfied the need, < 0
harmed it); ``need.<u> --gen--> aff`` is a learned affordance weight (Rescorla-Wagner). The
Python index here is a cache rebuilt from node names and links, so a saved and reloaded net
has the same memory.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from core.nodenet import Nodenet, builders

from .layout import ACTIONS, ensure_layout
from .motivation import URGES

MOVES: tuple[str, ...] = ACTIONS[:4]
REVERSE = {
    "move_north": "move_south",
    "move_south": "move_north",
    "move_east": "move_west",
    "move_west": "move_east",
}

W_NEW = 0.2  # strength of a freshly experienced step
W_REPEAT = 0.05  # added when a step is experienced again
W_MAX = 0.95  # below 1 so that activation spreading around a loop dies out
KEEP = 0.5  # links at or above this strength do not decay (paper §4.3)
DECAY = 1e-4  # per tick, linear (MicroPsi 1's SLOW decay), for links below KEEP
TRACE = 40  # how many preceding steps an urge change reinforces
TRACE_DISCOUNT = 0.97  # per step back: a chain of ~20 steps before a 0.15 meal persists
EFFECT_GAIN = 4.0  # an urge change of 0.25 gives a need link of 1
EFFECT_RATE = 0.5  # need links move this far towards the observed effect
AFF_RATE = 1.0  # the summed prediction moves all the way to an observed effect ...
AFF_EXTINCTION = 0.25  # ... but only this far when nothing came of it (used up, regrowing)
GROUND_SALIENCE = 0.2  # the ground is background: an object in reach takes most of the credit
CONSUMPTIVE: tuple[str, ...] = ("eat", "drink")  # actions on what is within reach


@dataclass(frozen=True)
class Situation:
    """A perceived situation: place cell, ground code and the recognised objects nearest
    first, each ``<object concept name>@<where>`` (core.agents.senses.where)."""

    place: tuple[int, int]
    ground: int
    objects: tuple[str, ...]

    def name(self) -> str:
        """The situation's concept name: ``sit|x,y|ground|objects``."""
        return f"sit|{self.place[0]},{self.place[1]}|{self.ground}|{','.join(self.objects)}"

    def here(self) -> tuple[str, ...]:
        """What is within reach: the ground and the objects ``@here`` (what eat and drink can
        act on), as concept names; affordances are learned on these."""
        inside = (o.rsplit("@", 1)[0] for o in self.objects if o.endswith("@here"))
        return (f"ground.{self.ground}", *dict.fromkeys(inside))

    @staticmethod
    def parse(name: str) -> Situation:
        """The situation a concept name stands for (the inverse of ``name``)."""
        _, place, ground, objs = name.split("|")
        x, y = place.split(",")
        return Situation((int(x), int(y)), int(ground), tuple(f for f in objs.split(",") if f))


class ProtocolMemory:
    """Situations, experienced steps and learned effects stored in ``net``.

    ``ids``: the agent's node spaces and fixed nodes (core.agents.layout.ensure_layout, made
    if not given); ``things``: object and ground concept names -> uids (the recogniser's),
    which situations and affordances sub-link."""

    def __init__(
        self,
        net: Nodenet,
        ids: dict[str, str] | None = None,
        things: dict[str, str] | None = None,
    ) -> None:
        self.net = net
        self.ids = ensure_layout(net) if ids is None else ids
        self.proto = self.ids["protocol"]
        if things is None:
            things = {net.node(u).name: u for u in net.nodes(self.ids["objects"])}
        self.things = things
        self.sit_of: dict[Situation, str] = {}
        self.by_place: dict[tuple[tuple[int, int], int], list[Situation]] = {}
        self.situation: dict[str, Situation] = {}  # in the order they were made
        self.here_of: dict[str, tuple[str, ...]] = {}  # uid -> Situation.here()
        self.do_of: dict[tuple[str, str], str] = {}  # (sit uid, action) -> do uid
        self.action_of: dict[str, str] = {}  # do uid -> action
        self.sit_of_do: dict[str, str] = {}
        self.succ: dict[str, dict[str, int]] = {}  # do uid -> {next sit uid: por link id}
        self.ret_of: dict[int, int] = {}  # por link id -> its ret reciprocal
        self.effects: dict[str, dict[str, int]] = {}  # do uid -> {urge: need link id}
        self.trace: list[int] = []  # por link ids of the recent steps, newest last
        # affordances: (thing, action) -> node uid; their learned effects, mirrored in Python
        self.aff: dict[tuple[str, str], str] = {}
        self.aff_links: dict[str, dict[str, int]] = {}  # aff uid -> {urge: need link id}
        self.aff_w: dict[tuple[str, str], dict[str, float]] = {}  # (thing, action) -> effects
        self.aff_version = 0  # bumped whenever an affordance is learned (for callers' caches)
        self._rebuild()

    # ------------------------------------------------------------- the cache
    def _rebuild(self) -> None:
        net = self.net
        for uid in net.nodes(self.ids["affordances"]):
            name = net.node(uid).name
            if name.startswith("aff|") and name.count("|") == 2:
                _, f, a = name.split("|")
                self.aff[(f, a)] = uid
                self.aff_links[uid] = {}
                self.aff_w[(f, a)] = {}
        aff_key = {uid: k for k, uid in self.aff.items()}
        for uid in net.nodes(self.proto):
            name = net.node(uid).name
            if name.startswith("sit|") and name.count("|") == 3:
                self._index_sit(Situation.parse(name), uid)
        for uid in net.nodes(self.proto):
            name = net.node(uid).name
            if name.startswith("do|") and name.count("|") == 2:
                _, s, a = name.split("|")
                self.do_of[(s, a)] = uid
                self.action_of[uid] = a
                self.sit_of_do[uid] = s
                self.succ[uid] = {}
        for uid, _a in list(self.action_of.items()):
            for li in net.outgoing_links(uid, "por"):
                back = net.find_link(li.target, "ret", uid, "gen")
                self.succ[uid][li.target] = li.id
                if back is not None:
                    self.ret_of[li.id] = back
        for u in URGES:
            for li in net.outgoing_links(self.ids[f"need.{u}"], "gen"):
                if li.target in self.action_of:
                    self.effects.setdefault(li.target, {})[u] = li.id
                elif li.target in aff_key:
                    self.aff_links[li.target][u] = li.id
                    self.aff_w[aff_key[li.target]][u] = float(li.weight)

    def _index_sit(self, s: Situation, uid: str) -> None:
        self.sit_of[s] = uid
        self.situation[uid] = s
        self.here_of[uid] = s.here()
        self.by_place.setdefault((s.place, s.ground), []).append(s)

    # ----------------------------------------------------------- recognition
    def recognise(
        self,
        s: Situation,
        tested: int,
        offsets: dict[str, tuple[float, float]] | None = None,
    ) -> tuple[str, bool]:
        """The situation node matching ``s`` on place, ground and its first ``tested``
        objects (the resolution level sets how many); a new node if none (``offsets``: where
        each object concept was, relative to the agent, for the links' st). Returns
        (uid, known)."""
        if tested < 0:
            raise ValueError(f"the number of tested objects must be >= 0, got {tested}")
        if s in self.sit_of:
            return self.sit_of[s], True
        key = s.objects[:tested]
        best, score = None, -1
        for cand in self.by_place.get((s.place, s.ground), []):
            if cand.objects[:tested] == key:
                sc = len(set(cand.objects) & set(s.objects))
                if sc > score:
                    best, score = cand, sc
        if best is not None:
            return self.sit_of[best], True
        return self._new_situation(s, offsets or {}), False

    def _new_situation(self, s: Situation, offsets: dict[str, tuple[float, float]]) -> str:
        """A situation concept sub-linking its ground (st = the place) and each object
        concept once (st = its offset; a second instance of a concept is in the name only:
        links are unique per pair of nodes)."""
        net = self.net
        uid = net.create_node(
            "concept", self.proto, name=s.name(), position=(20.0 * s.place[0], 20.0 * s.place[1])
        )
        self._index_sit(s, uid)
        parts: dict[str, tuple[float, float, float, float]] = {}
        ground = self.things.get(f"ground.{s.ground}")
        if ground is not None:
            parts[ground] = (float(s.place[0]), float(s.place[1]), 0.0, 0.0)
        for o in s.objects:
            name = o.rsplit("@", 1)[0]
            c = self.things.get(name)
            if c is not None and c not in parts:
                dx, dy = offsets.get(name, (0.0, 0.0))
                parts[c] = (float(dx), float(dy), 0.0, 0.0)
        if parts:
            n = len(parts)
            targets = list(parts)
            sts = list(parts.values())
            net.create_links(
                [uid] * n + targets,
                ["sub"] * n + ["sur"] * n,
                targets + [uid] * n,
                ["gen"] * (2 * n),
                [1.0] * (2 * n),
                sts + sts,
            )
        return uid

    def schema(self, sit: str, action: str) -> str:
        """The ``do`` node of performing ``action`` in situation ``sit`` (created on demand)."""
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r}; known: {', '.join(ACTIONS)}")
        if sit not in self.situation:
            raise ValueError(f"{sit!r} is not a situation node")
        key = (sit, action)
        if key not in self.do_of:
            net = self.net
            x, y = net.node(sit).position
            uid = net.create_node(
                "concept", self.proto, name=f"do|{sit}|{action}", position=(x + 5, y + 5)
            )
            self._pair(sit, uid)  # structural: part of the schema, never decays
            net.create_link(uid, "sub", self.ids[f"act.{action}"], "gen")
            self.do_of[key] = uid
            self.action_of[uid] = action
            self.sit_of_do[uid] = sit
            self.succ[uid] = {}
        return self.do_of[key]

    def _pair(
        self,
        a: str,
        b: str,
        weight: float = W_MAX,
        st: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    ) -> tuple[int, int]:
        ids = self.net.create_links(
            [a, b],
            ["por", "ret"],
            [b, a],
            ["gen", "gen"],
            [weight, weight],
            [tuple(st)] * 2,
        )
        return ids[0], ids[1]

    # ------------------------------------------------------------- experience
    def record(
        self,
        sit: str,
        action: str,
        result: str,
        st: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    ) -> str:
        """One experienced step: ``action`` in ``sit`` led to ``result``. Strengthens (or
        creates) the por link do -> result and appends it to the trace; a new link's ``st``
        is the step's (dx, dy, 0, ticks). Returns the do uid."""
        do = self.schema(sit, action)
        if result not in self.situation:
            raise ValueError(f"{result!r} is not a situation node")
        links = self.succ[do]
        if result in links:
            lid = links[result]
            w = min(W_MAX, max(W_NEW, float(self.net.get_link_weights([lid])[0])) + W_REPEAT)
            self._set(lid, w)
        else:
            lid, back = self._pair(do, result, W_NEW, st)
            links[result] = lid
            self.ret_of[lid] = back
        self.trace.append(lid)
        del self.trace[:-TRACE]
        return do

    def _set(self, lid: int, w: float) -> None:
        self.net.set_link_weights([lid, self.ret_of[lid]], [w, w])

    def reinforce(self, amount: float) -> None:
        """An urge changed by ``amount`` (its size counts, paper §4.3): strengthen the links
        of the preceding steps, the latest most."""
        if not math.isfinite(amount):
            raise ValueError(f"reinforcement must be finite, got {amount}")
        live = [lid for lid in self.trace if lid in self.ret_of]
        if not live:
            return
        ws = self.net.get_link_weights(live)
        new = []
        for k, (lid, w) in enumerate(zip(reversed(live), ws[::-1], strict=True)):
            new.append((lid, min(W_MAX, float(w) + abs(amount) * TRACE_DISCOUNT**k)))
        ids = [lid for lid, _ in new] + [self.ret_of[lid] for lid, _ in new]
        self.net.set_link_weights(ids, [w for _, w in new] * 2)

    def learn_effect(self, do: str, urge: str, change: float) -> None:
        """Link the need to the schema: the action in that situation changed the urge level by
        ``change`` (> 0 satisfied it). Repeated experience averages (EMA)."""
        if urge not in URGES:
            raise ValueError(f"unknown urge {urge!r}")
        target = max(-1.0, min(1.0, EFFECT_GAIN * change))
        eff = self.effects.setdefault(do, {})
        if urge in eff:
            lid = eff[urge]
            w = float(self.net.get_link_weights([lid])[0])
            self.net.set_link_weight(lid, w + EFFECT_RATE * (target - w))
        else:
            eff[urge] = self.net.create_link(
                self.ids[f"need.{urge}"], "gen", do, "gen", weight=target
            )

    def effect(self, do: str, urge: str) -> float:
        """The learned effect of a do-node on an urge (its link weight; 0 when never seen)."""
        lid = self.effects.get(do, {}).get(urge)
        return 0.0 if lid is None else float(self.net.get_link_weights([lid])[0])

    def harm(self, do: str) -> float:
        """The most negative learned effect of a schema (0 if none)."""
        eff = self.effects.get(do)
        if not eff:
            return 0.0
        return min(0.0, float(self.net.get_link_weights(list(eff.values())).min()))

    def goals(self, urge: str) -> list[tuple[str, float]]:
        """Schemas that satisfied ``urge``, strongest first."""
        out = [
            (do, float(self.net.get_link_weights([eff[urge]])[0]))
            for do, eff in self.effects.items()
            if urge in eff
        ]
        return sorted((g for g in out if g[1] > 0.05), key=lambda g: (-g[1], g[0]))

    def decay(self, ticks: int) -> int:
        """Weaken steps below KEEP by DECAY per tick; delete those that reach 0. Returns the
        number of steps forgotten."""
        if ticks < 0:
            raise ValueError("ticks must be >= 0")
        lids = list(self.ret_of)
        if not lids or ticks == 0:
            return 0
        ws = self.net.get_link_weights(lids)
        weak = ws < KEEP
        if not weak.any():
            return 0
        new = ws[weak] - DECAY * ticks
        ids = [lid for lid, w in zip(lids, weak, strict=True) if w]
        gone = [lid for lid, w in zip(ids, new, strict=True) if w <= 0.0]
        keep = [(lid, w) for lid, w in zip(ids, new, strict=True) if w > 0.0]
        if keep:
            ks = [lid for lid, _ in keep]
            self.net.set_link_weights(ks + [self.ret_of[k] for k in ks], [w for _, w in keep] * 2)
        if gone:
            self.forget(gone)
        return len(gone)

    def forget(self, lids: Iterable[int]) -> None:
        """Delete por links (and their ret reciprocals) from the protocol."""
        lids = [lid for lid in lids if lid in self.ret_of]
        dels = set(lids)
        for links in self.succ.values():
            for s, lid in list(links.items()):
                if lid in dels:
                    del links[s]
        for lid in lids:
            self.net.delete_links([lid, self.ret_of.pop(lid)])
        self.trace = [t for t in self.trace if t not in dels]

    # ------------------------------------------------------------ affordances
    def _affordance(self, thing: str, action: str) -> str:
        """The concept ``aff|<thing>|<action>`` (created on demand): doing ``action`` where
        ``thing`` (an object or ground concept name) is within reach; sub links to the thing's
        concept and the action concept."""
        key = (thing, action)
        if key not in self.aff:
            net = self.net
            k = len(self.aff)
            uid = net.create_node(
                "concept",
                self.ids["affordances"],
                name=f"aff|{thing}|{action}",
                position=(80.0 * (k % 10), 80.0 * (k // 10)),
            )
            concept = self.things.get(thing)
            if concept is not None:
                builders.link_pair(net, uid, concept, "sub")
            net.create_link(uid, "sub", self.ids[f"act.{action}"], "gen")
            self.aff[key] = uid
            self.aff_links[uid] = {}
            self.aff_w[key] = {}
        return self.aff[key]

    def predict(self, features: Iterable[str], action: str) -> dict[str, float]:
        """Expected level change (scaled by EFFECT_GAIN) per urge of ``action`` where these
        features are within reach: the sum of their learned affordance weights."""
        out: dict[str, float] = {}
        for f in features:
            for u, w in self.aff_w.get((f, action), {}).items():
                out[u] = out.get(u, 0.0) + w
        return out

    def untested(self, features: Iterable[str], action: str) -> bool:
        """Some thing within reach was never tried with this action (trial and error)."""
        return any((f, action) not in self.aff for f in features)

    def learn_affordance(
        self, features: Sequence[str], action: str, changes: dict[str, float]
    ) -> None:
        """Rescorla-Wagner on the features within reach: the summed prediction moves by
        AFF_RATE towards an observed (scaled) change, AFF_EXTINCTION towards 0 when nothing
        changed, shared by salience (objects 1, the ground GROUND_SALIENCE), so a feature
        present in failures too (grass) loses the credit to the one present only in
        successes (a nut)."""
        if action not in CONSUMPTIVE:
            raise ValueError(f"affordances are learned for {CONSUMPTIVE}, not {action!r}")
        feats = list(dict.fromkeys(features))
        if not feats:
            return
        uids = [self._affordance(f, action) for f in feats]
        self.aff_version += 1
        pred = self.predict(feats, action)
        urges = set(pred) | {u for u, c in changes.items() if c != 0.0}
        alpha = [GROUND_SALIENCE if f.startswith("ground.") else 1.0 for f in feats]
        total = sum(alpha)
        ids, ws = [], []
        for u in sorted(urges):
            target = max(-1.0, min(1.0, EFFECT_GAIN * changes.get(u, 0.0)))
            rate = AFF_RATE if target != 0.0 else AFF_EXTINCTION
            err = rate * (target - pred.get(u, 0.0))
            for f, uid, a in zip(feats, uids, alpha, strict=True):
                w = self.aff_w[(f, action)].get(u, 0.0) + err * a / total
                self.aff_w[(f, action)][u] = w
                lid = self.aff_links[uid].get(u)
                if lid is None:
                    self.aff_links[uid][u] = self.net.create_link(
                        self.ids[f"need.{u}"], "gen", uid, "gen", weight=w
                    )
                else:
                    ids.append(lid)
                    ws.append(w)
        if ids:
            self.net.set_link_weights(ids, ws)

    def affordance_total(self, urge: str) -> float:
        """Sum of the positive learned affordance weights for ``urge`` (known ways to satisfy
        it; the motive's expectancy rises with it)."""
        return sum(max(0.0, e.get(urge, 0.0)) for e in self.aff_w.values())

    def at_place(self, sit: str) -> list[str]:
        """Every situation remembered at the same place and ground as ``sit`` (itself first)."""
        s = self.situation[sit]
        return [sit, *(self.sit_of[o] for o in self.by_place[(s.place, s.ground)] if o != s)]

    def place_successors(self, sit: str) -> list[tuple[str, str, str, float]]:
        """Remembered steps from any situation at ``sit``'s place: a place looks different
        once a nut is eaten, but the way on from it is the same."""
        out = []
        for s in self.at_place(sit):
            out.extend(self.successors(s))
        return out

    def strength(self, lid: int) -> float:
        """The weight of a remembered link."""
        return float(self.net.get_link_weights([lid])[0])

    def successors(self, sit: str) -> list[tuple[str, str, str, float]]:
        """(action, do uid, next situation uid, strength) for every remembered step from sit."""
        out = []
        for a in ACTIONS:
            do = self.do_of.get((sit, a))
            if do is None:
                continue
            links = self.succ[do]
            if not links:
                continue
            ws = self.net.get_link_weights(list(links.values()))
            for (nxt, _), w in zip(links.items(), ws, strict=True):
                out.append((a, do, nxt, float(w)))
        return out

    def stats(self) -> dict[str, int]:
        """How many situations, schemas, steps, effects and affordances are remembered."""
        return {
            "situations": len(self.situation),
            "schemas": len(self.action_of),
            "steps": len(self.ret_of),
            "effects": sum(len(e) for e in self.effects.values()),
            "affordances": len(self.aff),
        }
