"""Reversible editing commands and a bounded undo/redo history (every front end gets undo)."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from .errors import NodenetError
from .net import Nodenet
from .persist import LinkModel, NodeModel, NodespaceModel, nodespace_model
from .persist import link_model as _capture_link
from .persist import node_model as _capture_node
from .types import RECIPROCAL


class Command:
    """An edit: ``do`` applies it (and may be called again after ``undo``), ``undo`` reverts it."""

    label = "edit"

    def do(self, net: Nodenet) -> Any:
        """Apply the edit to ``net``; returns what the edit made (a uid, link ids) or None."""
        raise NotImplementedError

    def undo(self, net: Nodenet) -> None:
        """Take the edit back, leaving ``net`` as it was before ``do``."""
        raise NotImplementedError


# ------------------------------------------------------------------ capture and restore
def _restore_node(net: Nodenet, m: NodeModel) -> None:
    net.create_node(m.type, m.nodespace, m.name, m.position, m.parameters, uid=m.uid)
    for g, gp in m.gates.items():
        net.set_gate_params(m.uid, g, **gp.model_dump(exclude_none=True))
    if m.state:
        net.set_state(m.uid, m.state)


def _restore_links(net: Nodenet, links: Sequence[LinkModel]) -> list[int]:
    if not links:
        return []
    return net.create_links(
        [li.source for li in links],
        [li.gate for li in links],
        [li.target for li in links],
        [li.slot for li in links],
        [li.weight for li in links],
        [li.st for li in links],
    )


def _link_id(net: Nodenet, m: LinkModel) -> int:
    lid = net.find_link(m.source, m.gate, m.target, m.slot)
    if lid is None:
        raise NodenetError(f"no link {m.source}.{m.gate} -> {m.target}.{m.slot}")
    return lid


# ------------------------------------------------------------------ nodes
@dataclass
class CreateNode(Command):
    """Create a node; redo recreates it with the same uid."""

    type: str
    nodespace: str = "root"
    name: str | None = None
    position: tuple[float, float] = (0.0, 0.0)
    params: dict[str, Any] | None = None
    uid: str | None = None
    label = "create node"

    def do(self, net: Nodenet) -> str:
        self.uid = net.create_node(
            self.type, self.nodespace, self.name, self.position, self.params, uid=self.uid
        )
        return self.uid

    def undo(self, net: Nodenet) -> None:
        assert self.uid is not None
        net.delete_node(self.uid)


@dataclass
class DeleteNodes(Command):
    """Delete nodes with their links; undo restores nodes, parameters, state and links."""

    uids: list[str]
    _nodes: list[NodeModel] = field(default_factory=list)
    _links: list[LinkModel] = field(default_factory=list)
    label = "delete nodes"

    def do(self, net: Nodenet) -> None:
        uids = list(dict.fromkeys(self.uids))
        nodes = [_capture_node(net, u) for u in uids]
        lids = sorted({lid for u in uids for lid in net.links(u)})
        self._links = [_capture_link(net, lid) for lid in lids]
        self._nodes = nodes
        net.delete_nodes(uids)

    def undo(self, net: Nodenet) -> None:
        for m in self._nodes:
            _restore_node(net, m)
        _restore_links(net, self._links)


@dataclass
class RenameNode(Command):
    """Rename a node; undo restores the old name."""

    uid: str
    name: str
    _old: str = ""
    label = "rename node"

    def do(self, net: Nodenet) -> None:
        old = net.node(self.uid).name
        net.rename_node(self.uid, self.name)
        self._old = old

    def undo(self, net: Nodenet) -> None:
        net.rename_node(self.uid, self._old)


@dataclass
class MoveNodes(Command):
    """Move nodes to new positions; undo moves them back."""

    uids: list[str]
    positions: list[tuple[float, float]]
    _old: list[tuple[float, float]] = field(default_factory=list)
    label = "move nodes"

    def do(self, net: Nodenet) -> None:
        old = [net.node(u).position for u in self.uids]
        net.move_nodes(self.uids, self.positions)
        self._old = old

    def undo(self, net: Nodenet) -> None:
        net.move_nodes(self.uids, self._old)


@dataclass
class SetParams(Command):
    """Change some of a node's parameters; undo restores the old values of those keys."""

    uid: str
    params: dict[str, Any]
    _old: dict[str, Any] = field(default_factory=dict)
    label = "set parameters"

    def do(self, net: Nodenet) -> None:
        cur = net.node(self.uid).params
        old = {k: cur[k] for k in self.params if k in cur}
        net.set_params(self.uid, self.params)
        self._old = old

    def undo(self, net: Nodenet) -> None:
        net.set_params(self.uid, self._old)


