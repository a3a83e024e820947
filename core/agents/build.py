"""Builds the default agent net (saved_nets/agent_default.json): sensor nodes for every
modality of the default island (detectors of gestalt, colour, extent and weight of the attended
object, the terrain, the attended object's position, the body), the motivational sensors and
need concepts, action concepts on their actuators, motor commands, modulator sensors and
actuators, signalling and the wheels; and empty feature, schema, object, affordance and
protocol spaces that fill with experience. No object, route or map is built in.

Run ``python -m core.agents.build`` to rewrite the shipped file.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from core.nodenet import Nodenet
from core.nodenet.perception import Perception
from core.nodenet.persist import save_net

from .layout import ACTIONS, ensure_layout
from .motivation import MODULATORS

DEFAULT_NET = Path(__file__).resolve().parents[2] / "saved_nets" / "agent_default.json"


def island_gestalts() -> tuple[str, ...]:
    """The gestalts of the default island (the shipped net has a detector for each)."""
    from core.world import default_world

    return default_world().gestalts


def build_agent_net(
    seed: int = 0,
    gestalts: Sequence[str] | None = None,
    modalities: Sequence[str] | None = None,
    name: str = "agent_default",
) -> Nodenet:
    """A fresh agent net with the fixed structure an Agent needs (and nothing learned):
    detectors for ``modalities`` (default all: gestalt, colour, extent, weight; fewer for an
    ablation) and the gestalts of ``gestalts`` (default: the island's)."""
    net = Nodenet(seed=seed, name=name)
    gs = island_gestalts() if gestalts is None else tuple(gestalts)
    ids = ensure_layout(net, gs, modalities)
    ensure_motor(net, ids)
    Perception(net, nodespace=ids["perception"], standing=True, instantiate=False)
    return net


def ensure_motor(net: Nodenet, ids: dict[str, str]) -> dict[str, str]:
    """Command registers -> actuators for single actions (returns action -> register uid), and
    the modulator sensors and actuators; what exists already is kept."""
    ns = ids["actions"]
    cmd: dict[str, str] = {}
    for k, a in enumerate((*ACTIONS, "focus", "probe")):
        found = net.find_nodes(f"cmd.{a}", ns)
        if not found:
            r = net.create_node("register", ns, name=f"cmd.{a}", position=(100.0 * k, 150.0))
            m = net.create_node(
                "actuator",
                ns,
                name=f"out.{a}",
                position=(100.0 * k, 250.0),
                params={"datatarget": a},
            )
            net.create_link(r, "gen", m, "gen")
            if a in ACTIONS:  # the action concept rests on its actuator
                net.create_link(ids[f"act.{a}"], "sub", m, "gen")
            found = [r]
        cmd[a] = found[0]
    mot = ids["motivation"]
    for k, m in enumerate(MODULATORS):
        if not net.find_nodes(f"sense.mod.{m}", mot):
            net.create_node(
                "sensor",
                mot,
                name=f"sense.mod.{m}",
                position=(400.0, 80.0 * k),
                params={"datasource": f"mod.{m}"},
            )
            net.create_node(
                "actuator",
                mot,
                name=f"set.mod.{m}",
                position=(600.0, 80.0 * k),
                params={"datatarget": f"mod.{m}", "datasource": f"mod.{m}"},
            )
    return cmd


def main(path: Path = DEFAULT_NET) -> Path:
    save_net(build_agent_net(), path)
    return path


if __name__ == "__main__":
    print(main())
