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
        return self.add(net, MonitorModel(kind="gate", node=node, gate=gate, name=name))

    def add_slot(self, net: Nodenet, node: str, slot: str = "gen", name: str = "") -> int:
        return self.add(net, MonitorModel(kind="slot", node=node, slot=slot, name=name))

    def add_link(self, net: Nodenet, link_id: int, name: str = "") -> int:
        li = net.link_info(link_id)
        return self.add(
            net,
            MonitorModel(
                kind="link", node=li.source, gate=li.gate, target=li.target, slot=li.slot, name=name
            ),
        )

    def add_activator(self, net: Nodenet, nodespace: str, gate_type: str, name: str = "") -> int:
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
        return self.add(net, MonitorModel(kind="custom", expression=expression, name=name))

    def remove(self, mid: int) -> None:
        self.get(mid)
        del self._items[mid]

    def clear_values(self) -> None:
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
        m = self.get(mid)
        return np.asarray(m.steps, np.int64), np.asarray(m.values, float)

    def models(self) -> list[MonitorModel]:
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
        steps, names, rows = self.table()
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["step", *names])
        for s, row in zip(steps, rows, strict=True):
            w.writerow([s, *("" if math.isnan(v) else repr(v) for v in row)])
        return buf.getvalue()

    def export_csv(self, path: str | os.PathLike[str]) -> None:
        atomic_write_text(path, self.csv_text())

    def export_npz(self, path: str | os.PathLike[str]) -> None:
        arrays: dict[str, np.ndarray] = {}
        for m in self._items.values():
            arrays[f"m{m.id}_steps"] = np.asarray(m.steps, np.int64)
            arrays[f"m{m.id}_values"] = np.asarray(m.values, float)
        arrays["names"] = np.asarray([m.name for m in self._items.values()], dtype=str)
        arrays["ids"] = np.asarray([m.id for m in self._items.values()], np.int64)
        tmp = f"{os.fspath(path)}.tmp.npz"
        np.savez(tmp, **arrays)
        os.replace(tmp, path)
