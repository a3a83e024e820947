"""Object recognition in the agent's own net (paper §4, §4.1).

Structure (node spaces of core.agents.layout): a detector sensor (``att.red.2``) is the
condition of a feature, a request/confirm node (``red=2``, space ``features``); an object
schema (``see bush.1``, space ``schemas``) is a request/confirm node whose parts are its
features, one per feature group (gestalt, red, green, blue, extent, weight), as a weighted
conjunction (fig. 7a: ω = 1 each, θ = groups − ½); a group seen with several values is a
disjunction node (``bush.1 red=2|3``, θ = 0: any alternative confirms it) that keeps each
alternative's share of the examples in its state. The object concept (``bush.1``, space ``objects``) is the localist symbol memory and
plans refer to; it sub-links its schema. The ground under the agent is a concept
(``ground.3``) on one feature (``terrain=3``, its sensor ``terrain.3``).

Recognition of an attended object (hypothesis-based perception, core.nodenet.perception):

1. the detectors of the attended object are written and the net steps once: the sensors take
   their values (bottom-up) and the expected situations spread into the objects they contain;
2. the schemas the triggered sensors are part of (climbing sur links) are the candidates;
   their pre-activation is the activation of their object concepts: spread from urges (need →
   affordance → object) and from expected situations (situation → object);
3. the (at most ``FIRST``) candidates pre-activated above ``EXPECTED`` are raised as
   hypotheses first: linked to the activation source, they request their features, which test
   their sensors, and confirm or fail (7 net steps); if none confirms, all other candidates are
   tested together;
4. no candidate confirms: accommodation. The percept (its features as a graph) is matched with
   every schema by MatchBox (core.learning.prototypes): at a similarity >= ``MERGE`` it
   extends that prototype (a differing value becomes an alternative, weights are the shares
   of the examples), else it becomes a new schema with its own object concept.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from core.learning.graphs import PerceptGraph
from core.learning.matchbox import MatchConfig
from core.learning.prototypes import PrototypeMemory, merge
from core.nodenet import Nodenet, builders
from core.nodenet.perception import Perception
from core.nodenet.runtime import Runner

from . import senses
from .layout import SPACING, ensure_senses, modalities_of, sensors_by_source

FEATURE_WAIT = 3  # steps a feature waits for its detector (an unattended one reads 0)
FIRST = 2  # hypotheses tested first: the most pre-activated (expected, urged) candidates
EXPECTED = 0.05  # pre-activation above which a candidate is tested first
MERGE = 0.95  # MatchBox similarity above which an unknown percept extends a schema
MAX_STEPS = 40  # net steps a round may take (it takes 7)
GROUP_ORDER = ("gestalt", "red", "green", "blue", "extent", "weight")


@dataclass
class Schema:
    """One object schema: its node, its object concept and its features by group."""

    uid: str
    concept: str
    name: str
    groups: dict[str, dict[str, float]]  # group -> {value: weight}
    examples: int = 1
    parts: list[str] = field(default_factory=list)  # disjunction nodes it owns

    def label(self) -> str:
        def one(g: str) -> str:
            vals = self.groups[g]
            return "|".join(sorted(vals)) if len(vals) > 1 else next(iter(vals))

        return " ".join(f"{g}={one(g)}" for g in _order(self.groups))


@dataclass(frozen=True)
class Recognition:
    """How an attended object was recognised: its object concept and name, and ``how``:
    "expected" (a first-round hypothesis confirmed), "searched" (a later one), "new" or
    "merged" (accommodated), "unknown" (nothing matched and nothing was learned)."""

    concept: str | None
    name: str | None
    how: str
    tested: int = 0
    steps: int = 0
    similarity: float = 0.0


def _order(groups: Mapping[str, object]) -> list[str]:
    return sorted(groups, key=lambda g: (GROUP_ORDER.index(g) if g in GROUP_ORDER else 99, g))


def percept_graph(groups: Mapping[str, Mapping[str, float]]) -> PerceptGraph:
    """A percept (or schema) as a partonomic graph for MatchBox: ``object`` with an edge to
    one node per feature value, labelled ``group=value`` and weighted by its share."""
    nodes, labels, edges = ["object"], ["object"], []
    for g in _order(groups):
        for k, (value, w) in enumerate(sorted(groups[g].items())):
            node = g if k == 0 else f"{g}~{k}"
            nodes.append(node)
            labels.append(f"{g}={value}")
            edges.append(("object", node, float(w)))
    return PerceptGraph(nodes=tuple(nodes), labels=tuple(labels), edges=tuple(edges))


def groups_of(graph: PerceptGraph) -> dict[str, dict[str, float]]:
    """The feature groups of a percept graph (the inverse of ``percept_graph``)."""
    label = dict(zip(graph.nodes, graph.labels, strict=True))
    out: dict[str, dict[str, float]] = {}
    for src, dst, w in graph.edges:
        if src == "object" and w > 1e-9:
            g, value = label[dst].split("=", 1)
            out.setdefault(g, {})[value] = float(w)
    return out


class Recogniser:
    """Sensors, features, object schemas and object concepts in ``net``; recognition of the
    attended object by hypothesis-based perception and accommodation of unknown ones."""

    def __init__(
        self, net: Nodenet, runner: Runner, ids: Mapping[str, str], gestalts: Sequence[str]
    ) -> None:
        self.net = net
        self.runner = runner
        self.ids = dict(ids)
        self.gestalts = tuple(gestalts)
        self.modalities = modalities_of(net, ids["senses"])
        self.perception = Perception(
            net, nodespace=ids["perception"], standing=True, instantiate=False
        )
        self.things: dict[str, str] = {}  # concept name -> uid (objects and grounds)
        self.schemas: dict[str, Schema] = {}  # schema uid ->
        self.of_concept: dict[str, Schema] = {}  # object concept uid ->
        self.features: dict[tuple[str, str], str] = {}  # (group, value) -> feature uid
        self.grounds: dict[int, tuple[str, str]] = {}  # terrain code -> (feature, concept)
        self.stats: Counter[str] = Counter()
        self.similarities: list[float] = []  # best MatchBox similarity at each accommodation
        self._written: dict[str, float] = {}
        self._tops: dict[str, list[str]] = {}  # sensor -> the schemas it is part of
        self._rebuild()

    # ------------------------------------------------------------------ the structure
    def _rebuild(self) -> None:
        net, ids = self.net, self.ids
        self.sensors = sensors_by_source(net, ids["senses"])
        for uid in net.nodes(ids["features"]):
            name = net.node(uid).name
            if "=" in name:
                g, value = name.split("=", 1)
                self.features[(g, value)] = uid
        for uid in net.nodes(ids["objects"]):
            self.things[net.node(uid).name] = uid
        feature_key = {u: k for k, u in self.features.items()}
        for uid in net.nodes(ids["schemas"]):
            name = net.node(uid).name
            if not name.startswith("see "):
                continue
            concept = next(
                (
                    li.target
                    for li in net.outgoing_links(uid, "sur")
                    if net.node(li.target).nodespace == ids["objects"]
                ),
                None,
            )
            if concept is None:
                continue
            sc = Schema(uid, concept, name[4:], {}, int(net.node_state(uid).get("examples", 1)))
            for li in net.outgoing_links(uid, "sub"):
                if li.target in feature_key:
                    g, value = feature_key[li.target]
                    sc.groups.setdefault(g, {})[value] = 1.0
                    continue
                sc.parts.append(li.target)  # a disjunction: its alternatives and their shares
                shares = net.node_state(li.target).get("shares", {})
                for alt in net.outgoing_links(li.target, "sub"):
                    if alt.target in feature_key:
                        g, value = feature_key[alt.target]
                        sc.groups.setdefault(g, {})[value] = float(shares.get(value, 1.0))
            self.schemas[uid] = sc
            self.of_concept[concept] = sc
        for (g, value), uid in self.features.items():
            if g == "terrain":
                code = int(value)
                concept = self.things.get(f"ground.{code}")
                if concept is not None:
                    self.grounds[code] = (uid, concept)

    def meet(self, gestalts: Sequence[str]) -> None:
        """A world with these gestalts: detectors for the ones the net has not met yet (if it
        has the gestalt modality at all)."""
        self.gestalts = tuple(gestalts)
        if "gestalt" in self.modalities:
            known = {n[len("att.gestalt.") :] for n in self.sensors if n.startswith("att.gestalt.")}
            if set(gestalts) - known:
                ensure_senses(self.net, self.ids["senses"], gestalts, ("gestalt",))
                self.sensors = sensors_by_source(self.net, self.ids["senses"])

    def _sensor(self, ds: str, row: int) -> str:
        if ds not in self.sensors:
            k = sum(1 for n in self.sensors if n.startswith(ds.rsplit(".", 1)[0] + "."))
            self.sensors[ds] = self.net.create_node(
                "sensor",
                self.ids["senses"],
                name=ds,
                position=(SPACING * k, SPACING * row),
                params={"datasource": ds},
            )
        return self.sensors[ds]

    def _feature(self, group: str, value: str) -> str | None:
        """The feature node ``group=value`` (made with its sensor condition on first use);
        None if the agent has no detector for it."""
        key = (group, value)
        if key in self.features:
            return self.features[key]
        if group == "terrain":
            sensor = self._sensor(senses.terrain_detector(int(value)), 6)
        else:
            sensor = self.sensors.get(senses.detector(group, value))
            if sensor is None:
                return None
        x, y = self.net.node(sensor).position
        uid = self.net.create_node(
            "recon",
            self.ids["features"],
            name=f"{group}={value}",
            position=(x, y),
            params={"wait": FEATURE_WAIT},
        )
        self.net.create_link(sensor, "gen", uid, "gen")
        self.features[key] = uid
        return uid

    def ground(self, code: int) -> tuple[str, str, bool]:
        """(feature, concept, made now) of the ground with terrain ``code``."""
        if code in self.grounds:
            return (*self.grounds[code], False)
        feat = self._feature("terrain", str(code))
        assert feat is not None
        concept = self.net.create_node(
            "concept", self.ids["objects"], name=f"ground.{code}", position=(SPACING * code, 0.0)
        )
        builders.link_pair(self.net, concept, feat, "sub")
        self.things[f"ground.{code}"] = concept
        self.grounds[code] = (feat, concept)
        return feat, concept, True

    def _name(self, groups: Mapping[str, Mapping[str, float]]) -> str:
        g = next(iter(groups.get("gestalt", {"thing": 1.0})))
        k = 1
        while f"{g}.{k}" in self.things:
            k += 1
        return f"{g}.{k}"

    def _write_schema(self, sc: Schema) -> None:
        """Make ``sc``'s schema node, its disjunctions and their links from ``sc.groups``."""
        net = self.net
        k = len(self.schemas)
        pos = (SPACING * 2 * (k % 8), SPACING * 2 * (k // 8))
        sc.uid = net.create_node("recon", self.ids["schemas"], name=f"see {sc.name}", position=pos)
        net.set_state(sc.uid, {"examples": sc.examples})
        children: list[str] = []
        sc.parts = []
        for j, g in enumerate(_order(sc.groups)):
            vals = sc.groups[g]
            feats = {v: self._feature(g, v) for v in sorted(vals)}
            feats = {v: u for v, u in feats.items() if u is not None}
            if not feats:
                continue
            if len(feats) == 1:
                children.append(next(iter(feats.values())))
                continue
            alt = net.create_node(
                "recon",
                self.ids["schemas"],
                name=f"{sc.name} {g}={'|'.join(feats)}",
                position=(pos[0] + 20.0 * j, pos[1] + SPACING),
            )
            # any alternative confirms the group fully (ω = 1: the disjunction's confirmation
            # is Σω·a_c); the share of the examples each had is kept in the node's state
            builders.partonomy(net, alt, list(feats.values()))
            net.set_state(alt, {"shares": {v: float(vals[v]) for v in feats}})
            children.append(alt)
            sc.parts.append(alt)
        builders.conjunction_weights(net, sc.uid, children)
        builders.link_pair(net, sc.concept, sc.uid, "sub")
        self.schemas[sc.uid] = sc
        self.of_concept[sc.concept] = sc
        self._tops.clear()

    def _new_schema(self, groups: dict[str, dict[str, float]]) -> Schema:
        name = self._name(groups)
        k = len(self.of_concept)
        concept = self.net.create_node(
            "concept",
            self.ids["objects"],
            name=name,
            position=(SPACING * 2 * (k % 8), SPACING * (2 + 2 * (k // 8))),
        )
        self.things[name] = concept
        sc = Schema("", concept, name, groups)
        self._write_schema(sc)
        return sc

    def _rewrite(self, sc: Schema, groups: dict[str, dict[str, float]]) -> None:
        """Replace a schema's structure (the concept stays: memory refers to it)."""
        net = self.net
        old = sc.uid
        for u in [old, *sc.parts]:
            self.perception.discard(u)
        net.delete_nodes([old, *sc.parts])
        del self.schemas[old]
        sc.groups = groups
        self._write_schema(sc)

    # ------------------------------------------------------------------ perceiving
    def _set(self, values: Mapping[str, float]) -> None:
        last = self._written
        changed = {k: v for k, v in values.items() if last.get(k) != v}
        if changed:
            self.net.set_datasources(changed)
            last.update(changed)

    def _mark(self, expected: Mapping[str, float]) -> None:
        """Activate the expected situations (their sub gates spread into their objects)."""
        for sit, w in expected.items():
            if self.net.has_node(sit):
                self.net.set_gate_output(sit, "sub", float(w))

    def _candidates(self, sensors: list[str]) -> list[str]:
        """The schemas the triggered ``sensors`` are part of (bottom-up, climbing sur links
        as core.nodenet.perception does), cached until a schema is made or changed."""
        out: set[str] = set()
        net = self.net
        for sensor in sensors:
            if net.gate(sensor, "gen") <= 0.0:
                continue
            tops = self._tops.get(sensor)
            if tops is None:
                tops = [c for c in self.perception.concepts_of(sensor) if c in self.schemas]
                self._tops[sensor] = tops
            out.update(tops)
        return sorted(out)

    def _round(self, hyps: list[str]) -> tuple[set[str], int]:
        """Test ``hyps`` top-down until each is decided; returns the confirmed and the steps."""
        p = self.perception
        p.hypothesise(hyps)
        n = 0
        while p.hypotheses and n < MAX_STEPS:
            self.runner.step()
            n += 1
            p.update()
        p.release()
        return {c for c in hyps if c in p.percepts}, n

    def perceive(
        self,
        objects: Sequence[senses.Seen],
        ground: int | None = None,
        expected: Mapping[str, float] | None = None,
        learn: bool = True,
    ) -> tuple[list[Recognition], str | None]:
        """Recognise ``objects`` one after another (attending each) and, if ``ground`` is
        given, the ground with that terrain code; ``expected``: situation uid -> activation.
        Returns a Recognition per object and the ground concept (None if not asked)."""
        expected = expected or {}
        out: list[Recognition] = []
        gfeat = gconcept = None
        if ground is not None:
            self._set(senses.terrain(ground, [c for c, _ in self._terrain_codes(ground)]))
            gfeat, gconcept, made = self.ground(ground)
            self.stats["grounds"] += 1
            if made:
                gfeat = None  # a new ground: nothing to test
        for s in objects:
            out.append(self._recognise(s, expected, gfeat, learn))
            gfeat = None
        # With no object to attend, the ground is perceived bottom-up alone: its schema is one
        # feature, and its triggered detector is what a top-down test would ask again.
        return out, gconcept

    def _terrain_codes(self, code: int) -> list[tuple[int, str]]:
        codes = set(senses.TERRAIN_CODES) | set(self.grounds) | {code}
        return [(c, senses.terrain_detector(c)) for c in sorted(codes)]

    def _recognise(
        self,
        s: senses.Seen,
        expected: Mapping[str, float],
        gfeat: str | None,
        learn: bool,
    ) -> Recognition:
        net = self.net
        feats = s.features(self.gestalts, self.modalities)
        self._set(senses.attention(s, self.gestalts, self.modalities))
        self._mark(expected)
        # what each schema confirmed to its concept in the last step (a recognition just
        # before) reaches the concept in this one, and is no expectation
        own = {u: max(0.0, net.gate(u, "sur")) for u in self.schemas}
        self.runner.step()  # sensors read the detectors; expectation reaches the objects
        steps = 1
        triggered = [
            self.sensors[d]
            for d in (senses.detector(g, v) for g, v in feats.items())
            if d in self.sensors
        ]
        cands = self._candidates(triggered)
        # pre-activation: what reaches the object concept from above (affordances, situations);
        # the confirmation its own schema sent it (a recognition just before) does not count
        pre = {c: net.gate(self.schemas[c].concept, "gen") - own[c] for c in cands}
        ranked = sorted(cands, key=lambda c: (-pre[c], self.schemas[c].name))
        first = [c for c in ranked if pre[c] > EXPECTED][:FIRST]
        rest = [c for c in ranked if c not in first]
        confirmed: set[str] = set()
        tested = 0
        how = "new"
        for k, rnd in enumerate([first, rest]):
            hyps = rnd + ([gfeat] if gfeat is not None else [])
            if not hyps:
                continue
            ok, n = self._round(hyps)
            steps += n
            tested += len(rnd)
            gfeat = None
            confirmed = ok & set(rnd)
            if confirmed:
                how = "expected" if k == 0 else "searched"
                break
        self.perception.forget()
        self.stats["hypotheses"] += tested
        self.stats["steps"] += steps
        if confirmed:
            best = max(confirmed, key=lambda c: (len(self.schemas[c].groups), pre[c]))
            sc = self.schemas[best]
            self.stats[how] += 1
            return Recognition(sc.concept, sc.name, how, tested, steps)
        if not learn:
            self.stats["unknown"] += 1
            return Recognition(None, None, "unknown", tested, steps)
        return self._accommodate(feats, tested, steps)

    # ------------------------------------------------------------------ accommodation
    def _accommodate(self, feats: Mapping[str, str], tested: int, steps: int) -> Recognition:
        groups = {g: {v: 1.0} for g, v in feats.items() if self._feature(g, v) is not None}
        graph = percept_graph(groups)
        order = list(self.of_concept.values())
        memory = PrototypeMemory(threshold=MERGE, config=MatchConfig(restarts=1))
        memory.prototypes = [percept_graph(sc.groups) for sc in order]
        memory.counts = [sc.examples for sc in order]
        k, m = memory.best_match(graph) if order else (-1, None)
        sim = 0.0 if m is None else float(m.similarity)
        self.similarities.append(sim)
        if m is not None and sim >= MERGE:
            sc = order[k]
            merged = merge(memory.prototypes[k], sc.examples, graph, m)
            sc.examples += 1
            self._rewrite(sc, groups_of(merged))
            self.stats["merged"] += 1
            return Recognition(sc.concept, sc.name, "merged", tested, steps, sim)
        sc = self._new_schema(groups)
        self.stats["new"] += 1
        return Recognition(sc.concept, sc.name, "new", tested, steps, sim)

    # ------------------------------------------------------------------ reading
    def table(self) -> list[tuple[str, str, int]]:
        """(object concept name, its features, examples) of every schema, by name."""
        return sorted((sc.name, sc.label(), sc.examples) for sc in self.of_concept.values())


__all__ = ["MERGE", "Recogniser", "Recognition", "Schema", "groups_of", "percept_graph"]
