"""Errors raised by the node-net core."""

from __future__ import annotations

from ..errors import FileProblem, ProjectError


class NodenetError(ProjectError, ValueError):
    """A bad request to the node net (unknown id, type, gate or slot; bad value).

    The net is unchanged when this is raised.
    """


class NetFileError(FileProblem, NodenetError):
    """A net file that cannot be loaded: names the file and the JSON path of the first problem."""
