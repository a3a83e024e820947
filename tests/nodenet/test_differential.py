"""Differential tests: the vectorised engine against the plain-loop reference stepper.

Random nets with every standard node type (plus two native modules), random gate parameters,
weights, activators, nested node spaces and DataSource values are stepped by both; random edits
between steps exercise the engine's incremental paths (pending links, CSR rebuilds, tombstones).
Each test runs in both number types. Both are compared after every step, from the same state
(the engine gets the reference's values after each comparison), within the rounding one step
may give: ``TOL`` (float64) or ``TOL32`` (float32) times a value's magnitude, the size of the
terms it is computed from (tests/nodenet/bounds.py; docs/semantics.md "Number type").
"""

from __future__ import annotations

import random

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.nodenet import Nodenet

from .bounds import Bounds
from .helpers import register_natives
from .reference import Reference

TOL = 1e-9  # float64: |engine - reference| <= TOL · (1 + M)
# float32 against the float64 reference, one step from equal state:
# |engine - reference| <= TOL32 · (1 + M), M the value's magnitude (tests/nodenet/bounds.py)
TOL32 = 1e-3
DTYPES = ("float64", "float32")
FACTS = ("threshold", "sigmoid", "tanh", "relu", "absolute", "step", "identity")
TYPES = ("register", "concept", "sensor", "actuator", "activator", "associator", "scaler", "clock")
FAST_TYPES = ("register", "concept", "activator", "associator")
# Mostly dyadic values: sums of them are exact in any order, so ties with θ (x == θ) really occur
# and are decided identically by both implementations; a few generic values break the grid.
GRID = [k / 4 for k in range(-8, 9)] + [0.3, -0.7, 1.1]
# float32 nets get only the dyadic values: sums of generic values round differently in float32
# and float64, so a tie with θ in one is a near miss in the other (a jump, not a rounding error)
DYADIC = GRID[:-3]
DS_NAMES = ("a", "b", "fb")
DT_NAMES = ("a", "b", "c", "")


