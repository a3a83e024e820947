"""Builders for the example nets shipped in saved_nets/ (run this module to regenerate them)."""

from __future__ import annotations

from pathlib import Path

from .net import Nodenet
from .persist import MonitorModel, save_net

SAVED = Path(__file__).resolve().parents[2] / "saved_nets"


def braitenberg() -> tuple[Nodenet, list[MonitorModel]]:
    """Braitenberg vehicle 2b: each light sensor drives the wheel on the other side."""
    net = Nodenet(name="braitenberg")
    left = net.create_node(
        "sensor", name="light left", position=(-2, 2), params={"datasource": "light.left"}
    )
    right = net.create_node(
        "sensor", name="light right", position=(2, 2), params={"datasource": "light.right"}
    )
    wl = net.create_node(
        "actuator", name="wheel left", position=(-2, -2), params={"datatarget": "wheel_left"}
    )
    wr = net.create_node(
        "actuator", name="wheel right", position=(2, -2), params={"datatarget": "wheel_right"}
    )
    net.create_link(left, "gen", wr, "gen", 1.0)
    net.create_link(right, "gen", wl, "gen", 1.0)
    mons = [
        MonitorModel(kind="slot", node=wl, slot="gen", name="wheel left"),
        MonitorModel(kind="slot", node=wr, slot="gen", name="wheel right"),
    ]
    return net, mons


def face_partonomy() -> tuple[Nodenet, list[MonitorModel]]:
    """The face of paper §3.1 (figs. 5-6): face -> eyes, nose, mouth; mouth -> lips.

    The parts are por-ordered (left eye, right eye, nose, mouth) with st annotations giving
    each part's position relative to the previous one; sensors ground the lowest level.
    """
    net = Nodenet(name="face partonomy")
    face = net.create_node("concept", name="face", position=(0, 6))
    parts = {}
    layout = {"left eye": (-3, 3), "right eye": (-1, 3), "nose": (1, 3), "mouth": (3, 3)}
    for name, pos in layout.items():
        parts[name] = net.create_node("concept", name=name, position=pos)
        net.link_with_reciprocal(face, parts[name], "sub")
    rel = {"right eye": (2.0, 0.0), "nose": (-1.0, -1.5), "mouth": (0.0, -1.5)}
    order = list(layout)
    for a, b in zip(order, order[1:], strict=False):
        st = (*rel[b], 0.0, 1.0)
        net.link_with_reciprocal(parts[a], parts[b], "por", st=st)
    upper = net.create_node("concept", name="upper lip", position=(2, 0))
    lower = net.create_node("concept", name="lower lip", position=(4, 0))
    for lip in (upper, lower):
        net.link_with_reciprocal(parts["mouth"], lip, "sub")
    net.link_with_reciprocal(upper, lower, "por", st=(0.0, -0.3, 0.0, 1.0))
    leaves = {"left eye": "feature.eye_l", "right eye": "feature.eye_r", "nose": "feature.nose"}
    x = -3.0
    for name, ds in leaves.items():
        s = net.create_node(
            "sensor", name=f"{name} sensor", position=(x, 0), params={"datasource": ds}
        )
        net.create_link(s, "gen", parts[name], "gen", 1.0)
        x += 2
    for lip, ds, px in ((upper, "feature.lip_upper", 2), (lower, "feature.lip_lower", 4)):
        s = net.create_node(
            "sensor",
            name=f"{net.node(lip).name} sensor",
            position=(px, -3),
            params={"datasource": ds},
        )
        net.create_link(s, "gen", lip, "gen", 1.0)
    mons = [MonitorModel(kind="gate", node=face, gate="gen", name="face")]
    return net, mons


def nested_spaces() -> tuple[Nodenet, list[MonitorModel]]:
    """Nested node spaces with activators: a module whose por chain runs only when enabled.

    ``control`` holds a por activator node fed by the register ``enable``; the chain
    a -> b -> c in ``control/chain`` spreads along por only while ``enable`` is active, and a
    ``percepts`` node space with its own DataSources reads ``signal`` independently.
    """
    net = Nodenet(name="nested node spaces")
    control = net.create_nodespace(net.root, "control", position=(0, 0))
    chain = net.create_nodespace(control, "chain", position=(4, 0))
    percepts = net.create_nodespace(net.root, "percepts", position=(0, -6), own_io=True)
    enable = net.create_node("register", control, name="enable", position=(0, 2))
    net.create_link(enable, "gen", enable, "gen", 1.0)
    act = net.create_node(
        "activator", chain, name="por activator", position=(0, 3), params={"gate_type": "por"}
    )
    net.create_link(enable, "gen", act, "gen", 1.0)
    nodes = [
        net.create_node("concept", chain, name=n, position=(2 * k, 0)) for k, n in enumerate("abc")
    ]
    for a, b in zip(nodes, nodes[1:], strict=False):
        net.link_with_reciprocal(a, b, "por")
    net.set_activator(chain, "ret", 0.0)
    start = net.create_node("register", chain, name="start", position=(-2, 0))
    net.create_link(start, "gen", start, "gen", 1.0)
    net.create_link(start, "gen", nodes[0], "gen", 1.0)
    sensor = net.create_node("sensor", percepts, name="signal", params={"datasource": "signal"})
    net.create_link(sensor, "gen", enable, "gen", 0.0)
    net.set_gate_output(start, "gen", 1.0)
    net.set_gate_output(enable, "gen", 1.0)
    mons = [MonitorModel(kind="gate", node=nodes[-1], gate="gen", name="c")]
    return net, mons


EXAMPLES = {
    "braitenberg": braitenberg,
    "face_partonomy": face_partonomy,
    "nested_spaces": nested_spaces,
}


def write_all(folder: Path = SAVED) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, build in EXAMPLES.items():
        net, mons = build()
        path = folder / f"{name}.json"
        save_net(net, path, mons, include_state=(name == "nested_spaces"))
        out.append(path)
    return out


if __name__ == "__main__":
    for p in write_all():
        print(p)
