"""Node types, gate types and activation functions of the node-net formalism (paper §2.1)."""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..validation import describe
from .checks import finite
from .errors import NodenetError

STANDARD_GATE_TYPES: tuple[str, ...] = (
    "gen",
    "por",
    "ret",
    "sub",
    "sur",
    "cat",
    "exp",
    "sym",
    "ref",
)

# Each link type and its reciprocal, as used by link_with_reciprocal (paper §3.1, §3.2).
RECIPROCAL: dict[str, str] = {
    "por": "ret",
    "ret": "por",
    "sub": "sur",
    "sur": "sub",
    "cat": "exp",
    "exp": "cat",
    "sym": "ref",
    "ref": "sym",
}

# Activation functions f_act(in, θ) -> α. Codes are stable: they are stored in arrays.
ACTIVATION_FUNCTIONS: tuple[str, ...] = (
    "threshold",  # α = in if in >= θ else 0
    "sigmoid",  # α = 1 / (1 + exp(-(in - θ)))
    "tanh",  # α = tanh(in - θ)
    "relu",  # α = max(0, in - θ)
    "absolute",  # α = |in| if |in| >= θ else 0
    "step",  # α = 1 if in >= θ else 0
    "identity",  # α = in (θ ignored)
)
FACT_CODE: dict[str, int] = {name: i for i, name in enumerate(ACTIVATION_FUNCTIONS)}


def f_act_scalar(name: str, x: float, theta: float) -> float:
    """The scalar definition of each activation function (mirrors docs/semantics.md)."""
    if name == "threshold":
        return x if x >= theta else 0.0
    if name == "sigmoid":
        z = x - theta
        if z >= 0:
            return 1.0 / (1.0 + math.exp(-z))
        e = math.exp(z)
        return e / (1.0 + e)
    if name == "tanh":
        return math.tanh(x - theta)
    if name == "relu":
        return max(0.0, x - theta)
    if name == "absolute":
        return abs(x) if abs(x) >= theta else 0.0
    if name == "step":
        return 1.0 if x >= theta else 0.0
    if name == "identity":
        return x
    raise KeyError(name)


GATE_PARAM_NAMES: tuple[str, ...] = ("theta", "minimum", "maximum", "amp", "fact")


@dataclass(frozen=True)
class GateDefaults:
    """Default gate parameters (θ, min, max, amp, f_act) for one gate of a node type."""

    theta: float = 0.0
    minimum: float = -1.0
    maximum: float = 1.0
    amp: float = 1.0
    fact: str = "threshold"

    def as_dict(self) -> dict[str, Any]:
        """The defaults as keyword arguments of ``set_gate_params``."""
        return {
            "theta": self.theta,
            "minimum": self.minimum,
            "maximum": self.maximum,
            "amp": self.amp,
            "fact": self.fact,
        }


DEFAULT_GATE = GateDefaults()
# Sensors and actuators pass negative values by default: -1 is how an actuator reports failure.
IO_GATE = GateDefaults(theta=-1.0)


