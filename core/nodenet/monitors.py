"""Monitors: time series of gates, slots, link weights, activators, DataSources and expressions."""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import NodenetError
from .net import Nodenet
from .persist import MonitorModel, atomic_write_text


@dataclass
class Monitor:
    """One monitor: its definition, a reader, and the recorded (step, value) series."""

    id: int
    model: MonitorModel
    read: Callable[[Nodenet], float]
    steps: list[int] = field(default_factory=list)
    values: list[float] = field(default_factory=list)

    @property
    def name(self) -> str:
        """The monitor's name (its column in a trace or export)."""
        return self.model.name


def _default_name(m: MonitorModel) -> str:
    if m.kind in ("gate", "slot"):
        return f"{m.kind} {m.gate or m.slot} @ {m.node}"
    if m.kind == "link":
        return f"link {m.node}.{m.gate} -> {m.target}.{m.slot}"
    if m.kind == "activator":
        return f"activator {m.gate_type} @ {m.nodespace}"
    if m.kind == "datasource":
        return f"datasource {m.datasource}"
    return f"custom {m.expression}"


MONITOR_SPECS = (
    "gate:NODE[:GATE], slot:NODE[:SLOT], link:SRC:GATE:DST:SLOT, activator:NODESPACE:TYPE "
    "or datasource:[SPACE/]NAME"
)


def datasource_address(net: Nodenet, text: str) -> tuple[str, str]:
    """``NAME`` or ``SPACE/NAME`` -> (node-space uid, DataSource name).

    ``NAME`` is a DataSource of the root's tables. ``SPACE/NAME`` (split at the first ``/``)
    is one of node space SPACE (a uid or a unique name), which must own its DataSources
    (``own_io``); an empty SPACE means the root, so ``/a/b`` is the root's ``a/b``.
    Raises NodenetError naming the problem (callers add where the text came from).
    """
    space, sep, name = text.partition("/")
    if not sep:
        space, name = "", text
    if not name:
        raise NodenetError("empty DataSource name")
    if not space:
        return net.root, name
    if net.has_nodespace(space):
        uid = space
    else:
        found = [u for u in net.nodespaces() if net.nodespace(u).name == space]
        if not found:
            raise NodenetError(f"no node space with uid or name {space!r}")
        if len(found) > 1:
            raise NodenetError(f"node-space name {space!r} is not unique; use a uid")
        uid = found[0]
    if not net.nodespace_owns_io(uid):
        owner = uid
        while not net.nodespace_owns_io(owner):
            owner = net.nodespace(owner).parent or net.root
        hint = name if owner == net.root else f"{net.nodespace(owner).name}/{name}"
        raise NodenetError(
            f"node space {space!r} has no DataSources of its own (its sensors read "
            f"those of {net.nodespace(owner).name!r}); write {hint!r}"
        )
    return uid, name


def parse_monitor(net: Nodenet, spec: str) -> MonitorModel:
    """A monitor definition from its one-line form (the CLI's ``--monitor``, a sweep's
    ``monitors``): ``gate:NODE[:GATE]``, ``slot:NODE[:SLOT]``, ``link:SRC:GATE:DST:SLOT``,
    ``activator:NODESPACE:GATETYPE`` or ``datasource:[SPACE/]NAME``; NODE is a uid or a unique
    name, SPACE/NAME as in :func:`datasource_address`.

    Raises NodenetError ``monitor 'SPEC': ...`` naming the spec and the problem.
    """
    parts = spec.split(":")
    kind = parts[0]

    def node(ref: str) -> str:
        if net.has_node(ref):
            return ref
        found = net.find_nodes(ref)
        if len(found) == 1:
            return found[0]
        if not found:
            raise NodenetError(f"monitor {spec!r}: no node with uid or name {ref!r}")
        raise NodenetError(f"monitor {spec!r}: name {ref!r} is not unique; use a uid")

    if kind in ("gate", "slot") and len(parts) in (2, 3):
        which = parts[2] if len(parts) == 3 else "gen"
        if kind == "gate":
            return MonitorModel(kind="gate", node=node(parts[1]), gate=which)
        return MonitorModel(kind="slot", node=node(parts[1]), slot=which)
    if kind == "link" and len(parts) == 5:
        return MonitorModel(
            kind="link", node=node(parts[1]), gate=parts[2], target=node(parts[3]), slot=parts[4]
        )
    if kind == "activator" and len(parts) == 3:
        return MonitorModel(kind="activator", nodespace=parts[1], gate_type=parts[2])
    if kind == "datasource" and len(parts) == 2:
        try:
            ns, name = datasource_address(net, parts[1])
        except NodenetError as exc:
            raise NodenetError(f"monitor {spec!r}: {exc}") from None
        if ns == net.root:
            return MonitorModel(kind="datasource", datasource=name)
        return MonitorModel(
            kind="datasource", datasource=name, nodespace=ns, name=f"datasource {parts[1]}"
        )
    raise NodenetError(f"monitor {spec!r}: expected {MONITOR_SPECS}")


