"""What travels to Ray workers: files by content, never as the driver's paths.

Nets and worlds travel as their file text (a world with its agents' nets inside, as
``load_world_model`` resolves them). Native modules travel as a ``NativeBundle``: the source
of every module file of a folder, written into a private folder on the worker and loaded
there once per process. The project's own code and data (the default island, the default
agent net's builder, theories shipped as package data) travel with the ``core`` package in
the run's ``runtime_env`` (``cluster.project_runtime_env``).
"""

from __future__ import annotations

import atexit
import hashlib
import shutil
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from core.nodenet.errors import NodenetError

_LOADED: dict[str, Any] = {}  # digest -> NativeModules, once per worker process
_LOCK = threading.Lock()


@dataclass(frozen=True)
class NativeBundle:
    """The native-module files of a folder by content: ((file name, source), ...)."""

    files: tuple[tuple[str, str], ...]

    @classmethod
    def read(cls, folder: str | Path | None) -> NativeBundle | None:
        """The module files ``NativeModules(folder)`` would load (``*.py`` not starting with
        ``_``); None for no folder or one without modules. OSError when a file is unreadable."""
        if folder is None:
            return None
        path = Path(folder)
        if not path.is_dir():
            return None
        files = sorted(p for p in path.glob("*.py") if not p.name.startswith("_"))
        if not files:
            return None
        return cls(tuple((p.name, p.read_text(encoding="utf-8")) for p in files))

    def digest(self) -> str:
        """A short hash of the bundle's file names and texts (equal bundles, equal digests)."""
        h = hashlib.sha256()
        for name, text in self.files:
            h.update(name.encode() + b"\0" + text.encode() + b"\0")
        return h.hexdigest()[:16]

    def names(self) -> list[str]:
        """The file names in the bundle."""
        return [name for name, _ in self.files]

    def modules(self) -> Any:
        """This bundle's ``NativeModules`` in this process, loaded from a private folder the
        first time; NodenetError (one line: the file and its error) when a module fails,
        e.g. for a package the node lacks."""
        from core.nodenet.native import NativeModules

        key = self.digest()
        with _LOCK:
            natives = _LOADED.get(key)
            if natives is not None:
                return natives
            folder = Path(tempfile.mkdtemp(prefix=f"micropsi-native-{key}-"))
            atexit.register(shutil.rmtree, folder, ignore_errors=True)
            for name, text in self.files:
                (folder / name).write_text(text, encoding="utf-8")
            natives = NativeModules(folder)
            report = natives.load()
            if report.errors:
                path, tb = next(iter(report.errors.items()))
                last = tb.strip().splitlines()[-1] if tb.strip() else "failed"
                raise NodenetError(f"native module {Path(path).name} does not load here: {last}")
            _LOADED[key] = natives
            return natives

    def registry(self) -> Any:
        """The node-type registry nets with these native modules load with."""
        return self.modules().registry


def registry_of(bundle: NativeBundle | None) -> Any:
    """``bundle.registry()``, or None (the shipped types only) without a bundle."""
    return bundle.registry() if bundle is not None else None


def digest_text(text: str) -> str:
    """A short content key (for sharing one copy of a file among many tasks)."""
    return hashlib.sha256(text.encode()).hexdigest()[:16]
