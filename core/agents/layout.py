"""The node spaces of a motivated agent's net and its fixed nodes (docs/agent.md, "The net").

From the sensors up: ``senses`` (a sensor node per detector of each modality, per terrain type,
the attended object's position, the body), ``features`` (a request/confirm node per feature,
its condition a sensor), ``schemas`` (request/confirm object schemas: conjunctions of features),
``objects`` (a concept per known object and ground, the localist symbol memory and plans refer
to, sub-linked to its schema), ``perception`` (the hypothesis source and the percepts of the
current field), ``affordances``, ``protocol`` (situations and the actions done in them),
``motivation``, ``actions``, ``social`` (signalling) and ``motor`` (the wheels). Everything here
is made idempotently: ``ensure_layout`` finds what a saved net has and adds what is missing.
"""

from __future__ import annotations

from collections.abc import Sequence

from core.nodenet import Nodenet

from . import senses
from .motivation import URGES

SPACES: tuple[str, ...] = (
    "senses",
    "features",
    "schemas",
    "objects",
    "perception",
    "affordances",
    "protocol",
    "motivation",
    "actions",
    "social",
    "motor",
)
ACTIONS: tuple[str, ...] = ("move_north", "move_east", "move_south", "move_west", "eat", "drink")
BODY_SENSORS: tuple[str, ...] = ("body.food", "body.water", "body.integrity", "body.x", "body.y")
SOCIAL_SENSORS: tuple[str, ...] = ("agents.near", "signal.heard")
MOTOR_SENSORS: tuple[str, ...] = ("motor.go", "motor.turn")
GROUPS_ROW = {"gestalt": 0, "red": 1, "green": 2, "blue": 3, "extent": 4, "weight": 5}
SPACING = 80.0


