"""The engine's four parts and their contracts: the node-type registry, kernels that see only a
KernelView, the typed NetState, both propagation kernels, and no private access from outside."""

from __future__ import annotations

import ast
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from core.nodenet import (
    SHIPPED,
    KernelView,
    NetState,
    Nodenet,
    NodenetError,
    NodeType,
    NodeTypeRegistry,
)
from core.nodenet import stepper as stepper_mod
from core.nodenet.native import BUILTIN_NAMES, NativeModules
from core.nodenet.persist import loads_net
from core.nodenet.recon import recon_type

ROOT = Path(__file__).resolve().parents[2]


# ---------------------------------------------------------------- the registry
def test_shipped_registry_holds_every_type_the_project_ships() -> None:
    assert SHIPPED.names() == [
        "register",
        "concept",
        "sensor",
        "actuator",
        "activator",
        "associator",
        "recon",
        "script_executor",
    ]
    net = Nodenet()
    assert sorted(net.types) == sorted(SHIPPED.names())
    assert BUILTIN_NAMES == frozenset(SHIPPED.names())  # a native module cannot shadow them


def test_each_net_gets_fresh_types_so_kernel_state_is_its_own() -> None:
    a, b = Nodenet(), Nodenet()
    assert a.types["recon"] is not b.types["recon"]
    assert a.types["recon"].kernel is not b.types["recon"].kernel
    assert a.types["concept"] is not b.types["concept"]  # mutating one net's types is local


def test_a_net_from_a_child_registry_knows_the_extra_type() -> None:
    reg = SHIPPED.child()
    reg.register(
        lambda: NodeType("twice", ("gen",), ("gen",), "native", function=_twice), origin="test"
    )
    assert "twice" in reg and "twice" not in SHIPPED
    text = (
        '{"format_version": 1, "name": "t", "nodespaces": [{"uid": "root", "name": "root", '
        '"parent": null}], "nodes": [{"uid": "a", "type": "twice", "name": "a", '
        '"nodespace": "root"}]}'
    )
    with pytest.raises(NodenetError, match="unknown node type 'twice'"):
        loads_net(text, "t.json")
    net, _ = loads_net(text, "t.json", registry=reg)
    assert net.node_type("a").name == "twice"
    net.set_gate_output("a", "gen", 0.0)
    net.create_link("a", "gen", "a", "gen", 1.0)
    net.set_gate_output("a", "gen", 1.5)
    net.step()
    assert net.gate("a") == 1.0  # 2 · 1.5 = 3, clipped to the gate's maximum 1


def _twice(node: Any, net: Any) -> None:
    node.set_gate("gen", 2.0 * node.slot("gen"))


def test_registry_refuses_duplicates_and_non_types() -> None:
    reg = NodeTypeRegistry()
    reg.register(recon_type)
    with pytest.raises(NodenetError, match="already registered"):
        reg.register(recon_type)
    with pytest.raises(NodenetError, match="must return a NodeType"):
        reg.register(lambda: "nope")  # type: ignore[arg-type, return-value]
    with pytest.raises(NodenetError, match="unknown node type 'x'"):
        reg.make("x")
    with pytest.raises(NodenetError, match="not registered here"):
        SHIPPED.child().unregister("recon")


def test_native_modules_live_in_a_child_of_the_shipped_registry(tmp_path: Path) -> None:
    (tmp_path / "mods.py").write_text(
        "from core.nodenet.native import native_module\n"
        "@native_module(slots=['gen'], gates=['gen'])\n"
        "def Echo(node, net):\n"
        "    node.set_gate('gen', node.slot('gen'))\n"
        "@native_module(name='recon')\n"
        "def Clash(node, net):\n"
        "    pass\n"
    )
    nm = NativeModules(tmp_path)
    report = nm.load()
    assert "recon" in report.errors[str(tmp_path / "mods.py")]  # a shipped name is taken
    (tmp_path / "mods.py").write_text(
        (tmp_path / "mods.py").read_text().split("@native_module(name='recon')")[0]
    )
    assert nm.load().ok
    assert nm.registry.own_names() == ["Echo"] and nm.registry.parent is SHIPPED
    net = Nodenet(registry=nm.registry)
    assert {"Echo", "recon", "script_executor"} <= set(net.types)
    (tmp_path / "mods.py").unlink()
    nm.load([tmp_path / "mods.py"])
    assert "Echo" not in nm.registry and "Echo" not in nm.types


