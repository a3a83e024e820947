"""Hierarchical scripts (paper §3.3): the formal model, its executor, and its node-net mapping.

A script is a graph of options, conditions and actions. ``FormalExecutor`` applies the paper's
transition rules literally (docs/scripts.md lists each rule and the gaps filled);
``build_net`` maps a script onto a node net of concept nodes (run by the script-execution
module) or of request/confirm nodes. ``script_state``/``script_states``/``node_in_state`` read
the execution state of any node at any step.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

from . import builders
from .errors import NodenetError
from .net import Nodenet
from .recon import STATES as RECON_STATES
from .recon import TYPE_NAME as RECON
from .recon import recon_state, recon_states

OPTION_STATES: tuple[str, ...] = ("inactive", "intended", "active", "accomplished", "failed")
ALL_STATES: tuple[str, ...] = tuple(dict.fromkeys(OPTION_STATES + RECON_STATES))
# The outcome of an option, named in either vocabulary.
SUCCESS = {"accomplished", "confirmed"}
FAILURE = {"failed"}


@dataclass
class Script:
    """Options O, conditions C, actions A and the relations of §3.3.

    ``contains[o]`` are the options part-of ``o``; ``succ`` pairs (o1, o2) mean o2 follows
    o1; ``conj`` / ``alt`` pairs are and / or (symmetric); ``conditions[o]`` and
    ``actions[o]`` name the conditions/actions ``o`` is activated by; ``macros[o]`` is an
    option used as ``o``'s body (mapped to exp links).
    """

    top: str
    contains: dict[str, list[str]] = field(default_factory=dict)
    succ: list[tuple[str, str]] = field(default_factory=list)
    conj: list[tuple[str, str]] = field(default_factory=list)
    alt: list[tuple[str, str]] = field(default_factory=list)
    conditions: dict[str, list[str]] = field(default_factory=dict)
    actions: dict[str, list[str]] = field(default_factory=dict)
    macros: dict[str, str] = field(default_factory=dict)

    # ------------------------------------------------------------ derived relations
    @property
    def options(self) -> list[str]:
        """All options, top first, in first-mention order."""
        seen = dict.fromkeys([self.top])
        for p, cs in self.contains.items():
            seen.setdefault(p)
            for c in cs:
                seen.setdefault(c)
        for a, b in self.succ + self.conj + self.alt:
            seen.setdefault(a)
            seen.setdefault(b)
        for o, m in self.macros.items():
            seen.setdefault(o)
            seen.setdefault(m)
        for o in list(self.conditions) + list(self.actions):
            seen.setdefault(o)
        return list(seen)

    def parts(self, o: str) -> list[str]:
        """Options part-of ``o`` (a macro counts as a part)."""
        out = list(self.contains.get(o, []))
        if o in self.macros:
            out.append(self.macros[o])
        return out

    def parents(self, o: str) -> list[str]:
        """Options that have ``o`` as a part."""
        return [p for p in self.options if o in self.parts(p)]

    def preds(self, o: str) -> list[str]:
        """Options directly before ``o`` in a succession."""
        return [a for a, b in self.succ if b == o]

    def succs(self, o: str) -> list[str]:
        """Options directly after ``o`` in a succession."""
        return [b for a, b in self.succ if a == o]

    def partners(self, o: str) -> list[str]:
        """Options in a conjunction with ``o``."""
        return [b for a, b in self.conj if a == o] + [a for a, b in self.conj if b == o]

    def in_conj(self, o: str) -> bool:
        """Whether ``o`` is in a conjunction."""
        return any(o in pair for pair in self.conj)

    def in_succ(self, o: str) -> bool:
        """Whether ``o`` is in a succession."""
        return any(o in pair for pair in self.succ)

    def leaves(self) -> list[str]:
        """Every condition and action of every option."""
        return [c for o in self.options for c in self.conditions.get(o, [])] + [
            a for o in self.options for a in self.actions.get(o, [])
        ]

    # ------------------------------------------------------------ validation
    def validate(self) -> None:
        """Raise :class:`NodenetError` unless the script is well formed (§3.3 restriction)."""
        opts = self.options
        names = set(opts)
        leaves = set(self.leaves())
        clash = names & leaves
        if clash:
            raise NodenetError(f"names used both as option and condition/action: {sorted(clash)}")
        for o in list(self.conditions) + list(self.actions):
            if o not in names:
                raise NodenetError(f"conditions/actions given for unknown option {o!r}")
        if self.parents(self.top):
            raise NodenetError(f"the top option {self.top!r} cannot be part of another option")
        for p in opts:
            ps = self.parts(p)
            if len(set(ps)) != len(ps):
                raise NodenetError(f"option {p!r} contains the same option twice")
        self._check_acyclic("part-of", {o: self.parts(o) for o in opts})
        self._check_acyclic("succ", {o: self.succs(o) for o in opts})
        for rel, pairs in (("and", self.conj), ("or", self.alt), ("succ", self.succ)):
            for a, b in pairs:
                if a == b:
                    raise NodenetError(f"{rel}({a}, {b}): an option cannot relate to itself")
                common = set(self.parents(a)) & set(self.parents(b))
                if not common:
                    raise NodenetError(
                        f"{rel}({a}, {b}) violates the restriction of §3.3: "
                        "both must be part of a common option"
                    )
        for a, b in self.alt:
            if (a, b) in self.succ or (b, a) in self.succ or a in self.partners(b):
                raise NodenetError(f"or({a}, {b}) contradicts a succ or and relation")
        for o in opts:
            if self.in_conj(o) and self.in_succ(o):
                raise NodenetError(
                    f"option {o!r} is both in a conjunction and a succession; "
                    "express the conjunction as converging chains instead"
                )
        unreachable = set(opts) - self._reachable()
        if unreachable:
            raise NodenetError(f"options not part of the top option: {sorted(unreachable)}")

    def _reachable(self) -> set[str]:
        seen, todo = set(), [self.top]
        while todo:
            o = todo.pop()
            if o not in seen:
                seen.add(o)
                todo.extend(self.parts(o))
        return seen

    @staticmethod
    def _check_acyclic(rel: str, edges: Mapping[str, list[str]]) -> None:
        color: dict[str, int] = {}

        def visit(u: str, path: list[str]) -> None:
            color[u] = 1
            for v in edges.get(u, []):
                if color.get(v) == 1:
                    raise NodenetError(f"cycle in {rel}: {' -> '.join(path + [u, v])}")
                if v not in color:
                    visit(v, path + [u])
            color[u] = 2

        for u in edges:
            if u not in color:
                visit(u, [])


def conj_groups(script: Script, members: Iterable[str]) -> list[list[str]]:
    """The conjunctions (connected by and) among ``members``."""
    members = list(members)
    left, out = set(members), []
    for m in members:
        if m not in left:
            continue
        group, todo = [], [m]
        while todo:
            x = todo.pop()
            if x in left:
                left.discard(x)
                group.append(x)
                todo.extend(p for p in script.partners(x) if p in left)
        if len(group) > 1:
            out.append(group)
    return out


class FormalExecutor:
    """Applies the option-state rules of §3.3 synchronously, one step at a time.

    ``values`` maps conditions/actions to their value: > 0 true (success), < 0 failed,
    0 undecided. Undecided conditions fail an option after ``wait`` steps (a gap of the paper).
    Options in ``blocked`` never become intended (inhibited from outside the script) and do
    not count as parts of their parents.
    """

    def __init__(
        self,
        script: Script,
        values: Mapping[str, float] | Callable[[str, int], float],
        wait: int = 10,
        blocked: Iterable[str] = (),
    ) -> None:
        script.validate()
        if isinstance(wait, bool) or not isinstance(wait, int) or wait < 1:
            raise NodenetError(f"wait must be a whole number of steps >= 1, got {wait!r}")
        self.script = script
        self._values = values
        self.wait = wait
        self.blocked = set(blocked)
        unknown = self.blocked - set(script.options)
        if unknown:
            raise NodenetError(f"blocked options are not in the script: {sorted(unknown)}")
        opts = script.options
        self.states: dict[str, str] = dict.fromkeys(opts, "inactive")
        self.timer: dict[str, int] = dict.fromkeys(opts, 0)
        self.requested = False
        self.step_count = 0
        self.history: list[dict[str, str]] = []
        s = script
        # options behind a blocked predecessor can never start: unavailable like blocked ones
        cut = set(self.blocked)
        grew = True
        while grew:
            grew = False
            for a, b in s.succ:
                if a in cut and b not in cut:
                    cut.add(b)
                    grew = True
        self.unavailable = cut
        self._had_parts = {o: bool(s.parts(o)) for o in opts}
        self._parts = {o: [p for p in s.parts(o) if p not in cut] for o in opts}
        self._parents = {o: s.parents(o) for o in opts}
        self._preds = {o: s.preds(o) for o in opts}
        # a chain ends before a blocked element (its successors can never start)
        self._succs = {o: [x for x in s.succs(o) if x not in cut] for o in opts}
        self._groups = {o: conj_groups(s, self._parts[o]) for o in opts}
        # conjunction members among the parts that are not blocked (a blocked partner is
        # removed from its conjunction, as in the net mechanisms)
        self._in_conj = {p for o in opts for g in self._groups[o] for p in g}
        self._free = {
            o: [p for p in self._parts[o] if p not in self._in_conj and not s.in_succ(p)]
            for o in opts
        }
        self._leaves = {o: s.conditions.get(o, []) + s.actions.get(o, []) for o in opts}

    def value(self, name: str) -> float:
        """The current value of a condition or action's feedback."""
        v = self._values(name, self.step_count) if callable(self._values) else self._values[name]
        return float(v)

    def start(self) -> None:
        """Request the top option (it becomes intended in the next step)."""
        self.requested = True

    def stop(self) -> None:
        """Stop requesting the top option (it and its parts become inactive)."""
        self.requested = False

    @property
    def outcome(self) -> str:
        """The top option's state."""
        return self.states[self.script.top]

    def step(self) -> dict[str, str]:
        """One step of the formalism (rules R1-R5, docs/scripts.md); returns every option's state."""
        prev = self.states
        new = dict(prev)
        s = self.script
        for o, st in prev.items():
            if st == "inactive":
                # R1: intended when part of an active option (the top: when requested)
                if o in self.blocked:
                    continue
                if (o == s.top and self.requested) or any(
                    prev[p] == "active" for p in self._parents[o]
                ):
                    new[o] = "intended"
            elif st == "intended":
                # R2: active when no predecessor is not accomplished
                if all(prev[q] == "accomplished" for q in self._preds[o]):
                    new[o] = "active"
                    self.timer[o] = 0
            elif st == "active":
                new[o] = self._active_rule(o, prev)
        if not self.requested:
            new[s.top] = "inactive"
        # R5: parts of an option that stops being active become inactive (unless part of
        # another active option); this cascades down the hierarchy within the step.
        todo = [o for o in prev if prev[o] == "active" and new[o] != "active"]
        while todo:
            p = todo.pop()
            for c in self._parts_all(p):
                if new[c] != "inactive" and not any(new[q] == "active" for q in self._parents[c]):
                    was_active = new[c] == "active" or prev[c] == "active"
                    new[c] = "inactive"
                    if was_active:
                        todo.append(c)
        self.states = new
        self.step_count += 1
        self.history.append(dict(new))
        return new

    def _parts_all(self, o: str) -> list[str]:
        return self.script.parts(o)

    def _active_rule(self, o: str, prev: Mapping[str, str]) -> str:
        vals = [self.value(c) for c in self._leaves[o]]
        parts = self._parts[o]
        # R4 (condition): a condition or action reports failure
        if any(v < 0 for v in vals):
            return "failed"
        if self._had_parts[o] and not parts:
            return "failed"  # gap: every part is blocked, nothing can be executed
        parts_ok = self._parts_accomplished(o, prev)
        if parts_ok and all(v > 0 for v in vals):
            return "accomplished"  # R3
        # R4 (parts)
        free = self._free[o]
        if free:
            if all(prev[p] == "failed" for p in free):
                return "failed"
        elif parts and any(prev[p] == "failed" for p in parts):
            return "failed"
        # gap: undecided conditions fail after ``wait`` steps (counted once parts are done)
        if parts_ok:
            self.timer[o] += 1
            if self.timer[o] >= self.wait:
                return "failed"
        return "active"

    def _parts_accomplished(self, o: str, prev: Mapping[str, str]) -> bool:
        parts = self._parts[o]
        if not parts:
            return True  # gap: an option without parts is decided by its conditions alone
        for g in self._groups[o]:
            if all(prev[p] == "accomplished" for p in g):
                return True
        for p in parts:
            if p in self._in_conj or prev[p] != "accomplished":
                continue
            # gap: "no predecessors that are not accomplished" would let a chain's head
            # finish it; only the end of a chain (no successor) finishes its parent.
            if not self._succs[p] and all(prev[q] == "accomplished" for q in self._preds[p]):
                return True
        return False

    def run(self, max_steps: int = 1000) -> str:
        """Start and step until the top option is accomplished or failed; return its state."""
        self.start()
        for _ in range(max_steps):
            self.step()
            if self.outcome in ("accomplished", "failed"):
                return self.outcome
        raise NodenetError(f"script did not finish within {max_steps} steps")


