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


@dataclass
class Perception:
    """Bottom-up hypotheses, top-down tests, confirmed percepts in their own node space."""

    net: Nodenet
    nodespace: str | None = None
    percept_space: str = ""
    source: str = ""
    hypotheses: dict[str, int] = field(default_factory=dict)  # concept -> source link id
    percepts: dict[str, str] = field(default_factory=dict)  # concept -> percept node
    failed: set[str] = field(default_factory=set)

    def __post_init__(self) -> None:
        net = self.net
        ns = self.nodespace if self.nodespace is not None else net.root
        if not self.percept_space:
            self.percept_space = net.create_nodespace(ns, name=PERCEPT_SPACE)
        if not self.source:
            self.source = net.create_node("register", ns, name="hypothesis source")
            net.create_link(self.source, "gen", self.source, "gen")
        net.set_gate_output(self.source, "gen", 1.0)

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

    def trigger(self) -> list[str]:
        """Turn concepts of triggered sensors into hypotheses; returns the new ones."""
        net = self.net
        new = []
        for sensor in net.nodes(type="sensor"):
            if net.gate(sensor, "gen") <= 0.0:
                continue
            for c in self.concepts_of(sensor):
                if c in self.hypotheses or c in self.percepts or c in self.failed:
                    continue
                self.hypotheses[c] = net.create_link(self.source, "gen", c, "sub")
                new.append(c)
        return new

    def update(self) -> None:
        """Move decided hypotheses to percepts or to the failed set."""
        net = self.net
        for c, lid in list(self.hypotheses.items()):
            st = recon_state(net, c)
            if st == "confirmed":
                name = net.node(c).name
                p = net.create_node("concept", self.percept_space, name=name)
                builders.categorise(net, p, c)
                self.percepts[c] = p
            elif st != "failed":
                continue
            else:
                self.failed.add(c)
            net.delete_link(lid)
            del self.hypotheses[c]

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