def _space(net: Nodenet, name: str, k: int) -> str:
    by_name = {net.nodespace(s).name: s for s in net.nodespaces(net.root)}
    if name in by_name:
        return by_name[name]
    return net.create_nodespace(net.root, name, position=(400.0 * (k % 4), 300.0 * (k // 4)))


def _sensor(net: Nodenet, ns: str, ds: str, pos: tuple[float, float], have: dict[str, str]) -> str:
    if ds not in have:
        have[ds] = net.create_node("sensor", ns, name=ds, position=pos, params={"datasource": ds})
    return have[ds]


def sensors_by_source(net: Nodenet, ns: str) -> dict[str, str]:
    """DataSource name -> sensor uid in node space ``ns``."""
    out = {}
    for uid in net.nodes(ns, type="sensor"):
        out[str(net.node(uid).params.get("datasource", ""))] = uid
    return out


def modalities_of(net: Nodenet, ns: str) -> tuple[str, ...]:
    """The modalities the net has detector sensors for (its modes of access)."""
    names = set(sensors_by_source(net, ns))
    return tuple(
        m
        for m in senses.MODALITIES
        if any(
            senses.modality_of(n.split(".")[1]) == m
            for n in names
            if n.count(".") == 2 and n.startswith("att.")
        )
    )


def ensure_senses(
    net: Nodenet, ns: str, gestalts: Sequence[str], modalities: Sequence[str]
) -> dict[str, str]:
    """Sensor nodes for every detector of ``modalities`` (gestalt detectors for ``gestalts``),
    the default terrain types, the attended object's position and the body."""
    have = sensors_by_source(net, ns)
    for m in modalities:
        cols: dict[str, int] = {}
        for group, value in senses.values_of(m, gestalts):
            k = cols.get(group, 0)
            cols[group] = k + 1
            pos = (SPACING * k, SPACING * GROUPS_ROW[group])
            _sensor(net, ns, senses.detector(group, value), pos, have)
    for k, code in enumerate(senses.TERRAIN_CODES):
        _sensor(net, ns, senses.terrain_detector(code), (SPACING * k, SPACING * 6), have)
    for k, f in enumerate(senses.RAW_ATTENTION):
        _sensor(net, ns, f"att.{f}", (SPACING * k, SPACING * 7), have)
    for k, ds in enumerate(BODY_SENSORS):
        _sensor(net, ns, ds, (SPACING * k, SPACING * 8), have)
    return have


def ensure_layout(
    net: Nodenet,
    gestalts: Sequence[str] = (),
    modalities: Sequence[str] | None = None,
) -> dict[str, str]:
    """Create (or find) the agent's node spaces and fixed nodes; returns name -> uid.

    ``modalities``: the detector modalities to give a new net (default: all); a net that
    already has detector sensors keeps exactly its own modalities (an ablated net stays
    ablated), only gaining detectors for gestalts it has not met yet."""
    out: dict[str, str] = {name: _space(net, name, k) for k, name in enumerate(SPACES)}
    have = modalities_of(net, out["senses"])
    mods = have or tuple(senses.MODALITIES if modalities is None else modalities)
    for m in mods:
        if m not in senses.MODALITIES:
            raise ValueError(f"unknown modality {m!r}; known: {', '.join(senses.MODALITIES)}")
    ensure_senses(net, out["senses"], gestalts, mods)
    mot = out["motivation"]
    for k, u in enumerate(URGES):
        if not net.find_nodes(f"need.{u}", mot):
            s = net.create_node(
                "sensor",
                mot,
                name=f"urge.{u}",
                position=(0.0, SPACING * k),
                params={"datasource": f"urge.{u}"},
            )
            n = net.create_node("concept", mot, name=f"need.{u}", position=(200.0, SPACING * k))
            net.create_link(s, "gen", n, "gen")
        out[f"need.{u}"] = net.find_nodes(f"need.{u}", mot)[0]
    for k, a in enumerate(ACTIONS):
        if not net.find_nodes(f"act.{a}", out["actions"]):
            net.create_node("concept", out["actions"], name=f"act.{a}", position=(100.0 * k, 0.0))
        out[f"act.{a}"] = net.find_nodes(f"act.{a}", out["actions"])[0]
    _social(net, out["social"])
    _motor(net, out["motor"])
    # Spreading in the protocol runs backwards only (ret): an urge pre-activates its goal
    # schemas and, along ret links, the situations and steps that led there; forward (por)
    # spreading would flood the whole protocol. Situations spread into the objects they
    # contain (sub): what is expected is pre-activated for perception.
    net.set_activator(out["protocol"], "por", 0.0)
    # Object and ground concepts do not request their schemas by spreading (the hypothesis
    # source does, at full strength) and do not spread back up into every situation.
    for gate in ("sub", "sur", "exp"):
        net.set_activator(out["objects"], gate, 0.0)
    # Action concepts rest on their actuators (sub) but never drive them by spreading.
    net.set_activator(out["actions"], "sub", 0.0)
    return out


def _social(net: Nodenet, ns: str) -> None:
    """Signalling: while another agent is near, a register drives the ``signal`` actuator
    (a friendly signal, +1); ``signal.heard`` is what the others signal (it satisfies
    affiliation, core.agents.motivation)."""
    if net.find_nodes("greet", ns):
        return
    near = net.create_node(
        "sensor", ns, name="agents.near", position=(0.0, 0.0), params={"datasource": "agents.near"}
    )
    net.create_node(
        "sensor",
        ns,
        name="signal.heard",
        position=(0.0, SPACING),
        params={"datasource": "signal.heard"},
    )
    greet = net.create_node("register", ns, name="greet", position=(200.0, 0.0))
    out = net.create_node(
        "actuator", ns, name="signal", position=(400.0, 0.0), params={"datatarget": "signal"}
    )
    net.create_link(near, "gen", greet, "gen", weight=1.0)
    net.create_link(greet, "gen", out, "gen", weight=1.0)


def _motor(net: Nodenet, ns: str) -> None:
    """The wheels of a wheeled body: ``wheel_left = go − turn``, ``wheel_right = go + turn``,
    from the motor program's error signals (core.agents.motor); a grid body leaves them 0."""
    if net.find_nodes("motor.go", ns):
        return
    go = net.create_node(
        "sensor", ns, name="motor.go", position=(0.0, 0.0), params={"datasource": "motor.go"}
    )
    turn = net.create_node(
        "sensor",
        ns,
        name="motor.turn",
        position=(0.0, SPACING),
        params={"datasource": "motor.turn"},
    )
    for k, (side, sign) in enumerate((("wheel_left", -1.0), ("wheel_right", 1.0))):
        w = net.create_node(
            "actuator",
            ns,
            name=side,
            position=(300.0, SPACING * k),
            params={"datatarget": side},
        )
        net.create_link(go, "gen", w, "gen", weight=1.0)
        net.create_link(turn, "gen", w, "gen", weight=sign)


__all__ = ["ACTIONS", "SPACES", "ensure_layout", "ensure_senses", "modalities_of"]
