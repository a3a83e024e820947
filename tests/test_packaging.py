"""The headless package: ``pip install .`` gives the engine, world, agents, learning and the CLI
(``micropsi``) without the web stack; ``python -m app`` then says which extra to install.

The install test builds the package from a copy of the source (not editable) and installs it,
with its dependencies, into a fresh virtual environment (not byte-compiled up front: that took
half the test's time). It needs PyPI (or a warm cache): deselect it with ``-m 'not install'``
where neither is at hand.
"""

from __future__ import annotations

import csv
import importlib.metadata
import io
import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import grimp
import pytest

from core.cli import main
from tests.waiting import limit

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
# Used only where it is installed, and then with a one-line hint (core.distributed.cluster).
OPTIONAL = {"ray"}


def _distribution(requirement: str) -> str:
    name = requirement
    for stop in "<>=!~[; ":
        name = name.split(stop)[0]
    return name.lower().replace("_", "-")


def test_core_imports_only_the_declared_dependencies() -> None:
    graph = grimp.build_graph("core", include_external_packages=True, cache_dir=None)
    stdlib = set(sys.stdlib_module_names)
    imported = {m.split(".")[0] for m in graph.modules if not m.startswith("core")} - stdlib
    declared = {_distribution(r) for r in PYPROJECT["project"]["dependencies"]}
    providers = importlib.metadata.packages_distributions()  # import name -> distributions
    missing = {
        name
        for name in imported - OPTIONAL
        if not {d.lower() for d in providers.get(name, [])} & declared
    }
    assert imported >= {"numpy", "PIL", "tqdm"} and missing == set()
    assert (
        "viser" not in imported
        and "viser==1.1.1" in PYPROJECT["project"]["optional-dependencies"]["app"]
    )


def test_python_m_app_without_viser_says_to_install_the_extra() -> None:
    code = (
        "import sys, runpy; sys.modules['viser'] = None\n"
        "runpy.run_module('app', run_name='__main__', alter_sys=True)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=limit(60)
    )
    assert done.returncode == 1
    assert done.stderr == (
        "error: viser is not installed; install the web app's extra with: pip install .[app]\n"
    )


def _source_copy(dest: Path) -> Path:
    """What a fresh clone holds for the build: the packages, pyproject and README."""
    dest.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, dest / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for package in ("core", "app"):
        shutil.copytree(ROOT / package, dest / package, ignore=ignore)
    return dest


def _run(cmd: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=limit(240))


@pytest.mark.install
def test_headless_install_runs_a_saved_net_without_the_web_stack(tmp_path: Path) -> None:
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PIP_DISABLE_PIP_VERSION_CHECK"] = "1"
    source = _source_copy(tmp_path / "source")
    # This environment's pip installs into the new one (--python): no pip inside it needed.
    # --no-compile: Python compiles what it imports when it imports it; byte-compiling every
    # module of numpy and scipy up front took half of this test's time.
    pip = [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-compile"]
    done = _run([*pip, str(source)], tmp_path, env)
    assert done.returncode == 0, done.stderr[-3000:]

    work = tmp_path / "work"  # outside the checkout: only the installed package can be found
    work.mkdir()
    done = _run([str(venv / "bin" / "micropsi"), "--help"], work, env)
    assert done.returncode == 0 and done.stdout.startswith("usage: micropsi [-h]")
    assert "{run,validate,schema,info,layout,sweep,world}" in done.stdout
    shutil.copy2(ROOT / "saved_nets" / "braitenberg.json", work / "net.json")
    run = ["run", "net.json", "--steps", "4", "--set", "light.left=0.8", "--trace", "t.csv"]
    done = _run([str(venv / "bin" / "micropsi"), *run], work, env)
    assert done.returncode == 0, done.stderr
    # the saved slot monitors of the crossed wiring: light.left reaches the right wheel a step later
    assert done.stdout == (
        "ran 4 steps of 'braitenberg': now at step 4\nwheel left: 0\nwheel right: 0.8\n"
    )
    rows = list(csv.reader((work / "t.csv").open()))
    assert rows == [
        ["step", "wheel left", "wheel right"],
        ["1", "0.0", "0.0"],
        ["2", "0.0", "0.8"],
        ["3", "0.0", "0.8"],
        ["4", "0.0", "0.8"],
    ]
    # the same run in this checkout writes the same trace
    here = tmp_path / "here.csv"
    run_here = [str(work / "net.json"), "--steps", "4", "--set", "light.left=0.8"]
    assert main(["run", *run_here, "--trace", str(here)], io.StringIO(), io.StringIO()) == 0
    assert here.read_text() == (work / "t.csv").read_text()

    probe = (
        "import importlib.resources as r, importlib.util, json, core, core.cli\n"
        "from core.world import default_world\n"
        "from core.learning.data import load_promoters\n"
        "default_world()\n"
        "print(json.dumps({'viser': importlib.util.find_spec('viser') is not None,\n"
        "    'core': core.__file__, 'promoters': len(load_promoters().y),\n"
        "    'island': r.files('core.world').joinpath('data/island.json').is_file()}))\n"
    )
    done = _run([str(python), "-c", probe], work, env)
    assert done.returncode == 0, done.stderr
    facts = json.loads(done.stdout)
    assert facts["viser"] is False
    assert facts["core"].startswith(str(venv)) and "site-packages" in facts["core"]
    # the data files come with the wheel: the 106 promoter examples and the shipped island
    assert facts["promoters"] == 106 and facts["island"] is True

    # a sweep of the default motivated agent, in the package's own process
    spec = {"agents": [{"name": "m"}], "seeds": [1], "steps": 4, "monitors": ["body.food"]}
    (work / "spec.json").write_text(json.dumps(spec))
    done = _run([str(venv / "bin" / "micropsi"), "sweep", "spec.json", "--serial"], work, env)
    assert done.returncode == 0, done.stderr
    assert "m: survived 4.0 of 4 steps on average, 100% alive" in done.stdout
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    out = ["sweep", str(tmp_path / "spec.json"), "--serial"]
    assert main(out, io.StringIO(), io.StringIO()) == 0
    assert (work / "sweep.csv").read_text() == (tmp_path / "sweep.csv").read_text()

    done = _run([str(python), "-m", "app"], work, env)
    assert done.returncode == 1 and "pip install .[app]" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
