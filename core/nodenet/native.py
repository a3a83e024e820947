"""Native modules: node types defined in user Python files, reloaded while nets run.

A native-module file declares its types with the :func:`native_module` decorator::

    from core.nodenet.native import native_module

    @native_module(slots=["gen"], gates=["gen", "count"], parameters={"step": 1.0})
    def Counter(node, net):
        node.state["n"] = node.state.get("n", 0) + node.params["step"]
        node.set_gate("count", node.state["n"])

The function runs in a step when one of its slots receives activation (or always, with
``always_run=True``). Reloading keeps every instance with its links and state.
"""

from __future__ import annotations

import importlib.util
import sys
import threading
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import NodenetError
from .net import Nodenet
from .registry import SHIPPED, NodeTypeRegistry
from .types import GateDefaults, NodeType

_MARK = "__micropsi_native__"
# names a native module may not take: every type the project ships
BUILTIN_NAMES = frozenset(SHIPPED.names())


def native_module(
    name: str | None = None,
    *,
    slots: Sequence[str] = ("gen",),
    gates: Sequence[str] = ("gen",),
    parameters: Mapping[str, Any] | None = None,
    gate_defaults: Mapping[str, Mapping[str, Any]] | None = None,
    always_run: bool = False,
) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """Declare a node function as a native-module node type."""

    def wrap(fn: Callable[..., None]) -> Callable[..., None]:
        setattr(
            fn,
            _MARK,
            {
                "name": name or fn.__name__,
                "slots": tuple(slots),
                "gates": tuple(gates),
                "parameters": dict(parameters or {}),
                "gate_defaults": {g: dict(v) for g, v in (gate_defaults or {}).items()},
                "always_run": always_run,
                "doc": (fn.__doc__ or "").strip(),
            },
        )
        return fn

    return wrap


def _node_type(fn: Callable[..., None], spec: dict[str, Any], source: str) -> NodeType:
    name = spec["name"]
    if not isinstance(name, str) or not name.isidentifier():
        raise NodenetError(f"{source}: native module name {name!r} is not an identifier")
    for what in ("slots", "gates"):
        items = spec[what]
        if len(set(items)) != len(items) or not all(isinstance(x, str) and x for x in items):
            raise NodenetError(f"{source}: {name}: {what} must be distinct non-empty names")
    defaults = {}
    for g, v in spec["gate_defaults"].items():
        if g not in spec["gates"]:
            raise NodenetError(f"{source}: {name}: gate_defaults for unknown gate {g!r}")
        try:
            defaults[g] = GateDefaults(**v)
        except TypeError as exc:
            raise NodenetError(f"{source}: {name}: bad gate_defaults for {g!r}: {exc}") from None
    return NodeType(
        name=name,
        slots=spec["slots"],
        gates=spec["gates"],
        kind="native",
        parameters=spec["parameters"],
        gate_defaults=defaults,
        function=fn,
        always_run=spec["always_run"],
        doc=spec["doc"],
        source_file=source,
    )


