"""Small nets for the script tests."""

from __future__ import annotations

from core.nodenet import Nodenet
from core.nodenet.scripts import Script, ScriptNet, build_net, request, script_state


def make(
    script: Script, values: dict[str, float], kind: str = "recon", **kw: object
) -> tuple[Nodenet, ScriptNet]:
    net = Nodenet(seed=kw.pop("seed", 0))  # type: ignore[arg-type]
    sn = build_net(script, net, kind=kind, **kw)  # type: ignore[arg-type]
    net.set_datasources(values)
    return net, sn


def trace(net: Nodenet, sn: ScriptNet, names: list[str], steps: int) -> dict[str, list[str]]:
    """Request the top and record the state of each named option after every step."""
    request(net, sn.source)
    out: dict[str, list[str]] = {n: [] for n in names}
    for _ in range(steps):
        net.step()
        for n in names:
            out[n].append(script_state(net, sn.uid(n)))
    return out


def abbreviate(states: list[str]) -> str:
    code = {
        "inactive": "-",
        "requested": "r",
        "requesting": "R",
        "waiting": "W",
        "confirmed": "C",
        "failed": "F",
        "intended": "i",
        "active": "A",
        "accomplished": "C",
    }
    return "".join(code[s] for s in states)