class Monitors:
    """The monitors of one net. Values are recorded after every runner step.

    A monitor whose target is gone records NaN. Custom monitors evaluate a Python expression
    with ``net`` in scope; they exist only when ``allow_python`` is set (the app allows it
    only when bound to loopback).
    """

    def __init__(self, allow_python: bool = True) -> None:
        self.allow_python = allow_python
        self._items: dict[int, Monitor] = {}
        self._next = 1

    def __iter__(self):
        return iter(list(self._items.values()))

    def __len__(self) -> int:
        return len(self._items)

    def get(self, mid: int) -> Monitor:
        """The monitor with id ``mid``; NodenetError for an unknown id."""
        m = self._items.get(mid)
        if m is None:
            raise NodenetError(f"unknown monitor {mid!r}")
        return m

    def add(self, net: Nodenet, model: MonitorModel) -> int:
        """Add a monitor from its definition (validated against ``net`` now)."""
        reader = self._reader(net, model)
        if not model.name:
            model = model.model_copy(update={"name": _default_name(model)})
        mid = self._next
        self._next += 1
        self._items[mid] = Monitor(mid, model, reader)
        return mid

    def add_gate(self, net: Nodenet, node: str, gate: str = "gen", name: str = "") -> int:
        """Record a gate's output every step; returns the monitor's id."""
        return self.add(net, MonitorModel(kind="gate", node=node, gate=gate, name=name))

    def add_slot(self, net: Nodenet, node: str, slot: str = "gen", name: str = "") -> int:
        """Record a slot's input every step; returns the monitor's id."""
        return self.add(net, MonitorModel(kind="slot", node=node, slot=slot, name=name))

    def add_link(self, net: Nodenet, link_id: int, name: str = "") -> int:
        """Record a link's weight every step; returns the monitor's id."""
        li = net.link_info(link_id)
        return self.add(
            net,
            MonitorModel(
                kind="link", node=li.source, gate=li.gate, target=li.target, slot=li.slot, name=name
            ),
        )

    def add_activator(self, net: Nodenet, nodespace: str, gate_type: str, name: str = "") -> int:
        """Record a node space's activator for ``gate_type`` every step; returns the id."""
        return self.add(
            net, MonitorModel(kind="activator", nodespace=nodespace, gate_type=gate_type, name=name)
        )

    def add_datasource(
        self, net: Nodenet, datasource: str, nodespace: str = "root", name: str = ""
    ) -> int:
        """A DataSource value (this is how agent modulators are monitored)."""
        return self.add(
            net,
            MonitorModel(kind="datasource", datasource=datasource, nodespace=nodespace, name=name),
        )

    def add_custom(self, net: Nodenet, expression: str, name: str = "") -> int:
        """Record a Python expression over ``net`` every step (only with ``allow_python``)."""
        return self.add(net, MonitorModel(kind="custom", expression=expression, name=name))

    def remove(self, mid: int) -> None:
        """Remove a monitor and its values."""
        self.get(mid)
        del self._items[mid]

    def clear_values(self) -> None:
        """Forget every recorded value (the monitors stay)."""
        for m in self._items.values():
            m.steps.clear()
            m.values.clear()

    def _reader(self, net: Nodenet, m: MonitorModel) -> Callable[[Nodenet], float]:
        def need(value: str | None, what: str) -> str:
            if not value:
                raise NodenetError(f"{m.kind} monitor needs {what}")
            return value

        if m.kind == "gate":
            node, gate = need(m.node, "a node"), m.gate or "gen"
            net.gate(node, gate)
            return lambda n: n.gate(node, gate) if n.has_node(node) else math.nan
        if m.kind == "slot":
            node, slot = need(m.node, "a node"), m.slot or "gen"
            net.slot(node, slot)
            return lambda n: n.slot(node, slot) if n.has_node(node) else math.nan
        if m.kind == "link":
            ends = (need(m.node, "a source"), need(m.gate, "a gate"))
            ends2 = (need(m.target, "a target"), need(m.slot, "a slot"))
            if net.find_link(*ends, *ends2) is None:
                raise NodenetError(f"no link {ends[0]}.{ends[1]} -> {ends2[0]}.{ends2[1]}")

            def read_link(n: Nodenet) -> float:
                try:
                    lid = n.find_link(*ends, *ends2)
                except NodenetError:
                    return math.nan
                return math.nan if lid is None else float(n.get_link_weights([lid])[0])

            return read_link
        if m.kind == "activator":
            ns, gt = need(m.nodespace, "a node space"), need(m.gate_type, "a gate type")
            net.activator(ns, gt)
            return lambda n: n.activator(ns, gt) if n.has_nodespace(ns) else math.nan
        if m.kind == "datasource":
            ds, ns = need(m.datasource, "a DataSource name"), m.nodespace or "root"
            net.datasource(ds, ns)
            return lambda n: n.datasource(ds, ns) if n.has_nodespace(ns) else math.nan
        if m.kind == "custom":
            if not self.allow_python:
                raise NodenetError("custom (Python) monitors are disabled on this server")
            expr = need(m.expression, "an expression")
            try:
                code = compile(expr, "<monitor>", "eval")
            except SyntaxError as exc:
                raise NodenetError(
                    f"custom monitor expression is not valid Python: {exc.msg}"
                ) from None
            env: dict[str, Any] = {"np": np, "math": math}

            def read_custom(n: Nodenet) -> float:
                try:
                    return float(eval(code, env, {"net": n}))  # noqa: S307 - loopback-only feature
                except Exception:
                    return math.nan

            return read_custom
        raise NodenetError(f"unknown monitor kind {m.kind!r}")

    def record(self, net: Nodenet) -> None:
        """Append every monitor's value at the net's current step."""
        step = net.step_count
        for m in self._items.values():
            m.steps.append(step)
            m.values.append(float(m.read(net)))

    def truncate(self, step: int) -> None:
        """Forget values recorded after ``step`` (used by step-back)."""
        for m in self._items.values():
            while m.steps and m.steps[-1] > step:
                m.steps.pop()
                m.values.pop()

    def series(self, mid: int) -> tuple[np.ndarray, np.ndarray]:
        """(steps, values) of one monitor as numpy arrays."""
        m = self.get(mid)
        return np.asarray(m.steps, np.int64), np.asarray(m.values, float)

    def models(self) -> list[MonitorModel]:
        """The monitors' definitions, as saved in a net file."""
        return [m.model for m in self._items.values()]

    def table(self) -> tuple[list[int], list[str], list[list[float]]]:
        """All series aligned by step: (steps, names, rows)."""
        items = list(self._items.values())
        steps = sorted({s for m in items for s in m.steps})
        index = {s: k for k, s in enumerate(steps)}
        rows = [[math.nan] * len(items) for _ in steps]
        for j, m in enumerate(items):
            for s, v in zip(m.steps, m.values, strict=True):
                rows[index[s]][j] = v
        return steps, [m.name for m in items], rows

    def csv_text(self) -> str:
        """Every monitor's values as CSV text: a ``step`` column, then one column per monitor."""
        steps, names, rows = self.table()
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["step", *names])
        for s, row in zip(steps, rows, strict=True):
            w.writerow([s, *("" if math.isnan(v) else repr(v) for v in row)])
        return buf.getvalue()

    def export_csv(self, path: str | os.PathLike[str]) -> None:
        """Write ``csv_text()`` to ``path``."""
        atomic_write_text(path, self.csv_text())

    def export_npz(self, path: str | os.PathLike[str]) -> None:
        """Write every monitor's steps and values to a numpy ``.npz`` file."""
        arrays: dict[str, np.ndarray] = {}
        for m in self._items.values():
            arrays[f"m{m.id}_steps"] = np.asarray(m.steps, np.int64)
            arrays[f"m{m.id}_values"] = np.asarray(m.values, float)
        arrays["names"] = np.asarray([m.name for m in self._items.values()], dtype=str)
        arrays["ids"] = np.asarray([m.id for m in self._items.values()], np.int64)
        tmp = f"{os.fspath(path)}.tmp.npz"
        np.savez(tmp, **arrays)
        os.replace(tmp, path)
