"""Errors raised by the node-net core."""

from __future__ import annotations

from ..errors import ProjectError


class NodenetError(ProjectError, ValueError):
    """A bad request to the node net (unknown id, type, gate or slot; bad value).

    The net is unchanged when this is raised.
    """


class NetFileError(NodenetError):
    """A net file that cannot be loaded: names the file and the JSON path of the first problem."""

    def __init__(self, path: str, where: str, message: str) -> None:
        super().__init__(path, where, message)
        self.path = path
        self.where = where
        self.problem = message

    def _message(self) -> str:
        return f"{self.path}: at {self.where}: {self.problem}"
