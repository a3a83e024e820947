"""Errors raised by the node-net core."""

from __future__ import annotations

from ..errors import FileProblem, ProjectError


class NodenetError(ProjectError, ValueError):
    """A bad request to the node net (unknown id, type, gate or slot; bad value).

    The net is unchanged when this is raised.
    """


class BulkError(NodenetError):
    """A bad entry of a bulk request (many nodes or links at once): ``index`` is its position,
    ``part`` what was wrong with it (``"end"``, ``"duplicate"``, ``"node"``)."""

    def __init__(self, message: str, index: int, part: str) -> None:
        super().__init__(message, index, part)  # all three in args: it pickles equal
        self.message = message
        self.index = index
        self.part = part

    def _message(self) -> str:
        return self.message


class NetFileError(FileProblem, NodenetError):
    """A net file that cannot be loaded: names the file and the JSON path of the first problem."""
