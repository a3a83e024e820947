"""How a front end's single controller thread applies one request from a browser."""

from __future__ import annotations

import queue
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any


def apply_request(
    target: Any,
    cs: Any,
    action: str,
    args: tuple[Any, ...],
    fut: Future[Any] | None,
    refused: tuple[type[BaseException], ...],
    after: Callable[[], None] | None = None,
) -> None:
    """Run ``target.do_<action>(cs, *args)``.

    Refused input (``refused``) is notified to the client ``cs`` and changes nothing; any other
    exception is reported too, because a bug must not kill the controller thread. ``after`` runs
    on success, before the caller's future gets the result.
    """
    try:
        result = getattr(target, "do_" + action)(cs, *args)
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


Request = tuple[int | None, str, tuple[Any, ...], Future[Any] | None]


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
        self._q.put((None, "noop", (), None))

    def post(self, client_id: int | None, action: str, *args: Any) -> Future[Any]:
        """Queue ``action`` (a ``do_<action>`` method) for the controller thread."""
        fut: Future[Any] = Future()
        self._q.put((client_id, action, args, fut))
        return fut

    def call(self, client_id: int | None, action: str, *args: Any, timeout: float = 30) -> Any:
        """Post and wait for the result (tests, the benchmarks)."""
        return self.post(client_id, action, *args).result(timeout=timeout)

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
        self, client_id: int | None, action: str, args: tuple[Any, ...], fut: Future[Any] | None
    ) -> None:
        """Apply one request; refused input is reported to its client and changes nothing."""
        if action == "noop":
            if fut is not None:
                fut.set_result(None)
            return
        cs = self.clients.get(client_id) if client_id is not None else None
        apply_request(self, cs, action, args, fut, self.refused, after=self._after_request)

    def _after_request(self) -> None:
        """Runs after every successful request (before its future is resolved)."""