@dataclass
class NodeType:
    """A node type: its slots, gates, parameters and how its gates get their input.

    ``kind`` is one of:
      * ``"copy"``: every gate takes the value of one slot (``gate_source``), vectorised;
      * ``"sensor"`` / ``"actuator"`` / ``"activator"`` / ``"associator"``: built-in behaviour;
      * ``"kernel"``: a vectorised node function (``kernel``, an object with
        ``compute(nodes, s_in, g_in, g_out)`` and optionally ``bind(view)``, ``snapshot()``,
        ``restore(state)``, ``reset()``; docs/engine.md);
      * ``"native"``: a user Python function run per node (``function``).
    """

    name: str
    slots: tuple[str, ...]
    gates: tuple[str, ...]
    kind: str
    parameters: Mapping[str, Any] = field(default_factory=dict)
    gate_defaults: Mapping[str, GateDefaults] = field(default_factory=dict)
    gate_source: Mapping[str, str] = field(default_factory=dict)
    function: Callable[..., None] | None = None
    kernel: Any = None
    always_run: bool = False
    doc: str = ""
    source_file: str | None = None

    def defaults_for(self, gate: str) -> GateDefaults:
        """The default parameters of ``gate`` for nodes of this type."""
        return self.gate_defaults.get(gate, DEFAULT_GATE)

    def check_params(
        self, params: Mapping[str, Any] | None, gate_types: Collection[str]
    ) -> dict[str, Any]:
        """The type's parameters with ``params`` applied, each checked against its default's
        kind (bool, whole or real number, string); raises NodenetError naming the first bad
        one. ``gate_types`` are the net's gate types (an activator's ``gate_type``)."""
        out = dict(copy.deepcopy(dict(self.parameters)))
        if params is None:
            return out
        if not isinstance(params, Mapping):
            raise NodenetError(f"parameters must be a mapping, got {describe(params)}")
        for k, v in params.items():
            if k not in self.parameters:
                raise NodenetError(
                    f"node type {self.name!r} has no parameter {k!r}; "
                    f"parameters: {', '.join(self.parameters) or 'none'}"
                )
            default = self.parameters[k]
            if isinstance(default, bool):
                if not isinstance(v, bool):
                    raise NodenetError(f"parameter {k!r} must be true or false, got {describe(v)}")
            elif isinstance(default, (int, float)):
                v = finite(v, f"parameter {k!r}")
                if isinstance(default, int) and not float(v).is_integer():
                    raise NodenetError(f"parameter {k!r} must be a whole number, got {describe(v)}")
                v = int(v) if isinstance(default, int) else v
            elif isinstance(default, str):
                if not isinstance(v, str):
                    raise NodenetError(f"parameter {k!r} must be a string, got {describe(v)}")
            out[k] = v
        if self.kind == "activator" and out["gate_type"] not in gate_types:
            raise NodenetError(f"activator gate_type {out['gate_type']!r} is not a gate type")
        return out


def _copy_type(name: str, gates: tuple[str, ...], doc: str) -> NodeType:
    return NodeType(
        name=name,
        slots=("gen",),
        gates=gates,
        kind="copy",
        gate_source={g: "gen" for g in gates},
        doc=doc,
    )


def _register_type() -> NodeType:
    return _copy_type("register", ("gen",), "A threshold element: slot gen -> gate gen.")


def _concept_type() -> NodeType:
    return _copy_type(
        "concept",
        STANDARD_GATE_TYPES,
        "Slot gen feeds all nine gates; activators choose which link types spread.",
    )


def _sensor_type() -> NodeType:
    return NodeType(
        name="sensor",
        slots=(),
        gates=("gen",),
        kind="sensor",
        parameters={"datasource": ""},
        gate_defaults={"gen": IO_GATE},
        doc="Gate gen takes the value of its DataSource.",
    )


def _actuator_type() -> NodeType:
    return NodeType(
        name="actuator",
        slots=("gen",),
        gates=("gen",),
        kind="actuator",
        parameters={"datatarget": "", "datasource": ""},
        gate_defaults={"gen": IO_GATE},
        doc=(
            "Slot gen is written to its DataTarget; gate gen reads its DataSource "
            "(by default the one named like the DataTarget), which reports success (+) "
            "or failure (-)."
        ),
    )


def _activator_type() -> NodeType:
    return NodeType(
        name="activator",
        slots=("gen",),
        gates=(),
        kind="activator",
        parameters={"gate_type": "gen"},
        doc="Its slot value becomes the activator of one gate type in its node space.",
    )


def _associator_type() -> NodeType:
    return NodeType(
        name="associator",
        slots=("gen",),
        gates=(),
        kind="associator",
        parameters={"rate": 0.1, "max_weight": 1.0},
        doc="Strengthens links between co-active nodes of its node space.",
    )


# One factory per built-in node type of paper §2.1, by name (the registry makes fresh ones).
STANDARD_FACTORIES: dict[str, Callable[[], NodeType]] = {
    "register": _register_type,
    "concept": _concept_type,
    "sensor": _sensor_type,
    "actuator": _actuator_type,
    "activator": _activator_type,
    "associator": _associator_type,
}


def standard_types() -> dict[str, NodeType]:
    """The built-in node types of paper §2.1 (node spaces are separate entities)."""
    return {name: make() for name, make in STANDARD_FACTORIES.items()}
