"""The runner: stepping, running in a background thread, stop conditions, hooks, step back."""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .commands import Command, History
from .errors import NodenetError
from .monitors import Monitors
from .net import Nodenet
from .state import NetState

StepHook = Callable[[Nodenet], None]


class StopCondition:
    """Something that ends a run: ``check(runner)`` returns a reason string or None."""

    def check(self, runner: Runner) -> str | None:
        """A reason to stop now, or None to go on."""
        raise NotImplementedError


@dataclass
class AtStep(StopCondition):
    """Stop when the net's step counter reaches ``step``."""

    step: int

    def check(self, runner: Runner) -> str | None:
        return f"reached step {self.step}" if runner.net.step_count >= self.step else None


@dataclass
class MonitorCrosses(StopCondition):
    """Stop when a monitor's value crosses ``value`` (``direction``: up, down or either)."""

    monitor: int
    value: float
    direction: str = "either"

    def __post_init__(self) -> None:
        if self.direction not in ("up", "down", "either"):
            raise NodenetError(f"direction must be up, down or either, not {self.direction!r}")
        if not math.isfinite(self.value):
            raise NodenetError("the crossing value must be finite")

    def check(self, runner: Runner) -> str | None:
        m = runner.monitors.get(self.monitor)
        if len(m.values) < 2:
            return None
        a, b = m.values[-2], m.values[-1]
        up = a < self.value <= b
        down = a > self.value >= b
        if (self.direction in ("up", "either") and up) or (
            self.direction in ("down", "either") and down
        ):
            return f"monitor {m.name!r} crossed {self.value} ({a:g} -> {b:g})"
        return None


@dataclass
class NodeInState(StopCondition):
    """Stop when node ``uid`` is in ``state`` according to ``state_of(net, uid)``."""

    uid: str
    state: str
    state_of: Callable[[Nodenet, str], str]

    def check(self, runner: Runner) -> str | None:
        if runner.net.has_node(self.uid) and self.state_of(runner.net, self.uid) == self.state:
            return f"node {self.uid} entered state {self.state!r}"
        return None


@dataclass
class Predicate(StopCondition):
    """Stop when ``fn(net)`` is true."""

    fn: Callable[[Nodenet], bool]
    label: str = "condition"

    def check(self, runner: Runner) -> str | None:
        return f"{self.label} holds" if self.fn(runner.net) else None