@dataclass
class SetGateParams(Command):
    """Change a gate's parameters (theta, minimum, maximum, amp, fact); undo restores them."""

    uid: str
    gate: str
    params: dict[str, Any]
    _old: dict[str, Any] = field(default_factory=dict)
    label = "set gate parameters"

    def do(self, net: Nodenet) -> None:
        old = net.gate_params(self.uid, self.gate)
        net.set_gate_params(self.uid, self.gate, **self.params)
        self._old = old

    def undo(self, net: Nodenet) -> None:
        net.set_gate_params(self.uid, self.gate, **self._old)


# ------------------------------------------------------------------ links
@dataclass
class CreateLinks(Command):
    """Create links (all or none)."""

    links: list[LinkModel]
    label = "create links"

    def do(self, net: Nodenet) -> list[int]:
        return _restore_links(net, self.links)

    def undo(self, net: Nodenet) -> None:
        net.delete_links([_link_id(net, m) for m in self.links])


def create_link(
    source: str,
    gate: str,
    target: str,
    slot: str,
    weight: float = 1.0,
    st: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    reciprocal: bool = False,
) -> CreateLinks:
    """A CreateLinks command for one link, or for it and its reciprocal (to gen slots)."""
    links = [LinkModel(source=source, gate=gate, target=target, slot=slot, weight=weight, st=st)]
    if reciprocal:
        if gate not in RECIPROCAL:
            raise NodenetError(f"link type {gate!r} has no reciprocal")
        links.append(
            LinkModel(
                source=target,
                gate=RECIPROCAL[gate],
                target=source,
                slot="gen",
                weight=weight,
                st=st,
            )
        )
    return CreateLinks(links)


@dataclass
class DeleteLinks(Command):
    """Delete links; undo recreates them with their weights and st."""

    link_ids: list[int]
    _links: list[LinkModel] = field(default_factory=list)
    label = "delete links"

    def do(self, net: Nodenet) -> None:
        if not self._links:
            self._links = [_capture_link(net, lid) for lid in self.link_ids]
            net.delete_links(self.link_ids)
        else:  # redo: the ids changed when undo recreated the links
            net.delete_links([_link_id(net, m) for m in self._links])

    def undo(self, net: Nodenet) -> None:
        _restore_links(net, self._links)


@dataclass
class SetLinkWeight(Command):
    """Change a link's weight; undo restores the old weight."""

    link_id: int
    weight: float
    _link: LinkModel | None = None
    label = "set link weight"

    def do(self, net: Nodenet) -> None:
        if self._link is None:
            self._link = _capture_link(net, self.link_id)
        lid = _link_id(net, self._link)
        net.set_link_weight(lid, self.weight)

    def undo(self, net: Nodenet) -> None:
        assert self._link is not None
        net.set_link_weight(_link_id(net, self._link), self._link.weight)


@dataclass
class SetLinkSt(Command):
    """Change a link's spatio-temporal annotation st; undo restores it."""

    link_id: int
    st: tuple[float, float, float, float]
    _link: LinkModel | None = None
    label = "set link annotation"

    def do(self, net: Nodenet) -> None:
        if self._link is None:
            self._link = _capture_link(net, self.link_id)
        net.set_link_st(_link_id(net, self._link), self.st)

    def undo(self, net: Nodenet) -> None:
        assert self._link is not None
        net.set_link_st(_link_id(net, self._link), self._link.st)


# ------------------------------------------------------------------ node spaces and activators
@dataclass
class CreateNodespace(Command):
    """Create a node space; redo recreates it with the same uid."""

    parent: str = "root"
    name: str | None = None
    position: tuple[float, float] = (0.0, 0.0)
    own_io: bool = False
    uid: str | None = None
    label = "create node space"

    def do(self, net: Nodenet) -> str:
        self.uid = net.create_nodespace(
            self.parent, self.name, self.position, uid=self.uid, own_io=self.own_io
        )
        return self.uid

    def undo(self, net: Nodenet) -> None:
        assert self.uid is not None
        net.delete_nodespace(self.uid)


@dataclass
class DeleteNodespace(Command):
    """Delete a node space and its contents; undo restores all of it, links included."""

    uid: str
    _spaces: list[NodespaceModel] = field(default_factory=list)
    _nodes: list[NodeModel] = field(default_factory=list)
    _links: list[LinkModel] = field(default_factory=list)
    label = "delete node space"

    def do(self, net: Nodenet) -> None:
        if self.uid == "root":
            raise NodenetError("the root node space cannot be deleted")
        order = [self.uid]
        k = 0
        while k < len(order):
            order.extend(net.nodespaces(order[k]))
            k += 1
        spaces = [nodespace_model(net, s) for s in order]
        nodes = [_capture_node(net, u) for s in order for u in net.nodes(s)]
        lids = sorted({lid for m in nodes for lid in net.links(m.uid)})
        self._links = [_capture_link(net, lid) for lid in lids]
        self._spaces, self._nodes = spaces, nodes
        net.delete_nodespace(self.uid)

    def undo(self, net: Nodenet) -> None:
        for s in self._spaces:
            net.create_nodespace(s.parent, s.name, s.position, uid=s.uid, own_io=s.own_io)
            for g, v in s.activators.items():
                net.set_activator(s.uid, g, v)
        for m in self._nodes:
            _restore_node(net, m)
        _restore_links(net, self._links)