class Twin:
    """An engine net and its reference copy, edited in lockstep."""

    def __init__(self, data: st.DataObject, fast: bool = False, dtype: str = "float64") -> None:
        self.data = data
        self.tol = TOL if dtype == "float64" else TOL32
        self.grid = GRID if dtype == "float64" else DYADIC
        self.grid_st = st.sampled_from(self.grid)
        # fast: only the parameters the engine's fast paths accept (copy types, threshold, θ = 0,
        # minimum <= 0), so that those paths are the ones compared
        self.fast = fast
        self.types = FAST_TYPES if fast else TYPES
        self.net = Nodenet(seed=0, dtype=dtype)
        register_natives(self.net)
        self.rng = random.Random(data.draw(st.integers(0, 2**32 - 1), label="seed"))
        # Copied from the empty net and mirrored from then on, so it sees every edit.
        self.ref = Reference.from_net(self.net)
        self.edits: list[str] = []

    def draw(self, strategy: st.SearchStrategy, label: str | None = None):  # noqa: ANN201
        return self.data.draw(strategy, label=label)

    # ------------------------------------------------------------------ random pieces
    def random_params(self, type_name: str) -> dict:
        if type_name == "sensor":
            return {"datasource": self.draw(st.sampled_from(DS_NAMES + ("",)))}
        if type_name == "actuator":
            return {
                "datatarget": self.draw(st.sampled_from(DT_NAMES)),
                "datasource": self.draw(st.sampled_from(("", "fb", "a"))),
            }
        if type_name == "activator":
            return {"gate_type": self.draw(st.sampled_from(self.net.gate_types))}
        if type_name == "associator":
            return {"rate": self.draw(st.sampled_from([0.1, 0.5, 1.0])), "max_weight": 1.5}
        if type_name == "scaler":
            return {"k": self.draw(self.grid_st)}
        return {}

    def random_gate_params(self) -> dict:
        lo, hi = sorted((self.draw(self.grid_st), self.draw(self.grid_st)))
        if self.fast:
            lo = min(lo, 0.0)
            amp = self.draw(st.sampled_from([0.0, 0.5, 1.0, 2.0, -1.0]))
            return {"minimum": lo, "maximum": hi, "amp": amp}
        out = {
            "theta": self.draw(self.grid_st),
            "minimum": lo,
            "maximum": hi,
            "amp": self.draw(st.sampled_from([0.0, 0.5, 1.0, 2.0, -1.0])),
            "fact": self.draw(st.sampled_from(FACTS)),
        }
        keys = self.draw(st.sets(st.sampled_from(sorted(out)), min_size=1))
        if "minimum" in keys or "maximum" in keys:  # keep min <= max whatever the old values
            keys |= {"minimum", "maximum"}
        return {k: out[k] for k in keys}

    def free_pairs(self) -> list[tuple[str, str, str, str]]:
        """All (source, gate, target, slot) combinations that have no link yet."""
        net = self.net
        nodes = net.nodes()
        taken = {(li.source, li.gate, li.target, li.slot) for li in map(net.link_info, net.links())}
        out = []
        for s in nodes:
            for g in net.node_type(s).gates:
                for t in nodes:
                    for sl in net.node_type(t).slots:
                        if (s, g, t, sl) not in taken:
                            out.append((s, g, t, sl))
        return out

    # ------------------------------------------------------------------ building
    def add_nodespace(self) -> None:
        parent = self.draw(st.sampled_from(self.net.nodespaces()))
        own_io = self.draw(st.booleans())
        uid = self.net.create_nodespace(parent, own_io=own_io)
        self.ref.add_nodespace(uid, parent, own_io)
        self.edits.append(f"nodespace {uid} in {parent} own_io={own_io}")

    def add_node(self) -> None:
        type_name = self.draw(st.sampled_from(self.types))
        ns = self.draw(st.sampled_from(self.net.nodespaces()))
        params = self.random_params(type_name)
        uid = self.net.create_node(type_name, ns, params=params)
        self.ref.add_node(uid, type_name, ns, params)
        self.edits.append(f"node {uid} {type_name} in {ns} {params}")
        for g in self.net.node_type(uid).gates:
            if self.draw(st.booleans()):
                self.set_gate_params(uid, g)

    def set_gate_params(self, uid: str, gate: str) -> None:
        gp = self.random_gate_params()
        self.net.set_gate_params(uid, gate, **gp)
        self.ref.set_gate_params(uid, gate, **gp)
        self.edits.append(f"gate params {uid}.{gate} {gp}")

    def add_links(self, count: int) -> None:
        pairs = self.free_pairs()
        chosen = self.rng.sample(pairs, min(count, len(pairs)))
        if not chosen:
            return
        weights = [self.rng.choice(self.grid) for _ in chosen]
        sts = [(self.rng.random(), 0.0, -1.0, float(k)) for k in range(len(chosen))]
        src, gates, dst, slots = (list(c) for c in zip(*chosen, strict=True))
        ids = self.net.create_links(src, gates, dst, slots, weights, sts)
        for lid, pair, w, s in zip(ids, chosen, weights, sts, strict=True):
            self.ref.add_link(lid, *pair, w, s)
        self.edits.append(f"{len(ids)} links")

    def set_activator(self) -> None:
        ns = self.draw(st.sampled_from(self.net.nodespaces()))
        gt = self.draw(st.sampled_from(self.net.gate_types))
        v = self.draw(st.sampled_from([0.0, 0.5, 1.0, 2.0, -1.0]))
        self.net.set_activator(ns, gt, v)
        self.ref.set_activator(ns, gt, v)
        self.edits.append(f"activator {ns}.{gt} = {v}")

    def set_datasources(self) -> None:
        if self.fast:
            return
        spaces = [ns for ns in self.net.nodespaces() if self.net.nodespace_owns_io(ns)]
        ns = self.draw(st.sampled_from(spaces))
        values = {name: self.draw(self.grid_st) for name in DS_NAMES if self.draw(st.booleans())}
        self.net.set_datasources(values, ns)
        self.ref.set_datasources(values, ns)
        self.edits.append(f"datasources {ns} {values}")

    def build(self) -> None:
        for _ in range(self.draw(st.integers(0, 3), label="nodespaces")):
            self.add_nodespace()
        for _ in range(self.draw(st.integers(3, 14), label="nodes")):
            self.add_node()
        self.add_links(self.draw(st.integers(0, 60), label="links"))
        for _ in range(self.draw(st.integers(0, 3))):
            self.set_activator()
        for _ in range(self.draw(st.integers(1, 2))):
            self.set_datasources()
        # Random initial outputs, so that the first steps already carry activation.
        for uid in self.net.nodes():
            for g in self.net.node_type(uid).gates:
                if self.rng.random() < 0.5:
                    v = self.rng.choice(self.grid)
                    self.net.set_gate_output(uid, g, v)
                    self.ref.set_gate_output(uid, g, v)

    # ------------------------------------------------------------------ editing
    def random_edit(self) -> None:
        net, ref = self.net, self.ref
        kind = self.draw(
            st.sampled_from(
                (
                    "add_node",
                    "delete_node",
                    "add_links",
                    "many_links",
                    "delete_links",
                    "weights",
                    "gate_params",
                    "activator",
                    "datasources",
                    "add_nodespace",
                    "delete_nodespace",
                    "move_node",
                    "set_params",
                )
            ),
            label="edit",
        )
        nodes = net.nodes()
        links = net.links()
        if kind == "add_node":
            self.add_node()
        elif kind == "delete_node" and nodes:
            uid = self.draw(st.sampled_from(nodes))
            net.delete_node(uid)
            ref.delete_node(uid)
            self.edits.append(f"delete {uid}")
        elif kind == "add_links":
            self.add_links(self.draw(st.integers(1, 10)))
        elif kind == "many_links":
            # more than 256 pending links makes the engine rebuild its CSR matrix
            for _ in range(self.draw(st.integers(0, 8))):
                self.add_node()
            self.add_links(300)
        elif kind == "delete_links" and links:
            doomed = self.rng.sample(links, self.rng.randint(1, len(links)))
            net.delete_links(doomed)
            for lid in doomed:
                ref.delete_link(lid)
            self.edits.append(f"delete {len(doomed)} links")
        elif kind == "weights" and links:
            chosen = self.rng.sample(links, self.rng.randint(1, len(links)))
            weights = [self.rng.choice(self.grid) for _ in chosen]
            net.set_link_weights(chosen, weights)
            for lid, w in zip(chosen, weights, strict=True):
                ref.set_weight(lid, w)
            self.edits.append(f"{len(chosen)} weights")
        elif kind == "gate_params":
            gated = [u for u in nodes if net.node_type(u).gates]
            if gated:
                uid = self.draw(st.sampled_from(gated))
                self.set_gate_params(uid, self.draw(st.sampled_from(net.node_type(uid).gates)))
        elif kind == "activator":
            self.set_activator()
        elif kind == "datasources":
            self.set_datasources()
        elif kind == "add_nodespace":
            self.add_nodespace()
        elif kind == "delete_nodespace":
            spaces = [ns for ns in net.nodespaces() if ns != "root"]
            if spaces:
                ns = self.draw(st.sampled_from(spaces))
                net.delete_nodespace(ns)
                ref.delete_nodespace(ns)
                self.edits.append(f"delete nodespace {ns}")
        elif kind == "move_node" and nodes:
            uid = self.draw(st.sampled_from(nodes))
            ns = self.draw(st.sampled_from(net.nodespaces()))
            net.move_node_to(uid, ns)
            ref.move_node_to(uid, ns)
            self.edits.append(f"move {uid} to {ns}")
        elif kind == "set_params" and nodes:
            uid = self.draw(st.sampled_from(nodes))
            params = self.random_params(net.node(uid).type)
            if params:
                net.set_params(uid, params)
                ref.set_params(uid, params)
                self.edits.append(f"params {uid} {params}")

    # ------------------------------------------------------------------ comparing
    def run(self, k: int) -> None:
        """``k`` steps of both, compared after every step; then the reference's values are put
        into the engine (``resync``), so each comparison checks one step from the same state.
        Over several steps rounding grows through gains and loops (1.8e-3 relative after five
        float32 steps of a 450-link net; 8.8e-9 absolute at 8e5 in float64, from the order of
        a sum), and a value that lands on the other side of a jump (not compared) would pass a
        discrete difference on to the next step (10.375 against 10.5)."""
        for _ in range(k):
            self.net.step(1)
            self.ref.step(1)
            self.compare()
            self.resync()

    def resync(self) -> None:
        """Put the reference's values into the engine (rounded to float32 in a float32 net)."""
        net = self.net
        for uid, node in self.ref.nodes.items():
            for g, gp in node.gates.items():
                net.set_gate_output(uid, g, gp["out"])
            for s, v in node.slots.items():
                net.set_slot_input(uid, s, v)
        for lid, lk in self.ref.links.items():
            net.set_link_weight(lid, lk.weight)
        net.native_errors[:] = []
        self.ref.native_errors[:] = []

    def compare(self, after_step: bool = True) -> None:
        """Assert that engine and reference agree on every observable value.

        Within ``Bounds`` (tests/nodenet/bounds.py): ``TOL`` or ``TOL32`` times the rounding
        one step from equal state may give; values at a jump of the definition are skipped.
        Activator values are "the ones used in the last step", so they are compared only right
        after a step (set_activator may show its value at once).
        """
        net, ref = self.net, self.ref
        b = Bounds(ref, self.tol)

        def close(a: float, want: float, allowed: float | None) -> bool:
            return allowed is None or abs(a - want) <= allowed

        where = f"step {net.step_count}, edits: {self.edits[-6:]}"
        assert net.step_count == ref.step_count
        assert net.nodes() == list(ref.nodes), where
        for uid, node in ref.nodes.items():
            for g, gp in node.gates.items():
                got = net.gate(uid, g)
                allowed = b.gate(uid, g)
                assert close(got, gp["out"], allowed), (uid, g, got, gp["out"], allowed, where)
            for s, v in node.slots.items():
                got = net.slot(uid, s)
                allowed = b.slot(uid, s)
                assert close(got, v, allowed), (uid, s, got, v, allowed, where)
        assert net.links() == sorted(ref.links), where
        for lid, lk in ref.links.items():
            li = net.link_info(lid)
            assert (li.source, li.gate, li.target, li.slot, li.st) == (
                lk.source,
                lk.gate,
                lk.target,
                lk.slot,
                lk.st,
            ), where
            allowed = b.weight(lid)
            assert close(li.weight, lk.weight, allowed), (lid, li, lk.weight, allowed, where)
        for ns in net.nodespaces():
            if net.nodespace_owns_io(ns):
                got_dt = net.datatargets(ns)
                want_dt = ref.datatargets_of(ns)
                for name in set(got_dt) | set(want_dt):
                    g, w = got_dt.get(name, 0.0), want_dt.get(name, 0.0)
                    allowed = b.datatarget(ns, name, w)
                    assert close(g, w, allowed), (ns, name, g, w, allowed, where)
            if after_step and net.step_count:
                for gt in net.gate_types:
                    got = net.activator(ns, gt)
                    want = ref.activator_values.get((ns, gt), 1.0)
                    allowed = b.activator(ns, gt, want)
                    assert close(got, want, allowed), (ns, gt, got, want, allowed, where)
        if not b.natives_unsure:  # a scaler's in(aux) within rounding of its limit may fail
            assert len(net.native_errors) == len(ref.native_errors), where


RUNS = {"cases": 0, "steps": 0}


@settings(
    max_examples=200,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@pytest.mark.parametrize("dtype", DTYPES)
@given(st.data(), st.booleans())
def test_engine_matches_reference_with_edits(dtype: str, data: st.DataObject, fast: bool) -> None:
    twin = Twin(data, fast, dtype)
    twin.build()
    twin.compare()
    for _ in range(data.draw(st.integers(4, 10), label="rounds")):
        twin.run(data.draw(st.integers(1, 6), label="steps"))
        if data.draw(st.booleans(), label="edit?"):
            twin.random_edit()
            twin.compare(after_step=False)  # an edit alone must not change any activation
    RUNS["cases"] += 1
    RUNS["steps"] += twin.net.step_count


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@pytest.mark.parametrize("dtype", DTYPES)
@given(st.data(), st.booleans())
def test_engine_matches_reference_static(dtype: str, data: st.DataObject, fast: bool) -> None:
    """Long runs without edits: 50 steps on one structure."""
    twin = Twin(data, fast, dtype)
    twin.build()
    for _ in range(10):
        twin.run(5)
    RUNS["cases"] += 1
    RUNS["steps"] += twin.net.step_count