@dataclass
class ReloadReport:
    """What a (re)load did: types loaded per file and errors (with tracebacks) per file."""

    loaded: dict[str, list[str]] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when every file loaded without error."""
        return not self.errors


def _constant(t: NodeType) -> Callable[[], NodeType]:
    """A registry factory for a native type (it keeps no per-net state, so one object serves)."""

    def make() -> NodeType:
        return t

    return make


class NativeModules:
    """The native-module node types of a folder, installed into nets and kept up to date.

    ``registry`` is the shipped registry plus these types: load nets with
    ``load_net_file(path, registry=natives.registry)`` (or ``prepare=natives.install``) so that
    they know both, and call :meth:`install` on nets made otherwise to keep them updated.
    """

    def __init__(
        self, folder: str | Path = "native_modules", parent: NodeTypeRegistry | None = None
    ) -> None:
        self.folder = Path(folder)
        self._parent = parent or SHIPPED  # the types a native module may not replace
        self.registry = self._parent.child()
        self.types: dict[str, NodeType] = {}
        self._by_file: dict[str, list[str]] = {}
        self._nets: list[Nodenet] = []
        self._listeners: list[Callable[[ReloadReport], None]] = []
        self._watch_stop = threading.Event()
        self._watcher: threading.Thread | None = None
        self._lock = threading.Lock()

    def add_listener(self, fn: Callable[[ReloadReport], None]) -> None:
        """Call ``fn(report)`` after each reload (the editor shows a notice)."""
        self._listeners.append(fn)

    def files(self) -> list[Path]:
        """The folder's Python files, sorted."""
        if not self.folder.is_dir():
            return []
        return sorted(p for p in self.folder.glob("*.py") if not p.name.startswith("_"))

    def _load_file(self, path: Path) -> list[NodeType]:
        mod_name = f"micropsi_native_{path.stem}_{abs(hash(str(path.resolve())))}"
        spec = importlib.util.spec_from_file_location(mod_name, path)
        if spec is None or spec.loader is None:
            raise NodenetError(f"{path}: cannot be imported")
        module = importlib.util.module_from_spec(spec)
        sys.modules[mod_name] = module
        try:
            spec.loader.exec_module(module)
        finally:
            sys.modules.pop(mod_name, None)
        out = []
        for value in vars(module).values():
            decl = getattr(value, _MARK, None)
            if decl is not None and callable(value):
                out.append(_node_type(value, decl, str(path)))
        return out

    def load(self, paths: Iterable[Path] | None = None) -> ReloadReport:
        """(Re)load files; a file that fails keeps its previous types active."""
        report = ReloadReport()
        with self._lock:
            targets = list(paths) if paths is not None else self.files()
            for path in targets:
                key = str(path)
                if not path.exists():
                    for name in self._by_file.pop(key, []):
                        self._forget_type(name)
                    continue
                try:
                    new = self._load_file(path)
                    clash = [
                        t.name
                        for t in new
                        if (t.name in self.types and self.types[t.name].source_file != key)
                        or t.name in self._parent
                    ]
                    if clash:
                        raise NodenetError(f"node type names already taken: {', '.join(clash)}")
                    for net in self._nets:
                        for t in new:
                            net.register_type(t, replace=True)
                except Exception:
                    report.errors[key] = traceback.format_exc()
                    continue
                for name in self._by_file.get(key, []):
                    if name not in {t.name for t in new}:
                        self._forget_type(name)
                for t in new:
                    self.types[t.name] = t
                    self.registry.register(_constant(t), origin=key, replace=True)
                self._by_file[key] = [t.name for t in new]
                report.loaded[key] = [t.name for t in new]
        for fn in list(self._listeners):
            fn(report)
        return report

    def _forget_type(self, name: str) -> None:
        if self.types.pop(name, None) is not None:
            self.registry.unregister(name)

    def install(self, net: Nodenet) -> None:
        """Register the current types with ``net`` and keep it updated on reloads."""
        with self._lock:
            for t in self.types.values():
                net.register_type(t, replace=True)
            if net not in self._nets:
                self._nets.append(net)

    def forget(self, net: Nodenet) -> None:
        """Stop keeping ``net``'s types up to date on reloads."""
        with self._lock:
            if net in self._nets:
                self._nets.remove(net)

    def watch(self) -> None:
        """Reload changed files in a background thread (watchfiles)."""
        if self._watcher is not None:
            return
        self.folder.mkdir(parents=True, exist_ok=True)

        def loop() -> None:
            from watchfiles import watch

            for changes in watch(self.folder, stop_event=self._watch_stop, debounce=200):
                paths = sorted({Path(p) for _, p in changes if p.endswith(".py")})
                if paths:
                    self.load(paths)

        self._watcher = threading.Thread(target=loop, name="native-watch", daemon=True)
        self._watcher.start()

    def stop(self) -> None:
        """Stop watching the folder."""
        self._watch_stop.set()
        if self._watcher is not None:
            self._watcher.join(2.0)
            self._watcher = None
