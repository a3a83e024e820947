"""The validation layer every boundary of the program uses (docs/formats.md, "Validation").

Net files, world files, sweep specs, CLI flags and UI forms all come in through here, and
everything the program will later need is checked on the way in, including what saving needs:

* :func:`read_json` / :func:`read_toml`: text to plain data, refusing what json/tomllib would
  crash on or silently change (nesting deeper than :data:`MAX_DEPTH`, ``NaN``/``Infinity``,
  ``1e999``, integers of more than :data:`MAX_INT_DIGITS` digits, strings that cannot be
  written as UTF-8 such as a lone surrogate ``"\\ud800"``);
* :func:`check_tree`: the same checks for values handed over through the Python API (a node's
  state, a script's payload), so nothing that cannot be saved gets in;
* strict field types for the pydantic models (:data:`Int`, :data:`Seed`, :data:`Version`,
  :data:`Text`, ...): no ``true`` for a number, no ``1.0`` or ``"1"`` for a whole number;
* :func:`problem_of`: a pydantic error as one plain sentence with its JSON path
  (``format_version must be the number 1, got the string '1'``).

Errors carry ``where`` (a JSON path or ``line L column C``) and ``problem``; each format wraps
them in its own error class (``NetFileError``, ``WorldFileError``, ``CliError``).
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Sequence
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    ValidationError,
)

from .errors import ProjectError, cut

#: The deepest nesting of objects and lists a file may have. The formats need a handful of
#: levels (a world file embeds its agents' net files: about 12); pydantic cannot serialize
#: beyond about 250, and Python's json beyond about 1,000.
MAX_DEPTH = 64
#: How deep a net file may nest. A world file embeds its agents' nets four levels down
#: ($.agents[i].mind.net) and allows MAX_DEPTH, so every net that loads fits into a world too.
NET_DEPTH = 48
#: Integers with more digits are refused (Python refuses 4,300; a 128-bit generator state has 39).
MAX_INT_DIGITS = 100
#: Seeds are whole numbers 0 .. 2**63 - 1 (numpy refuses negative seeds; int64 holds these).
MAX_SEED = 2**63 - 1
#: The largest magnitude of a number that configures a net (link weights, gate parameters,
#: activators, node parameters, positions, DataSource values): products of three such numbers
#: summed over millions of links stay far from float64's limit, so one step cannot overflow.
MAX_MAGNITUDE = 1e6


class DocumentError(ProjectError, ValueError):
    """A problem found at ``where`` (a JSON path such as ``$.nodes[3].state``, or ``line L
    column C``) of a document; the format's loader wraps it in its own error class."""

    def __init__(self, where: str, problem: str) -> None:
        super().__init__(where, problem)
        self.where = where
        self.problem = problem

    def _message(self) -> str:
        return f"at {self.where}: {self.problem}"


