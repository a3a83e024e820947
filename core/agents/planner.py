"""Planning on protocol memory (paper §4.3): first an automatism (a chain of strong links from
the current situation to a goal), then a limited breadth-first search that combines pieces of
earlier experience. The plan is a list of steps; core.agents.agent runs it as a script."""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from .memory import KEEP, ProtocolMemory


@dataclass(frozen=True)
class Step:
    """Do ``action`` in situation ``sit``; ``expect`` is the situation it should lead to
    (None for the final, goal action)."""

    sit: str
    action: str
    expect: str | None


@dataclass(frozen=True)
class Plan:
    """A plan: the steps to take and how it was found (``automatism`` or ``search``)."""

    steps: tuple[Step, ...]
    kind: str  # "automatism" or "search"
    expanded: int = 0  # situations the search looked at

    @property
    def actions(self) -> list[str]:
        """The plan's actions in order."""
        return [s.action for s in self.steps]


Avoid = Callable[[str], bool]


def _edges(
    mem: ProtocolMemory, sit: str, avoid: Avoid, min_strength: float
) -> list[tuple[str, str, str, float]]:
    """Remembered steps out of sit (strongest outcome per action), self-loops left out."""
    best: dict[str, tuple[str, str, str, float]] = {}
    here = _key(mem, sit)
    for a, do, nxt, w in mem.place_successors(sit):
        if _key(mem, nxt) == here or w < min_strength or avoid(do):
            continue
        if a not in best or w > best[a][3] or (w == best[a][3] and nxt < best[a][2]):
            best[a] = (a, do, nxt, w)
    return sorted(best.values(), key=lambda e: (-e[3], e[0]))


def _key(mem: ProtocolMemory, sit: str) -> tuple[tuple[int, int], int]:
    """Plans run over places (cell and ground): the situations remembered at one place share
    their ways on (objects there come and go, the place stays)."""
    s = mem.situation[sit]
    return s.place, s.ground


def _by_key(mem: ProtocolMemory, targets: Mapping[str, str]) -> dict[tuple, str]:
    out: dict[tuple, str] = {}
    for sit, a in targets.items():
        out.setdefault(_key(mem, sit), a)
    return out


def automatism(
    mem: ProtocolMemory,
    start: str,
    targets: Mapping[str, str],
    max_depth: int,
    avoid: Avoid = lambda do: False,
) -> Plan | None:
    """Follow the strongest link (>= KEEP) from ``start`` until a target situation; targets
    maps situation uid -> the final action to perform there."""
    goal = _by_key(mem, targets)
    sit, seen, steps = start, {_key(mem, start)}, []
    for _ in range(max_depth + 1):
        if _key(mem, sit) in goal:
            return Plan((*steps, Step(sit, goal[_key(mem, sit)], None)), "automatism")
        edges = [e for e in _edges(mem, sit, avoid, KEEP) if _key(mem, e[2]) not in seen]
        if not edges:
            return None
        a, _do, nxt, _w = edges[0]
        steps.append(Step(sit, a, nxt))
        seen.add(_key(mem, nxt))
        sit = nxt
    return None


def search(
    mem: ProtocolMemory,
    start: str,
    targets: Mapping[str, str],
    max_depth: int,
    budget: int = 5000,
    avoid: Avoid = lambda do: False,
) -> Plan | None:
    """Breadth-first search over remembered steps of any strength, at most ``max_depth`` steps
    long and ``budget`` situations expanded: the shortest chain to a target, or None."""
    if max_depth < 0 or budget < 1:
        raise ValueError("max_depth must be >= 0 and budget >= 1")
    goal = _by_key(mem, targets)
    # keyed by place; each place is represented by the first situation that reached it
    parent: dict[tuple, tuple[str, str, tuple] | None] = {_key(mem, start): None}
    rep = {_key(mem, start): start}
    depth = {_key(mem, start): 0}
    queue = deque([_key(mem, start)])
    expanded = 0
    while queue and expanded < budget:
        k = queue.popleft()
        sit = rep[k]
        expanded += 1
        if k in goal:
            steps = [Step(sit, goal[k], None)]
            cur = k
            while parent[cur] is not None:
                prev_sit, a, prev = parent[cur]  # type: ignore[misc]
                steps.append(Step(prev_sit, a, rep[cur]))
                cur = prev
            return Plan(tuple(reversed(steps)), "search", expanded)
        if depth[k] >= max_depth:
            continue
        for a, _do, nxt, _w in _edges(mem, sit, avoid, 0.0):
            nk = _key(mem, nxt)
            if nk not in parent:
                parent[nk] = (sit, a, k)
                rep[nk] = nxt
                depth[nk] = depth[k] + 1
                queue.append(nk)
    return None


def make_plan(
    mem: ProtocolMemory,
    start: str,
    targets: Mapping[str, str],
    max_depth: int,
    budget: int = 5000,
    avoid: Avoid = lambda do: False,
) -> Plan | None:
    """An automatism if there is one, else a searched plan, else None."""
    return automatism(mem, start, targets, max_depth, avoid) or search(
        mem, start, targets, max_depth, budget, avoid
    )
