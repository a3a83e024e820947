"""Exceptions raised by the world simulator."""

from __future__ import annotations

from ..errors import FileProblem, ProjectError


class WorldError(ProjectError, ValueError):
    """Bad input to a world API call (unknown names, NaN positions, ...); nothing was changed."""


class WorldFileError(FileProblem, WorldError):
    """A world file could not be read; names the file and the JSON path of the problem."""

    @property
    def message(self) -> str:
        """The problem (without the file and the place)."""
        return self.problem
