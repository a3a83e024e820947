"""The browser world view and world editor: a viser panel over core.world (issue 9)."""

from .panel import WorldViewPanel, attach, default_session

__all__ = ["WorldViewPanel", "attach", "default_session"]
