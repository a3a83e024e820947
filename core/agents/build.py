"""Builds the default agent net (saved_nets/agent_default.json): the motivational sensors and
need concepts, action concepts, motor commands and modulator sensors/actuators, and empty
feature and protocol spaces that fill with experience. No route or map is built in.

Run ``python -m core.agents.build`` to rewrite the shipped file.
"""

from __future__ import annotations

from pathlib import Path

from core.nodenet import Nodenet
from core.nodenet.persist import save_net

DEFAULT_NET = Path(__file__).resolve().parents[2] / "saved_nets" / "agent_default.json"


def build_agent_net(seed: int = 0) -> Nodenet:
    """A fresh agent net with the fixed structure an Agent needs (and nothing learned)."""
    from .agent import Agent  # noqa: F401  (imports the motor layout below)
    from .memory import ensure_layout

    net = Nodenet(seed=seed, name="agent_default")
    ensure_layout(net)
    _motor(net)
    return net


def _motor(net: Nodenet) -> None:
    from .agent import Agent

    # Agent._ensure_motor creates the command registers and modulator actuators; reuse it.
    class _Shim(Agent):
        def __init__(self, net: Nodenet) -> None:
            from .memory import ProtocolMemory

            self.net = net
            self.memory = ProtocolMemory(net)

    _Shim(net)._ensure_motor()


def main(path: Path = DEFAULT_NET) -> Path:
    save_net(build_agent_net(), path)
    return path


if __name__ == "__main__":
    print(main())
