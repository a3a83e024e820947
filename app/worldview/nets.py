"""Nets an agent can be given: built-in reflex nets, the saved nets of a folder, and motivated
agents (core.agents: urges, modulators, protocol memory) running the default agent net or a
saved one."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from core.nodenet import Nodenet
from core.world import ObjectKind

NONE = "none"
FORAGER = "forager:"  # + gestalt, e.g. "forager:mushroom"
SAVED = "file:"  # + file name in the nets folder
MOTIVATED = "motivated:"  # + "default" (saved_nets/agent_default.json) or a saved net's file
MOTIVATED_DEFAULT = MOTIVATED + "default"
DEFAULT_FILE = "agent_default.json"


def forager_net(gestalt: str) -> Nodenet:
    """A reflex net that walks (grid moves) to the nearest seen ``gestalt`` and eats it.

    seen.<g>.dx drives move_east (+) and move_west (−), dy north/south; a sensor's gen gate is
    clipped to [−1, 1], so a move fires while the offset is at least half a cell (the
    adapter's threshold 0.5). ``present`` drives eat at 0.6: weaker than a far move, so the
    agent walks first and eats once it is within half a cell on both axes.
    """
    net = Nodenet(name=f"forager {gestalt}")
    src = f"seen.{gestalt}"

    def sensor(name: str, ds: str, x: float, y: float) -> str:
        return net.create_node("sensor", name=name, position=(x, y), params={"datasource": ds})

    def actuator(name: str, dt: str, x: float, y: float) -> str:
        return net.create_node("actuator", name=name, position=(x, y), params={"datatarget": dt})

    dx = sensor("dx", f"{src}.dx", -3, 3)
    dy = sensor("dy", f"{src}.dy", 0, 3)
    present = sensor("present", f"{src}.present", 3, 3)
    east, west = actuator("east", "move_east", -4.5, -3), actuator("west", "move_west", -2.5, -3)
    north = actuator("north", "move_north", -0.5, -3)
    south = actuator("south", "move_south", 1.5, -3)
    eat = actuator("eat", "eat", 4, -3)
    net.create_link(dx, "gen", east, "gen", 1.0)
    net.create_link(dx, "gen", west, "gen", -1.0)
    net.create_link(dy, "gen", north, "gen", 1.0)
    net.create_link(dy, "gen", south, "gen", -1.0)
    net.create_link(present, "gen", eat, "gen", 0.6)
    return net


class NetCatalogue:
    """Names of the nets agents can run, and how to make a fresh copy of each."""

    def __init__(self, nets_dir: Path | None = None) -> None:
        self.nets_dir = nets_dir

    def names(self, kinds: Sequence[ObjectKind]) -> list[str]:
        """``none``, a forager for every edible gestalt, the saved nets' files, then motivated
        agents: the default agent net and every saved net whose file name starts with agent."""
        out = [NONE]
        for k in kinds:
            name = FORAGER + k.gestalt
            if k.eat is not None and name not in out:
                out.append(name)
        saved = []
        if self.nets_dir is not None and self.nets_dir.is_dir():
            saved = [p.name for p in sorted(self.nets_dir.glob("*.json"))]
        out += [SAVED + n for n in saved]
        out.append(MOTIVATED_DEFAULT)
        # Saved agent nets (e.g. one an agent learned in and was saved from) by file name.
        out += [MOTIVATED + n for n in saved if n.startswith("agent") and n != DEFAULT_FILE]
        return out

    @staticmethod
    def motivated(name: str) -> bool:
        """Whether ``name`` runs as a core.agents Agent (motivation, memory, planning)."""
        return name.startswith(MOTIVATED)

    def make(self, name: str) -> Nodenet | None:
        """A fresh net for ``name`` (None for ``none``); raises ValueError if unknown."""
        if name == NONE:
            return None
        if name.startswith(FORAGER) and len(name) > len(FORAGER):
            return forager_net(name[len(FORAGER) :])
        if name == MOTIVATED_DEFAULT:
            from core.agents import DEFAULT_NET

            return _load(DEFAULT_NET)
        if name.startswith(MOTIVATED):
            name = SAVED + name[len(MOTIVATED) :]
        if name.startswith(SAVED) and self.nets_dir is not None:
            fname = name[len(SAVED) :]
            path = self.nets_dir / fname
            if "/" in fname or "\\" in fname or not path.is_file():
                raise ValueError(f"no saved net {fname!r} in {self.nets_dir}")
            return _load(path)
        raise ValueError(
            f"unknown net {name!r} (use none, forager:<gestalt>, file:<name> or motivated:<name>)"
        )


def _load(path: Path) -> Nodenet:
    from core.nodenet import persist

    return persist.load_net(path)


NetFactory = Callable[[str], Nodenet | None]
