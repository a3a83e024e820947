"""The base of every error the program raises on purpose (refusals of bad input).

Errors cross process boundaries (Ray tasks, actors) by pickling, so each one keeps its
constructor arguments in ``args`` and formats its message in ``__str__``: unpickling calls the
class with ``args`` again and gets an equal error. Messages are one line and never echo more
than :data:`VALUE_LIMIT` characters of a value.
"""

from __future__ import annotations

import re
from typing import Any

#: The longest value (quoted text, a run of non-space characters) a message repeats in full.
VALUE_LIMIT = 200
#: The longest message: a message that echoes a long value with spaces in it (a dict's repr)
#: is cut here, however it was made.
MESSAGE_LIMIT = 1000

_N = VALUE_LIMIT
# A quoted value ('...' or "..."), or any run of non-space characters, longer than the limit.
_QUOTED = re.compile(rf"""'(?:[^'\\\n]|\\.){{{_N},}}'|"(?:[^"\\\n]|\\.){{{_N},}}"|\S{{{_N},}}""")


def cut(text: str, limit: int = VALUE_LIMIT) -> str:
    """``text``, or its first ``limit`` characters and how long it was."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text):,} characters)"


def one_line(message: str) -> str:
    """A message as one line with no value longer than :data:`VALUE_LIMIT` characters."""
    message = " ".join(message.split()) if "\n" in message or "\r" in message else message
    return cut(_QUOTED.sub(lambda m: cut(m.group(0)), message), MESSAGE_LIMIT)


class ProjectError(Exception):
    """Base of the project's errors: one-line messages; pickles and compares by value."""

    def _message(self) -> str:
        """The full message (subclasses that keep structured ``args`` override this)."""
        return super().__str__()

    def __str__(self) -> str:
        return one_line(self._message())

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, ProjectError)
        return self.args == other.args and _state(self) == _state(other)

    def __hash__(self) -> int:
        return hash((type(self), repr(self.args)))


class FileProblem(ProjectError):
    """A file that cannot be used: ``path``, ``where`` (a JSON path such as ``$.nodes[3]``, or
    ``line L column C``) and ``problem``; the message is ``PATH: at WHERE: PROBLEM``."""

    def __init__(self, path: str, where: str, problem: str) -> None:
        super().__init__(path, where, problem)
        self.path = path
        self.where = where
        self.problem = problem

    def _message(self) -> str:
        return f"{self.path}: at {self.where}: {self.problem}"


def _state(exc: BaseException) -> dict[str, Any]:
    return {k: v for k, v in vars(exc).items() if not k.startswith("__")}


__all__ = ["MESSAGE_LIMIT", "VALUE_LIMIT", "FileProblem", "ProjectError", "cut", "one_line"]
