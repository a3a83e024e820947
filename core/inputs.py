"""DataSource values fed to a headless run: ``--set NAME=VALUE`` and ``--set-file FILE``.

Addresses are ``NAME`` (a DataSource of the root's tables) or ``SPACE/NAME`` (of node space
SPACE, a uid or unique name, which owns its DataSources); see
:func:`core.nodenet.monitors.datasource_address`. A file holds one row of values per step:
a row is written before its step, a missing value keeps the DataSource as it is, and after
the last row every DataSource keeps its last value (DataSources persist until overwritten).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from core.console import CliError
from core.nodenet import Nodenet, NodenetError
from core.nodenet.monitors import datasource_address
from core.validation import DocumentError, read_json

STEP = "step"  # the optional column/key that numbers a row's step (the trace's numbering)


@dataclass
class Schedule:
    """DataSource values to write before given steps: ``{step: {node space: {name: value}}}``.

    ``step`` counts like the trace's ``step`` column: the value of ``net.step_count`` after the
    step that reads the values.
    """

    rows: dict[int, dict[str, dict[str, float]]] = field(default_factory=dict)
    addresses: list[tuple[str, str, str]] = field(default_factory=list)  # (text, space, name)
    origin: str = "--set"  # where the values came from, for messages

    def apply(self, net: Nodenet) -> None:
        """Write the values of the step about to run (``net.step_count + 1``), if any."""
        for ns, values in self.rows.get(net.step_count + 1, {}).items():
            net.set_datasources(values, ns)

    @property
    def last_step(self) -> int | None:
        return max(self.rows) if self.rows else None


def _number(text: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise CliError(f"{where}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise CliError(f"{where}: {text!r} is not a finite number")
    return v


def _address(net: Nodenet, text: str, where: str) -> tuple[str, str]:
    try:
        return datasource_address(net, text)
    except NodenetError as exc:
        raise CliError(f"{where}: {exc}") from None


def parse_assignments(net: Nodenet, texts: Iterable[str]) -> Schedule:
    """``--set NAME=VALUE`` options (the last of several for one DataSource wins) as values
    for the next step."""
    out = Schedule()
    values: dict[str, dict[str, float]] = {}
    for text in texts:
        where = f"--set {text!r}"
        name, sep, value = text.rpartition("=")
        if not sep or not name:
            raise CliError(f"{where}: expected NAME=VALUE or SPACE/NAME=VALUE")
        ns, ds = _address(net, name.strip(), where)
        values.setdefault(ns, {})[ds] = _number(value.strip(), where)
        out.addresses.append((name.strip(), ns, ds))
    if values:
        out.rows[net.step_count + 1] = values
    return out


def read_schedule(net: Nodenet, path: str | Path) -> Schedule:
    """A ``--set-file``: CSV (a header of addresses, one row per step) or JSONL (one object of
    address: value per line). An optional ``step`` column/key gives a row's step; without it
    a row is for the step after the previous row's (the first: the next step of ``net``).
    Empty cells and JSON nulls leave a DataSource unchanged. The whole file is checked first.
    """
    p = Path(path)
    where = f"--set-file {p}"
    if p.suffix not in (".csv", ".jsonl"):
        raise CliError(f"{where}: expected a .csv or .jsonl file")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise CliError(f"{where}: cannot read file ({reason})") from None
    rows = _csv_rows(text, where) if p.suffix == ".csv" else _jsonl_rows(text, where)
    out = Schedule(origin=f"{where}:")
    resolved: dict[str, tuple[str, str]] = {}
    step = net.step_count
    for line, given, values in rows:
        if given is None:
            given = step + 1
        elif given <= step:
            raise CliError(
                f"{where}: line {line}: step {given} must be after {step} (steps increase; "
                "they count like the trace's, from the net's current step)"
            )
        step = given
        row: dict[str, dict[str, float]] = {}
        for text_addr, v in values.items():
            if text_addr not in resolved:
                resolved[text_addr] = _address(
                    net, text_addr, f"{where}: line {line}: {text_addr!r}"
                )
                out.addresses.append((text_addr, *resolved[text_addr]))
            ns, ds = resolved[text_addr]
            row.setdefault(ns, {})[ds] = v
        out.rows[step] = row
    return out


Row = tuple[int, int | None, dict[str, float]]  # (line, step or None, {address: value})


def _step_value(v: Any, where: str) -> int:
    if isinstance(v, bool) or not (
        isinstance(v, int) or (isinstance(v, str) and v.strip().isdigit())
    ):
        raise CliError(f"{where}: step {v!r} is not a whole number >= 1")
    n = int(v)
    if n < 1:
        raise CliError(f"{where}: step {v!r} is not a whole number >= 1")
    return n


def _csv_rows(text: str, where: str) -> list[Row]:
    # Only \n and \r\n end a row (csv's own rule; str.splitlines would also split at U+2028).
    reader = csv.reader(io.StringIO(text, newline=""))
    header: list[str] | None = None
    rows: list[Row] = []
    try:
        for cells in reader:
            header = _csv_row(cells, reader.line_num, header, rows, where)
    except csv.Error as exc:  # a field over csv's size limit, a NUL byte, a stray quote
        raise CliError(f"{where}: line {reader.line_num}: not valid CSV ({exc})") from None
    if header is None:
        raise CliError(f"{where}: the file is empty")
    return rows


def _csv_row(
    cells: list[str], line: int, header: list[str] | None, rows: list[Row], where: str
) -> list[str] | None:
    """Read one CSV row (the header first); returns the header."""
    if not cells:
        return header  # a blank line
    if header is None:
        header = [c.strip() for c in cells]
        names = [h for h in header if h != STEP]
        if not names or any(not h for h in header):
            raise CliError(f"{where}: line {line}: the header needs DataSource names, none empty")
        dup = sorted({h for h in header if header.count(h) > 1})
        if dup:
            raise CliError(f"{where}: line {line}: repeated columns {dup}")
        return header
    if len(cells) != len(header):
        raise CliError(f"{where}: line {line}: {len(cells)} cells, the header has {len(header)}")
    step: int | None = None
    values: dict[str, float] = {}
    for name, cell in zip(header, cells, strict=True):
        cell = cell.strip()
        if not cell:
            continue
        if name == STEP:
            step = _step_value(cell, f"{where}: line {line}")
        else:
            values[name] = _number(cell, f"{where}: line {line}, column {name!r}")
    rows.append((line, step, values))
    return header


def _jsonl_rows(text: str, where: str) -> list[Row]:
    rows: list[Row] = []
    for line, raw in enumerate(text.split("\n"), start=1):  # JSON Lines: only \n ends a line
        if not raw.strip():
            continue
        try:
            obj = read_json(raw)
        except DocumentError as exc:
            raise CliError(f"{where}: line {line}: {exc.problem}") from None
        if not isinstance(obj, dict):
            raise CliError(f"{where}: line {line}: expected an object of DataSource: value")
        step: int | None = None
        values: dict[str, float] = {}
        for key, v in obj.items():
            if key == STEP:
                step = _step_value(v, f"{where}: line {line}")
            elif v is None:
                continue
            elif isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise CliError(f"{where}: line {line}: {key!r}: {v!r} is not a finite number")
            else:
                values[key] = float(v)
        rows.append((line, step, values))
    return rows


def unread(net: Nodenet, schedules: Iterable[Schedule]) -> list[str]:
    """A warning for each address that no sensor (nor actuator feedback) of its node space's
    tables reads: probably a typo or the wrong node space. The values are written anyway (a
    native module or a monitor may read them)."""
    owner: dict[str, str] = {}
    for ns in net.nodespaces():
        o = ns
        while not net.nodespace_owns_io(o):
            o = net.nodespace(o).parent or net.root
        owner[ns] = o
    read: set[tuple[str, str]] = set()
    for uid in net.nodes():
        info = net.node(uid)
        name = info.params.get("datasource") or info.params.get("datatarget")
        if name:
            read.add((owner[info.nodespace], name))
    warnings: list[str] = []
    seen: set[str] = set()
    for schedule in schedules:
        for text, ns, ds in schedule.addresses:
            if (ns, ds) in read or text in seen:
                continue
            seen.add(text)
            elsewhere = sorted(
                ds if o == net.root else f"{net.nodespace(o).name}/{ds}"
                for o, name in read
                if name == ds and o != ns
            )
            hint = f"; sensors read {', '.join(map(repr, elsewhere))}" if elsewhere else ""
            where = "root" if ns == net.root else repr(net.nodespace(ns).name)
            warnings.append(
                f"{schedule.origin} {text!r}: no sensor of node space {where} reads DataSource "
                f"{ds!r}{hint} (the value is written anyway)"
            )
    return warnings


__all__ = ["Schedule", "parse_assignments", "read_schedule", "unread"]