# ---------------------------------------------------------------------------- mapping
@dataclass
class ScriptNet:
    """Where a script was built: option/condition/action name -> node uid."""

    script: Script
    kind: str
    uids: dict[str, str]
    source: str  # the register whose activation requests the top option

    def uid(self, name: str) -> str:
        """The net uid of the script element called ``name``."""
        return self.uids[name]


SPACING = 100.0  # between neighbouring nodes of a script's drawing
SOURCE, INHIBITOR = "\0source", "\0inhibitor"  # keys of the two registers in a layout


def script_layout(script: Script, x0: float = 0.0) -> dict[str, tuple[float, float]]:
    """Where :func:`build_net` puts each node, so every node of the drawing can be seen and
    clicked: the part-of tree top-down (the top highest, each option centred over its
    parts, leaves side by side from ``x0``), an option's sensors and actuators side by side
    below it, the request source left of the top and the inhibitor below the source. A
    condition or action shared by several options sits under the first."""
    at: dict[str, tuple[float, float]] = {}
    slot = [x0]

    def place(o: str, depth: int, seen: frozenset[str]) -> float:
        kids = [p for p in script.contains.get(o, []) if p not in seen and p not in at]
        y = 0.0 - 1.5 * SPACING * depth  # 0.0 - : never -0.0 in files
        if not kids:
            x = slot[0]
            slot[0] += SPACING
        else:
            xs = [place(p, depth + 1, seen | {o}) for p in kids]
            x = (xs[0] + xs[-1]) / 2
        at[o] = (x, y)
        return x

    place(script.top, 0, frozenset())
    for o in script.options:  # options outside the top's tree: a row to the right
        if o not in at:
            place(o, 0, frozenset())
    for o in script.options:
        ox, oy = at[o]
        leaves = [n for n in (*script.conditions.get(o, []), *script.actions.get(o, []))]
        leaves = [n for n in dict.fromkeys(leaves) if n not in at]
        for k, n in enumerate(leaves):
            at[n] = (ox + 0.45 * SPACING * (k - (len(leaves) - 1) / 2), oy - 0.75 * SPACING)
    ty = at[script.top][1]
    left = min(x for x, _ in at.values())
    at[SOURCE] = (left - SPACING, ty)
    at[INHIBITOR] = (left - SPACING, ty - SPACING)
    return at


