"""The browser node-net editor: a thin viser front end over core.nodenet."""

from .panel import EditorPanel

__all__ = ["EditorPanel"]
