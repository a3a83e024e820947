"""The UI forms use the project's validation layer (issue 16): what a form accepts can be
saved; what it refuses is one readable line (a FormError)."""

from __future__ import annotations

import pytest

from app.editor.forms import ExpressionForm, LinkForm, NameForm, parse_params, validate
from app.forms import FormError
from app.worldview.forms import AgentForm


@pytest.mark.parametrize("name", ["a\ud800", "\udfff", "x" * 201, "", "a\nb"])
def test_names_that_could_not_be_saved_are_refused(name: str) -> None:
    with pytest.raises(FormError) as info:
        validate(NameForm, name=name)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400


def test_saveable_names_pass() -> None:
    assert validate(NameForm, name="  café \U0001f600 ").name == "café \U0001f600"
    assert validate(ExpressionForm, expression="net.step_count", name="steps").name == "steps"
    assert validate(AgentForm, net="grazer.json").net == "grazer.json"
    with pytest.raises(FormError):
        validate(AgentForm, net="\ud800.json")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"threshold": ' + "[" * 2000 + "]" * 2000 + "}", "nested deeper than"),
        ('{"threshold": 1e999}', "too large"),
        ('{"threshold": NaN}', "NaN is not a number JSON allows"),
        ('{"threshold": ' + "9" * 5000 + "}", "an integer of 5000 digits"),
        ("", "the file is empty or not JSON"),
        ('{"threshold": 2e6}', "between -1e+06 and 1e+06"),
    ],
)
def test_node_parameters_typed_as_json_go_through_the_validation_layer(
    text: str, message: str
) -> None:
    with pytest.raises(FormError) as info:
        parse_params(text, {"threshold": 0.0, "wait": 10})
    assert message in str(info.value) and "\n" not in str(info.value)


def test_link_weights_are_finite_numbers() -> None:
    for bad in ("1e999", "nan", True, "x" * 10_000):
        with pytest.raises(FormError) as info:
            validate(LinkForm, weight=bad, st=(0, 0, 0, 0))
        assert len(str(info.value)) < 400
