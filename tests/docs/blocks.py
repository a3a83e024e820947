"""Run the fenced code blocks of a markdown document, in order, as a reader would.

Every fenced block names its language, and the language says what the block is:

* ``python``: run (all of a document's Python blocks share one namespace, like one session);
* ``sh``: run with bash, a line at a time (``\\`` continues a line), with the virtual
  environment's ``python`` and ``micropsi`` first on ``PATH``;
* ``json`` / ``toml``: parsed; ``text``: not run (a synopsis, a diagram, formulas, output).

An HTML comment on the line before a block (invisible on the rendered page) changes that:

* ``<!-- example: skip REASON -->``: the block is not run; the reason is required;
* ``<!-- example: file NAME -->``: the block's text is written to NAME before what follows;
* ``<!-- example: output -->``: the block is what the previous run block printed (stdout);
* ``<!-- example: contents NAME -->``: the block is the text of the file NAME after that.

Expected text matches line by line after trailing blanks are stripped; ``...`` in it stands for
any text within a line, and a line that is only ``...`` for any number of lines.

A document runs in a fresh folder holding copies of ``saved_nets/`` and ``saved_worlds/``, so
the paths the docs use work and nothing is written into the repository.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

from tests.waiting import limit

ROOT = Path(__file__).resolve().parents[2]
RUN = {"python", "sh"}
PARSED = {"json", "toml"}
LANGUAGES = RUN | PARSED | {"text", "csv"}
FENCE = re.compile(r"^(`{3,})(.*)$")
DIRECTIVE = re.compile(r"^<!--\s*example:\s*(skip|file|output|contents)\b\s*(.*?)\s*-->\s*$")
COPIED = ("saved_nets", "saved_worlds")


class ExampleError(AssertionError):
    """A block that failed: the message names the document, the line and what went wrong."""


@dataclass(frozen=True)
class Block:
    """One fenced block: where it starts, its language, its directive and its text."""

    path: Path
    line: int  # the line of the opening fence, counted from 1
    lang: str
    directive: str  # "", "skip", "file", "output" or "contents"
    arg: str  # the reason, or the file name
    text: str

    @property
    def where(self) -> str:
        return f"{_shown(self.path)}:{self.line}"


def _shown(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def parse(path: Path) -> list[Block]:
    """The fenced blocks of ``path`` in order, each with the directive on the line before it."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, info = m.group(1), m.group(2).strip()
        start = i
        body: list[str] = []
        i += 1
        while i < len(lines) and not lines[i].startswith(fence):
            body.append(lines[i])
            i += 1
        if i == len(lines):
            raise ExampleError(f"{_shown(path)}:{start + 1}: the block is never closed")
        i += 1
        d = DIRECTIVE.match(lines[start - 1]) if start > 0 else None
        directive, arg = (d.group(1), d.group(2)) if d else ("", "")
        lang = info.split()[0] if info else ""
        blocks.append(Block(path, start + 1, lang, directive, arg, "\n".join(body) + "\n"))
    return blocks


def problems(blocks: list[Block]) -> list[str]:
    """What is wrong with the blocks' labels, before anything runs (one line each)."""
    out = []
    previous_runs = False
    for b in blocks:
        if b.lang not in LANGUAGES:
            out.append(f"{b.where}: language {b.lang!r} is not one of {sorted(LANGUAGES)}")
        if b.directive == "skip" and not b.arg:
            out.append(f"{b.where}: 'example: skip' needs a reason")
        if b.directive in ("file", "contents") and not b.arg:
            out.append(f"{b.where}: 'example: {b.directive}' needs a file name")
        if b.directive == "output" and not previous_runs:
            out.append(f"{b.where}: 'example: output' follows no block that runs")
        previous_runs = b.lang in RUN and b.directive == ""
    return out


def matches(expected: str, actual: str) -> bool:
    """Whether ``actual`` fits ``expected`` line by line, with ``...`` as the wildcard."""
    pattern = []
    for line in expected.rstrip("\n").splitlines():
        line = line.rstrip()
        if line == "...":
            pattern.append(r"(?:[^\n]*\n)*?")
        else:
            pattern.append(".*?".join(map(re.escape, line.split("..."))) + r"[ \t]*\n")
    text = "".join(ln.rstrip() + "\n" for ln in actual.rstrip("\n").splitlines())
    return re.fullmatch("".join(pattern), text, re.S) is not None


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env["RAY_USAGE_STATS_ENABLED"] = "0"
    return env


def _run_python(block: Block, namespace: dict) -> str:
    out = io.StringIO()
    code = compile("\n" * (block.line) + block.text, str(block.path), "exec")
    with contextlib.redirect_stdout(out):
        exec(code, namespace)
    return out.getvalue()


def _run_sh(block: Block, cwd: Path, timeout: float) -> str:
    try:
        done = subprocess.run(
            ["bash", "-e", "-o", "pipefail", "-c", block.text],
            cwd=cwd,
            env=_env(),
            capture_output=True,
            text=True,
            timeout=limit(timeout),
        )
    except subprocess.TimeoutExpired as e:
        raise ExampleError(f"{block.where}: still running after {limit(timeout):.0f} s") from e
    if done.returncode != 0:
        raise ExampleError(
            f"{block.where}: exit status {done.returncode}\n{done.stdout}{done.stderr}"
        )
    return done.stdout


def run_document(path: Path, workdir: Path, timeout: float = 120.0) -> int:
    """Run every block of ``path`` in ``workdir``; raise ExampleError at the first failure.

    Returns how many blocks ran or were checked (skipped and ``text`` blocks not counted)."""
    blocks = parse(path)
    bad = problems(blocks)
    if bad:
        raise ExampleError("\n".join(bad))
    for name in COPIED:
        shutil.copytree(ROOT / name, workdir / name)
    namespace: dict = {"__name__": "__doc_example__"}
    last_out: str | None = None
    checked = 0
    old = Path.cwd()
    os.chdir(workdir)
    try:
        for b in blocks:
            if b.directive == "skip" or (b.lang == "text" and not b.directive):
                continue
            checked += 1
            if b.directive == "file":
                target = workdir / b.arg
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(b.text, encoding="utf-8")
            elif b.directive == "output":
                if not matches(b.text, last_out or ""):
                    raise ExampleError(
                        f"{b.where}: the block before printed\n{last_out}\nnot\n{b.text}"
                    )
            elif b.directive == "contents":
                target = workdir / b.arg
                got = target.read_text(encoding="utf-8") if target.exists() else "(no file)"
                if not matches(b.text, got):
                    raise ExampleError(f"{b.where}: {b.arg} holds\n{got}\nnot\n{b.text}")
            if b.lang == "json":
                try:
                    json.loads(b.text)
                except json.JSONDecodeError as e:
                    raise ExampleError(f"{b.where}: not JSON: {e}") from e
            elif b.lang == "toml":
                try:
                    tomllib.loads(b.text)
                except tomllib.TOMLDecodeError as e:
                    raise ExampleError(f"{b.where}: not TOML: {e}") from e
            elif b.lang == "python" and not b.directive:
                try:
                    last_out = _run_python(b, namespace)
                except Exception as e:
                    raise ExampleError(f"{b.where}: {type(e).__name__}: {e}") from e
            elif b.lang == "sh" and not b.directive:
                last_out = _run_sh(b, workdir, timeout)
    finally:
        os.chdir(old)
    return checked
