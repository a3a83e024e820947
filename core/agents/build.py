"""Builds the default agent net (saved_nets/agent_default.json): the motivational sensors and
need concepts, action concepts, motor commands and modulator sensors/actuators, and empty
feature and protocol spaces that fill with experience. No route or map is built in.

Run ``python -m core.agents.build`` to rewrite the shipped file.
"""

from __future__ import annotations

from pathlib import Path

from core.nodenet import Nodenet
from core.nodenet.persist import save_net

from .memory import ACTIONS, ensure_layout
from .motivation import MODULATORS

DEFAULT_NET = Path(__file__).resolve().parents[2] / "saved_nets" / "agent_default.json"


def build_agent_net(seed: int = 0) -> Nodenet:
    """A fresh agent net with the fixed structure an Agent needs (and nothing learned)."""
    net = Nodenet(seed=seed, name="agent_default")
    ensure_motor(net, ensure_layout(net))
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
