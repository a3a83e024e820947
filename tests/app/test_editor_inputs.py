"""Values set by hand in the editor (a gate output, DataSources), script states of the
script-execution module, and saving a net with its state (no browser: a fake port)."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from app.editor.controller import Controller
from app.editor.forms import FormError
from app.editor.session import open_session
from app.editor.ui import SCRIPT_STATES
from app.editor.view import SCRIPT_STATE_COLORS
from core.nodenet import script_module as sm
from core.nodenet.perception import FACE_FEATURES
from core.nodenet.scripts import ALL_STATES

from .test_controller import FakePort, do, uid

SAVED = Path(__file__).resolve().parents[2] / "saved_nets"
ALL_SEEN = ", ".join(f"see_{f}=1" for f in FACE_FEATURES)


@pytest.fixture
def face(tmp_path: Path) -> tuple[Controller, FakePort]:
    shutil.copy(SAVED / "face_script_module.json", tmp_path)
    c = Controller(open_session(tmp_path / "face_script_module.json", sm.install), tmp_path)
    port = FakePort()
    do(c, None, c.connect, 1, port)
    return c, port


def _select(c: Controller, name: str) -> None:
    c.clients[1].selection = [uid(c, name)]


def test_every_script_state_can_be_chosen_and_has_a_colour() -> None:
    assert set(SCRIPT_STATES) == set(ALL_STATES)
    assert set(ALL_STATES) <= set(SCRIPT_STATE_COLORS)
    # success and failure look alike for both mechanisms, the rest apart
    assert SCRIPT_STATE_COLORS["accomplished"] == SCRIPT_STATE_COLORS["confirmed"]
    assert len({SCRIPT_STATE_COLORS[s] for s in ("intended", "active", "inactive")}) == 3


def test_the_module_script_runs_from_the_editor_to_accomplished(face: Any) -> None:
    c, port = face
    assert port.status.datasources == tuple(sorted(f"see_{f}" for f in FACE_FEATURES))
    assert do(c, 1, c.stepper.set_datasources, ALL_SEEN) == {f"see_{f}": 1.0 for f in FACE_FEATURES}
    _select(c, "source")
    do(c, 1, c.stepper.set_output, "gen", "1")  # the request: the self-looped source is on
    assert c.net.gate(uid(c, "source"), "gen") == 1.0
    do(
        c,
        1,
        c.stepper.set_condition,
        kind="node in state",
        node=uid(c, "face"),
        state="accomplished",
    )
    done = do(c, 1, c.stepper.step, 100)  # Step N stops when the condition is met
    assert done < 100 and port.notes[-1][0] == "Condition met"
    assert "accomplished" in port.notes[-1][1]
    # the badges show the module's option states: the face part ends accomplished ...
    k = c.publisher.layout("root").index[uid(c, "face")]
    assert port.activity[-1].script_names[k] == "accomplished"
    assert sm.result(c.net, uid(c, "executor")) == 1.0  # ... and the module reports success
    do(c, 1, c.stepper.step_back, done - 3)  # single steps from step 3 on: every state shows
    seen = set()
    for _ in range(done - 3):
        do(c, 1, c.stepper.step, 1)
        seen |= set(port.activity[-1].script_names.values())
    assert {"intended", "active", "accomplished", "inactive"} <= seen


def test_without_the_sensors_the_script_fails(face: Any) -> None:
    c, _port = face
    _select(c, "source")
    do(c, 1, c.stepper.set_output, "gen", 1)
    for _ in range(60):
        do(c, 1, c.stepper.step, 1)
        if sm.result(c.net, uid(c, "executor")):
            break
    assert sm.result(c.net, uid(c, "executor")) == -1.0


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("see_nose=abc", "see_nose: the string 'abc' is not a number"),
        ("see_nose", "is not name=value"),
        ("", "name=value"),
        ("smell=1", "unknown DataSource 'smell'"),
        ("see_nose=1e9", "must be between"),
    ],
)
def test_bad_datasource_values_are_refused_and_change_nothing(
    face: Any, text: str, problem: str
) -> None:
    c, _port = face
    err = do(c, 1, c.stepper.set_datasources, text)
    assert isinstance(err, FormError) and problem in str(err)
    assert c.net.datasource("see_nose") == 0.0


def test_gate_output_needs_one_node_a_gate_and_a_number(face: Any) -> None:
    c, _port = face
    assert "select one node" in str(do(c, 1, c.stepper.set_output, "gen", 1))
    _select(c, "source")
    assert "no gate 'sub'" in str(do(c, 1, c.stepper.set_output, "sub", 1))
    assert "not a number" in str(do(c, 1, c.stepper.set_output, "gen", "x"))
    assert c.net.gate(uid(c, "source"), "gen") == 0.0


def test_a_saved_net_reopens_in_its_state_and_continues(face: Any) -> None:
    c, _port = face
    do(c, 1, c.stepper.set_datasources, ALL_SEEN)
    _select(c, "source")
    do(c, 1, c.stepper.set_output, "gen", 1)
    do(c, 1, c.stepper.step, 7)
    do(c, 1, c.files.save_as, "mid_script")
    do(c, 1, c.stepper.step, 9)
    want = c.net.step_count, sm.module_states(c.net), _gates(c)
    do(c, 1, c.files.open, "mid_script")
    assert c.net.step_count == 7 and c.net.datasource("see_nose") == 1.0
    do(c, 1, c.stepper.step, 9)
    assert (c.net.step_count, sm.module_states(c.net)) == want[:2]
    assert np.array_equal(_gates(c), want[2])


def _gates(c: Controller) -> np.ndarray:
    return np.array([list(c.net.gates(u).values()) for u in c.net.nodes()], dtype=object)
