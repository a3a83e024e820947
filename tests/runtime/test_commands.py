"""Undo/redo of every editing command at the model level."""

from __future__ import annotations

import pytest

from core.nodenet import Nodenet, NodenetError
from core.nodenet import commands as c
from core.nodenet.persist import dumps, net_to_model
from core.nodenet.runtime import Runner


def fingerprint(net: Nodenet) -> str:
    """The saved form with nodes and links sorted (undo may recreate them in another order)."""
    model = net_to_model(net)
    model.nodes.sort(key=lambda n: n.uid)
    model.links.sort(key=lambda li: (li.source, li.gate, li.target, li.slot))
    return dumps(model)


def base() -> tuple[Runner, dict[str, str]]:
    net = Nodenet()
    ns = net.create_nodespace(net.root, "inner")
    a = net.create_node("concept", name="a")
    b = net.create_node("concept", ns, name="b", position=(1, 1))
    r = net.create_node("register", ns, name="r")
    net.link_with_reciprocal(a, b, "sub")
    net.create_link(b, "gen", r, "gen", 0.5, st=(1, 2, 3, 4))
    net.set_gate_params(b, "gen", theta=0.2)
    net.set_state(r, {"k": 1})
    return Runner(net), {"a": a, "b": b, "r": r, "ns": ns}


def lid(net: Nodenet, src: str, gate: str, dst: str) -> int:
    found = net.find_link(src, gate, dst, "gen")
    assert found is not None
    return found


CASES = {
    "create node": lambda n, u: c.CreateNode("register", u["ns"], "new", (3, 4)),
    "delete nodes": lambda n, u: c.DeleteNodes([u["b"], u["r"]]),
    "rename": lambda n, u: c.RenameNode(u["a"], "renamed"),
    "move": lambda n, u: c.MoveNodes([u["a"], u["b"]], [(9, 9), (8, 8)]),
    "move nodespaces": lambda n, u: c.MoveNodespaces([u["ns"]], [(-4, 7.5)]),
    "params": lambda n, u: c.SetParams(n.create_node("sensor"), {"datasource": "x"}),
    "gate params": lambda n, u: c.SetGateParams(u["b"], "por", {"theta": 0.4, "fact": "tanh"}),
    "create link": lambda n, u: c.create_link(u["a"], "por", u["r"], "gen", 0.3),
    "create reciprocal": lambda n, u: c.create_link(u["b"], "por", u["a"], "gen", reciprocal=True),
    "delete links": lambda n, u: c.DeleteLinks([lid(n, u["a"], "sub", u["b"])]),
    "weight": lambda n, u: c.SetLinkWeight(lid(n, u["b"], "gen", u["r"]), -0.7),
    "st": lambda n, u: c.SetLinkSt(lid(n, u["b"], "gen", u["r"]), (0, 0, 0, 9)),
    "create nodespace": lambda n, u: c.CreateNodespace(u["ns"], "deeper", own_io=True),
    "delete nodespace": lambda n, u: c.DeleteNodespace(u["ns"]),
    "rename nodespace": lambda n, u: c.RenameNodespace(u["ns"], "outer"),
    "activator": lambda n, u: c.SetActivator(u["ns"], "sub", 0.0),
    "batch": lambda n, u: c.Batch([c.RenameNode(u["a"], "z"), c.DeleteNodes([u["r"]])]),
}


@pytest.mark.parametrize("kind", sorted(CASES))
def test_each_command_undoes_and_redoes_exactly(kind: str) -> None:
    run, u = base()
    cmd = CASES[kind](run.net, u)
    before = fingerprint(run.net)
    run.edit(cmd)
    after = fingerprint(run.net)
    assert after != before
    assert run.undo() is not None
    assert fingerprint(run.net) == before
    assert run.redo() is not None
    assert fingerprint(run.net) == after
    run.undo()
    assert fingerprint(run.net) == before


def test_failed_command_changes_nothing_and_batch_rolls_back() -> None:
    run, u = base()
    before = fingerprint(run.net)
    with pytest.raises(NodenetError):
        run.edit(c.CreateNode("nonsense"))
    with pytest.raises(NodenetError):
        run.edit(
            c.Batch(
                [c.RenameNode(u["a"], "z"), c.SetGateParams(u["a"], "gen", {"theta": float("nan")})]
            )
        )
    assert fingerprint(run.net) == before
    assert not run.history.can_undo


def test_history_is_bounded_and_new_edit_clears_redo() -> None:
    net = Nodenet()
    run = Runner(net, undo_limit=3)
    for k in range(5):
        run.edit(c.CreateNode("register", name=f"n{k}"))
    assert [run.undo() for _ in range(4)] == ["create node"] * 3 + [None]
    assert net.node_count == 2
    run.edit(c.CreateNode("register"))
    assert run.redo() is None


def test_move_nodespaces_moves_undoes_and_refuses_bad_input() -> None:
    run, u = base()
    net = run.net
    inner = net.nodespace(u["ns"]).position
    run.edit(c.MoveNodespaces([u["ns"]], [(3.0, -2.0)]))
    assert net.nodespace(u["ns"]).position == (3.0, -2.0)
    assert net.node(u["b"]).position == (1.0, 1.0)  # contents keep their own coordinates
    run.undo()
    assert net.nodespace(u["ns"]).position == inner
    before = fingerprint(net)
    for bad in (
        c.MoveNodespaces([u["ns"], "nope"], [(1, 1), (2, 2)]),  # unknown uid: nothing moves
        c.MoveNodespaces([u["ns"]], [(float("nan"), 0.0)]),
        c.MoveNodespaces([u["ns"]], [("a", 1)]),
        c.MoveNodespaces([u["ns"]], [(1, 1), (2, 2)]),
    ):
        with pytest.raises(NodenetError):
            run.edit(bad)
        assert fingerprint(net) == before