# ---------------------------------------------------------------- kernels see a view
class _CountInputs:
    """A test kernel: gate gen = slot gen + the number of links into the node (from the view)."""

    def __init__(self) -> None:
        self.view: KernelView | None = None
        self.rebuilds = 0
        self._version = -1
        self._fan_in = np.zeros(0)

    def bind(self, view: KernelView) -> None:
        self.view = view

    def compute(self, nodes: np.ndarray, s_in: np.ndarray, g_in: np.ndarray, g_out: Any) -> None:
        view = self.view
        assert view is not None
        if view.version != self._version:
            links = view.links()
            owner = view.slot_node()[links.dst]
            self._fan_in = np.bincount(owner, minlength=view.node_rows).astype(float)
            self._version = view.version
            self.rebuilds += 1
        g_in[view.first_gate(nodes)] = s_in[view.first_slot(nodes)] + self._fan_in[nodes]


def _counter_type(kernel: _CountInputs) -> NodeType:
    return NodeType("counter", ("gen",), ("gen",), "kernel", kernel=kernel)


def test_a_kernel_reads_the_structure_through_its_view_only() -> None:
    k = _CountInputs()
    net = Nodenet()
    net.register_type(_counter_type(k))
    assert isinstance(k.view, KernelView) and not hasattr(k.view, "net")
    c = net.create_node("counter", name="c")
    r1, r2 = net.create_nodes("register", count=2)
    net.create_link(r1, "gen", c, "gen", 0.25)
    net.create_link(r2, "gen", c, "gen", 0.5)
    net.set_gate_output(r1, "gen", 1.0)
    net.step()
    assert net.gate(c) == 1.0  # 0.25 + 2 links, clipped to 1
    net.set_gate_params(c, "gen", maximum=10.0)
    net.set_gate_output(r1, "gen", 1.0)
    net.step()
    assert net.gate(c) == pytest.approx(2.25)
    net.step()  # nothing changed: the kernel kept what it derived from the links
    assert k.rebuilds == 2
    net.delete_link(net.find_link(r2, "gen", c, "gen"))
    net.step()
    assert net.gate(c) == 1.0 and k.rebuilds == 3  # 0 input + 1 link


def test_view_arrays_are_read_only() -> None:
    net = Nodenet()
    a = net.create_node("recon")
    net.step()
    view = net.types["recon"].kernel.view
    assert view.nodes.tolist() == [0] and view.uids(view.nodes) == [a]
    for arr in (view.g_out, view.gate_node(), view.slot_node(), view.gate_type(), view.slot_type()):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1


def test_a_kernel_cannot_serve_two_nets() -> None:
    t = recon_type()
    Nodenet().register_type(t, replace=True)
    with pytest.raises(NodenetError, match="another net"):
        Nodenet().register_type(t, replace=True)


# ---------------------------------------------------------------- NetState
def _busy_net() -> Nodenet:
    net = Nodenet(seed=3)
    s = net.create_node("sensor", params={"datasource": "light"})
    a = net.create_node("concept", name="a")
    m = net.create_node("actuator", params={"datatarget": "move"})
    net.create_node("associator")
    net.create_link(s, "gen", a, "gen", 0.5)
    net.create_link(a, "gen", m, "gen", 1.0)
    net.set_datasources({"light": 0.8})
    net.step(3)
    return net


def test_snapshot_is_a_typed_net_state_that_still_reads_like_a_mapping() -> None:
    net = _busy_net()
    snap = net.snapshot()
    assert isinstance(snap, NetState)
    assert snap.step == snap["step"] == 3
    assert set(snap) == {
        "step",
        "g_in",
        "g_out",
        "s_in",
        "l_w",
        "act_value",
        "ds",
        "dt",
        "states",
        "rng",
        "kernels",
    }
    assert snap.ds[(0, "light")] == 0.8 and snap.dt[(0, "move")] == 0.4
    assert snap.l_w is not None  # an associator can change weights
    assert "recon" in snap.kernels
    with pytest.raises(KeyError):
        snap["nope"]
    plain = dict(snap)
    assert NetState.from_mapping(plain).g_out.tolist() == snap.g_out.tolist()


def test_net_state_pickles_and_restores_a_copy_of_the_net() -> None:
    """What a Ray transfer does: the state crosses a process boundary as a pickle."""
    a, b = _busy_net(), _busy_net()
    a.step(4)
    state = pickle.loads(pickle.dumps(a.snapshot()))
    b.restore(state)
    a.step(5)
    b.step(5)
    assert a.snapshot().g_out.tolist() == b.snapshot().g_out.tolist()
    assert a.datatargets() == b.datatargets() and a.step_count == b.step_count == 12


