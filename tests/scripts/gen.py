"""Random scripts for the differential tests, and one runner per mechanism."""

from __future__ import annotations

from typing import Any

from core.nodenet import Nodenet
from core.nodenet import script_module as sm
from core.nodenet.scripts import FormalExecutor, Script, build_net, outcome, request, run_until_done


def random_script(rng: Any, max_depth: int = 3) -> tuple[Script, dict[str, float]]:
    """Sequences, alternatives, conjunctions and leaves with conditions or actions."""
    s = Script(top="o0")
    values: dict[str, float] = {}
    counter = [0]

    def new(prefix: str) -> str:
        counter[0] += 1
        return f"{prefix}{counter[0]}"

    def grow(o: str, depth: int) -> None:
        kind = rng.choice(["leaf"] if depth >= max_depth else ["leaf", "seq", "alt", "conj"])
        if kind == "leaf":
            if rng.random() < 0.3:
                a = new("act")
                s.actions[o] = [a]
                values[a] = rng.choice([1.0, 1.0, -1.0, 0.0])
            else:
                cs = [new("c") for _ in range(rng.randint(1, 2))]
                s.conditions[o] = cs
                for c in cs:
                    values[c] = rng.choice([1.0, 1.0, 1.0, -1.0, 0.0])
            return
        kids = [new("o") for _ in range(rng.randint(2, 3))]
        s.contains[o] = kids
        if kind == "seq":
            s.succ += list(zip(kids, kids[1:], strict=False))
        elif kind == "conj":
            s.conj += [(a, b) for i, a in enumerate(kids) for b in kids[i + 1 :]]
        for k in kids:
            grow(k, depth + 1)

    grow("o0", 0)
    return s, values


def random_blocked(rng: Any, s: Script, p: float = 0.15) -> list[str]:
    """Options inhibited from outside the script (never the top)."""
    return [o for o in s.options[1:] if rng.random() < p]


def run_formal(s: Script, values: dict[str, float], wait: int = 3, blocked: Any = ()) -> str:
    return outcome(FormalExecutor(s, values, wait=wait, blocked=blocked).run(max_steps=5000))


def run_recon(
    s: Script,
    values: dict[str, float],
    wait: int = 3,
    conj: str = "clique",
    blocked: Any = (),
    dtype: str = "float64",
) -> str:
    net = Nodenet(seed=0, dtype=dtype)
    sn = build_net(s, net, kind="recon", wait=wait, conjunction=conj, blocked=blocked)
    net.set_datasources(values)
    request(net, sn.source)
    return outcome(run_until_done(net, sn.uid(s.top), 5000)[0])


def run_module(
    s: Script,
    values: dict[str, float],
    wait: int = 3,
    conj: str = "clique",
    seed: int = 0,
    blocked: Any = (),
    dtype: str = "float64",
) -> str:
    net = Nodenet(seed=seed, dtype=dtype)
    sn = build_net(s, net, kind="concept", wait=wait, conjunction=conj, blocked=blocked)
    net.set_datasources(values)
    sm.attach(net, sn.uid(s.top), sn.source, wait=wait)
    request(net, sn.source)
    st, _ = run_until_done(net, sn.uid(s.top), 5000)
    assert not net.native_errors, net.native_errors
    return outcome(st)
