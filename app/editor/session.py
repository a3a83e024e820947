"""The document the editor shows: a net, its file, monitor definitions and an environment.

Stepping, monitors, step-back and undo/redo are core's (``core.nodenet.runtime.Runner`` and
``core.nodenet.commands.History``, owned by the controller); this module only holds what a
file open produces and the reads the view needs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.nodenet import Nodenet
from core.nodenet.layout import lay_out_overlapping
from core.nodenet.persist import MonitorModel, load_net_file
from core.nodenet.scripts import script_state as core_script_state
from core.nodenet.scripts import script_states as core_script_states

Driver = Callable[[Nodenet], None]


@dataclass
class Session:
    """A net being edited and where it came from.

    ``monitors`` are the definitions read from the file (the controller installs them in
    its runner); ``before_step`` is an environment that writes DataSources before each step;
    ``driver`` names who steps the net when the editor does not (the world, for an agent's
    live net), so the panel does not call a net the world is running "paused".
    """

    net: Nodenet
    path: Path | None = None
    monitors: list[MonitorModel] = field(default_factory=list)
    before_step: Driver | None = None
    laid_out: list[str] = field(default_factory=list)  # node spaces laid out on opening
    driver: str = ""


def open_session(path: Path, prepare: Driver | None = None) -> Session:
    """Load a net file with its monitor definitions (``prepare`` registers native types).

    Node spaces whose nodes have no positions or overlap (``layout.overlapping``) are laid
    out (``layout.lay_out_overlapping``) as the net is opened: the file is not changed
    until the user saves, and the layout is part of the opened net, not an undo step.
    ``laid_out`` names those node spaces."""
    net, monitors = load_net_file(path, prepare)
    session = Session(net, Path(path), monitors)
    session.laid_out = lay_out_overlapping(net)
    return session


def script_states(net: Nodenet) -> dict[str, str]:
    """The script state of each script node: recon nodes' request/confirm states and the
    option states of script-execution modules (empty without script nodes)."""
    try:
        return dict(core_script_states(net))
    except Exception:  # a half-built net must not break drawing
        return {}


def script_state_of(net: Nodenet, uid: str) -> str:
    """One node's script state ("" if it is not a script node); for NodeInState conditions."""
    try:
        return core_script_state(net, uid)
    except Exception:  # not a script node (or no script type): never in a script state
        return ""


def activations(net: Nodenet, uids: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Node activations, gate outputs and slot inputs for ``uids`` (in type gate/slot order),
    read as arrays (``Nodenet.read_values``); a layout keeps the rows and reads them itself."""
    return net.read_values(net.value_rows(uids))