def test_a_state_without_changing_weights_carries_none() -> None:
    net = Nodenet()
    net.create_node("register")
    assert net.snapshot().l_w is None


def test_bad_state_is_refused_by_name() -> None:
    net = _busy_net()
    snap = dict(net.snapshot())
    with pytest.raises(NodenetError, match="missing g_in"):
        net.restore({k: v for k, v in snap.items() if k != "g_in"})
    with pytest.raises(NodenetError, match=r"act_value must have 2 dimension\(s\), got shape"):
        net.restore({**snap, "act_value": [1.0, 2.0]})
    with pytest.raises(NodenetError, match="not a snapshot"):
        net.restore({**snap, "step": "three"})


# ---------------------------------------------------------------- propagation kernels
@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 12),
    cols=st.integers(1, 12),
    density=st.floats(0.0, 1.0),
    seed=st.integers(0, 2**16),
)
def test_private_and_public_propagation_agree(
    rows: int, cols: int, density: float, seed: int
) -> None:
    m = sp.random(rows, cols, density=density, format="csr", random_state=seed, dtype=float)
    csr = (rows, cols, m.indptr.astype(np.int32), m.indices.astype(np.int32), m.data)
    g_out = np.random.default_rng(seed).uniform(-1, 1, cols + 3)  # longer than the matrix
    want = m @ g_out[:cols]
    public = np.zeros(rows + 2)
    stepper_mod.propagate_public(m, g_out, public)
    assert np.allclose(public[:rows], want) and not public[rows:].any()
    assert stepper_mod.CSR_MATVEC is not None  # this scipy has the kernel we measured
    private = np.zeros(rows + 2)
    stepper_mod.CSR_MATVEC(*csr, g_out[:cols], private[:rows])
    assert np.allclose(private, public)


def test_a_net_steps_the_same_without_the_private_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    fast = _busy_net()
    monkeypatch.setattr(stepper_mod, "CSR_MATVEC", None)
    slow = _busy_net()
    fast.step(300)  # past the pending-link threshold: both multiply a built CSR matrix
    slow.step(300)
    assert fast.snapshot().g_out.tolist() == slow.snapshot().g_out.tolist()
    assert (
        fast.get_link_weights(fast.links()).tolist() == slow.get_link_weights(slow.links()).tolist()
    )


def test_weight_matrix_is_the_matrix_of_eq_3() -> None:
    net = _busy_net()
    m = net.weight_matrix()
    assert m.shape == (3, 11)  # slots: concept gen, actuator gen, associator gen
    x = net.snapshot().g_out
    net.step()
    assert np.allclose(m @ x, net.snapshot().s_in)


# ---------------------------------------------------------------- no private access from outside
ENGINE = ROOT / "core" / "nodenet"
OUTSIDE = [ROOT / "core", ROOT / "app", ROOT / "bench", ROOT / "tests"]
ENGINE_OBJECTS = ("net", "nodenet", "runner", "kernel")  # names engine objects go by


def _private_names(files: list[Path]) -> set[str]:
    out: set[str] = set()
    for f in files:
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef) and node.name.startswith("_"):
                out.add(node.name)
            elif (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id == "self"
                and node.attr.startswith("_")
            ):
                out.add(node.attr)
    return {n for n in out if not n.startswith("__")}


def _outside_files() -> list[Path]:
    files = []
    for top in OUTSIDE:
        for f in sorted(top.rglob("*.py")):
            if ENGINE not in f.parents:
                files.append(f)
    return files


def test_no_module_outside_the_engine_touches_its_private_attributes() -> None:
    outside = _outside_files()
    # names the engine alone uses (a name other modules use for their own objects is ambiguous)
    engine_only = _private_names(sorted(ENGINE.glob("*.py"))) - _private_names(outside)
    found = []
    for f in outside:
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.Attribute) or not node.attr.startswith("_"):
                continue
            if node.attr.startswith("__") or (
                isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")
            ):
                continue
            owner = ast.unparse(node.value).rsplit(".", 1)[-1].lower()
            if node.attr in engine_only or owner.endswith(ENGINE_OBJECTS):
                found.append(f"{f.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node)}")
    assert not found, "private engine attributes used outside core/nodenet:\n" + "\n".join(found)
