"""The import layering: core never imports app, the world never imports the engine, and no two
modules import each other (directly or round a longer loop).

The import graph comes from grimp (the library behind import-linter): every ``import`` in a
module counts, also those inside functions, because a lazy import back is still a cycle of the
design. Imports under ``if TYPE_CHECKING:`` are left out of the cycle check only: they never run,
and annotating with a caller's class is what they are for; they do count for the layer rules.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import grimp
import networkx as nx
import pytest

# (importer, what it must not reach, why) -- a chain of imports counts, not just a direct one.
FORBIDDEN = [
    ("core", "app", "core is GUI-free: the front ends use core, never the other way"),
    ("core.world", "core.nodenet", "the world reaches a net only through the adapter protocol"),
]


def layer_violations(
    graph: grimp.ImportGraph, rules: list[tuple[str, str, str]] = FORBIDDEN
) -> list[str]:
    """One line per forbidden chain: ``core.x -> core.y -> app.z (why)``."""
    found = []
    for importer, imported, why in rules:
        for chain in sorted(graph.find_shortest_chains(importer=importer, imported=imported)):
            found.append(f"{' -> '.join(chain)} ({why})")
    return found


def import_cycles(graph: grimp.ImportGraph) -> list[str]:
    """One line per group of modules that import each other round a loop."""
    g = nx.DiGraph()
    for module in graph.modules:
        g.add_node(module)
        g.add_edges_from((module, m) for m in graph.find_modules_directly_imported_by(module))
    cycles = []
    for group in nx.strongly_connected_components(g):
        if len(group) > 1:
            loop = nx.find_cycle(g.subgraph(group))
            cycles.append(" -> ".join([a for a, _ in loop] + [loop[0][0]]))
    self_loops = [f"{a} -> {a}" for a, _ in nx.selfloop_edges(g)]
    return sorted(cycles + self_loops)


def _graphs(*packages: str) -> tuple[grimp.ImportGraph, grimp.ImportGraph]:
    every = grimp.build_graph(*packages, cache_dir=None)
    running = grimp.build_graph(*packages, cache_dir=None, exclude_type_checking_imports=True)
    return every, running


def test_the_project_keeps_its_layers_and_has_no_import_cycle() -> None:
    every, running = _graphs("core", "app")
    assert len(every.modules) > 50  # the real tree, not an empty graph
    assert layer_violations(every) == []
    assert import_cycles(running) == []


def _package(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


@pytest.fixture
def toy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """Write a throw-away tree of packages and return its two import graphs."""
    monkeypatch.syspath_prepend(str(tmp_path))

    def make(files: dict[str, str], *packages: str):
        _package(tmp_path, files)
        return _graphs(*packages)

    return make


RULES = [
    ("lay_core", "lay_app", "core is GUI-free"),
    ("lay_core.world", "lay_core.engine", "no engine in the world"),
]


def test_the_checks_catch_a_forbidden_chain_and_a_lazy_cycle(toy) -> None:
    every, running = toy(
        {
            "lay_core/__init__.py": "",
            "lay_core/engine.py": "X = 1\n",
            "lay_core/files.py": "from lay_core import engine\n",
            "lay_core/world/__init__.py": "",
            "lay_core/world/map.py": "import lay_core.files\n",  # reaches the engine via files
            "lay_core/cli.py": """
                def build():
                    from lay_core import sweep  # lazy, still an import
                    return sweep
            """,
            "lay_core/sweep.py": "from lay_core.cli import build\nimport lay_app.view\n",
            "lay_app/__init__.py": "",
            "lay_app/view.py": "import lay_core.engine\n",
        },
        "lay_core",
        "lay_app",
    )
    assert layer_violations(every, RULES) == [
        "lay_core.sweep -> lay_app.view (core is GUI-free)",
        "lay_core.world.map -> lay_core.files -> lay_core.engine (no engine in the world)",
    ]
    assert import_cycles(running) in (
        ["lay_core.cli -> lay_core.sweep -> lay_core.cli"],
        ["lay_core.sweep -> lay_core.cli -> lay_core.sweep"],
    )


def test_type_checking_imports_count_for_layers_but_not_for_cycles(toy) -> None:
    every, running = toy(
        {
            "lay_core/__init__.py": "",
            "lay_core/engine.py": "X = 1\n",
            "lay_core/world/__init__.py": "",
            "lay_core/world/world.py": "from lay_core.world.sensing import sense\n",
            "lay_core/world/sensing.py": """
                from typing import TYPE_CHECKING
                if TYPE_CHECKING:
                    from lay_core.world.world import World
                    from lay_core.engine import X
                def sense(w: "World") -> None: ...
            """,
            "lay_app/__init__.py": "",
        },
        "lay_core",
        "lay_app",
    )
    assert import_cycles(running) == []
    assert import_cycles(every) != []  # the annotation-only loop is in the full graph
    assert layer_violations(every, RULES) == [
        "lay_core.world.sensing -> lay_core.engine (no engine in the world)"
    ]
