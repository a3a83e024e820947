"""The editor's file requests: new, open, save, save as (nets in the nets folder)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from core.nodenet.persist import save_net

from .forms import FileNameForm, FormError, validate
from .session import Session, open_session

if TYPE_CHECKING:
    from .controller import ClientState, Controller


class Files:
    """Requests that replace the net or write it to a file."""

    def __init__(self, controller: Controller) -> None:
        self.c = controller

    def new(self, cs: ClientState | None) -> None:
        c = self.c
        net = c.make_net()
        if c.setup_net is not None:
            c.setup_net(net)
        c.replace_session(Session(net))

    def open(self, cs: ClientState | None, name: str) -> None:
        """Open ``name``.json from the nets folder; every browser frames the new net."""
        c = self.c
        fname = validate(FileNameForm, name=name).name + ".json"
        path = c.nets_dir / fname
        if not path.is_file():
            raise FormError(f"no net file {fname} in {c.nets_dir}")
        session = open_session(path, c.setup_net)
        c.replace_session(session)
        if session.laid_out:  # the file's nodes had no positions, or overlapped
            where = ", ".join(c.net.nodespace(u).name or u for u in session.laid_out)
            c.notify_all(cs, "Laid out", f"{fname}: {where} (saved only when you save)")

    def _save(self, path: Path) -> str:
        c = self.c
        with c.runner.lock:  # a consistent net while it may be running
            models = [*c.runner.monitors.models(), *c.kept_monitors]
            save_net(c.net, path, models, include_state=True)  # a reopened net continues
            c.saved_revision = c.runner.history.revision
        c.session.path = Path(path)
        return str(path)

    def save(self, cs: ClientState | None) -> str:
        if self.c.session.path is None:
            raise FormError("this net has no file yet: use Save as")
        return self._save(self.c.session.path)

    def save_as(self, cs: ClientState | None, name: str) -> str:
        fname = validate(FileNameForm, name=name).name + ".json"
        self.c.nets_dir.mkdir(parents=True, exist_ok=True)
        return self._save(self.c.nets_dir / fname)
