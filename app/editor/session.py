"""The editor's thin interface over the core: one net, its history, stepping, monitors and files.

Only the controller thread calls into a Session, so nothing here is locked beyond the net's
own lock. Everything the editor needs from core goes through this class, which keeps the
switch-over points to core's runtime/persistence modules in one place.
"""

from __future__ import annotations

import csv
import io
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from core.nodenet import Nodenet, NodenetError

from .edits import Command, History

try:  # request/confirm script states, once core provides them
    from core.nodenet.recon import recon_states as _script_states
except ImportError:  # pragma: no cover - depends on what core provides
    _script_states = None

try:
    from core.nodenet import persist as _persist  # type: ignore
except ImportError:  # pragma: no cover
    _persist = None


@dataclass
class Monitor:
    """A recorded value per step: a gate, a slot or a link weight."""

    id: int
    kind: str  # "gate" | "slot" | "link"
    target: tuple[Any, ...]
    label: str
    steps: list[int] = field(default_factory=list)
    values: list[float] = field(default_factory=list)


def _read_monitor(net: Nodenet, m: Monitor) -> float:
    if m.kind == "gate":
        return net.gate(m.target[0], m.target[1])
    if m.kind == "slot":
        return net.slot(m.target[0], m.target[1])
    lid = net.find_link(*m.target)
    return float("nan") if lid is None else net.link_info(lid).weight


class Session:
    """A net being edited: the net, undo history, step-back buffer, monitors and its file."""

    def __init__(self, net: Nodenet, path: Path | None = None, back_limit: int = 200) -> None:
        self.net = net
        self.path = path
        self.dirty = False
        self.history = History()
        self._back: deque[dict[str, Any]] = deque(maxlen=back_limit)
        self.monitors: dict[int, Monitor] = {}
        self._next_monitor = 1
        # Called before every step, e.g. by an environment that writes DataSources.
        self.before_step: Callable[[Nodenet], None] | None = None

    # ---------------------------------------------------------------- editing
    def edit(self, cmd: Command) -> Any:
        result = self.history.apply(self.net, cmd)
        self.dirty = True
        return result

    def undo(self) -> str | None:
        label = self.history.undo(self.net)
        self.dirty = self.dirty or label is not None
        return label

    def redo(self) -> str | None:
        label = self.history.redo(self.net)
        self.dirty = self.dirty or label is not None
        return label

    # ---------------------------------------------------------------- stepping
    def step(self, n: int = 1, until: Callable[[Nodenet], bool] | None = None) -> int:
        """Step ``n`` times (stopping early once ``until`` holds); returns the steps done."""
        done = 0
        for _ in range(n):
            self._back.append(self.net.snapshot())
            if self.before_step is not None:
                self.before_step(self.net)
            self.net.step(1)
            done += 1
            self._sample()
            if until is not None and until(self.net):
                break
        return done

    @property
    def can_step_back(self) -> bool:
        return bool(self._back)

    def step_back(self, n: int = 1) -> int:
        done = 0
        while done < n and self._back:
            self.net.restore(self._back.pop())
            done += 1
        if done:
            s = self.net.step_count
            for m in self.monitors.values():
                while m.steps and m.steps[-1] > s:
                    m.steps.pop()
                    m.values.pop()
        return done

    def reset(self) -> None:
        self.net.reset()
        self._back.clear()
        for m in self.monitors.values():
            m.steps.clear()
            m.values.clear()

    @property
    def step_count(self) -> int:
        return self.net.step_count

    def script_states(self) -> dict[str, str]:
        """The script state of each script node (empty until core provides script nodes)."""
        if _script_states is None:
            return {}
        try:
            return dict(_script_states(self.net))
        except Exception:  # a half-built net must not break drawing
            return {}

    # ---------------------------------------------------------------- monitors
    def add_monitor(self, kind: str, target: tuple[Any, ...], label: str | None = None) -> int:
        """Add a gate/slot/link monitor after checking that its target exists."""
        if kind == "gate":
            self.net.gate(*target)
        elif kind == "slot":
            self.net.slot(*target)
        elif kind == "link":
            if self.net.find_link(*target) is None:
                raise NodenetError(f"no link {target}")
        else:
            raise NodenetError(f"unknown monitor kind {kind!r}")
        mid = self._next_monitor
        self._next_monitor += 1
        if label is None:
            if kind == "link":
                label = f"{target[0]}.{target[1]}->{target[2]}.{target[3]}"
            else:
                label = f"{self.net.node(target[0]).name}.{target[1]}"
        m = Monitor(mid, kind, tuple(target), label)
        self.monitors[mid] = m
        m.steps.append(self.net.step_count)
        m.values.append(_read_monitor(self.net, m))
        return mid

    def remove_monitor(self, mid: int) -> None:
        if mid not in self.monitors:
            raise NodenetError(f"unknown monitor {mid}")
        del self.monitors[mid]

    def monitor_value(self, mid: int) -> float:
        m = self.monitors[mid]
        return m.values[-1] if m.values else _read_monitor(self.net, m)

    def _sample(self) -> None:
        s = self.net.step_count
        for m in self.monitors.values():
            try:
                v = _read_monitor(self.net, m)
            except NodenetError:  # its node was deleted: record a gap
                v = float("nan")
            m.steps.append(s)
            m.values.append(v)
            if len(m.steps) > 10000:  # keep plots and memory bounded
                del m.steps[:1000]
                del m.values[:1000]

    def monitors_csv(self) -> str:
        """All monitors as CSV: one row per step, one column per monitor."""
        steps = sorted({s for m in self.monitors.values() for s in m.steps})
        cols = list(self.monitors.values())
        lookup = [dict(zip(m.steps, m.values, strict=True)) for m in cols]
        out = io.StringIO()
        w = csv.writer(out)
        w.writerow(["step", *[m.label for m in cols]])
        for s in steps:
            w.writerow([s, *["" if s not in d else repr(d[s]) for d in lookup]])
        return out.getvalue()

    # ---------------------------------------------------------------- files
    def save(self, path: Path | None = None) -> Path:
        target = path or self.path
        if target is None:
            raise NodenetError("this net has no file yet: use Save as")
        save_net(self.net, target)
        self.path = Path(target)
        self.dirty = False
        return self.path


def save_net(net: Nodenet, path: Path) -> None:
    if _persist is None:
        raise NodenetError("saving needs core.nodenet.persist, which is not available")
    _persist.save_net(net, path)


def load_net(path: Path, prepare: Callable[[Nodenet], None] | None = None) -> Nodenet:
    """Load a net file; ``prepare`` registers extra node types (native modules) first."""
    if _persist is None:
        raise NodenetError("opening needs core.nodenet.persist, which is not available")
    return _persist.load_net(path, prepare)


def activations(net: Nodenet, uids: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Node activations, gate outputs and slot inputs for ``uids`` (in type gate/slot order)."""
    act = np.empty(len(uids))
    gates: list[float] = []
    slots: list[float] = []
    with net.lock:
        for k, u in enumerate(uids):
            act[k] = net.activation(u)
            gates.extend(net.gates(u).values())
            slots.extend(net.slots(u).values())
    return act, np.asarray(gates), np.asarray(slots)
