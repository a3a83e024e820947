"""Nets an agent can be given: built-in reflex nets and the saved nets of a folder."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from core.nodenet import Nodenet
from core.world import ObjectKind

NONE = "none"
FORAGER = "forager:"  # + gestalt, e.g. "forager:mushroom"
SAVED = "file:"  # + file name in the nets folder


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
        """``none``, a forager for every edible gestalt, then the saved nets' files."""
        out = [NONE]
        for k in kinds:
            name = FORAGER + k.gestalt
            if k.eat is not None and name not in out:
                out.append(name)
        if self.nets_dir is not None and self.nets_dir.is_dir():
            out += [SAVED + p.name for p in sorted(self.nets_dir.glob("*.json"))]
        return out

    def make(self, name: str) -> Nodenet | None:
        """A fresh net for ``name`` (None for ``none``); raises ValueError if unknown."""
        if name == NONE:
            return None
        if name.startswith(FORAGER) and len(name) > len(FORAGER):
            return forager_net(name[len(FORAGER) :])
        if name.startswith(SAVED) and self.nets_dir is not None:
            fname = name[len(SAVED) :]
            path = self.nets_dir / fname
            if "/" in fname or "\\" in fname or not path.is_file():
                raise ValueError(f"no saved net {fname!r} in {self.nets_dir}")
            return _load(path)
        raise ValueError(f"unknown net {name!r} (use none, forager:<gestalt> or file:<name>)")


def _load(path: Path) -> Nodenet:
    from core.nodenet import persist

    return persist.load_net(path)


NetFactory = Callable[[str], Nodenet | None]
