"""The validation layer (core/validation.py): what every boundary refuses, in plain words."""

from __future__ import annotations

from typing import Any

import pytest
from pydantic import BaseModel, ConfigDict, ValidationError

from core.files import json_path as files_json_path
from core.validation import (
    MAX_DEPTH,
    MAX_SEED,
    Count,
    DocumentError,
    FileName,
    Float,
    Int,
    Seed,
    Text,
    Version,
    check_tree,
    describe,
    problem_of,
    read_json,
    read_toml,
    seed_error,
)


def problem(text: str) -> tuple[str, str]:
    with pytest.raises(DocumentError) as info:
        read_json(text)
    return info.value.where, info.value.problem


@pytest.mark.parametrize("text", ["", "   \n", "\ufeff", "hello", "<xml/>"])
def test_empty_or_foreign_text_reads_plainly(text: str) -> None:
    where, msg = problem(text)
    assert where == "$" and msg.startswith("the file is empty or not JSON")


def test_broken_json_names_line_and_column() -> None:
    assert problem('{"a": 1,\n "b": }') == ("line 2 column 7", "not valid JSON: Expecting value")


@pytest.mark.parametrize("levels", [MAX_DEPTH + 1, 400, 1000, 100_000])
def test_deep_nesting_is_refused_not_a_recursion_error(levels: int) -> None:
    where, msg = problem("[" * levels + "]" * levels)
    assert msg == f"nested deeper than {MAX_DEPTH} levels"
    assert read_json("[" * MAX_DEPTH + "]" * MAX_DEPTH) is not None  # the limit itself is fine


def test_deep_objects_name_the_place() -> None:
    text = '{"nodes": [{"state": ' + '{"a": ' * 70 + "0" + "}" * 70 + "}]}"
    where, msg = problem(text)
    assert where.startswith("$.nodes[0].state.a.a") and "nested deeper" in msg


@pytest.mark.parametrize(
    ("text", "where", "fragment"),
    [
        ('{"x": 1e999}', "$.x", "too large for a number"),
        ('{"x": [-1e400]}', "$.x[0]", "too large for a number"),
        ('{"x": NaN}', "$", "NaN is not a number JSON allows"),
        ('{"x": Infinity}', "$", "Infinity is not a number JSON allows"),
        ('{"x": ' + "9" * 5000 + "}", "$.x", "an integer of 5000 digits"),
        ('{"name": "\\ud800"}', "$.name", "lone surrogate"),
        ('{"\\udfff": 1}', "$.\udfff", "a key: the string"),
    ],
)
def test_values_that_cannot_be_saved_are_refused_at_their_place(
    text: str, where: str, fragment: str
) -> None:
    got_where, msg = problem(text)
    assert got_where == where and fragment in msg


def test_surrogate_pairs_and_ordinary_text_pass() -> None:
    assert read_json('{"a": "\\ud83d\\ude00", "b": "é"}') == {"a": "\U0001f600", "b": "é"}


def test_check_tree_refuses_python_values_json_would_change() -> None:
    import numpy as np

    check_tree({"a": [1, 2.5, "x", None, True, {"b": []}]})
    for bad, fragment in [
        ({"a": (1, 2)}, "tuple"),
        ({"a": np.int64(3)}, "int64"),
        ({1: 2}, "key 1 is not a string"),
        ({"a": float("inf")}, "too large"),
        ({"a": float("nan")}, "not a number"),
        ({"a": 10**200}, "more than 100 digits"),
        ({"a": "\ud800"}, "lone surrogate"),
    ]:
        with pytest.raises(DocumentError, match=fragment):
            check_tree(bad)


def test_toml_is_checked_like_json() -> None:
    assert read_toml("a = 1\n[b]\nc = 'x'\n") == {"a": 1, "b": {"c": "x"}}
    for text, fragment in [
        ("a = " + "[" * 1200 + "]" * 1200, "nested deeper|not valid TOML"),
        ("a = " + "[" * 70 + "]" * 70, "nested deeper"),
        ("a = inf", "too large"),
        ("a = nan", "not a number"),
        ("a = " + "9" * 5000, "not valid TOML"),
        ("a = 1979-05-27", "date"),
        ("a = = 1", "not valid TOML"),
    ]:
        with pytest.raises(DocumentError, match=fragment):
            read_toml(text)


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)

    format_version: Version
    count: Count = 0
    n: Int = 0
    x: Float = 0.0
    seed: Seed = 0
    name: Text = ""
    file: FileName = "f"


def refusal(data: dict[str, Any]) -> str:
    with pytest.raises(ValidationError) as info:
        Strict.model_validate(data)
    p = problem_of(info.value, data)
    return f"{p.where}: {p.problem}"


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"format_version": "1"}, "$.format_version: format_version must be the number 1, got the string '1'"),
        ({"format_version": True}, "$.format_version: format_version must be the number 1, got true"),
        ({"format_version": 1.0}, "$.format_version: format_version must be the number 1, got the number 1.0"),
        ({"format_version": 2}, "$.format_version: format_version must be the number 1, got the number 2"),
        ({"format_version": 1, "n": True}, "$.n: n must be a whole number, got true"),
        ({"format_version": 1, "n": 2.0}, "$.n: n must be a whole number, got the number 2.0"),
        ({"format_version": 1, "x": False}, "$.x: x must be a number, got false"),
        ({"format_version": 1, "count": -1}, "$.count: count must be at least 0, got the number -1"),
        ({"format_version": 1, "seed": -1}, "$.seed: seed must be at least 0, got the number -1"),
        ({"format_version": 1, "seed": 2**64}, f"$.seed: seed must be at most {MAX_SEED}, got the number {2**64}"),
        ({"format_version": 1, "name": 3}, "$.name: name must be a string, got the number 3"),
        ({"format_version": 1, "colour": "red"}, "$.colour: colour is not a field of this format"),
        ({}, "$.format_version: format_version is missing"),
        ({"format_version": 1, "file": "a\x00b"}, "$.file: a file name must be non-empty text without NUL characters, got the string 'a\\x00b'"),
    ],
)  # fmt: skip
def test_pydantic_errors_read_plainly(data: dict[str, Any], message: str) -> None:
    assert refusal(data) == message


def test_text_fields_refuse_lone_surrogates() -> None:
    assert "lone surrogate" in refusal({"format_version": 1, "name": "a\ud800"})


def test_describe_and_seed_error() -> None:
    assert describe("1") == "the string '1'" and describe(None) == "null"
    assert describe([1, "x"]) == "the list [1, 'x']" and describe({}) == "the object {}"
    assert describe(list(range(20))) == "a list of 20 items" and describe(1.5) == "the number 1.5"
    assert describe({"a": "x" * 100}) == "an object of 1 entries"
    assert len(describe("x" * 10_000)) < 260
    assert seed_error(0) is None and seed_error(MAX_SEED) is None
    assert seed_error(-1) == f"must be a whole number from 0 to {MAX_SEED}, got -1"
    assert seed_error(True) == f"must be a whole number from 0 to {MAX_SEED}, got true"
    assert files_json_path(("links", 0, "weight")) == "$.links[0].weight"
