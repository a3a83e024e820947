"""The editor's running requests: step, run, pause, speed, step back, reset, run-until, and
values set by hand (a gate output, DataSources) for a net no world feeds.

Stepping is core's (``core.nodenet.runtime.Runner``): ``run`` steps in the runner's own thread,
so stepping speed does not depend on drawing; long *Step N* requests go there too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from core.nodenet import ROOT, NodenetError
from core.nodenet.runtime import AtStep, MonitorCrosses, NodeInState

from .forms import (
    ConditionForm,
    DataSourcesForm,
    FormError,
    OutputForm,
    RateForm,
    StepsForm,
    validate,
)
from .session import script_state_of

if TYPE_CHECKING:
    from .controller import ClientState, Controller

# Step N runs in the runner's thread beyond this many steps, so the editor stays responsive.
SYNC_STEPS = 500


class Stepper:
    """Requests that step the net or change how it runs."""

    def __init__(self, controller: Controller) -> None:
        self.c = controller

    def step(self, cs: ClientState | None, n: Any = 1) -> int:
        steps = validate(StepsForm, n=n).n
        c = self.c
        c.runner.pause()
        c.watching_run = False
        if steps > SYNC_STEPS:  # long: let the runner do it in its thread, as fast as it can
            c.runner.run(None, max_steps=steps)
            c.watching_run = True
            return 0
        done = c.runner.step(steps)
        c.report_stop()
        return done

    def run(self, cs: ClientState | None, rate: Any = None) -> None:
        c = self.c
        if rate is not None:
            c.rate = validate(RateForm, rate=rate).rate
        c.runner.run(c.rate)
        c.watching_run = True

    def pause(self, cs: ClientState | None) -> None:
        self.c.watching_run = False
        self.c.runner.pause()

    def set_rate(self, cs: ClientState | None, rate: Any) -> None:
        c = self.c
        c.rate = validate(RateForm, rate=rate).rate
        if c.runner.running and c.runner.rate is not None:
            c.runner.run(c.rate)  # a running runner only takes the new rate

    def step_back(self, cs: ClientState | None, n: Any = 1) -> int:
        steps = validate(StepsForm, n=n).n
        self.pause(cs)
        done = self.c.runner.step_back(steps)
        if not done:
            raise FormError("no earlier step is stored")
        self.c.prime()
        return done

    def reset(self, cs: ClientState | None) -> None:
        c = self.c
        self.pause(cs)
        with c.runner.lock:
            c.net.reset()
            c.runner.monitors.clear_values()
            # Step back after a reset must not return to the steps before it.
            c.runner.clear_step_history()
        c.prime()

    def set_condition(self, cs: ClientState | None, **kw: Any) -> None:
        """Run until: a monitor crosses a value, a node is in a script state, a step."""
        cond = validate(ConditionForm, **kw)
        r = self.c.runner
        if cond.kind.startswith("monitor"):
            try:
                r.monitors.get(cond.monitor or -1)
            except NodenetError:
                raise FormError(f"unknown monitor {cond.monitor}") from None
        if cond.kind == "node in state" and not self.c.net.has_node(cond.node or ""):
            raise FormError(f"unknown node {cond.node!r}")
        new: Any = None
        if cond.kind.startswith("monitor"):
            assert cond.monitor is not None and cond.value is not None
            new = MonitorCrosses(cond.monitor, cond.value, cond.direction)
        elif cond.kind == "node in state":
            assert cond.node is not None and cond.state is not None
            new = NodeInState(cond.node, cond.state, script_state_of)
        elif cond.kind == "at step":
            assert cond.step is not None
            new = AtStep(cond.step)
        with r.lock:  # the runner checks conditions under this lock
            r.clear_conditions()
            if new is not None:
                r.add_condition(new)
        self.c.condition = cond

    # ------------------------------------------------------------------ values by hand
    def set_output(self, cs: ClientState | None, gate: Any, value: Any) -> None:
        """Set a gate output of the one selected node, e.g. switch a script's request source
        (a self-looped register) on; the next step spreads it."""
        if cs is None or len(cs.selection) != 1:
            raise FormError("select one node to set its gate output")
        v = validate(OutputForm, value=value).value
        uid, net = cs.selection[0], self.c.net
        if gate not in net.types[net.node(uid).type].gates:
            raise FormError(f"node {net.node(uid).name!r} has no gate {gate!r}")
        with self.c.runner.lock:
            net.set_gate_output(uid, str(gate), v)
        self.c.publisher.forget_colours()

    def set_datasources(self, cs: ClientState | None, text: Any) -> dict[str, float]:
        """Write DataSource values typed as ``name=value`` pairs; sensors read them from the
        next step on, until changed (a net in the world has them written every tick)."""
        values = validate(DataSourcesForm, values=text).values
        net = self.c.net
        known = net.datasource_names()
        unknown = [n for n in values if n not in known]
        if unknown:
            have = ", ".join(known) or "none"
            raise FormError(f"unknown DataSource {unknown[0]!r} (this net reads: {have})")
        space = ROOT
        for uid in net.nodespace_path(cs.nodespace if cs is not None else ROOT):
            if uid != ROOT and net.nodespace_owns_io(uid):
                space = uid  # the innermost node space with DataSources of its own
        with self.c.runner.lock:
            net.set_datasources(values, space)
        return values