# ----------------------------------------------------------------------------- messages
def describe(value: Any) -> str:
    """A value as a message names it: ``the string '1'``, ``true``, ``the number 1.0``."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int) and value.bit_length() > 3000:  # repr would refuse (4,300 digits)
        return f"an integer of about {int(value.bit_length() * 0.30103)} digits"
    if isinstance(value, int | float):
        return f"the number {cut(repr(value))}"
    if isinstance(value, str):
        return f"the string {cut(repr(value))}"
    if isinstance(value, dict | list | tuple):
        what = "object" if isinstance(value, dict) else "list"
        try:
            text = repr(value) if len(value) <= 10 else ""
        except RecursionError:
            text = ""
        if text and len(text) <= 60:
            return f"the {what} {text}"
        n = len(value)
        return f"an object of {n} entries" if what == "object" else f"a list of {n} items"
    return cut(repr(value))


def json_path(loc: Sequence[Any]) -> str:
    """A location as a JSON path: ``("links", 0, "weight")`` -> ``$.links[0].weight``."""
    return "$" + "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in loc)


def _real_loc(data: Any, loc: Sequence[Any]) -> tuple[Any, ...]:
    """The part of a pydantic error location that exists in ``data`` (pydantic appends the
    name of a union member, ``...x[0].int``, which is no place in the file)."""
    out: list[Any] = []
    node = data
    for part in loc:
        if isinstance(node, dict) and isinstance(part, str) and part in node:
            node = node[part]
        elif isinstance(node, list | tuple) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        elif isinstance(node, dict) and isinstance(part, str):
            out.append(part)  # a missing or unknown field: the place is still this key
            break
        else:
            break
        out.append(part)
    return tuple(out)


_TYPE_WORDS = {
    "int_type": "a whole number",
    "int_parsing": "a whole number",
    "int_from_float": "a whole number",
    "float_type": "a number",
    "float_parsing": "a number",
    "finite_number": "a finite number",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
    "string_type": "a string",
    "dict_type": "an object",
    "model_type": "an object",
    "model_attributes_type": "an object",
    "list_type": "a list",
    "tuple_type": "a list",
    "none_required": "null",
}
_BOUNDS = {
    "greater_than_equal": ("ge", "at least"),
    "greater_than": ("gt", "greater than"),
    "less_than_equal": ("le", "at most"),
    "less_than": ("lt", "less than"),
}


def _plain(err: dict[str, Any], name: str) -> str:
    kind, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    got = f", got {describe(value)}"
    if kind == "missing":
        return f"{name} is missing"
    if kind == "extra_forbidden":
        return f"{name} is not a field of this format"
    if kind in _TYPE_WORDS:
        return f"{name} must be {_TYPE_WORDS[kind]}{got}"
    if kind in _BOUNDS:
        key, words = _BOUNDS[kind]
        return f"{name} must be {words} {ctx.get(key)}{got}"
    if kind == "literal_error":
        expected = str(ctx.get("expected", ""))
        if re.fullmatch(r"-?\d+", expected):
            expected = f"the number {expected}"
        return f"{name} must be {expected}{got}"
    if kind in ("too_short", "too_long", "string_too_short", "string_too_long"):
        if kind == "string_too_short" and ctx.get("min_length") == 1:
            return f"{name} must not be empty"
        word = "at least" if kind.endswith("short") else "at most"
        n = ctx.get("min_length" if kind.endswith("short") else "max_length")
        unit = "characters" if kind.startswith("string") else "items"
        return f"{name} must have {word} {n} {unit}{got if unit == 'characters' else ''}"
    if kind == "string_pattern_mismatch":
        return f"{name} must match {ctx.get('pattern')}{got}"
    msg = str(err.get("msg", "invalid"))
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            return msg[len(prefix) :]
    return f"{name} {msg.replace('Input should be', 'must be')}"


def problem_of(exc: ValidationError, data: Any = None, name: str | None = None) -> DocumentError:
    """The first problem of a pydantic error as a :class:`DocumentError`, in plain words.

    ``data`` (what was validated) trims locations to places that exist in it; ``name`` is
    what the message calls the value (default: the last part of its JSON path)."""
    err = exc.errors(include_url=False)[0]
    loc = tuple(err["loc"]) if data is None else _real_loc(data, err["loc"])
    where = json_path(loc)
    if name is None:
        name = where.rsplit(".", 1)[-1] if loc else "the document"
        if name == "$":
            name = "the document"
    return DocumentError(where, _plain(err, name))


# ----------------------------------------------------------------------------- reading
class _Ints:
    """json's parse_int hook: reads integers, keeps those too long to be read as a marker
    (reported with its place by :func:`check_tree`) and notes that it saw one."""

    def __init__(self) -> None:
        self.long = False

    def __call__(self, text: str) -> int | _BigInt:
        if len(text) <= MAX_INT_DIGITS:
            return int(text)
        self.long = True
        return _BigInt(text)


class _BigInt:
    """An integer literal too long to read (reported with its place by :func:`check_tree`)."""

    __slots__ = ("digits",)

    def __init__(self, text: str) -> None:
        self.digits = len(text.lstrip("-"))


def _no_constant(token: str) -> Any:
    raise DocumentError("$", f"{token} is not a number JSON allows")


_SURROGATE_ESCAPE = re.compile(r"\\u[dD][89a-fA-F]")


def read_json(text: str, *, max_depth: int = MAX_DEPTH) -> Any:
    """Parse JSON text to plain data and run :func:`check_tree` on it; raises
    :class:`DocumentError` (never RecursionError, OverflowError or a value that reads back
    differently)."""
    stripped = text.lstrip("\ufeff \t\r\n")
    if not stripped:
        raise DocumentError("$", "the file is empty or not JSON")
    ints = _Ints()
    try:
        data = json.loads(text, parse_constant=_no_constant, parse_int=ints)
    except RecursionError:
        raise DocumentError("$", f"nested deeper than {max_depth} levels") from None
    except json.JSONDecodeError as exc:
        if exc.pos <= len(text) - len(stripped):
            raise DocumentError(
                "$", f"the file is empty or not JSON ({exc.msg} at line {exc.lineno})"
            ) from None
        raise DocumentError(
            f"line {exc.lineno} column {exc.colno}", f"not valid JSON: {exc.msg}"
        ) from None
    strings = bool(_SURROGATE_ESCAPE.search(text)) or _bad_string(text) is not None
    # The walk finds each problem's place; a cheap look at the text says whether there can be
    # one (most files have none, and walking a large net costs more than parsing it).
    if strings or ints.long or _BIG_EXPONENT.search(text) or _nesting_bound(text) > max_depth:
        check_tree(data, max_depth=max_depth, strings=strings)
    return data


_BIG_EXPONENT = re.compile(r"[eE][+]?0*\d{3}")  # 1e999 and the like read as infinity


def _nesting_bound(text: str) -> int:
    """At least how deep the objects and lists of JSON text nest: brackets inside strings
    count too, so this is an upper bound, and exact for the usual file (vectorised: a
    600 kB net takes a few milliseconds). In UTF-8 no byte of a longer character is a bracket."""
    raw = np.frombuffer(text.encode("utf-8", "surrogatepass"), np.uint8)
    opens = (raw == 91) | (raw == 123)  # [ {
    at = np.flatnonzero(opens | (raw == 93) | (raw == 125))  # and ] }
    return int(np.cumsum(np.where(opens[at], 1, -1)).max(initial=0))


def read_toml(text: str, *, max_depth: int = MAX_DEPTH) -> Any:
    """Parse TOML text to plain data (dates and times refused) and check it like JSON."""
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise DocumentError("$", f"nested deeper than {max_depth} levels") from None
    except (tomllib.TOMLDecodeError, ValueError) as exc:  # ValueError: a 5,000-digit number
        raise DocumentError("$", f"not valid TOML: {exc}") from None
    check_tree(data, max_depth=max_depth)
    return data


def _bad_string(s: str) -> str | None:
    try:
        s.encode("utf-8")
    except UnicodeEncodeError as exc:
        bad = s[exc.start]
        return f"the string {cut(repr(s), 60)} has a lone surrogate ({bad!r}): it cannot be saved"
    return None


def check_tree(value: Any, *, max_depth: int = MAX_DEPTH, strings: bool = True) -> None:
    """Refuse what cannot be saved as JSON and read back equal: types other than dict (with
    string keys), list, str, int, float, bool and None; non-finite floats; integers beyond
    :data:`MAX_INT_DIGITS` digits; strings with lone surrogates (``strings``); nesting deeper
    than ``max_depth``. Raises :class:`DocumentError` with the JSON path of the first one."""
    stack: list[tuple[Any, tuple[Any, ...]]] = [(value, ())]
    while stack:
        v, loc = stack.pop()
        t = type(v)
        if t is dict or t is list:
            if len(loc) >= max_depth:
                raise DocumentError(json_path(loc), f"nested deeper than {max_depth} levels")
            items = v.items() if t is dict else enumerate(v)
            for k, x in items:
                if t is dict:
                    if type(k) is not str:
                        raise DocumentError(json_path(loc), f"key {k!r} is not a string")
                    if strings and (bad := _bad_string(k)):
                        raise DocumentError(json_path((*loc, k)), f"a key: {bad}")
                tx = type(x)
                if tx is dict or tx is list:
                    stack.append((x, (*loc, k)))
                elif tx is str:
                    if strings and (bad := _bad_string(x)):
                        raise DocumentError(json_path((*loc, k)), bad)
                elif tx is float or tx is int or tx is bool or x is None:
                    _check_number(x, (*loc, k))
                else:
                    _check_scalar(x, (*loc, k))
        elif t is str:
            if strings and (bad := _bad_string(v)):
                raise DocumentError(json_path(loc), bad)
        elif t is float or t is int or t is bool or v is None:
            _check_number(v, loc)
        else:
            _check_scalar(v, loc)


def _check_number(x: Any, loc: tuple[Any, ...]) -> None:
    if type(x) is float and not math.isfinite(x):
        what = "not a number" if math.isnan(x) else "too large for a number (it reads as infinity)"
        raise DocumentError(json_path(loc), f"the value is {what}")
    if type(x) is int and x.bit_length() > 3.33 * MAX_INT_DIGITS:
        raise DocumentError(json_path(loc), f"an integer of more than {MAX_INT_DIGITS} digits")


def _check_scalar(x: Any, loc: tuple[Any, ...]) -> None:
    if isinstance(x, _BigInt):
        raise DocumentError(
            json_path(loc), f"an integer of {x.digits} digits (at most {MAX_INT_DIGITS})"
        )
    raise DocumentError(
        json_path(loc), f"a {type(x).__name__} value cannot be saved (JSON values only)"
    )


# ----------------------------------------------------------------------------- field types
def text_error(s: str) -> str | None:
    """Why ``s`` cannot be saved (a lone surrogate), or None."""
    return _bad_string(s)


def _encodable(s: str) -> str:
    bad = _bad_string(s)
    if bad:
        raise ValueError(bad)
    return s


def _file_name(s: str) -> str:
    if not s or "\x00" in s:
        raise ValueError(
            f"a file name must be non-empty text without NUL characters, got {describe(s)}"
        )
    return s


def _whole_only(v: Any) -> Any:
    if type(v) is not int:
        raise ValueError(f"must be a whole number, got {describe(v)}")
    return v


def _exact_one(v: Any) -> Any:
    if type(v) is not int:
        raise ValueError(f"format_version must be the number 1, got {describe(v)}")
    return v


#: A whole number: refuses true/false, 1.0 and "1".
Int = Annotated[int, Strict()]
#: A whole number >= 0.
Count = Annotated[int, Strict(), Field(ge=0)]
#: A random seed: a whole number 0 .. 2**63 - 1.
Seed = Annotated[int, Strict(), Field(ge=0, le=MAX_SEED)]
#: A number (a whole number is accepted; true/false are not); the models refuse inf/NaN.
Float = Annotated[float, Strict()]
#: A number from -MAX_MAGNITUDE to MAX_MAGNITUDE (a whole number is accepted; true/false not).
Magnitude = Annotated[float, Strict(), Field(ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)]
#: true or false only.
Bool = Annotated[bool, Strict()]
#: Text that can be saved (UTF-8 encodable).
Text = Annotated[str, Strict(), AfterValidator(_encodable)]
#: A file's name or path (non-empty; no NUL, which no file system allows).
FileName = Annotated[str, Strict(), AfterValidator(_encodable), AfterValidator(_file_name)]
#: Put in front of a ``Literal`` of numbers: pydantic's Literal[1] takes true and 1.0 too.
WholeOnly = BeforeValidator(_whole_only)
#: ``format_version``: exactly the number 1 (pydantic's Literal[1] also takes true and 1.0).
Version = Annotated[Literal[1], BeforeValidator(_exact_one)]


def magnitude_error(value: float) -> str | None:
    """Why a finite number is too large to configure a net or a world with, or None."""
    if abs(value) > MAX_MAGNITUDE:
        return f"must be between -{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g}, got {cut(repr(value))}"
    return None


class _PCG64State(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    state: Annotated[int, Strict(), Field(ge=0, lt=2**128)]
    inc: Annotated[int, Strict(), Field(ge=0, lt=2**128)]


class RngState(BaseModel):
    """A numpy PCG64 generator's state (``Generator.bit_generator.state``) as the net and
    world files save it; every number in the range numpy can set (no OverflowError)."""

    model_config = ConfigDict(extra="forbid", strict=True)

    bit_generator: Literal["PCG64"]
    state: _PCG64State
    has_uint32: Annotated[int, Strict(), Field(ge=0, le=1)]
    uinteger: Annotated[int, Strict(), Field(ge=0, lt=2**32)]


def seed_error(value: Any) -> str | None:
    """Why ``value`` is not a seed, or None (for seeds given outside a model: CLI, API)."""
    if type(value) is not int:
        return f"must be a whole number from 0 to {MAX_SEED}, got {describe(value)}"
    if not 0 <= value <= MAX_SEED:
        return f"must be a whole number from 0 to {MAX_SEED}, got {cut(str(value))}"
    return None


__all__ = [
    "MAX_DEPTH",
    "MAX_INT_DIGITS",
    "MAX_MAGNITUDE",
    "MAX_SEED",
    "NET_DEPTH",
    "Bool",
    "Count",
    "DocumentError",
    "FileName",
    "Float",
    "Int",
    "Magnitude",
    "RngState",
    "Seed",
    "Text",
    "Version",
    "WholeOnly",
    "check_tree",
    "describe",
    "json_path",
    "magnitude_error",
    "problem_of",
    "read_json",
    "read_toml",
    "seed_error",
    "text_error",
]
