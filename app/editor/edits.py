"""Reversible editing commands used by the editor (an interim stand-in for core.nodenet.commands).

Every command has ``do(net)`` and ``undo(net)``; ``do`` may be called again after ``undo`` (redo)
and recreates entities with the same uids. Links are named by their key
(source, gate, target, slot) because link ids change when a link is recreated.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from core.nodenet import Nodenet, NodenetError

LinkKey = tuple[str, str, str, str]


class Command(Protocol):
    label: str

    def do(self, net: Nodenet) -> Any: ...

    def undo(self, net: Nodenet) -> None: ...


def link_key(net: Nodenet, lid: int) -> LinkKey:
    li = net.link_info(lid)
    return (li.source, li.gate, li.target, li.slot)


def _lid(net: Nodenet, key: LinkKey) -> int:
    lid = net.find_link(*key)
    if lid is None:
        raise NodenetError(f"link {key[0]}.{key[1]} -> {key[2]}.{key[3]} does not exist")
    return lid


@dataclass
class CreateNode:
    type: str
    nodespace: str
    position: tuple[float, float]
    name: str | None = None
    params: dict[str, Any] | None = None
    uid: str | None = None
    label: str = "create node"

    def do(self, net: Nodenet) -> str:
        self.uid = net.create_node(
            self.type, self.nodespace, self.name, self.position, self.params, uid=self.uid
        )
        return self.uid

    def undo(self, net: Nodenet) -> None:
        assert self.uid is not None
        net.delete_node(self.uid)


@dataclass
class CreateNodespace:
    parent: str
    position: tuple[float, float]
    name: str | None = None
    uid: str | None = None
    label: str = "create node space"

    def do(self, net: Nodenet) -> str:
        self.uid = net.create_nodespace(self.parent, self.name, self.position, uid=self.uid)
        return self.uid

    def undo(self, net: Nodenet) -> None:
        assert self.uid is not None
        net.delete_nodespace(self.uid)


@dataclass
class _NodeRecord:
    uid: str
    type: str
    nodespace: str
    name: str
    position: tuple[float, float]
    params: dict[str, Any]
    gates: dict[str, dict[str, Any]]
    state: dict[str, Any]


@dataclass
class _LinkRecord:
    key: LinkKey
    weight: float
    st: tuple[float, float, float, float]


@dataclass
class Delete:
    """Delete nodes, node spaces (with their contents) and links; undo recreates all of it."""

    nodes: Sequence[str] = ()
    nodespaces: Sequence[str] = ()
    links: Sequence[LinkKey] = ()
    label: str = "delete"
    _spaces: list[tuple[str, str, str, tuple[float, float], bool, dict[str, float]]] = field(
        default_factory=list
    )
    _nodes: list[_NodeRecord] = field(default_factory=list)
    _links: list[_LinkRecord] = field(default_factory=list)

    def _capture(self, net: Nodenet) -> None:
        spaces: list[str] = []
        for s in self.nodespaces:
            if s == net.root:
                raise NodenetError("the root node space cannot be deleted")
            for k in net.nodespaces():  # the subtree, parents before children
                if s in net.nodespace_path(k) and k not in spaces:
                    spaces.append(k)
        spaces.sort(key=lambda k: len(net.nodespace_path(k)))
        self._spaces = []
        for k in spaces:
            info = net.nodespace(k)
            self._spaces.append(
                (
                    k,
                    info.name,
                    info.parent or net.root,
                    info.position,
                    net.nodespace_owns_io(k),
                    net.activators(k),
                )
            )
        uids = list(dict.fromkeys(self.nodes))
        space_set = set(spaces)
        for s in spaces:
            uids.extend(u for u in net.nodes(s) if u not in uids)
        self._nodes = []
        lids: set[int] = set()
        for u in uids:
            info = net.node(u)
            t = net.node_type(u)
            self._nodes.append(
                _NodeRecord(
                    u,
                    info.type,
                    info.nodespace,
                    info.name,
                    info.position,
                    info.parameters,
                    {g: net.gate_params(u, g) for g in t.gates},
                    net.node_state(u),
                )
            )
            lids.update(net.links(u))
        for key in self.links:
            lids.add(_lid(net, key))
        self._links = []
        for lid in sorted(lids):
            li = net.link_info(lid)
            self._links.append(
                _LinkRecord((li.source, li.gate, li.target, li.slot), li.weight, li.st)
            )
        del space_set

    def do(self, net: Nodenet) -> None:
        with net.lock:
            self._capture(net)
            node_uids = [r.uid for r in self._nodes]
            top = [
                k for k, _, parent, *_ in self._spaces if parent not in {s[0] for s in self._spaces}
            ]
            free = [n.uid for n in self._nodes if n.nodespace not in {s[0] for s in self._spaces}]
            net.delete_links([_lid(net, r.key) for r in self._links])
            net.delete_nodes(free)
            for k in top:
                net.delete_nodespace(k)
            del node_uids

    def undo(self, net: Nodenet) -> None:
        with net.lock:
            for uid, name, parent, pos, own_io, acts in self._spaces:
                net.create_nodespace(parent, name, pos, uid=uid, own_io=own_io)
                for g, v in acts.items():
                    net.set_activator(uid, g, v)
            for r in self._nodes:
                net.create_node(r.type, r.nodespace, r.name, r.position, r.params, uid=r.uid)
                for g, gp in r.gates.items():
                    net.set_gate_params(r.uid, g, **gp)
                if r.state:
                    net.set_state(r.uid, r.state)
            if self._links:
                net.create_links(
                    [r.key[0] for r in self._links],
                    [r.key[1] for r in self._links],
                    [r.key[2] for r in self._links],
                    [r.key[3] for r in self._links],
                    [r.weight for r in self._links],
                    [r.st for r in self._links],
                )


@dataclass
class CreateLinks:
    """Create links (e.g. a reciprocal pair) as one undoable step."""

    keys: Sequence[LinkKey]
    weights: Sequence[float]
    label: str = "create link"

    def do(self, net: Nodenet) -> list[int]:
        return net.create_links(
            [k[0] for k in self.keys],
            [k[1] for k in self.keys],
            [k[2] for k in self.keys],
            [k[3] for k in self.keys],
            list(self.weights),
        )

    def undo(self, net: Nodenet) -> None:
        net.delete_links([_lid(net, k) for k in self.keys])


@dataclass
class MoveNodes:
    uids: Sequence[str]
    old: Sequence[tuple[float, float]]
    new: Sequence[tuple[float, float]]
    label: str = "move"

    def do(self, net: Nodenet) -> None:
        net.move_nodes(list(self.uids), [list(p) for p in self.new])

    def undo(self, net: Nodenet) -> None:
        net.move_nodes(list(self.uids), [list(p) for p in self.old])


@dataclass
class MoveNodespace:
    uid: str
    old: tuple[float, float]
    new: tuple[float, float]
    label: str = "move node space"

    def do(self, net: Nodenet) -> None:
        net.move_nodespace(self.uid, self.new)

    def undo(self, net: Nodenet) -> None:
        net.move_nodespace(self.uid, self.old)


@dataclass
class Rename:
    uid: str
    new: str
    old: str = ""
    is_nodespace: bool = False
    label: str = "rename"

    def do(self, net: Nodenet) -> None:
        if self.is_nodespace:
            self.old = net.nodespace(self.uid).name
            net.rename_nodespace(self.uid, self.new)
        else:
            self.old = net.node(self.uid).name
            net.rename_node(self.uid, self.new)

    def undo(self, net: Nodenet) -> None:
        if self.is_nodespace:
            net.rename_nodespace(self.uid, self.old)
        else:
            net.rename_node(self.uid, self.old)


@dataclass
class SetParams:
    uid: str
    new: dict[str, Any]
    old: dict[str, Any] = field(default_factory=dict)
    label: str = "set parameters"

    def do(self, net: Nodenet) -> None:
        cur = net.node(self.uid).parameters
        self.old = {k: cur.get(k) for k in self.new}
        net.set_params(self.uid, self.new)

    def undo(self, net: Nodenet) -> None:
        net.set_params(self.uid, self.old)


@dataclass
class SetGateParams:
    uid: str
    gate: str
    new: dict[str, Any]
    old: dict[str, Any] = field(default_factory=dict)
    label: str = "set gate parameters"

    def do(self, net: Nodenet) -> None:
        self.old = net.gate_params(self.uid, self.gate)
        net.set_gate_params(self.uid, self.gate, **self.new)

    def undo(self, net: Nodenet) -> None:
        net.set_gate_params(self.uid, self.gate, **self.old)


@dataclass
class SetLink:
    key: LinkKey
    weight: float
    st: tuple[float, float, float, float]
    old: tuple[float, tuple[float, float, float, float]] | None = None
    label: str = "set link"

    def do(self, net: Nodenet) -> None:
        lid = _lid(net, self.key)
        li = net.link_info(lid)
        self.old = (li.weight, li.st)
        with net.lock:
            net.set_link_weight(lid, self.weight)
            net.set_link_st(lid, self.st)

    def undo(self, net: Nodenet) -> None:
        assert self.old is not None
        lid = _lid(net, self.key)
        net.set_link_weight(lid, self.old[0])
        net.set_link_st(lid, self.old[1])


@dataclass
class SetActivator:
    nodespace: str
    gate_type: str
    value: float
    old: float = 1.0
    label: str = "set activator"

    def do(self, net: Nodenet) -> None:
        self.old = net.activators(self.nodespace).get(self.gate_type, 1.0)
        net.set_activator(self.nodespace, self.gate_type, self.value)

    def undo(self, net: Nodenet) -> None:
        net.set_activator(self.nodespace, self.gate_type, self.old)


class History:
    """Bounded undo/redo stacks of applied commands."""

    def __init__(self, limit: int = 200) -> None:
        self._undo: deque[Command] = deque(maxlen=limit)
        self._redo: list[Command] = []

    def apply(self, net: Nodenet, cmd: Command) -> Any:
        result = cmd.do(net)  # raises before anything is recorded if the edit is refused
        self._undo.append(cmd)
        self._redo.clear()
        return result

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def undo(self, net: Nodenet) -> str | None:
        if not self._undo:
            return None
        cmd = self._undo.pop()
        cmd.undo(net)
        self._redo.append(cmd)
        return cmd.label

    def redo(self, net: Nodenet) -> str | None:
        if not self._redo:
            return None
        cmd = self._redo.pop()
        cmd.do(net)
        self._undo.append(cmd)
        return cmd.label

    def clear(self) -> None:
        self._undo.clear()
        self._redo.clear()
