"""The node-type registry: every node type a net may hold, and the one place nets get them.

A registry maps type names to *factories*: each call makes a fresh :class:`NodeType`, because a
kernel type's kernel keeps the state of one net. :data:`SHIPPED` holds every type the project
ships: the built-in kinds of paper §2.1 (register, concept, sensor, actuator, activator,
associator), the request/confirm type ``recon`` and the script-execution module
``script_executor``. Every :class:`~core.nodenet.Nodenet` starts with the types of a registry
(:data:`SHIPPED` unless given another), so every loader (CLI, editor, world view, sweeps, Ray
actors, tests) knows every shipped type. Native modules the user loads live in a child registry
(:meth:`NodeTypeRegistry.child`, see ``core.nodenet.native``): a net made from it has the
shipped types and the user's.

How to add a node type to the project: write a factory returning a ``NodeType`` (its slots,
gates, parameters with their defaults, gate defaults and its kernel or node function) and
register it here with :meth:`NodeTypeRegistry.register`. Its saved form in a net file is a node
entry with ``type`` set to its name, all its parameters, the gate parameters that differ from
the type's defaults and the node's free-form state; a kernel type adds its kernel's per-node
state (``save_nodes``/``load_nodes``) to a net saved with its state (docs/engine.md).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import recon, script_module
from .errors import NodenetError
from .types import STANDARD_FACTORIES, NodeType

if TYPE_CHECKING:
    from .net import Nodenet

TypeFactory = Callable[[], NodeType]


@dataclass(frozen=True)
class TypeSpec:
    """One registered node type: its name, how to make it, and where it comes from."""

    name: str
    make: TypeFactory
    origin: str


class NodeTypeRegistry:
    """Node types by name; a child registry adds to (and may replace) its parent's types."""

    def __init__(self, parent: NodeTypeRegistry | None = None) -> None:
        self.parent = parent
        self._own: dict[str, TypeSpec] = {}

    def register(self, make: TypeFactory, *, origin: str = "", replace: bool = False) -> TypeSpec:
        """Register the type ``make()`` returns (its name is the type's name)."""
        sample = make()
        if not isinstance(sample, NodeType):
            raise NodenetError(f"{origin or make!r}: a type factory must return a NodeType")
        if not replace and sample.name in self:
            raise NodenetError(f"node type {sample.name!r} is already registered")
        spec = TypeSpec(sample.name, make, origin)
        self._own[sample.name] = spec
        return spec

    def unregister(self, name: str) -> None:
        """Forget a type registered in this registry (the parent's stay)."""
        if self._own.pop(name, None) is None:
            raise NodenetError(f"node type {name!r} is not registered here")

    def child(self) -> NodeTypeRegistry:
        """A registry with this one's types, to which more can be added."""
        return NodeTypeRegistry(parent=self)

    def spec(self, name: str) -> TypeSpec:
        """The registered spec of type ``name`` (looked up in the parent registries too)."""
        s = self._own.get(name)
        if s is None and self.parent is not None and name in self.parent:
            return self.parent.spec(name)
        if s is None:
            raise NodenetError(
                f"unknown node type {name!r}; known: {', '.join(sorted(self.names()))}"
            )
        return s

    def names(self) -> list[str]:
        """Every type name, the parent's first, in registration order."""
        out = self.parent.names() if self.parent is not None else []
        out += [n for n in self._own if n not in out]
        return out

    def own_names(self) -> list[str]:
        """The names registered in this registry itself (not in its parents)."""
        return list(self._own)

    def __contains__(self, name: object) -> bool:
        return name in self._own or (self.parent is not None and name in self.parent)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def make(self, name: str) -> NodeType:
        """A fresh node type of that name."""
        return self.spec(name).make()

    def types(self) -> dict[str, NodeType]:
        """A fresh node type for every name (what a new net starts with)."""
        return {n: self.make(n) for n in self.names()}

    def install(self, net: Nodenet, replace: bool = False) -> None:
        """Give ``net`` the types of this registry it lacks; with ``replace`` also replace the
        ones registered in this registry itself (a reloaded native module)."""
        for name in self.names():
            if name not in net.types or (replace and name in self._own):
                net.register_type(self.make(name), replace=True)


SHIPPED = NodeTypeRegistry()
for _make in STANDARD_FACTORIES.values():
    SHIPPED.register(_make, origin="core.nodenet.types (paper §2.1)")
SHIPPED.register(recon.recon_type, origin="core.nodenet.recon (paper §3.3)")
SHIPPED.register(script_module.module_type, origin="core.nodenet.script_module (paper §3.3)")
