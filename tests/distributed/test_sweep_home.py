"""Where sweeps live: core.distributed.sweep; the old core.sweep still imports, with a warning;
a motivated agent without a net file runs the default agent net even outside a checkout."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

import core.distributed.sweep as sweep
from core.agents import build


def test_core_sweep_is_a_deprecated_alias() -> None:
    sys.modules.pop("core.sweep", None)
    with pytest.warns(DeprecationWarning, match="core.distributed.sweep"):
        old = importlib.import_module("core.sweep")
    assert old.run_sweep is sweep.run_sweep and old.SweepSpec is sweep.SweepSpec
    assert old.__all__ == sweep.__all__


def test_default_agent_net_is_built_where_saved_nets_is_absent(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    spec = sweep.SweepSpec(agents=[{"name": "m"}], seeds=[2], steps=6, monitors=["body.food"])
    run = sweep.expand(spec, tmp_path)[0]
    assert run["agent"]["net_text"] == build.DEFAULT_NET.read_text("utf-8")  # sent by content
    from_file = sweep.run_one(run)
    monkeypatch.setattr(build, "DEFAULT_NET", tmp_path / "no" / "agent_default.json")
    run = sweep.expand(spec, tmp_path)[0]
    assert run["agent"]["net_text"] is None  # nothing to send: the worker builds it
    built = sweep.run_one(run)
    # build_agent_net() is what wrote the shipped file: the same agent, the same row
    assert built == from_file and built["steps_survived"] == 6
