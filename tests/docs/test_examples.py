"""Every code example in README.md and docs/ runs (tests/docs/blocks.py says how blocks are
labelled), and the runner itself catches a broken example, a wrong output and a bad label."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.docs.blocks import ROOT, ExampleError, matches, parse, problems, run_document

DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])


@pytest.mark.timeout(600)
@pytest.mark.parametrize("path", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_the_documents_examples_run(path: Path, tmp_path: Path) -> None:
    run_document(path, tmp_path)


def test_the_docs_have_examples_that_run() -> None:
    runnable = [b for p in DOCS for b in parse(p) if b.lang in ("python", "sh") and not b.directive]
    skipped = [b for p in DOCS for b in parse(p) if b.directive == "skip"]
    assert len(runnable) >= 14
    assert len(skipped) <= 8, [b.where for b in skipped]  # few, each with its reason


def test_every_picture_a_document_shows_exists() -> None:
    missing = []
    for path in DOCS:
        for target in re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", path.read_text(encoding="utf-8")):
            if not (path.parent / target).is_file():
                missing.append(f"{path.relative_to(ROOT)}: {target}")
    assert missing == []
    assert (ROOT / "docs" / "tutorial" / "editor-recognised.png").is_file()


def _doc(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "example.md"
    path.write_text(text)
    return path


def test_a_broken_example_fails_with_its_line(tmp_path: Path) -> None:
    doc = _doc(tmp_path, "text\n\n```python\nx = 1\n```\n\n```python\nisland(3)[0] ...\n```\n")
    with pytest.raises(ExampleError, match=r"example\.md:7: SyntaxError"):
        run_document(doc, tmp_path / "w")


def test_printed_output_and_written_files_are_checked(tmp_path: Path) -> None:
    good = (
        "<!-- example: file in.txt -->\n```text\nhello\n```\n"
        "```python\nprint(open('in.txt').read().upper(), end='')\n```\n"
        "<!-- example: output -->\n```text\nHELLO\n```\n"
        "```sh\necho a,b > out.csv && echo 1,2 >> out.csv && echo done\n```\n"
        "<!-- example: output -->\n```text\ndone\n```\n"
        "<!-- example: contents out.csv -->\n```csv\na,b\n...\n```\n"
        "<!-- example: skip starts a server -->\n```sh\nexit 1\n```\n"
    )
    doc = _doc(tmp_path, good)
    assert run_document(doc, tmp_path / "a") == 6
    doc.write_text(good.replace("HELLO", "HALLO"))
    with pytest.raises(ExampleError, match=r":9: the block before printed"):
        run_document(doc, tmp_path / "b")
    doc.write_text(good.replace("echo done", "false"))
    with pytest.raises(ExampleError, match=r":12: exit status 1"):
        run_document(doc, tmp_path / "c")
        doc.write_text(good.replace("a,b\n...", "a,c\n..."))
        with pytest.raises(ExampleError, match=r"out.csv holds"):
            run_document(doc, tmp_path / "d")


def test_labels_are_checked_before_anything_runs(tmp_path: Path) -> None:
    doc = _doc(
        tmp_path,
        "```\nno language\n```\n<!-- example: skip -->\n```sh\nls\n```\n"
        "<!-- example: output -->\n```text\nx\n```\n",
    )
    assert problems(parse(doc)) == [
        f"{doc}:1: language '' is not one of ['csv', 'json', 'python', 'sh', 'text', 'toml']",
        f"{doc}:5: 'example: skip' needs a reason",
        f"{doc}:9: 'example: output' follows no block that runs",
    ]


def test_the_wildcard_matches_within_a_line_and_across_lines() -> None:
    assert matches("a ... c\n", "a bbb c\n")
    assert matches("head\n...\ntail\n", "head\n1\n2\ntail\n")
    assert matches("head\n...\ntail\n", "head\ntail\n")
    assert not matches("head\n...\ntail\n", "head\n1\ntail\nmore\n")
    assert not matches("a ... c\n", "a b d\n")
    assert matches("x  \n", "x\n\n")  # trailing blanks and blank last lines do not count