def _right_of(net: Nodenet, ns: str) -> float:
    """Where a new drawing starts in node space ``ns``: right of the nodes it has."""
    uids = net.nodes(ns)
    if not uids:
        return 0.0
    return max(net.node(u).position[0] for u in uids) + 2 * SPACING


def build_net(
    script: Script,
    net: Nodenet,
    kind: str = "recon",
    nodespace: str | None = None,
    conjunction: str = "clique",
    wait: int = 10,
    blocked: Iterable[str] = (),
    prefix: str = "",
) -> ScriptNet:
    """Map ``script`` onto ``net`` (§3.3): options -> concept (or recon) nodes, part-of ->
    sub/sur, succ -> por/ret, conditions -> sensors, actions -> actuators (gen links), macros
    -> exp (sub in recon nets), and conjunctions as fig. 7c cliques or 7a weights.

    Conditions and actions read DataSources of their own name; actions write a DataTarget of
    that name. A register ``source`` requests the top (recon) or triggers the module (concept):
    set its output with :func:`request`. ``blocked`` options get an inhibitory link from an
    ``inhibitor`` register.
    """
    script.validate()
    if isinstance(wait, bool) or not isinstance(wait, int) or wait < 1:
        raise NodenetError(f"wait must be a whole number of steps >= 1, got {wait!r}")
    if kind not in ("recon", "concept"):
        raise NodenetError(f"kind must be 'recon' or 'concept', not {kind!r}")
    if conjunction not in ("clique", "weights"):
        raise NodenetError(f"conjunction must be 'clique' or 'weights', not {conjunction!r}")
    ns = nodespace if nodespace is not None else net.root
    node_type = RECON if kind == "recon" else "concept"
    at = script_layout(script, _right_of(net, ns))
    uids: dict[str, str] = {}
    for o in script.options:
        params = {"wait": wait} if kind == "recon" else None
        uids[o] = net.create_node(node_type, ns, name=prefix + o, position=at[o], params=params)
    for o in script.options:
        parts = script.contains.get(o, [])
        groups = conj_groups(script, parts)
        in_group = {p for g in groups for p in g}
        if conjunction == "weights" and groups:
            if len(groups) != 1 or in_group != set(parts):
                raise NodenetError(
                    f"option {o!r}: the weights encoding (fig. 7a) needs all parts of the "
                    "option to form one conjunction"
                )
            builders.conjunction_weights(net, uids[o], [uids[p] for p in parts])
        else:
            builders.partonomy(net, uids[o], [uids[p] for p in parts])
            for g in groups:
                for i, a in enumerate(g):
                    for b in g[i + 1 :]:
                        builders.link_pair(net, uids[a], uids[b], "por")
                        builders.link_pair(net, uids[b], uids[a], "por")
        if o in script.macros:
            builders.macro(net, uids[o], uids[script.macros[o]])
    for a, b in script.succ:
        builders.link_pair(net, uids[a], uids[b], "por")
    leaf_uids: dict[str, str] = {}
    for o in script.options:
        for c in script.conditions.get(o, []):
            if c not in leaf_uids:
                leaf_uids[c] = net.create_node(
                    "sensor", ns, name=prefix + c, position=at[c], params={"datasource": c}
                )
            net.create_link(leaf_uids[c], "gen", uids[o], "gen")
        for a in script.actions.get(o, []):
            if a not in leaf_uids:
                leaf_uids[a] = net.create_node(
                    "actuator", ns, name=prefix + a, position=at[a], params={"datatarget": a}
                )
            net.create_link(uids[o], "gen", leaf_uids[a], "gen")
            net.create_link(leaf_uids[a], "gen", uids[o], "gen")
    uids.update(leaf_uids)
    source = net.create_node("register", ns, name=prefix + "source", position=at[SOURCE])
    net.create_link(source, "gen", source, "gen")
    if kind == "recon":
        net.create_link(source, "gen", uids[script.top], "sub")
    blocked = list(blocked)
    if blocked:
        inhib = net.create_node("register", ns, name=prefix + "inhibitor", position=at[INHIBITOR])
        net.create_link(inhib, "gen", inhib, "gen")
        for b in blocked:
            slot = "sub" if kind == "recon" else "gen"
            net.create_link(inhib, "gen", uids[b], slot, weight=-2.0)
        net.set_gate_output(inhib, "gen", 1.0)
        uids["inhibitor"] = inhib
    return ScriptNet(script=script, kind=kind, uids=uids, source=source)


