"""Running a world: deterministic lock-step with nets, or asynchronously on its own clock."""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence

from .adapter import WorldAdapter
from .world import World


class Lockstep:
    """Deterministic loop: per tick every adapter senses, every net steps net_steps times,
    every adapter acts, then the world steps once (whatever the number of agents)."""

    def __init__(self, world: World, adapters: Sequence[WorldAdapter], net_steps: int = 1) -> None:
        if net_steps < 1:
            raise ValueError("net_steps must be >= 1")
        self.world = world
        self.adapters = list(adapters)
        self.net_steps = net_steps

    def tick(self, n: int = 1) -> None:
        for _ in range(n):
            for a in self.adapters:
                a.sense()
            for a in self.adapters:
                for _ in range(self.net_steps):
                    a.net.step()  # type: ignore[attr-defined]
            for a in self.adapters:
                a.act()
            self.world.step()


class AsyncRunner:
    """Steps a world in a background thread at `rate` ticks per second of wall time. Agents
    run on their own clocks and talk to the world through its thread-safe methods."""

    def __init__(self, world: World, rate: float = 20.0) -> None:
        if not rate > 0:
            raise ValueError("rate must be > 0 ticks per second")
        self.world = world
        self.rate = float(rate)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        if self.running:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="world-clock", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def _run(self) -> None:
        period = 1.0 / self.rate
        due = time.monotonic()
        try:
            while not self._stop.is_set():
                self.world.step()
                due += period
                # Sleeping to a schedule (not a fixed pause) keeps the rate when steps vary.
                delay = due - time.monotonic()
                if delay > 0:
                    self._stop.wait(delay)
                else:
                    due = time.monotonic()
        except BaseException as exc:  # kept for the owner; a dying clock must not go unseen
            self.error = exc
            raise

    def __enter__(self) -> AsyncRunner:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def run_agent(
    adapter: WorldAdapter, stop: threading.Event, rate: float = 50.0, net_steps: int = 1
) -> None:
    """An agent's own loop for asynchronous mode: sense, think, act at `rate` per second."""
    period = 1.0 / rate
    while not stop.is_set():
        adapter.sense()
        for _ in range(net_steps):
            adapter.net.step()  # type: ignore[attr-defined]
        adapter.act()
        stop.wait(period)
