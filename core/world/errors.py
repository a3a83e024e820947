"""Exceptions raised by the world simulator."""

from __future__ import annotations

from ..errors import ProjectError


class WorldError(ProjectError, ValueError):
    """Bad input to a world API call (unknown names, NaN positions, ...); nothing was changed."""


class WorldFileError(WorldError):
    """A world file could not be read; names the file and the JSON path of the problem."""

    def __init__(self, path: str, where: str, message: str) -> None:
        super().__init__(path, where, message)
        self.path = path
        self.where = where
        self.message = message

    def _message(self) -> str:
        return f"{self.path}: at {self.where}: {self.message}"