def request(net: Nodenet, source: str, on: bool = True) -> None:
    """Switch a request source (a self-looped register) on or off."""
    net.set_gate_output(source, "gen", 1.0 if on else 0.0)


# ---------------------------------------------------------------------------- state API
def script_state(net: Nodenet, uid: str) -> str:
    """The execution state of node ``uid`` after the last step.

    Recon nodes report their request/confirm state; options run by a script-execution
    module report the module's option state; any other node is ``inactive``.
    """
    with net.lock:
        info = net.node(uid)
        if info.type == RECON:
            return recon_state(net, uid)
        from .script_module import module_states  # the module imports this file's model

        return module_states(net).get(uid, "inactive")


def script_states(net: Nodenet) -> dict[str, str]:
    """The execution state of every node in scripts (recon nodes and module-run options)."""
    with net.lock:
        from .script_module import module_states

        out = module_states(net)
        out.update(recon_states(net))
        return out


def check_state(state: str) -> str:
    if state not in ALL_STATES:
        raise NodenetError(f"unknown script state {state!r}; known: {', '.join(ALL_STATES)}")
    return state


def node_in_state(net: Nodenet, uid: str, state: str) -> bool:
    """True if node ``uid`` is in ``state`` (a stop condition for the runner)."""
    check_state(state)
    return script_state(net, uid) == state