class Runner:
    """Runs one net: step, step N, run/pause in a background thread, stop conditions, step
    hooks, step back through a bounded history of snapshots, monitors, and undoable edits.

    All methods are thread-safe: they take the net's lock, so edits from other threads are
    applied between steps.
    """

    def __init__(
        self,
        net: Nodenet,
        history: int = 100,
        undo_limit: int = 200,
        allow_python: bool = True,
    ) -> None:
        if history < 0:
            raise NodenetError("step-back history must be >= 0")
        self._net = net
        self.monitors = Monitors(allow_python=allow_python)
        self.history = History(undo_limit)
        self._snapshots: deque[NetState] = deque(maxlen=history or None)
        self._history_size = history
        self._hooks: list[StepHook] = []
        self.conditions: list[StopCondition] = []
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._state_lock = threading.Lock()
        self.rate: float | None = None
        self.stop_reason: str | None = None
        self.error: str | None = None

    # ------------------------------------------------------------------ the net
    @property
    def net(self) -> Nodenet:
        """The net this runner runs."""
        return self._net

    @property
    def lock(self) -> threading.RLock:
        """The net's lock (held during a step and an edit)."""
        return self._net.lock

    def replace_net(self, net: Nodenet) -> None:
        """Switch to another net (open file): pauses, clears history, monitors and conditions."""
        self.pause()
        with self.lock:
            self._net = net
            self._snapshots.clear()
            self.history.clear()
            self.monitors = Monitors(allow_python=self.monitors.allow_python)
            self.conditions.clear()

    # ------------------------------------------------------------------ hooks and conditions
    def add_step_hook(self, fn: StepHook) -> None:
        """Call ``fn(net)`` after every step (under the net's lock)."""
        self._hooks.append(fn)

    def remove_step_hook(self, fn: StepHook) -> None:
        """Stop calling a step hook; NodenetError when it is not registered."""
        try:
            self._hooks.remove(fn)
        except ValueError:
            raise NodenetError("that step hook is not registered") from None

    def add_condition(self, cond: StopCondition) -> None:
        """Add a stop condition, checked after every step."""
        with self.lock:
            self.conditions.append(cond)

    def clear_conditions(self) -> None:
        """Remove every stop condition."""
        with self.lock:
            self.conditions.clear()

    # ------------------------------------------------------------------ stepping
    def _one_step(self) -> str | None:
        net = self._net
        if self._history_size:
            self._snapshots.append(net.snapshot())
        net.step()
        self.monitors.record(net)
        for hook in list(self._hooks):
            hook(net)
        for cond in self.conditions:
            reason = cond.check(self)
            if reason:
                return reason
        return None

    def step(self, n: int = 1) -> int:
        """Do up to ``n`` steps, stopping early when a condition holds; returns steps done."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise NodenetError(f"number of steps must be a non-negative integer, got {n!r}")
        done = 0
        with self.lock:
            self.stop_reason = None
            for _ in range(n):
                reason = self._one_step()
                done += 1
                if reason:
                    self.stop_reason = reason
                    break
        return done

    def step_back(self, n: int = 1) -> int:
        """Restore the state from ``n`` steps ago (as far as the history reaches)."""
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise NodenetError(f"number of steps must be a non-negative integer, got {n!r}")
        done = 0
        with self.lock:
            snap = None
            while done < n and self._snapshots:
                snap = self._snapshots.pop()
                done += 1
            if snap is not None:
                self._net.restore(snap)
                self.monitors.truncate(self._net.step_count)
        return done

    def clear_step_history(self) -> int:
        """Forget the step-back history (e.g. after a reset, so Step back cannot return to
        the steps before it); edits' undo history is kept. Returns the snapshots dropped."""
        with self.lock:
            n = len(self._snapshots)
            self._snapshots.clear()
        return n

    @property
    def can_step_back(self) -> int:
        """How many steps back the history reaches."""
        return len(self._snapshots)

    # ------------------------------------------------------------------ running
    @property
    def running(self) -> bool:
        """Whether the background thread of ``run`` is running."""
        t = self._thread
        return t is not None and t.is_alive()

    def run(self, rate: float | None = None, max_steps: int | None = None) -> None:
        """Run in a background thread at ``rate`` steps per second (None: as fast as possible)."""
        if rate is not None and (not math.isfinite(rate) or rate <= 0):
            raise NodenetError(f"rate must be a positive number of steps per second, got {rate!r}")
        if max_steps is not None and (not isinstance(max_steps, int) or max_steps < 0):
            raise NodenetError(f"max_steps must be a non-negative integer, got {max_steps!r}")
        with self._state_lock:
            if self.running:
                self.rate = rate
                return
            self.rate = rate
            self.stop_reason = None
            self.error = None
            self._stop.clear()
            self._thread = threading.Thread(
                target=self._loop, args=(max_steps,), name="nodenet-runner", daemon=True
            )
            self._thread.start()

    def _loop(self, max_steps: int | None) -> None:
        done = 0
        next_t = time.perf_counter()
        while not self._stop.is_set():
            if max_steps is not None and done >= max_steps:
                self.stop_reason = f"ran {max_steps} steps"
                break
            try:
                with self.lock:
                    reason = self._one_step()
            except Exception as exc:  # report, do not die silently
                self.error = f"{type(exc).__name__}: {exc}"
                self.stop_reason = f"error: {self.error}"
                break
            done += 1
            if reason:
                self.stop_reason = reason
                break
            rate = self.rate
            if rate is None:
                time.sleep(0)  # let other threads take the lock
                continue
            next_t += 1.0 / rate
            delay = next_t - time.perf_counter()
            if delay > 0:
                self._stop.wait(delay)
            else:
                next_t = time.perf_counter()  # fell behind: do not try to catch up in a burst

    def pause(self, timeout: float = 5.0) -> None:
        """Stop the background run (returns when the thread has finished its step)."""
        with self._state_lock:
            self._stop.set()
            t = self._thread
        if t is not None and t is not threading.current_thread():
            t.join(timeout)

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for a run to end by itself; True if it ended."""
        t = self._thread
        if t is None:
            return True
        t.join(timeout)
        return not t.is_alive()

    # ------------------------------------------------------------------ edits
    def edit(self, cmd: Command) -> Any:
        """Apply an undoable edit (between steps)."""
        return self.history.apply(self._net, cmd)

    def undo(self) -> str | None:
        """Undo the newest edit; returns its label (None when there is nothing to undo)."""
        return self.history.undo(self._net)

    def redo(self) -> str | None:
        """Redo the newest undone edit; returns its label (None when there is nothing to redo)."""
        return self.history.redo(self._net)
