"""Errors raised by the node-net core."""

from __future__ import annotations


class NodenetError(ValueError):
    """A bad request to the node net (unknown id, type, gate or slot; bad value).

    The net is unchanged when this is raised.
    """


class BulkError(NodenetError):
    """A bad entry of a bulk request (many nodes or links at once): ``index`` is its position,
    ``part`` what was wrong with it (``"end"``, ``"duplicate"``, ``"node"``)."""

    def __init__(self, message: str, index: int, part: str) -> None:
        self.index = index
        self.part = part
        super().__init__(message)


class NetFileError(NodenetError):
    """A net file that cannot be loaded: names the file and the JSON path of the first problem."""

    def __init__(self, path: str, where: str, message: str) -> None:
        self.path = path
        self.where = where
        self.problem = message
        super().__init__(f"{path}: at {where}: {message}")
