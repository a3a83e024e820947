"""Validation of every value typed into the editor (pydantic at the UI boundary).

Each form turns raw widget values into checked values or raises ``FormError`` with a
message meant for a notification; nothing is changed in the net until a form validated.
"""

from __future__ import annotations

import re
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from app.forms import Form, FormError, finite_number
from core.nodenet.types import ACTIVATION_FUNCTIONS
from core.validation import DocumentError, Text, read_json

FactName = Literal[ACTIVATION_FUNCTIONS]  # type: ignore[valid-type]


_finite = finite_number
_Form = Form


class GateParamsForm(_Form):
    theta: float
    minimum: float
    maximum: float
    amp: float
    fact: FactName

    _num = field_validator("theta", "minimum", "maximum", "amp", mode="before")(_finite)

    @model_validator(mode="after")
    def _range(self) -> GateParamsForm:
        if self.minimum > self.maximum:
            raise ValueError(f"minimum {self.minimum} is above maximum {self.maximum}")
        return self


class LinkForm(_Form):
    weight: float
    st: tuple[float, float, float, float]

    _w = field_validator("weight", mode="before")(_finite)

    @field_validator("st", mode="before")
    @classmethod
    def _st(cls, v: Any) -> tuple[float, ...]:
        if isinstance(v, str):
            parts = [p for p in re.split(r"[,\s]+", v.strip()) if p]
        else:
            parts = list(v)
        if len(parts) != 4:
            raise ValueError("st needs four numbers x, y, z, t")
        return tuple(_finite(p) for p in parts)


def _stripped_line(v: Any, refusal: str) -> Any:
    """A string stripped of surrounding blanks, refused (``refusal``) with control characters
    inside; other values pass to the field's own validation."""
    if isinstance(v, str):
        v = v.strip()
        if any(ord(c) < 32 for c in v):
            raise ValueError(refusal)
    return v


class NameForm(_Form):
    name: Text = Field(min_length=1, max_length=200)

    @field_validator("name", mode="before")
    @classmethod
    def _strip(cls, v: Any) -> Any:
        return _stripped_line(v, "control characters are not allowed")


class StepsForm(_Form):
    n: int = Field(ge=1, le=100_000)

    @field_validator("n", mode="before")
    @classmethod
    def _int(cls, v: Any) -> Any:
        if isinstance(v, str):
            v = v.strip()
        f = _finite(v)
        if not f.is_integer():
            raise ValueError("must be a whole number")
        return int(f)


class RateForm(_Form):
    rate: float = Field(gt=0, le=1000)

    _r = field_validator("rate", mode="before")(_finite)


CONDITION_KINDS = (
    "none",
    "monitor crosses up",
    "monitor crosses down",
    "monitor crosses",
    "node in state",
    "at step",
)


class ConditionForm(_Form):
    """Run until: a monitor crosses a value, a node enters a script state, or a step."""

    kind: Literal[CONDITION_KINDS]  # type: ignore[valid-type]
    monitor: int | None = None
    value: float | None = None
    node: str | None = None
    state: str | None = None
    step: int | None = Field(default=None, ge=1)

    @field_validator("value", mode="before")
    @classmethod
    def _v(cls, v: Any) -> Any:
        return None if v is None else _finite(v)

    @field_validator("step", mode="before")
    @classmethod
    def _s(cls, v: Any) -> Any:
        if v is None:
            return None
        f = _finite(v)
        if not f.is_integer():
            raise ValueError("must be a whole number")
        return int(f)

    @model_validator(mode="after")
    def _complete(self) -> ConditionForm:
        if self.kind.startswith("monitor") and (self.monitor is None or self.value is None):
            raise ValueError("choose a monitor and a value")
        if self.kind == "node in state" and not (self.node and self.state):
            raise ValueError("choose a node and a script state")
        if self.kind == "at step" and self.step is None:
            raise ValueError("give the step to stop at")
        return self

    @property
    def direction(self) -> str:
        """up, down or either (for monitor crossings)."""
        return {"monitor crosses up": "up", "monitor crosses down": "down"}.get(self.kind, "either")


class ExpressionForm(_Form):
    """A custom monitor: one Python expression over ``net`` (loopback servers only)."""

    expression: Text = Field(min_length=1, max_length=500)
    name: Text = Field(default="", max_length=200)

    @field_validator("expression", "name", mode="before")
    @classmethod
    def _line(cls, v: Any) -> Any:
        return _stripped_line(v, "one line, without control characters")


class FileNameForm(_Form):
    name: str

    @field_validator("name", mode="before")
    @classmethod
    def _safe(cls, v: Any) -> str:
        if not isinstance(v, str):
            raise ValueError("must be text")
        v = v.strip()
        if v.endswith(".json"):
            v = v[:-5]
        if not re.fullmatch(r"[A-Za-z0-9_\-][A-Za-z0-9_.\-]{0,80}", v):
            raise ValueError("use letters, digits, '_', '-' and '.' only")
        return v


def parse_params(text: str, defaults: dict[str, Any]) -> dict[str, Any]:
    """Node parameters typed as JSON; keys and value kinds must match the type's defaults.
    Read through the validation layer: what could not be saved is refused here."""
    try:
        data = read_json(text)
    except DocumentError as exc:
        raise FormError(f"parameters: {exc.problem}") from None
    if not isinstance(data, dict):
        raise FormError("parameters: expected a JSON object")
    out: dict[str, Any] = {}
    for k, v in data.items():
        if k not in defaults:
            raise FormError(f"parameters: unknown parameter {k!r}")
        d = defaults[k]
        if isinstance(d, bool):
            if not isinstance(v, bool):
                raise FormError(f"parameter {k!r} must be true or false")
        elif isinstance(d, (int, float)):
            try:
                v = _finite(v)
            except ValueError as exc:
                raise FormError(f"parameter {k!r}: {exc}") from None
            if isinstance(d, int):
                if not float(v).is_integer():
                    raise FormError(f"parameter {k!r} must be a whole number")
                v = int(v)
        elif isinstance(d, str) and not isinstance(v, str):
            raise FormError(f"parameter {k!r} must be text")
        out[k] = v
    return out


def validate(form: type[_Form], **values: Any) -> Any:
    """Build ``form`` from raw values, raising FormError with a short readable message."""
    try:
        return form(**values)
    except ValidationError as exc:
        msgs = []
        for e in exc.errors():
            where = ".".join(str(p) for p in e["loc"]) or form.__name__
            msgs.append(f"{where}: {e['msg'].removeprefix('Value error, ')}")
        raise FormError("; ".join(msgs)) from None


class OutputForm(_Form):
    """A gate output set by hand (e.g. a script's request source switched on)."""

    value: float

    _v = field_validator("value", mode="before")(_finite)


class DataSourcesForm(_Form):
    """DataSource values typed as ``name=value`` pairs, separated by commas or blanks."""

    values: dict[str, float]

    @field_validator("values", mode="before")
    @classmethod
    def _pairs(cls, v: Any) -> dict[str, float]:
        if not isinstance(v, str):
            raise ValueError("type name=value pairs, e.g. see_nose=1, see_hat=0.5")
        out: dict[str, float] = {}
        for part in (p for p in re.split(r"[,;\s]+", v.strip()) if p):
            name, eq, value = part.partition("=")
            if not eq or not name:
                raise ValueError(f"{part!r} is not name=value")
            try:
                out[name] = _finite(value)
            except ValueError as exc:
                raise ValueError(f"{name}: {exc}") from None
        if not out:
            raise ValueError("type name=value pairs, e.g. see_nose=1, see_hat=0.5")
        return out
