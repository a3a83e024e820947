"""Hypothesis-based perception (paper §4) on request/confirm nets, and the face example.

A triggered sensor (value > 0) spreads up along sur links to every concept it is part of; the
topmost of these become hypotheses: an activation source is linked to their sub slot, so they
are tested top-down like any script (a sensory schema is simply a script). Confirmed
hypotheses are placed in a distinct percept node space (an instance node cat-linked to the
concept); failed ones are marked failed and released.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from . import builders
from .errors import NodenetError
from .net import Nodenet
from .recon import TYPE_NAME as RECON
from .recon import recon_state
from .scripts import Script, ScriptNet, build_net

PERCEPT_SPACE = "percepts"
SOURCE_NAME = "hypothesis source"
STANDING_PREFIX = "hypothesis: "


@dataclass
class Perception:
    """Bottom-up hypotheses, top-down tests, confirmed percepts in their own node space.

    ``standing``: each concept that was ever a hypothesis keeps an activation source of its
    own (a self-looped register ``hypothesis: <name>`` linked to its sub slot), switched on
    while it is a hypothesis and off otherwise, so raising and dropping a hypothesis changes an
    activation, not the net (an agent perceiving every few ticks would otherwise change its
    net's structure or weights, which the engine caches, each time). ``instantiate``: a confirmed hypothesis gets a
    percept node (an instance cat-linked to the concept) in ``percept_space``; without it the
    caller makes its own percepts (``percepts`` then maps a confirmed concept to "").
    """

    net: Nodenet
    nodespace: str | None = None
    percept_space: str = ""
    source: str = ""
    hypotheses: dict[str, int] = field(
        default_factory=dict
    )  # concept -> source link (-1: standing)
    percepts: dict[str, str] = field(default_factory=dict)  # concept -> percept node
    failed: set[str] = field(default_factory=set)
    standing: bool = False
    instantiate: bool = True
    _links: dict[str, str] = field(default_factory=dict)  # standing sources, concept -> register

    def __post_init__(self) -> None:
        net = self.net
        ns = self.nodespace if self.nodespace is not None else net.root
        if not self.percept_space:
            found = [s for s in net.nodespaces(ns) if net.nodespace(s).name == PERCEPT_SPACE]
            self.percept_space = found[0] if found else net.create_nodespace(ns, PERCEPT_SPACE)
        if not self.source:
            found = net.find_nodes(SOURCE_NAME, ns)
            if found:
                self.source = found[0]
            else:
                self.source = net.create_node("register", ns, name=SOURCE_NAME)
                net.create_link(self.source, "gen", self.source, "gen")
        net.set_gate_output(self.source, "gen", 1.0)
        if self.standing:  # a saved net keeps its standing sources
            for reg in net.nodes(ns, type="register"):
                if net.node(reg).name.startswith(STANDING_PREFIX):
                    for li in net.outgoing_links(reg, "gen"):
                        if li.target != reg and li.slot == "sub":
                            self._links[li.target] = reg

    def concepts_of(self, sensor: str) -> list[str]:
        """The topmost recon concepts ``sensor`` is part of (climbing sur links)."""
        net = self.net
        if net.node(sensor).type != "sensor":
            raise NodenetError(f"node {sensor} is not a sensor")
        start = [li.target for li in net.outgoing_links(sensor, "gen")]
        seen, tops, todo = set(), [], [u for u in start if net.node(u).type == RECON]
        while todo:
            u = todo.pop()
            if u in seen:
                continue
            seen.add(u)
            ups = [li.target for li in net.outgoing_links(u, "sur") if li.slot == "sur"]
            if ups:
                todo.extend(ups)
            else:
                tops.append(u)
        return sorted(tops)

    def candidates(self, sensors: list[str] | None = None) -> list[str]:
        """Concepts of the triggered sensors (value > 0) among ``sensors`` (default: every
        sensor of the net) that are neither hypotheses nor decided yet, sorted."""
        net = self.net
        out: set[str] = set()
        for sensor in net.nodes(type="sensor") if sensors is None else sensors:
            if net.gate(sensor, "gen") > 0.0:
                out.update(self.concepts_of(sensor))
        busy = set(self.hypotheses) | set(self.percepts) | self.failed
        return sorted(out - busy)

    def hypothesise(self, concepts: list[str]) -> list[str]:
        """Mark ``concepts`` as hypotheses (linked to the activation source, so they are
        tested top-down from the next step); returns the ones that were not yet."""
        net = self.net
        new = [c for c in concepts if c not in self.hypotheses]
        if not self.standing:
            for c in new:
                self.hypotheses[c] = net.create_link(self.source, "gen", c, "sub")
            return new
        make = [c for c in new if c not in self._links]
        if make:
            ns = self.nodespace if self.nodespace is not None else net.root
            x, y = net.node(self.source).position
            regs = net.create_nodes(
                "register",
                ns,
                count=len(make),
                names=[f"{STANDING_PREFIX}{net.node(c).name}" for c in make],
                positions=[(x + 60.0 * (k + len(self._links)), y + 60.0) for k in range(len(make))],
            )
            n = len(make)
            net.create_links(
                list(regs) * 2,
                ["gen"] * (2 * n),
                list(regs) + make,
                ["gen"] * n + ["sub"] * n,
                [1.0] * (2 * n),
                [(0.0, 0.0, 0.0, 0.0)] * (2 * n),
            )
            self._links.update(zip(make, regs, strict=True))
        for c in new:
            self.hypotheses[c] = -1
            net.set_gate_output(self._links[c], "gen", 1.0)
        return new

    def trigger(self) -> list[str]:
        """Turn concepts of triggered sensors into hypotheses; returns the new ones."""
        return self.hypothesise(self.candidates())

    def _drop(self, concepts: list[str]) -> None:
        if not concepts:
            return
        if self.standing:
            for c in concepts:
                self.net.set_gate_output(self._links[c], "gen", 0.0)
        else:
            self.net.delete_links([self.hypotheses[c] for c in concepts])
        for c in concepts:
            del self.hypotheses[c]

    def update(self) -> None:
        """Move decided hypotheses to percepts or to the failed set."""
        net = self.net
        decided = []
        for c in list(self.hypotheses):
            st = recon_state(net, c)
            if st == "confirmed":
                if self.instantiate:
                    p = net.create_node("concept", self.percept_space, name=net.node(c).name)
                    builders.categorise(net, p, c)
                    self.percepts[c] = p
                else:
                    self.percepts[c] = ""
            elif st != "failed":
                continue
            else:
                self.failed.add(c)
            decided.append(c)
        self._drop(decided)

    def release(self) -> None:
        """Drop every hypothesis still pending (undecided), without marking it."""
        self._drop(list(self.hypotheses))

    def discard(self, concept: str) -> None:
        """Forget everything about ``concept`` (call it before the concept's node is deleted;
        its standing source is deleted with it)."""
        self.hypotheses.pop(concept, None)
        reg = self._links.pop(concept, None)
        if reg is not None and self.net.has_node(reg):
            self.net.delete_node(reg)
        self.percepts.pop(concept, None)
        self.failed.discard(concept)

    def step(self) -> None:
        """One perception cycle: step the net (sensors read the world, hypotheses are
        tested), collect decisions, then raise hypotheses for triggered sensors."""
        self.net.step()
        self.update()
        self.trigger()

    def run(self, max_steps: int = 500) -> dict[str, set[str]]:
        """Step until no hypothesis is pending; returns the confirmed and failed concepts."""
        for _ in range(max_steps):
            self.step()
            if not self.hypotheses:
                break
        else:
            raise NodenetError(f"hypotheses still pending after {max_steps} steps")
        return {"confirmed": set(self.percepts), "failed": set(self.failed)}

    def forget(self) -> None:
        """Forget decisions (percept nodes stay) so objects can be perceived again."""
        self.failed.clear()
        self.percepts.clear()


# ---------------------------------------------------------------------------- the face
FACE_FEATURES = ("left_eye", "right_eye", "nose", "upper_lip", "lower_lip")
# Spatial annotations (x, y, z, t) of the por links: where to look next, relative (fig. 6).
FACE_ST = [(2.0, 0.0, 0.0, 0.0), (-1.0, 1.5, 0.0, 0.0), (0.0, 1.5, 0.0, 0.0)]
MOUTH_ST = [(0.0, 0.5, 0.0, 0.0)]


def face_script() -> Script:
    """The face of §3.1: left eye, right eye, nose, mouth in por order; mouth = upper, lower
    lip. Each part is tested by a sensor of the same feature name."""
    return Script(
        top="face",
        contains={
            "face": ["left_eye", "right_eye", "nose", "mouth"],
            "mouth": ["upper_lip", "lower_lip"],
        },
        succ=[
            ("left_eye", "right_eye"),
            ("right_eye", "nose"),
            ("nose", "mouth"),
            ("upper_lip", "lower_lip"),
        ],
        conditions={f: [f"see_{f}"] for f in FACE_FEATURES},
    )


def annotate_face(net: Nodenet, sn: ScriptNet) -> None:
    """Put the spatial st annotations on the face's por (and ret) links."""
    chain = ["left_eye", "right_eye", "nose", "mouth"]
    pairs = list(zip(chain, chain[1:], strict=False)) + [("upper_lip", "lower_lip")]
    for (a, b), st in zip(pairs, FACE_ST + MOUTH_ST, strict=True):
        ua, ub = sn.uid(a), sn.uid(b)
        for src, gate, dst in ((ua, "por", ub), (ub, "ret", ua)):
            slot = builders.slot_for(net, dst, gate)
            lid = net.find_link(src, gate, dst, slot)
            assert lid is not None
            net.set_link_st(lid, st)


def build_face(net: Nodenet, kind: str = "recon", wait: int = 5) -> ScriptNet:
    """The face script as a recon (or concept) net, with st annotations."""
    sn = build_net(face_script(), net, kind=kind, wait=wait)
    annotate_face(net, sn)
    return sn


def build_perception_scene(net: Nodenet, wait: int = 5) -> tuple[ScriptNet, ScriptNet]:
    """The face plus a second object sharing the nose sensor (a "clown" that needs a
    red nose and a hat): seeing a nose raises both hypotheses."""
    face = build_face(net, wait=wait)
    clown = Script(
        top="clown",
        contains={"clown": ["red_nose", "hat"]},
        succ=[("red_nose", "hat")],
        conditions={"red_nose": ["see_nose", "see_red"], "hat": ["see_hat"]},
    )
    sn2 = build_net(clown, net, kind="recon", wait=wait, prefix="")
    # one sensor per feature: never instantiate sensors, share them
    dup = net.find_nodes("see_nose")
    keep = face.uid("see_nose")
    for u in dup:
        if u != keep:
            for li in net.outgoing_links(u):
                net.create_link(keep, li.gate, li.target, li.slot, li.weight, li.st)
            net.delete_node(u)
    sn2.uids["see_nose"] = keep
    return face, sn2


# ---------------------------------------------------------------------------- example nets
def example_nets() -> dict[str, Nodenet]:
    """The example nets saved in ``saved_nets/`` (regenerate with :func:`write_examples`)."""
    from . import script_module

    out: dict[str, Nodenet] = {}
    net = Nodenet(name="face recognition")
    build_perception_scene(net)
    out["face_recognition"] = net

    net = Nodenet(name="face script module")  # every net has the module's type (registry)
    sn = build_face(net, kind="concept")
    script_module.attach(net, sn.uid("face"), sn.source, wait=5)
    out["face_script_module"] = net

    net = Nodenet(name="conjunctions")
    parts = {"x": ["fx"], "y": ["fy"], "z": ["fz"]}
    conj = [("x", "y"), ("x", "z"), ("y", "z")]
    for enc in ("clique", "weights"):
        s = Script(top="T", contains={"T": ["x", "y", "z"]}, conj=conj, conditions=parts)
        build_net(s, net, kind="recon", conjunction=enc, prefix=f"{enc}:")
    s = Script(
        top="T",
        contains={"T": ["x", "y", "z"]},
        succ=[("x", "z"), ("y", "z")],
        conditions=parts,
    )
    build_net(s, net, kind="recon", prefix="converging:")
    out["conjunctions"] = net

    net = Nodenet(name="backtracking")
    s = Script(
        top="plan",
        contains={"plan": ["grab", "push"]},
        actions={"grab": ["gripper"], "push": ["pusher"]},
    )
    sn = build_net(s, net, kind="concept", blocked=[])
    lid = net.find_link(sn.uid("plan"), "sub", sn.uid("push"), "gen")
    assert lid is not None
    net.set_link_weight(lid, 0.5)  # grab first: it has the higher pre-activation
    script_module.attach(net, sn.uid("plan"), sn.source, wait=5)
    out["backtracking"] = net
    from .layout import lay_out_net

    for net in out.values():  # drawn as the editor's Layout draws them (docs/editor.md)
        lay_out_net(net)
    return out


def write_examples(directory: str) -> list[str]:
    """Save :func:`example_nets` as JSON files in ``directory``; returns the paths."""
    import os

    from .persist import save_net

    paths = []
    for name, net in example_nets().items():
        path = os.path.join(directory, f"{name}.json")
        save_net(net, path)
        paths.append(path)
    return paths
