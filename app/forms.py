"""Validation shared by the editor's and the world view's forms (pydantic at the UI boundary)."""

from __future__ import annotations

import math
from typing import Any

from pydantic import BaseModel, ConfigDict

from core.errors import ProjectError
from core.validation import describe, magnitude_error


class FormError(ProjectError, ValueError):
    """A refused input; the message is shown to the user."""


def finite_number(v: Any) -> float:
    """A UI value as a finite float within ``MAX_MAGNITUDE`` (the bound of every number that
    configures a net or a world; text is stripped); raises ValueError with the reason."""
    if isinstance(v, bool):
        raise ValueError("must be a number")
    if isinstance(v, str):
        v = v.strip()
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{describe(v)} is not a number") from None
    if not math.isfinite(f):
        raise ValueError("must be finite")
    problem = magnitude_error(f)
    if problem:
        raise ValueError(problem)
    return f


class Form(BaseModel):
    """Base of the form models: unknown fields refused, values frozen."""

    model_config = ConfigDict(extra="forbid", frozen=True)
