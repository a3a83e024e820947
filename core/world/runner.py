"""Running a world with its agents: deterministic lock-step, or the world on its own clock and
every agent on its own (asynchronous). Either way the world steps once per tick, whatever the
number of agents, and an agent's tick count is the number of world ticks it lived through."""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence

from .adapter import WorldAdapter
from .contract import Controller
from .world import World


class Lockstep:
    """Deterministic rounds over any mix of controllers (``WorldAdapter``s with their nets,
    motivated ``core.agents.Agent``s, ...): per round every controller senses, every one
    thinks, every one acts, then the world steps exactly once.

    Everybody senses the same state (actions only start with the world's step), so the order
    of the controllers does not matter for what they perceive. ``net_steps``, when given,
    sets the net steps per round of every ``WorldAdapter`` (motivated agents step their net
    once per tick).

    With ``batch`` (the default), the nets of two or more plain ``WorldAdapter``s that step
    alike are stepped together when their net type can do that (``type(net).batch(nets)``,
    e.g. the engine's block-diagonal batch stepper, docs/engine.md): same results, one
    sparse product for all of them."""

    def __init__(
        self,
        world: World,
        adapters: Sequence[Controller],
        net_steps: int | None = None,
        batch: bool = True,
    ) -> None:
        if net_steps is not None and net_steps < 1:
            raise ValueError("net_steps must be >= 1")
        self.world = world
        self.adapters = list(adapters)
        if net_steps is not None:
            for a in self.adapters:
                if isinstance(a, WorldAdapter):
                    a.net_steps = net_steps
        self.net_steps = net_steps
        self.batch = batch
        self.steppers: dict[tuple[int, ...], object] = {}  # batch steppers, by their nets

    @property
    def agents(self) -> list[Controller]:
        """The controllers, in order (the adapters and agents given)."""
        return self.adapters

    def tick(self, n: int = 1) -> None:
        """Run ``n`` rounds (each: sense all, think all, act all, one world step)."""
        for _ in range(n):
            for a in self.adapters:
                a.sense()
            self._think()
            for a in self.adapters:
                a.act()
            self.world.step()

    def _think(self) -> None:
        """Every controller thinks once; plain adapters' nets are stepped together where they
        can be (the controllers are independent, so their order does not matter)."""
        groups: dict[tuple[type, int], list[WorldAdapter]] = {}
        alone: list[Controller] = []
        for a in self.adapters:
            net = getattr(a, "net", None)
            if (
                self.batch
                and type(a) is WorldAdapter
                and "think" not in vars(a)
                and callable(getattr(type(net), "batch", None))
            ):
                groups.setdefault((type(net), a.net_steps), []).append(a)
            else:
                alone.append(a)
        used = set()
        for (kind, steps), members in groups.items():
            if len(members) < 2:
                alone += members
                continue
            key = tuple(id(a.net) for a in members)
            stepper = self.steppers.get(key)
            if stepper is None:
                stepper = self.steppers[key] = kind.batch([a.net for a in members])
            used.add(key)
            stepper.step(steps)  # type: ignore[attr-defined]
            for a in members:
                a.ticks += 1
        for key in [k for k in self.steppers if k not in used]:
            del self.steppers[key]
        for a in alone:
            a.think(1)


def step_on_schedule(world: World, stop: threading.Event, period: float, until: int | None) -> None:
    """Step ``world`` every ``period`` seconds (0: as fast as it goes) until ``stop`` is set or
    its tick reaches ``until``. It sleeps to a schedule, not a fixed pause, so the rate holds
    when steps take varying time; a step that overruns restarts the schedule."""
    due = time.monotonic()
    while not stop.is_set() and (until is None or world.tick < until):
        world.step()
        due += period
        delay = due - time.monotonic()
        if delay > 0:
            stop.wait(delay)
        else:
            due = time.monotonic()


class AsyncRunner:
    """Steps a world in a background thread at `rate` ticks per second of wall time (until
    tick ``until`` when given). Agents run on their own clocks (``run_agent``) and talk to the
    world through its thread-safe contract."""

    def __init__(self, world: World, rate: float = 20.0, until: int | None = None) -> None:
        if not rate > 0:
            raise ValueError("rate must be > 0 ticks per second")
        self.world = world
        self.rate = float(rate)
        self.until = until
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None

    @property
    def running(self) -> bool:
        """Whether the world's clock thread is running."""
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Start the world's clock thread (nothing when it already runs)."""
        if self.running:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="world-clock", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the world's clock thread and wait up to ``timeout`` seconds for it."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def join(self, timeout: float | None = None) -> bool:
        """Wait until the clock stopped by itself (tick ``until`` reached); False on timeout."""
        if self._thread is not None:
            self._thread.join(timeout)
        return not self.running

    def _run(self) -> None:
        try:
            step_on_schedule(self.world, self._stop, 1.0 / self.rate, self.until)
        except BaseException as exc:  # kept for the owner; a dying clock must not go unseen
            self.error = exc
            raise

    def __enter__(self) -> AsyncRunner:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def run_agent(
    agent: Controller,
    stop: threading.Event,
    rate: float | None = 50.0,
    net_steps: int | None = None,
    until: int | None = None,
    since: int | None = None,
) -> int:
    """An agent's own loop in asynchronous mode: sense, think, act, at most ``rate`` times a
    second (None: as often as the world ticks) and at most once per world tick, until
    ``stop`` is set or the agent has seen tick ``until``. ``think`` learns how many world ticks
    passed since the agent's last round, so its tick count follows the world's clock even when
    it falls behind; ``since`` is the tick its life began (default: now). ``net_steps`` sets a
    ``WorldAdapter``'s net steps per round. Returns the number of rounds run."""
    world: World = agent.world  # type: ignore[attr-defined]
    if net_steps is not None and isinstance(agent, WorldAdapter):
        agent.net_steps = net_steps
    period = 0.0 if rate is None else 1.0 / rate
    seen = world.tick if since is None else since
    rounds = 0
    while not stop.is_set():
        now = world.wait_tick(seen, timeout=0.05)
        if now <= seen:
            continue  # no new tick yet (or stop was set): nothing new to perceive
        agent.sense()
        agent.think(now - seen)
        agent.act()
        seen = now
        rounds += 1
        if until is not None and now >= until:
            break
        if period:
            stop.wait(period)
    return rounds
