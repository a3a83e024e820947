"""The editor's editing requests: canvas clicks and drags, create, link, select, delete,
undo/redo, names, parameters, gates, links, activators and moving between node spaces.

Every change to the net is one ``core.nodenet.commands`` command applied through the runner,
so it is one step of the undo history all front ends share. Selection, the armed *Create*
type and a pending link are per client (``ClientState``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from core.nodenet import RECIPROCAL
from core.nodenet import commands as cmd
from core.nodenet.layout import layout_nodespace

from .forms import FormError, GateParamsForm, LinkForm, NameForm, parse_params, validate
from .screen import in_rect, project
from .view import hit_test

if TYPE_CHECKING:
    from .controller import ClientState, Controller

NODESPACE_TYPE = "node space"


class Editing:
    """Requests that change the net or a client's selection."""

    def __init__(self, controller: Controller) -> None:
        self.c = controller

    def _edit(self, command: cmd.Command) -> Any:
        """Apply one core command through the runner: one undo step, shared by every client."""
        return self.c.runner.edit(command)

    # ------------------------------------------------------------------ create and link
    def set_place(self, cs: ClientState, type_name: str | None) -> None:
        """Arm *Create* with a node type (or node space); the next click on empty canvas
        places one and disarms it (choosing the type again re-arms)."""
        if type_name in (None, "", "(select)"):
            cs.place_type = None
            return
        if type_name != NODESPACE_TYPE and type_name not in self.c.net.types:
            raise FormError(f"unknown node type {type_name!r}")
        cs.place_type = type_name
        cs.link_source = None

    def set_reciprocal(self, cs: ClientState, on: bool) -> None:
        cs.reciprocal = bool(on)

    def create(
        self, cs: ClientState, type_name: str, x: float, y: float, name: str | None = None
    ) -> str:
        pos = (float(x), float(y))
        if type_name == NODESPACE_TYPE:
            uid = self._edit(cmd.CreateNodespace(cs.nodespace, name, pos))
            cs.selection, cs.ns_selection = [], [uid]
        else:
            uid = self._edit(cmd.CreateNode(type_name, cs.nodespace, name, pos))
            cs.selection, cs.ns_selection = [uid], []
        cs.link = None
        return uid

    def click(self, cs: ClientState, x: float, y: float, modifier: str | None = None) -> str:
        """A click on the canvas at world (x, y); returns what was hit (for tests)."""
        lay = self.c.publisher.layout(cs.nodespace)
        hit = hit_test(lay, (x, y))
        add = modifier == "shift"
        if cs.place_type is not None and hit.kind == "none":
            t = cs.place_type
            cs.place_type = None  # one node per choice: a stray click creates nothing
            self.create(cs, t, x, y)
            return "create"
        if hit.kind == "gate" and not add:
            assert hit.uid is not None and hit.port is not None
            cs.link_source = (hit.uid, hit.port)
            cs.selection, cs.ns_selection, cs.link = [hit.uid], [], None
            return "gate"
        if cs.link_source is not None and hit.kind in ("node", "slot"):
            assert hit.uid is not None
            self._link_to(cs, hit.uid, hit.port)
            return "link"
        if hit.kind in ("node", "gate", "slot"):
            assert hit.uid is not None
            self._select(cs, hit.uid, add, space=False)
        elif hit.kind == "portal":  # a placeholder for the node space a link leads to
            assert hit.uid is not None
            self.enter(cs, hit.uid)
        elif hit.kind == "nodespace":
            assert hit.uid is not None
            self._select(cs, hit.uid, add, space=True)
        elif hit.kind == "link":
            cs.selection, cs.ns_selection, cs.link = [], [], hit.link
        elif not add:
            cs.selection, cs.ns_selection, cs.link = [], [], None
            cs.link_source = None
        return hit.kind

    def _select(self, cs: ClientState, uid: str, add: bool, space: bool) -> None:
        lst = cs.ns_selection if space else cs.selection
        if add:
            if uid in lst:
                lst.remove(uid)
            else:
                lst.append(uid)
        else:
            cs.selection, cs.ns_selection = ([], [uid]) if space else ([uid], [])
        cs.link = None

    def _link_to(self, cs: ClientState, target: str, slot: str | None) -> None:
        net = self.c.net
        assert cs.link_source is not None
        src, gate = cs.link_source
        t = net.node_type(target)
        if slot is None:
            if not t.slots:
                raise FormError(f"{target} ({t.name}) has no slots to link to")
            slot = "gen" if "gen" in t.slots else t.slots[0]
        back = RECIPROCAL.get(gate)
        pair = cs.reciprocal and back is not None
        if pair and (back not in t.gates or "gen" not in net.node_type(src).slots):
            raise FormError(
                f"cannot create the reciprocal {back} link: {target} has no {back} gate"
            )
        self._edit(cmd.create_link(src, gate, target, slot, 1.0, reciprocal=pair))
        cs.link_source = None
        # the inspector follows what was just made: the new link, ready for its weight
        cs.selection, cs.ns_selection = [], []
        cs.link = net.find_link(src, gate, target, slot)

    def link(
        self,
        cs: ClientState | None,
        src: str,
        gate: str,
        dst: str,
        slot: str,
        weight: Any = 1.0,
        reciprocal: bool = False,
    ) -> None:
        w = validate(LinkForm, weight=weight, st=(0, 0, 0, 0)).weight
        pair = bool(reciprocal) and gate in RECIPROCAL
        self._edit(cmd.create_link(src, gate, dst, slot, w, reciprocal=pair))

    def cancel(self, cs: ClientState) -> None:
        """Escape: drop a pending link and disarm *Create*."""
        cs.link_source = None
        cs.place_type = None

    # ------------------------------------------------------------------ selection
    def rect_select(
        self,
        cs: ClientState,
        camera: dict[str, Any],
        lo: tuple[float, float],
        hi: tuple[float, float],
        add: bool = False,
    ) -> int:
        lay = self.c.publisher.layout(cs.nodespace)
        args = (camera["wxyz"], camera["position"], camera["fov"], camera["aspect"])
        nodes = [lay.uids[i] for i in np.nonzero(in_rect(project(lay.pos, *args), lo, hi))[0]]
        spaces = [
            lay.ns_uids[i] for i in np.nonzero(in_rect(project(lay.ns_pos, *args), lo, hi))[0]
        ]
        if add:
            cs.selection += [u for u in nodes if u not in cs.selection]
            cs.ns_selection += [u for u in spaces if u not in cs.ns_selection]
        else:
            cs.selection, cs.ns_selection = nodes, spaces
        cs.link = None
        return len(nodes) + len(spaces)

    def select(self, cs: ClientState, uids: list[str], spaces: list[str] | None = None) -> None:
        net = self.c.net
        for u in uids:
            if not net.has_node(u):
                raise FormError(f"unknown node {u!r}")
        cs.selection, cs.ns_selection, cs.link = list(uids), list(spaces or []), None

    def select_link(self, cs: ClientState, lid: int) -> None:
        self.c.net.link_info(lid)
        cs.selection, cs.ns_selection, cs.link = [], [], lid

    # ------------------------------------------------------------------ moving
    def drag(
        self,
        cs: ClientState,
        phase: str,
        uid: str | None,
        x: float,
        y: float,
        kind: str = "node",
    ) -> None:
        """Drag the grabbed node or node space (``kind``) and the rest of the selection
        (nodes and node spaces) with it; one undo step at the end."""
        lay = self.c.publisher.layout(cs.nodespace)
        if phase == "start":
            grabbed = lay.ns_uids if kind == "nodespace" else lay.uids
            if uid is None or uid not in grabbed:
                cs.drag = None
                return
            if kind == "nodespace" and uid not in cs.ns_selection:
                cs.selection, cs.ns_selection, cs.link = [], [uid], None
            elif kind != "nodespace" and uid not in cs.selection:
                cs.selection, cs.ns_selection, cs.link = [uid], [], None
            ix = lay.index
            cs.drag = {
                "grab": np.array([x, y]),
                "idx": [ix[u] for u in cs.selection if u in ix],
                "ns_idx": [lay.ns_uids.index(u) for u in cs.ns_selection if u in lay.ns_uids],
                "pos": lay.pos.copy(),
                "ns_pos": lay.ns_pos.copy(),
            }
            return
        if cs.drag is None:
            return
        d = cs.drag
        delta = np.array([x, y]) - d["grab"]
        pos, ns_pos = lay.pos.copy(), lay.ns_pos.copy()
        pos[d["idx"]] += delta
        ns_pos[d["ns_idx"]] += delta
        d["pos"], d["ns_pos"] = pos, ns_pos
        if phase == "update":
            cs.port.show_positions(lay.with_spaces(ns_pos) if d["ns_idx"] else lay, pos)
            return
        cs.drag = None  # phase "end"
        if not np.any(delta) or not (d["idx"] or d["ns_idx"]):
            cs.port.show_positions(lay, lay.pos)
            return
        parts: list[cmd.Command] = []
        if d["idx"]:
            parts.append(
                cmd.MoveNodes(
                    [lay.uids[i] for i in d["idx"]],
                    [(float(pos[i, 0]), float(pos[i, 1])) for i in d["idx"]],
                )
            )
        if d["ns_idx"]:
            parts.append(
                cmd.MoveNodespaces(
                    [lay.ns_uids[i] for i in d["ns_idx"]],
                    [(float(ns_pos[i, 0]), float(ns_pos[i, 1])) for i in d["ns_idx"]],
                )
            )
        self._edit(parts[0] if len(parts) == 1 else cmd.Batch(parts, label="move"))

    def move(
        self, cs: ClientState | None, uids: list[str], positions: list[tuple[float, float]]
    ) -> None:
        new = [(float(p[0]), float(p[1])) for p in positions]
        self._edit(cmd.MoveNodes(list(uids), new))

    def layout(self, cs: ClientState) -> int:
        """*Layout*: lay out the selection (nodes and node spaces), or the whole node space
        when nothing is selected, by link type (``core.nodenet.layout``); one undo step."""
        net = self.c.net
        if cs.selection or cs.ns_selection:
            p = layout_nodespace(net, cs.nodespace, cs.selection, cs.ns_selection)
        else:
            p = layout_nodespace(net, cs.nodespace)
        parts: list[cmd.Command] = []
        if p.nodes:
            parts.append(cmd.MoveNodes(p.nodes, p.node_positions))
        if p.spaces:
            parts.append(cmd.MoveNodespaces(p.spaces, p.space_positions))
        if not parts:
            raise FormError("nothing to lay out in this node space")
        self._edit(cmd.Batch(parts, label="layout"))
        return len(p.nodes) + len(p.spaces)

    # ------------------------------------------------------------------ delete, undo
    def delete(self, cs: ClientState) -> int:
        parts: list[cmd.Command] = []
        if cs.link is not None and not cs.selection and not cs.ns_selection:
            parts.append(cmd.DeleteLinks([cs.link]))
        if cs.selection:
            parts.append(cmd.DeleteNodes(list(cs.selection)))
        # selected spaces are children of the client's space, so they never hold selected nodes
        parts.extend(cmd.DeleteNodespace(u) for u in cs.ns_selection)
        if not parts:
            raise FormError("nothing selected to delete")
        n = len(cs.selection) + len(cs.ns_selection) + (1 if cs.link is not None else 0)
        self._edit(parts[0] if len(parts) == 1 else cmd.Batch(parts, label="delete"))
        cs.selection, cs.ns_selection, cs.link = [], [], None
        return n

    def undo(self, cs: ClientState | None) -> str:
        label = self.c.runner.undo()
        if label is None:
            raise FormError("nothing to undo")
        if cs is not None:
            cs.port.notify("Undone", label, "gray")
        return label

    def redo(self, cs: ClientState | None) -> str:
        label = self.c.runner.redo()
        if label is None:
            raise FormError("nothing to redo")
        if cs is not None:
            cs.port.notify("Redone", label, "gray")
        return label

    # ------------------------------------------------------------------ properties
    def _one_node(self, cs: ClientState) -> str:
        if len(cs.selection) != 1:
            raise FormError("select exactly one node")
        return cs.selection[0]

    def rename(self, cs: ClientState, name: Any) -> None:
        checked = validate(NameForm, name=name).name
        if len(cs.ns_selection) == 1 and not cs.selection:
            self._edit(cmd.RenameNodespace(cs.ns_selection[0], checked))
        else:
            self._edit(cmd.RenameNode(self._one_node(cs), checked))

    def set_params(self, cs: ClientState, text: str) -> None:
        uid = self._one_node(cs)
        t = self.c.net.node_type(uid)
        params = parse_params(text, dict(t.parameters))
        if params:
            self._edit(cmd.SetParams(uid, params))

    def set_gate(self, cs: ClientState, gate: str, **values: Any) -> None:
        uid = self._one_node(cs)
        if gate not in self.c.net.node_type(uid).gates:
            raise FormError(f"{uid} has no gate {gate!r}")
        form = validate(GateParamsForm, **values)
        self._edit(cmd.SetGateParams(uid, gate, form.model_dump()))

    def set_link(self, cs: ClientState, weight: Any, st: Any) -> None:
        if cs.link is None:
            raise FormError("select a link first")
        form = validate(LinkForm, weight=weight, st=st)
        net = self.c.net
        li = net.link_info(cs.link)
        self._edit(
            cmd.Batch(
                [cmd.SetLinkWeight(cs.link, form.weight), cmd.SetLinkSt(cs.link, form.st)],
                label="set link",
            )
        )
        cs.link = net.find_link(li.source, li.gate, li.target, li.slot)

    def set_activator(self, cs: ClientState, gate_type: str, value: Any) -> None:
        if gate_type not in self.c.net.gate_types:
            raise FormError(f"unknown gate type {gate_type!r}")
        v = validate(LinkForm, weight=value, st=(0, 0, 0, 0)).weight
        self._edit(cmd.SetActivator(cs.nodespace, gate_type, v))

    # ------------------------------------------------------------------ node spaces
    def enter(self, cs: ClientState, uid: str | None = None) -> None:
        """Show node space ``uid`` (default: the one selected); the browser frames it."""
        if uid is None:
            if len(cs.ns_selection) != 1:
                raise FormError("select one node space to enter")
            uid = cs.ns_selection[0]
        if not self.c.net.has_nodespace(uid):
            raise FormError(f"unknown node space {uid!r}")
        cs.nodespace = uid
        cs.selection, cs.ns_selection, cs.link, cs.link_source = [], [], None, None

    def leave(self, cs: ClientState) -> None:
        """Up: show the parent node space, with the one left selected."""
        info = self.c.net.nodespace(cs.nodespace)
        if info.parent is None:
            raise FormError("already at the root node space")
        prev = cs.nodespace
        self.enter(cs, info.parent)
        cs.ns_selection = [prev]