@dataclass
class RenameNodespace(Command):
    """Rename a node space; undo restores the old name."""

    uid: str
    name: str
    _old: str = ""
    label = "rename node space"

    def do(self, net: Nodenet) -> None:
        old = net.nodespace(self.uid).name
        net.rename_nodespace(self.uid, self.name)
        self._old = old

    def undo(self, net: Nodenet) -> None:
        net.rename_nodespace(self.uid, self._old)


@dataclass
class MoveNodespaces(Command):
    """Move node spaces (their squares in the parent's view); their contents keep their
    own coordinates. Every uid and position is checked before anything moves."""

    uids: list[str]
    positions: list[tuple[float, float]]
    _old: list[tuple[float, float]] = field(default_factory=list)
    label = "move node spaces"

    def do(self, net: Nodenet) -> None:
        if len(self.uids) != len(self.positions):
            raise NodenetError(f"{len(self.uids)} node spaces but {len(self.positions)} positions")
        new: list[tuple[float, float]] = []
        for p in self.positions:
            try:
                x, y = (float(v) for v in p)
            except (TypeError, ValueError):
                raise NodenetError(f"a position must be an (x, y) pair, got {p!r}") from None
            if not (math.isfinite(x) and math.isfinite(y)):
                raise NodenetError(f"a position must be finite, got {p!r}")
            new.append((x, y))
        old = [net.nodespace(u).position for u in self.uids]  # raises for unknown uids
        for u, p in zip(self.uids, new, strict=True):
            net.move_nodespace(u, p)
        self._old = old

    def undo(self, net: Nodenet) -> None:
        for u, p in zip(self.uids, self._old, strict=True):
            net.move_nodespace(u, p)


@dataclass
class SetActivator(Command):
    """Set a node space's activator for a gate type; undo restores the old value."""

    nodespace: str
    gate_type: str
    value: float
    _old: float = 1.0
    label = "set activator"

    def do(self, net: Nodenet) -> None:
        old = net.activators(self.nodespace).get(self.gate_type, 1.0)
        net.set_activator(self.nodespace, self.gate_type, self.value)
        self._old = old

    def undo(self, net: Nodenet) -> None:
        net.set_activator(self.nodespace, self.gate_type, self._old)


@dataclass
class Batch(Command):
    """Several commands as one undo step; if one fails, the ones before it are undone."""

    commands: list[Command]
    label: str = "edit"  # type: ignore[assignment]

    def do(self, net: Nodenet) -> list[Any]:
        done: list[Command] = []
        results = []
        try:
            for c in self.commands:
                results.append(c.do(net))
                done.append(c)
        except Exception:
            for c in reversed(done):
                c.undo(net)
            raise
        return results

    def undo(self, net: Nodenet) -> None:
        for c in reversed(self.commands):
            c.undo(net)


class History:
    """Applies commands to a net and keeps a bounded undo/redo history."""

    def __init__(self, limit: int = 200) -> None:
        if limit < 1:
            raise NodenetError("history limit must be at least 1")
        self.limit = limit
        self._undo: deque[Command] = deque(maxlen=limit)
        self._redo: list[Command] = []
        self.revision = 0  # bumped on every apply, undo and redo (for "unsaved changes")

    def apply(self, net: Nodenet, cmd: Command) -> Any:
        """Run ``cmd``; on error nothing changes and the error propagates."""
        with net.lock:
            result = cmd.do(net)
            self._undo.append(cmd)
            self._redo.clear()
            self.revision += 1
            return result

    @property
    def can_undo(self) -> bool:
        """Whether there is a command to undo."""
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        """Whether there is an undone command to redo."""
        return bool(self._redo)

    def undo(self, net: Nodenet) -> str | None:
        """Undo the newest command; returns its label (None if there was nothing to undo)."""
        with net.lock:
            if not self._undo:
                return None
            cmd = self._undo.pop()
            cmd.undo(net)
            self._redo.append(cmd)
            self.revision += 1
            return cmd.label

    def redo(self, net: Nodenet) -> str | None:
        """Redo the newest undone command; returns its label (None if there was nothing to redo)."""
        with net.lock:
            if not self._redo:
                return None
            cmd = self._redo.pop()
            cmd.do(net)
            self._undo.append(cmd)
            self.revision += 1
            return cmd.label

    def clear(self) -> None:
        """Forget every command (after loading another net)."""
        self._undo.clear()
        self._redo.clear()
