"""Validation of every value typed into the world view (pydantic at the UI boundary).

Each form turns raw widget values into checked values or raises ``FormError`` with a message
meant for a notification; nothing in the world changes until a form validated.
"""

from __future__ import annotations

import re
from typing import Any, Literal

from pydantic import Field, ValidationError, field_validator

from app.forms import Form, FormError, finite_number
from core.validation import Text

_finite = finite_number
_Form = Form


class ObjectForm(_Form):
    """An object's editable properties: absolute position and uses left."""

    x: float
    y: float
    amount: float = Field(ge=0)

    _num = field_validator("x", "y", "amount", mode="before")(_finite)


class LevelsForm(_Form):
    """An agent's body levels (1 = full, a demand is 1 − level)."""

    food: float = Field(gt=0, le=1)
    water: float = Field(gt=0, le=1)
    integrity: float = Field(gt=0, le=1)

    _num = field_validator("food", "water", "integrity", mode="before")(_finite)


class RateForm(_Form):
    rate: float = Field(gt=0, le=200, description="world ticks per second while running")

    _num = field_validator("rate", mode="before")(_finite)


class StepsForm(_Form):
    n: int = Field(ge=1, le=10000)


class BrushForm(_Form):
    size: int = Field(ge=1, le=16)


class AgentForm(_Form):
    locomotion: Literal["grid", "wheels"] = "grid"
    net: Text = Field(min_length=1)


_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_\-. ]{0,63}$")


class FileNameForm(_Form):
    """A world file name in the worlds folder (no paths), without or with ``.json``."""

    name: str

    @field_validator("name", mode="before")
    @classmethod
    def _clean(cls, v: Any) -> str:
        s = str(v).strip()
        if s.endswith(".json"):
            s = s[:-5]
        if not _NAME.match(s) or ".." in s:
            raise ValueError(
                "use letters, digits, '_', '-', '.' or spaces (at most 64), no folders"
            )
        return s


def validate(form: type[_Form], **values: Any) -> Any:
    """Build ``form`` or raise FormError naming the first bad field."""
    try:
        return form(**values)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err.get("loc", ())) or form.__name__
        msg = str(err.get("msg", "invalid")).removeprefix("Value error, ")
        raise FormError(f"{where}: {msg}") from None
