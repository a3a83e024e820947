"""The node-net engine: the paper's formalism as a vectorised numpy core (docs/engine.md).

Four parts: the structure tables (``tables``, ``links``), the plan built per node kind from the
node-type registry (``plan``, ``registry``), the stepper (``stepper``) and the typed dynamic
state (``state.NetState``); :class:`Nodenet` is the public description over them.
"""

from .errors import NetFileError, NodenetError
from .net import ROOT, LinkInfo, NodeInfo, Nodenet, NodespaceInfo, NodeView
from .registry import SHIPPED, NodeTypeRegistry
from .state import NetState
from .types import ACTIVATION_FUNCTIONS, RECIPROCAL, STANDARD_GATE_TYPES, GateDefaults, NodeType
from .view import KernelView

__all__ = [
    "ACTIVATION_FUNCTIONS",
    "GateDefaults",
    "KernelView",
    "LinkInfo",
    "NetFileError",
    "NetState",
    "NodeInfo",
    "NodeType",
    "NodeTypeRegistry",
    "NodeView",
    "Nodenet",
    "NodenetError",
    "NodespaceInfo",
    "RECIPROCAL",
    "ROOT",
    "SHIPPED",
    "STANDARD_GATE_TYPES",
]
