"""How a front end's single controller thread applies one request from a browser."""

from __future__ import annotations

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
