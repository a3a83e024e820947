"""docs/architecture.md's folder table is the import rule: every module of core/ and app/ is in
one row, and imports from the project only its own row's modules and what that row's last
column names. The import graph is grimp's, as in tests/test_layering.py (imports inside
functions and under TYPE_CHECKING count: they are part of the design)."""

from __future__ import annotations

import re
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "architecture.md"
CODE = re.compile(r"`([^`]+)`")


def rows(text: str) -> list[tuple[list[tuple[str, bool]], list[str]]]:
    """Per table row: its (module name, is a folder) paths and the prefixes it may import."""
    out = []
    table = text.split("## Folders", 1)[1].split("\n## ", 1)[0]
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 3 or not cells[0].startswith("`"):
            continue
        paths = []
        for p in CODE.findall(cells[0]):
            name = p.rstrip("/").removesuffix(".py").replace("/", ".").removesuffix(".__init__")
            paths.append((name, p.endswith("/")))
        allowed = [] if cells[2] == "nothing" else CODE.findall(cells[2])
        out.append((paths, allowed))
    return out


def _within(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def _row_of(module: str, table: list[tuple[list[tuple[str, bool]], list[str]]]) -> int | None:
    """The row that holds ``module``: a file's row, else its folder's (the deepest folder)."""
    best: tuple[int, int] | None = None
    for i, (paths, _) in enumerate(table):
        for name, folder in paths:
            if module == name or (folder and _within(module, name)):
                if best is None or len(name) > best[0]:
                    best = (len(name), i)
    return None if best is None else best[1]


def violations(graph: grimp.ImportGraph, text: str) -> list[str]:
    """One line per module without a row and per import its row does not allow."""
    table = rows(text)
    out = []
    for module in sorted(graph.modules):
        i = _row_of(module, table)
        if i is None:
            out.append(f"{module}: no row in docs/architecture.md")
            continue
        _, allowed = table[i]
        for imported in sorted(graph.find_modules_directly_imported_by(module)):
            if _row_of(imported, table) == i:
                continue
            # a package above an allowed module comes with it (``import core.errors`` runs
            # core/__init__.py), so naming it is no further reach
            if not any(_within(imported, a) or _within(a, imported) for a in allowed):
                out.append(f"{module} imports {imported}, which its row does not allow")
    return out


def test_the_code_keeps_the_documented_imports() -> None:
    graph = grimp.build_graph("core", "app", cache_dir=None)
    table = rows(DOC.read_text(encoding="utf-8"))
    assert len(table) >= 10
    assert violations(graph, DOC.read_text(encoding="utf-8")) == []


def test_a_forbidden_import_and_a_module_without_a_row_are_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    for rel, src in {
        "arc_core/__init__.py": "",
        "arc_core/base.py": "",
        "arc_core/engine/__init__.py": "",
        "arc_core/engine/net.py": "import arc_core.base\nimport arc_core.world.map\n",
        "arc_core/world/__init__.py": "",
        "arc_core/world/map.py": "from arc_core import base\n",
        "arc_core/extra.py": "",
    }.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(src)
    monkeypatch.syspath_prepend(str(tmp_path))
    doc = (
        "## Folders\n\n| folder | owns | may import |\n| --- | --- | --- |\n"
        "| `arc_core/__init__.py`, `arc_core/base.py` | the base | nothing |\n"
        "| `arc_core/engine/` | the engine | `arc_core.base` |\n"
        "| `arc_core/world/` | the world | `arc_core.base` |\n"
    )
    graph = grimp.build_graph("arc_core", cache_dir=None)
    assert violations(graph, doc) == [
        "arc_core.engine.net imports arc_core.world.map, which its row does not allow",
        "arc_core.extra: no row in docs/architecture.md",
    ]