def stop_when(uid: str, state: str) -> Callable[[Nodenet], bool]:
    """A runner stop condition: ``callable(net) -> bool`` true once ``uid`` is in ``state``."""
    check_state(state)
    return lambda net: node_in_state(net, uid, state)


def run_until_done(net: Nodenet, uid: str, max_steps: int = 2000) -> tuple[str, int]:
    """Step until ``uid`` is confirmed/accomplished or failed; return (state, steps)."""
    for k in range(1, max_steps + 1):
        net.step()
        st = script_state(net, uid)
        if st in SUCCESS or st in FAILURE:
            return st, k
    raise NodenetError(f"node {uid} undecided after {max_steps} steps")


def outcome(state: str) -> str:
    """'success' or 'failure' for a final state of either mechanism."""
    if state in SUCCESS:
        return "success"
    if state in FAILURE:
        return "failure"
    raise NodenetError(f"state {state!r} is not an outcome")


def set_values(net: Nodenet, values: Mapping[str, float]) -> None:
    """Set condition DataSources (and action feedback) of a mapped script."""
    net.set_datasources({k: float(v) for k, v in values.items()})


__all__ = [
    "ALL_STATES",
    "FAILURE",
    "OPTION_STATES",
    "SUCCESS",
    "FormalExecutor",
    "Script",
    "ScriptNet",
    "build_net",
    "node_in_state",
    "outcome",
    "request",
    "run_until_done",
    "script_state",
    "script_states",
    "stop_when",
]
