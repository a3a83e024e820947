"""The API reference in ``docs/reference/``, generated from the code: each page lists its modules'
public names (``__all__``, or what a module without one defines), each with its signature and
docstring, and for a class its public methods, properties and fields.

``python -m tools.apiref`` writes the pages; ``python -m tools.apiref --check`` exits 1 when a page
is stale or a public name has no docstring (tests/docs/test_reference.py runs both checks).

Why a small generator rather than pdoc or Sphinx: the pages are markdown in the repository, read
on GitHub and next to the guides, diffable in review, and a test can tell when one is stale;
pdoc writes HTML only, Sphinx needs a build and a theme, and neither is installed for users.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import re
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "reference"

# page -> (title, what it covers, modules in order)
PAGES: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "net": (
        "The net",
        "`Nodenet` and what describes a net: node types, the registry, the state, views.",
        ("core.nodenet", "core.nodenet.types", "core.nodenet.registry", "core.nodenet.state"),
    ),
    "files": (
        "Files",
        "Loading and saving nets, the net and world files' one opener, native modules.",
        ("core.nodenet.persist", "core.files", "core.nodenet.native", "core.errors"),
    ),
    "runner": (
        "The runner",
        "Stepping, running in the background, stop conditions, step-back, undoable edits.",
        ("core.nodenet.runtime",),
    ),
    "monitors": (
        "Monitors",
        "What a run records: gate, slot, link, activator, DataSource and Python monitors.",
        ("core.nodenet.monitors",),
    ),
    "commands": (
        "Commands (undo/redo)",
        "Every edit as a command with `do`/`undo`, and the bounded history.",
        ("core.nodenet.commands",),
    ),
    "scripts": (
        "Scripts and perception",
        "Request/confirm scripts, the script-execution module, builders, perception.",
        (
            "core.nodenet.scripts",
            "core.nodenet.script_module",
            "core.nodenet.recon",
            "core.nodenet.builders",
            "core.nodenet.perception",
        ),
    ),
    "world": (
        "The world and its agent contract",
        "The terrain world, the contract agents and adapters use, runners, files.",
        ("core.world", "core.world.contract"),
    ),
    "agents": (
        "Agents",
        "Motivated agents, their memory and planning, and `Simulation`.",
        ("core.agents",),
    ),
    "learning": (
        "Learning",
        "KBANN (theories, translation, backprop), graph matching, prototypes, accommodation.",
        (
            "core.learning.theory",
            "core.learning.kbann",
            "core.learning.network",
            "core.learning.backprop",
            "core.learning.netbridge",
            "core.learning.graphs",
            "core.learning.matchbox",
            "core.learning.prototypes",
            "core.learning.accommodation",
            "core.learning.data",
        ),
    ),
    "sweeps": (
        "Sweeps and distributed runs",
        "Experiment sweeps and the Ray actors, lock-step and asynchronous runs.",
        ("core.distributed.sweep", "core.distributed"),
    ),
}

_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")


def public_names(mod: ModuleType) -> list[str]:
    """``__all__``, or the classes and functions the module defines, in source order."""
    if hasattr(mod, "__all__"):
        return list(mod.__all__)
    own = [
        (inspect.getsourcelines(obj)[1], name)
        for name, obj in vars(mod).items()
        if not name.startswith("_")
        and (inspect.isclass(obj) or inspect.isfunction(obj))
        and getattr(obj, "__module__", None) == mod.__name__
    ]
    return [name for _, name in sorted(own)]


def _signature(obj: Callable[..., Any]) -> str:
    """``(a: int, b: str = 'x') -> T`` with annotations as written (no quotes)."""
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return "(...)"

    def ann(a: Any) -> str:
        return a if isinstance(a, str) else inspect.formatannotation(a)

    parts = []
    star_done = False
    for p in sig.parameters.values():
        if p.name.startswith("_"):  # private, or what Ray adds to an actor class's methods
            continue
        if p.kind is p.KEYWORD_ONLY and not star_done:
            parts.append("*")
            star_done = True
        if p.kind is p.VAR_POSITIONAL:
            star_done = True
        text = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name
        if p.annotation is not p.empty:
            text += f": {ann(p.annotation)}"
        if p.default is not p.empty:
            text += (" = " if p.annotation is not p.empty else "=") + repr(p.default)
        parts.append(text)
    out = f"({', '.join(parts)})"
    if sig.return_annotation is not sig.empty and not inspect.isclass(obj):
        out += f" -> {ann(sig.return_annotation)}"
    return _ADDRESS.sub("", out)


def _doc(obj: Any) -> str | None:
    doc = obj.__doc__ if isinstance(obj, property) else inspect.getdoc(obj)
    return inspect.cleandoc(doc) if doc else None


def _fields(cls: type) -> list[tuple[str, str]]:
    if dataclasses.is_dataclass(cls):
        return [
            (f.name, str(f.type)) for f in dataclasses.fields(cls) if not f.name.startswith("_")
        ]
    model_fields = getattr(cls, "model_fields", None)
    if isinstance(model_fields, dict):
        out = []
        for name, info in model_fields.items():
            ann = (
                cls.__annotations__.get(name, info.annotation)
                if hasattr(cls, "__annotations__")
                else info.annotation
            )
            out.append((name, ann if isinstance(ann, str) else _type_name(ann)))
        return out
    return []


def _type_name(t: Any) -> str:
    if isinstance(t, type):
        return t.__name__
    return str(t).replace("typing.", "")


def _members(cls: type) -> Iterator[tuple[str, Any]]:
    """Public methods and properties of the class and of the project's classes it inherits
    from (``Nodenet``'s mixins), not those of Python's or a library's base classes."""
    seen: set[str] = set()
    for klass in cls.__mro__:
        if klass is not cls and not klass.__module__.startswith("core."):
            continue
        for name, obj in vars(klass).items():
            if name.startswith("_") or name in seen:
                continue
            seen.add(name)
            if isinstance(obj, (staticmethod, classmethod)):
                obj = obj.__func__
            if inspect.isfunction(obj) or isinstance(obj, property):
                yield name, obj


def missing_docstrings(modules: list[str] | None = None) -> list[str]:
    """Every public class, function, method and property of the pages without a docstring.

    A method that overrides a documented one (``Command.do``) has its base's docstring."""
    out = []
    for module, name, obj in _entries(modules):
        if inspect.isclass(obj):
            if not _class_doc(obj):
                out.append(f"{module}.{name}")
            for mname, _ in _members(obj):
                if not _member_doc(obj, mname):
                    out.append(f"{module}.{name}.{mname}")
        elif callable(obj) and not _doc(obj):
            out.append(f"{module}.{name}")
    return sorted(set(out))


def _class_doc(cls: type) -> str | None:
    doc = vars(cls).get("__doc__")
    if not doc or doc.startswith(f"{cls.__name__}("):  # dataclasses make one up
        return None
    return inspect.cleandoc(doc)


def _member_doc(cls: type, name: str) -> str | None:
    raw = next(vars(k)[name] for k in cls.__mro__ if name in vars(k))
    if isinstance(raw, property):
        if raw.__doc__:
            return inspect.cleandoc(raw.__doc__)
        for base in cls.__mro__[1:]:
            inherited = vars(base).get(name)
            if isinstance(inherited, property) and inherited.__doc__:
                return inspect.cleandoc(inherited.__doc__)
        return None
    return inspect.getdoc(getattr(cls, name))


def _entries(modules: list[str] | None = None) -> Iterator[tuple[str, str, Any]]:
    names = modules or [m for _, _, mods in PAGES.values() for m in mods]
    for module in names:
        mod = importlib.import_module(module)
        for name in public_names(mod):
            yield module, name, getattr(mod, name)


def _render_object(name: str, obj: Any, module: str) -> list[str]:
    home = getattr(obj, "__module__", module)
    defined = inspect.isclass(obj) or inspect.isfunction(obj)
    where = f" *(defined in `{home}`)*" if defined and home != module else ""
    if inspect.isclass(obj):
        if isinstance(getattr(obj, "model_fields", None), dict):  # pydantic: keyword fields
            head = f"### class `{name}` (pydantic model: keyword arguments = fields){where}"
        else:
            head = f"### class `{name}{_signature(obj)}`{where}"
        lines = [head, ""]
        lines += [_class_doc(obj) or "", ""]
        fields = _fields(obj)
        if fields:
            lines += ["Fields: " + ", ".join(f"`{f}: {t}`" for f, t in fields) + ".", ""]
        for mname, m in _members(obj):
            doc = _first(_member_doc(obj, mname))
            if isinstance(m, property):
                lines += [f"* property `{mname}`: {doc}"]
            else:
                lines += [f"* `{mname}{_signature(m)}`: {doc}"]
        lines.append("")
        return lines
    if callable(obj):
        return [f"### `{name}{_signature(obj)}`{where}", "", _doc(obj) or "", ""]
    shown = sorted(obj) if isinstance(obj, (set, frozenset)) else obj  # hash order varies
    if isinstance(obj, Path) and obj.is_absolute() and obj.is_relative_to(ROOT):
        shown = obj.relative_to(ROOT)  # the same page in every checkout
    text = _ADDRESS.sub("", repr(shown))
    if isinstance(obj, (set, frozenset)):
        text = "{" + text[1:-1] + "}" if shown else "set()"
    if len(text) > 160:
        text = text[:157] + "..."
    return [f"### `{name}`", "", f"`{text}`", ""]


def _first(doc: str | None) -> str:
    """A member's docstring as one paragraph of running text."""
    if not doc:
        return ""
    return " ".join(line.strip() for line in doc.split("\n\n")[0].splitlines())


def render(page: str) -> str:
    """The markdown text of one reference page."""
    title, about, modules = PAGES[page]
    out = [
        f"# {title}",
        "",
        about,
        "",
        "Generated from the docstrings by `python -m tools.apiref` (do not edit by hand). The",
        "guides are docs/api.md and the other pages of docs/; [the index](index.md) lists every",
        "reference page.",
        "",
    ]
    for module in modules:
        mod = importlib.import_module(module)
        out += [f"## `{module}`", "", _first(_doc(mod)), ""]
        for name in public_names(mod):
            out += _render_object(name, getattr(mod, name), module)
    return _tidy(out)


def render_index() -> str:
    """The index page: one line per page with the modules it covers."""
    out = [
        "# API reference",
        "",
        "Generated from the code's docstrings (`python -m tools.apiref`); a test fails when a page",
        "is stale or a public name has no docstring. The guides explain how the parts fit:",
        "docs/api.md (net, files, runner), docs/world.md, docs/agent.md, docs/learning.md,",
        "docs/distributed.md, docs/cli.md, docs/architecture.md.",
        "",
        "| page | covers | modules |",
        "| --- | --- | --- |",
    ]
    for page, (title, about, modules) in PAGES.items():
        mods = ", ".join(f"`{m}`" for m in modules)
        out.append(f"| [{title}]({page}.md) | {about} | {mods} |")
    return _tidy(out)


def _tidy(lines: list[str]) -> str:
    text = "\n".join(line.rstrip() for line in lines).replace("\r", "\\r")
    return re.sub(r"\n{3,}", "\n\n", text).strip() + "\n"


def pages() -> dict[Path, str]:
    """Every page's path and text."""
    out = {OUT / "index.md": render_index()}
    for page in PAGES:
        out[OUT / f"{page}.md"] = render(page)
    return out


def stale() -> list[str]:
    """The pages whose file differs from what the code generates (or is missing or extra)."""
    want = pages()
    have = set(OUT.glob("*.md")) if OUT.exists() else set()
    out = [
        str(p.relative_to(ROOT)) for p, t in want.items() if not p.exists() or p.read_text() != t
    ]
    out += [str(p.relative_to(ROOT)) + " (not generated)" for p in sorted(have - set(want))]
    return sorted(out)


def main(argv: list[str] | None = None) -> int:
    """Write the pages, or with ``--check`` report stale pages and missing docstrings."""
    ap = argparse.ArgumentParser(prog="python -m tools.apiref", description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when a page is stale")
    args = ap.parse_args(argv)
    missing = missing_docstrings()
    if args.check:
        problems = [f"stale: {p}" for p in stale()] + [f"no docstring: {n}" for n in missing]
        for line in problems:
            print(line)
        return 1 if problems else 0
    OUT.mkdir(parents=True, exist_ok=True)
    for path, text in pages().items():
        path.write_text(text, encoding="utf-8")
    for n in missing:
        print(f"no docstring: {n}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
