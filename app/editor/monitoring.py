"""The editor's monitor requests: watch a gate, slot or link, a Python expression, remove,
export CSV. Monitors are core's (``core.nodenet.monitors`` in the runner)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .forms import ConditionForm, ExpressionForm, FormError, validate

if TYPE_CHECKING:
    from .controller import ClientState, Controller


class MonitorRequests:
    """Requests that add, remove or export the runner's monitors."""

    def __init__(self, controller: Controller) -> None:
        self.c = controller

    def add(self, cs: ClientState, kind: str, port: str | None = None) -> int:
        """Monitor the selected node's gate or slot ``port``, or the selected link."""
        c = self.c
        net, mons = c.net, c.runner.monitors
        with c.runner.lock:  # the runner records monitors under this lock
            if kind == "link":
                if cs.link is None:
                    raise FormError("select a link first")
                li = net.link_info(cs.link)
                name = f"{net.node(li.source).name}.{li.gate}->{net.node(li.target).name}.{li.slot}"
                return mons.add_link(net, cs.link, name=name)
            if len(cs.selection) != 1:
                raise FormError("select exactly one node")
            uid = cs.selection[0]
            if not port:
                raise FormError(f"choose a {kind}")
            name = f"{net.node(uid).name}.{port}"
            if kind == "gate":
                return mons.add_gate(net, uid, port, name=name)
            if kind == "slot":
                return mons.add_slot(net, uid, port, name=name)
        raise FormError(f"unknown monitor kind {kind!r}")

    def add_custom(self, cs: ClientState | None, expression: Any, name: Any = "") -> int:
        """A Python expression over ``net``; core refuses it unless the server is on loopback."""
        c = self.c
        if not c.allow_python:
            raise FormError(
                "custom (Python) monitors are only available when the editor is bound to "
                "loopback (127.0.0.1)"
            )
        form = validate(ExpressionForm, expression=expression, name=name)
        with c.runner.lock:
            return c.runner.monitors.add_custom(c.net, form.expression, form.name)

    def remove(self, cs: ClientState | None, mid: int) -> None:
        c = self.c
        with c.runner.lock:
            c.runner.monitors.remove(mid)
            if c.condition.kind.startswith("monitor") and c.condition.monitor == mid:
                c.runner.clear_conditions()  # a crossing of a removed monitor cannot happen
                c.condition = ConditionForm(kind="none")

    def export_csv(self, cs: ClientState | None) -> str:
        with self.c.runner.lock:
            text = self.c.runner.monitors.csv_text()
        if cs is not None:
            cs.port.download("monitors.csv", text.encode())
        return text
