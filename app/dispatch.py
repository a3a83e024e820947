"""How a front end's single controller thread applies the requests browsers post.

A request is a bound method (a handler) and its arguments: ``ctl.post(client_id,
ctl.stepper.step, 3)``. Every handler takes the posting client's state (or ``None``) first,
so a click can be followed to its handler by reading, and a misspelled handler fails when
the UI is built, not when the user clicks.
"""

from __future__ import annotations

import queue
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, Concatenate, NamedTuple, ParamSpec, TypeVar

P = ParamSpec("P")
R = TypeVar("R")
Handler = Callable[..., Any]


class Request(NamedTuple):
    """One posted request: ``handler(client_state, *args, **kwargs)`` (``None``: no-op)."""

    client_id: int | None
    handler: Handler | None
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = {}  # noqa: RUF012 - never mutated; NamedTuple defaults are shared
    future: Future[Any] | None = None


def apply_request(
    cs: Any,
    handler: Handler,
    args: tuple[Any, ...],
    kwargs: dict[str, Any],
    fut: Future[Any] | None,
    refused: tuple[type[BaseException], ...],
    after: Callable[[], None] | None = None,
) -> None:
    """Run ``handler(cs, *args, **kwargs)``.

    Refused input (``refused``) is notified to the client ``cs`` and changes nothing; any other
    exception is reported too, because a bug must not kill the controller thread. ``after`` runs
    on success, before the caller's future gets the result.
    """
    try:
        result = handler(cs, *args, **kwargs)
        if after is not None:
            after()
    except refused as exc:
        if cs is not None:
            cs.port.notify("Refused", str(exc), "red")
        if fut is not None:
            fut.set_exception(exc)
        return
    except Exception as exc:
        traceback.print_exc()
        if cs is not None:
            cs.port.notify("Error", repr(exc), "red")
        if fut is not None:
            fut.set_exception(exc)
        return
    if fut is not None:
        fut.set_result(result)


class RequestQueue:
    """The queue and thread of a front end's single controller.

    viser runs callbacks concurrently, so they only ``post`` requests; the controller thread
    (``_loop`` of the subclass) takes them with ``_drain`` and applies them one at a time with
    ``handle``. Subclasses set ``thread_name`` and ``refused``, keep ``clients`` (id -> client
    state with a ``port``), and may override ``_after_request``.
    """

    thread_name = "controller"
    refused: tuple[type[BaseException], ...] = ()
    clients: dict[int, Any]
    call_timeout = 120.0  # seconds ``call`` waits (tests and benchmarks; generous on purpose)

    def _init_queue(self) -> None:
        self._q: queue.Queue[Request] = queue.Queue()
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    def _loop(self) -> None:
        raise NotImplementedError

    def start(self) -> None:
        self._thread = threading.Thread(target=self._loop, name=self.thread_name, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self.wake()
        if self._thread is not None:
            self._thread.join(timeout=5)

    def wake(self) -> None:
        """Let the controller thread look at its state now (a no-op request)."""
        self._q.put(Request(None, None))

    def post(
        self,
        client_id: int | None,
        handler: Callable[Concatenate[Any, P], R],
        /,
        *args: P.args,
        **kwargs: P.kwargs,
    ) -> Future[R]:
        """Queue ``handler(client_state, *args, **kwargs)`` for the controller thread."""
        fut: Future[R] = Future()
        self._q.put(Request(client_id, handler, args, kwargs, fut))
        return fut

    def call(
        self,
        client_id: int | None,
        handler: Callable[Concatenate[Any, P], R],
        /,
        *args: P.args,
        **kwargs: P.kwargs,
    ) -> R:
        """Post and wait for the result (tests, the benchmarks)."""
        return self.post(client_id, handler, *args, **kwargs).result(timeout=self.call_timeout)

    def flush(self) -> None:
        """Wait until every request posted before this call has been applied."""
        fut: Future[None] = Future()
        self._q.put(Request(None, None, future=fut))
        fut.result(timeout=self.call_timeout)

    def _drain(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for a request, then take what else is waiting (up to 100)
        before the caller draws."""
        try:
            self.handle(*self._q.get(timeout=timeout))
        except queue.Empty:
            return
        for _ in range(100):
            try:
                self.handle(*self._q.get_nowait())
            except queue.Empty:
                return

    def handle(
        self,
        client_id: int | None,
        handler: Handler | None,
        args: tuple[Any, ...] = (),
        kwargs: dict[str, Any] | None = None,
        fut: Future[Any] | None = None,
    ) -> None:
        """Apply one request; refused input is reported to its client and changes nothing."""
        if handler is None:
            if fut is not None:
                fut.set_result(None)
            return
        cs = self.clients.get(client_id) if client_id is not None else None
        apply_request(cs, handler, args, kwargs or {}, fut, self.refused, after=self._after_request)

    def _after_request(self) -> None:
        """Runs after every successful request (before its future is resolved)."""
