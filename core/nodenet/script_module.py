"""The script-execution module (paper §3.3, fig. 9): a native module that climbs a script.

The module's ``sub`` gate is linked to the top option of a concept-node script (that link only
names the script). While its ``gen`` slot is triggered it runs the script depth first:

* the active option is marked by the module's ``focus`` link and gets activation through it;
  two steps later its parts show a pre-activation (sub link × the option's sub gate, plus any
  input from outside the script), which makes them *intended*; a part whose pre-activation is
  <= 0 (inhibited from outside) is blocked and skipped;
* conditions are the sensors gen-linked into the option; an action is an actuator the option
  gen-links to: it gets the option's activation while the option is focused, and the module
  waits ``wait`` steps for its gen gate to report success (> 0) or failure (< 0);
* parts are grouped into units (por-connected components); units are tried in order of
  pre-activation (ties: the net's seeded random generator) until the weighted confirmations
  exceed the option's θ (its sur gate's θ; 0 means "any unit"), and inside a unit the ready
  member (all por-predecessors done) with the highest pre-activation goes first;
* a failing unit makes the module backtrack to the next unit; the stack of frames (the
  backtracking positions) lives in the module's node state, so it is saved and restored.

The module's gen gate is +1 when the top option is accomplished, -1 when it failed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .errors import NodenetError
from .types import NodeType
from .view import NodeView

if TYPE_CHECKING:
    from .net import Nodenet

TYPE_NAME = "script_executor"
OPTION_STATES: tuple[str, ...] = ("inactive", "intended", "active", "accomplished", "failed")


def _parts(net: Nodenet, o: str) -> tuple[list[tuple[str, float]], dict[str, str]]:
    """Parts of option ``o`` with their weight ω (the part's sur link back, 1 if none), and
    the chain elements that are not sub-linked themselves, each mapped to its predecessor.

    Only the head of a sequence needs a sub link: the module follows its por links (the
    paper: it can find the parent of each element by parsing back along ret to the head).
    """
    out: list[tuple[str, float]] = []
    for li in net.outgoing_links(o):
        if li.gate not in ("sub", "exp") or li.weight <= 0.0:
            continue
        if net.node(li.target).type in ("sensor", "actuator"):
            continue
        out.append((li.target, _weight_back(net, li.target, o, li.gate)))
    chained: dict[str, str] = {}
    known = {p for p, _ in out}
    todo = [p for p, _ in out]
    while todo:
        p = todo.pop()
        for li in net.outgoing_links(p, "por"):
            t = li.target
            if t not in known and net.node(t).type not in ("sensor", "actuator"):
                known.add(t)
                chained[t] = p
                out.append((t, 1.0))
                todo.append(t)
    return out, chained


def _weight_back(net: Nodenet, part: str, o: str, gate: str) -> float:
    back = net.find_link(part, "sur" if gate == "sub" else "cat", o, "gen")
    return float(net.get_link_weights([back])[0]) if back is not None else 1.0


def _leaves(net: Nodenet, o: str) -> list[str]:
    """Sensors gen-linked into ``o`` and actuators ``o`` gen-links to."""
    out = [
        li.source
        for li in net.incoming_links(o, "gen")
        if li.gate == "gen" and net.node(li.source).type == "sensor"
    ]
    out += [
        li.target for li in net.outgoing_links(o, "gen") if net.node(li.target).type == "actuator"
    ]
    return out


def _preactivation(net: Nodenet, part: str, parent: str, script: set[str]) -> float:
    """What ``part`` receives from its focused ``parent``'s sub (or exp) link, plus what comes
    from outside the script (inhibition, bias).

    Inputs from other script nodes are left out: concept nodes joined by reciprocal links keep
    each other active after the focus has moved on, and that echo must neither order the parts
    nor cancel an inhibition. The part's own sensors and actuators are evaluated on their own.
    """
    total = 0.0
    for li in net.incoming_links(part, "gen"):
        src = li.source
        if src == parent and li.gate in ("sub", "exp"):
            total += li.weight * net.gate(src, li.gate)
        elif src not in script:
            total += li.weight * net.gate(src, li.gate)
    return total


def _script_nodes(net: Nodenet, top: str) -> list[str]:
    """Every node of the script: options reached by sub/exp/por links, with their sensors
    and actuators."""
    seen, todo = {top}, [top]
    while todo:
        o = todo.pop()
        for li in net.outgoing_links(o):
            if li.gate in ("sub", "exp", "por") and li.target not in seen:
                seen.add(li.target)
                if net.node(li.target).type not in ("sensor", "actuator"):
                    todo.append(li.target)
        for x in _leaves(net, o):
            seen.add(x)
    return sorted(seen)


def _por(net: Nodenet, members: set[str]) -> dict[str, list[str]]:
    """Predecessors inside ``members`` (mutual por pairs are partners, not predecessors)."""
    preds: dict[str, list[str]] = {m: [] for m in members}
    for m in members:
        for li in net.outgoing_links(m, "por"):
            t = li.target
            if t in members and t != m and net.find_link(t, "por", m, "gen") is None:
                preds[t].append(m)
    return preds


def _units(net: Nodenet, members: list[str]) -> list[list[str]]:
    """Por-connected components of ``members`` (in the given order)."""
    mset = set(members)
    adj: dict[str, set[str]] = {m: set() for m in members}
    for m in members:
        for li in net.outgoing_links(m, "por"):
            if li.target in mset and li.target != m:
                adj[m].add(li.target)
                adj[li.target].add(m)
    seen: set[str] = set()
    out = []
    for m in members:
        if m in seen:
            continue
        comp, todo = [], [m]
        while todo:
            x = todo.pop()
            if x not in seen:
                seen.add(x)
                comp.append(x)
                todo.extend(adj[x])
        out.append([x for x in members if x in comp])
    return out


def _pick(net: Nodenet, candidates: list[str], pre: dict[str, float]) -> str:
    """The candidate with the highest pre-activation; ties broken by the net's rng."""
    best = max(pre[c] for c in candidates)
    top = [c for c in candidates if pre[c] == best]
    if len(top) == 1:
        return top[0]
    return top[int(net.rng.integers(len(top)))]


class _Run:
    """One tick of the module: advances the frame stack by one step of execution."""

    def __init__(self, view: NodeView, net: Nodenet) -> None:
        self.view, self.net, self.st = view, net, view.state
        self.wait = int(view.params.get("wait", 10))

    def focus(self, target: str | None) -> None:
        """Point the module's single focus link at ``target`` (or remove it)."""
        me = self.view.uid
        links = self.net.outgoing_links(me, "focus")
        if target is not None and len(links) == 1 and links[0].target == target:
            return
        if links:
            self.net.delete_links([li.id for li in links])
        if target is not None:
            self.net.create_link(me, "focus", target, "gen", 1.0)

    def set(self, o: str, state: str) -> None:
        self.st["states"][o] = state

    def tick(self) -> None:
        stack = self.st["stack"]
        for _ in range(64):  # instantaneous transitions are chained; waiting ends the tick
            if not stack:
                return
            if self.advance(stack[-1]):
                return

    def advance(self, f: dict[str, Any]) -> bool:
        """Advance frame ``f``; True if this step is used up."""
        net, o, ph = self.net, f["o"], f["ph"]
        if ph == "focus":
            self.focus(o)
            self.set(o, "active")
            f["ph"], f["t"] = "pre", 2
            return True
        if ph == "pre":
            f["t"] -= 1
            if f["t"] > 0:
                return True
            parts, chained = _parts(net, o)
            f["has_parts"] = bool(parts)
            f["parts"] = [p for p, _ in parts]
            script = set(self.st["script"])
            pre = {p: _preactivation(net, p, o, script) for p, _ in parts if p not in chained}
            for p, _ in parts:  # a chain element without a sub link: its head's activation
                if p in chained:
                    pre[p] = pre[chained[p]]
            f["pre"] = pre
            f["w"] = {p: w for p, w in parts}
            live = [p for p, _ in parts if pre[p] > 0.0]
            for p in live:
                self.set(p, "intended")
            units = _units(net, live)
            units.sort(key=lambda u: -max(pre[m] for m in u))
            f["units"] = self._tie_break(units, pre)
            f["theta"] = net.gate_params(o, "sur")["theta"]
            f["conf"] = 0.0
            f["cur"] = None
            f["ph"], f["t"] = "cond", 0
            return False
        if ph == "cond":
            leaves = _leaves(net, o)
            vals = [net.gate(x, "gen") for x in leaves]
            if any(v < 0.0 for v in vals):
                return self.finish("failed")
            if all(v > 0.0 for v in vals):
                f["ph"] = "kids"
                return False
            f["t"] += 1
            if f["t"] >= self.wait:
                return self.finish("failed")
            return True
        if ph == "back":  # a part returned: the parent is the active option again
            self.focus(o)
            child, res = f.pop("ret")
            if res == "accomplished":
                f["cur"]["done"].append(child)
            else:  # backtrack: the unit failed, try the next one
                f["cur"] = None
                if self._decide(f):
                    return True
            f["ph"] = "kids"
            return True
        return self.children(f)

    def _tie_break(self, units: list[list[str]], pre: dict[str, float]) -> list[list[str]]:
        out: list[list[str]] = []
        rest = list(units)
        while rest:
            key = {id(u): max(pre[m] for m in u) for u in rest}
            best = max(key.values())
            tied = [u for u in rest if key[id(u)] == best]
            pick = tied[0] if len(tied) == 1 else tied[int(self.net.rng.integers(len(tied)))]
            out.append(pick)
            rest.remove(pick)
        return out

    def children(self, f: dict[str, Any]) -> bool:
        if not f["has_parts"]:
            return self.finish("accomplished")
        cur = f["cur"]
        if cur is None:
            if not f["units"]:
                return self.finish("failed")
            members = f["units"].pop(0)
            # predecessors among all parts: a member after a blocked one never becomes ready
            preds = _por(self.net, set(f["parts"]))
            f["cur"] = cur = {"members": members, "done": [], "preds": preds}
        ready = [
            m
            for m in cur["members"]
            if m not in cur["done"] and all(q in cur["done"] for q in cur["preds"][m])
        ]
        if ready:
            m = _pick(self.net, ready, f["pre"])
            self.st["stack"].append({"o": m, "ph": "focus", "t": 0})
            return False
        # the unit is finished: its weighted confirmations count (a blocked member ends it)
        f["cur"] = None
        if cur["done"]:
            f["conf"] += sum(f["w"][m] for m in cur["done"])
        return self._decide(f)

    def _decide(self, f: dict[str, Any]) -> bool:
        """Finish ``f`` if its confirmations exceed θ or can no longer do so."""
        if f["conf"] > f["theta"]:
            return self.finish("accomplished")
        possible = f["conf"] + sum(max(f["w"][m], 0.0) for u in f["units"] for m in u)
        if possible <= f["theta"]:
            return self.finish("failed")
        return False

    def finish(self, result: str) -> bool:
        """Pop the active frame with ``result``; the parent resumes in the next step, so every
        state is visible for at least one step."""
        stack = self.st["stack"]
        f = stack.pop()
        o = f["o"]
        self.set(o, result)
        # parts of an option that stops being active become inactive
        for p in f.get("w", {}):
            self._deactivate(p)
        if not stack:
            self.st["phase"] = "done"
            self.st["result"] = 1.0 if result == "accomplished" else -1.0
            self.focus(None)
            return True
        stack[-1]["ph"] = "back"
        stack[-1]["ret"] = [o, result]
        return True

    def _deactivate(self, o: str) -> None:
        states = self.st["states"]
        if states.get(o, "inactive") != "inactive":
            states[o] = "inactive"


def script_executor(view: NodeView, net: Nodenet) -> None:
    """Node function of the script-execution module."""
    st = view.state
    trig = view.slot("gen") > 0.0
    run = _Run(view, net)
    if not trig:
        if st.get("phase", "idle") != "idle":
            run.focus(None)
            st.clear()
            st["phase"] = "idle"
        return
    if st.get("phase", "idle") == "idle":
        tops = [li.target for li in net.outgoing_links(view.uid, "sub")]
        if len(tops) != 1:
            raise NodenetError(f"script module {view.uid} must sub-link exactly one top option")
        st.clear()
        st.update({"phase": "running", "top": tops[0], "result": 0.0, "states": {}})
        st["script"] = _script_nodes(net, tops[0])
        st["stack"] = [{"o": tops[0], "ph": "focus", "t": 0}]
        run.set(tops[0], "intended")
    if st["phase"] == "running":
        # after a restore the focus link may be stale: re-point it at the active frame
        if st["stack"] and st["stack"][-1]["ph"] != "focus":
            run.focus(st["stack"][-1]["o"])
        run.tick()
        view.set_gate("focus", 1.0)
    view.set_gate("gen", float(st.get("result", 0.0)))


def module_type() -> NodeType:
    """The ``script_executor`` node type (shipped: every net made from the registry has it)."""
    return NodeType(
        name=TYPE_NAME,
        slots=("gen",),
        gates=("gen", "sub", "focus"),
        kind="native",
        parameters={"wait": 10},
        function=script_executor,
        always_run=True,
        doc=(
            "Script-execution module (§3.3, fig. 9): sub-link it to a script's top option and "
            "trigger its gen slot; it climbs the script, marking the active option with its "
            "focus link. gen: +1 accomplished, -1 failed. Parameter wait: steps an action or "
            "condition may take."
        ),
    )


def install(net: Nodenet) -> None:
    """Register the script-execution module type in ``net`` if it lacks it (every net made
    from the shipped registry has it; kept for callers of the old API)."""
    if TYPE_NAME not in net.types:
        net.register_type(module_type())


def attach(net: Nodenet, top: str, trigger: str, wait: int = 10, name: str = "executor") -> str:
    """Create a module that runs the script whose top option is ``top``; ``trigger`` is a node
    whose gen gate starts it. Returns the module's uid."""
    if isinstance(wait, bool) or not isinstance(wait, int) or wait < 1:
        raise NodenetError(f"wait must be a whole number of steps >= 1, got {wait!r}")
    info = net.node(top)
    x, y = info.position  # above the top option it runs
    m = net.create_node(
        TYPE_NAME, info.nodespace, name=name, position=(x, y + 100.0), params={"wait": wait}
    )
    net.create_link(m, "sub", top, "gen", 1.0)
    net.create_link(trigger, "gen", m, "gen", 1.0)
    return m


def module_states(net: Nodenet) -> dict[str, str]:
    """Option states of every script-execution module in ``net`` (uid -> state)."""
    if TYPE_NAME not in net.types:
        return {}
    out: dict[str, str] = {}
    for m in net.nodes(type=TYPE_NAME):
        st = net.node_state(m)
        for uid, s in st.get("states", {}).items():
            if net.has_node(uid):
                out[uid] = s
    return out


def result(net: Nodenet, module: str) -> float:
    """+1 accomplished, -1 failed, 0 still running/idle."""
    return float(net.node_state(module).get("result", 0.0))
