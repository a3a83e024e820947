"""Random scripts for the differential tests, and one runner per mechanism."""

from __future__ import annotations

from typing import Any

from core.nodenet import Nodenet
from core.nodenet import script_module as sm
from core.nodenet.scripts import FormalExecutor, Script, build_net, outcome, request, run_until_done


def random_script(
    rng: Any, max_depth: int = 3, top_kind: str | None = None, heads: tuple[int, int] = (2, 2)
) -> tuple[Script, dict[str, float]]:
    """Sequences, alternatives, conjunctions, converging chains (``heads`` heads por-linked
    into one join, which may have a tail) and leaves with conditions or actions; the top's
    construct is ``top_kind`` when given."""
    s = Script(top="o0")
    values: dict[str, float] = {}
    counter = [0]

    def new(prefix: str) -> str:
        counter[0] += 1
        return f"{prefix}{counter[0]}"

    def grow(o: str, depth: int) -> None:
        kinds = ["leaf"] if depth >= max_depth else ["leaf", "seq", "alt", "conj", "conv"]
        kind = top_kind if depth == 0 and top_kind else rng.choice(kinds)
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
        n = rng.randint(*heads) if kind == "conv" else rng.randint(2, 3)
        kids = [new("o") for _ in range(n)]
        s.contains[o] = kids
        if kind == "conv":  # heads -> join (-> tail): e.g. a -> z and b -> z
            join = new("o")
            kids.append(join)
            s.succ += [(h, join) for h in kids[:-1]]
            if rng.random() < 0.5:
                tail = new("o")
                kids.append(tail)
                s.succ.append((join, tail))
        elif kind == "seq":
            s.succ += list(zip(kids, kids[1:], strict=False))
        elif kind == "conj":
            s.conj += [(a, b) for i, a in enumerate(kids) for b in kids[i + 1 :]]
        for k in kids:
            grow(k, depth + 1)

    grow("o0", 0)
    return s, values


def converging_with_blocked_head(rng: Any) -> tuple[Script, dict[str, float], list[str]]:
    """A random script whose top holds a converging chain (2-3 heads -> join, maybe a tail)
    with every head but one inhibited from outside (sometimes all of them); returns the
    script, the values and the blocked heads.

    The shape that once left request/confirm nodes waiting forever: the join can never start
    (a predecessor never runs), and the remaining head waited for it instead of reporting."""
    s, values = random_script(rng, max_depth=2, top_kind="conv", heads=(2, 3))
    join = next(o for o in s.contains[s.top] if len(s.preds(o)) > 1)
    hs = s.preds(join)
    keep = rng.choice([*hs, None])  # None: every head blocked (then the top fails)
    return s, values, [h for h in hs if h != keep]


def random_blocked(rng: Any, s: Script, p: float = 0.15) -> list[str]:
    """Options inhibited from outside the script (never the top).

    Never a converging chain's join or what follows it: that would leave the chain's heads
    as separate chain ends in one parent, where the formal rules race R3 (a chain end is
    accomplished) against R4 (a part failed) and the outcome depends on each mechanism's
    timing, not on the script. For the same reason converging chains have two heads here:
    blocking one leaves exactly one chain."""
    after_join = {o for o in s.options if len(s.preds(o)) > 1}
    grew = True
    while grew:
        grew = False
        for a, b in s.succ:
            if a in after_join and b not in after_join:
                after_join.add(b)
                grew = True
    return [o for o in s.options[1:] if o not in after_join and rng.random() < p]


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
