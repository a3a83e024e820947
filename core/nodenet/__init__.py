"""The node-net engine: the paper's formalism as a vectorised numpy core."""

from .errors import NetFileError, NodenetError
from .net import ROOT, LinkInfo, NodeInfo, Nodenet, NodespaceInfo, NodeView
from .types import ACTIVATION_FUNCTIONS, RECIPROCAL, STANDARD_GATE_TYPES, GateDefaults, NodeType

__all__ = [
    "ACTIVATION_FUNCTIONS",
    "GateDefaults",
    "LinkInfo",
    "NetFileError",
    "NodeInfo",
    "NodeType",
    "NodeView",
    "Nodenet",
    "NodenetError",
    "NodespaceInfo",
    "RECIPROCAL",
    "ROOT",
    "STANDARD_GATE_TYPES",
]
