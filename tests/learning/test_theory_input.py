"""Theory files as input (issue 16): line breaks, long chains, the bench's one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from core.learning.data import promoter_theory_text
from core.learning.kbann import sufficient_omega, translate
from core.learning.theory import TheoryError, parse_theory, theory_lines
from tests.waiting import limit

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("sep", ["\x0b", "\x0c", "\u2028", "\u2029", "\x1c", "\x85", "\r"])
def test_only_newlines_end_a_line(sep: str) -> None:
    # a comment runs to the end of the line: the clause after the odd character is comment too
    theory = parse_theory(f"a :- b. % note{sep}c :- d.\ne :- f.\n")
    assert [c.head for c in theory.clauses] == ["a", "e"]
    assert theory.clauses[1].line == 2  # line numbers do not shift
    # outside a comment the character is white space and the columns count it
    with pytest.raises(TheoryError) as info:
        parse_theory(f"a :-{sep}b.\nc :- $.")
    assert (info.value.line, info.value.column) == (2, 6)


def test_crlf_ends_a_line_like_lf() -> None:
    lf = parse_theory("a :- b.\nc :- d.\n")
    crlf = parse_theory("a :- b.\r\nc :- d.\r\n")
    assert lf == crlf
    assert theory_lines("a\r\nb\nc") == ["a", "b", "c"] and theory_lines("a\n") == ["a"]


def test_a_chain_of_thousands_of_clauses_parses_and_orders() -> None:
    n = 5000
    text = "".join(f"h{i} :- h{i + 1}.\n" for i in range(n)) + f"h{n} :- x.\n"
    theory = parse_theory(text)
    assert theory.head_order() == [f"h{i}" for i in range(n, -1, -1)]
    assert theory.evaluate({"x": True})["h0"] is True
    cycle = text + f"h{n} :- h0.\n"
    with pytest.raises(TheoryError, match="recursive definition of 'h0'") as info:
        parse_theory(cycle)
    assert info.value.line == n + 2


def test_a_theory_no_omega_makes_exact_is_a_theory_error() -> None:
    from .test_kbann import DEEP_THEORY

    theory = parse_theory(DEEP_THEORY)  # needs omega 8: two disjunctive levels lose margin
    with pytest.raises(TheoryError, match="no omega up to 4 makes") as info:
        sufficient_omega(theory, limit=4)
    assert info.value.line is None and "line" not in str(info.value)
    assert sufficient_omega(theory) == 8.0 and translate(theory).units[-1] == "top"


def test_errors_name_the_file_when_given() -> None:
    with pytest.raises(TheoryError) as info:
        parse_theory("a :- b c.", source="mine.theory")
    assert str(info.value) == "mine.theory: line 1, column 8: expected ',' or '.', found 'c'"


def bench(tmp_path: Path, theory: bytes | str) -> subprocess.CompletedProcess[str]:
    data = tmp_path / "data"
    data.mkdir(exist_ok=True)
    (data / "promoters.csv").write_bytes(
        (ROOT / "core/learning/datasets/promoters.csv").read_bytes()
    )
    path = data / "promoters.theory"
    path.write_bytes(theory if isinstance(theory, bytes) else theory.encode())
    return subprocess.run(
        [sys.executable, "-m", "bench.kbann_bench"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={"MICROPSI_DATA_DIR": str(data), "PATH": "/usr/bin:/bin"},
        timeout=limit(300),
    )


@pytest.mark.parametrize(
    ("theory", "message"),
    [
        ("promoter :- contact conformation.\n", "line 1, column 21: expected ',' or '.'"),
        (b"\xff\xfe promoter.", "not UTF-8 text"),
        (promoter_theory_text().replace("p-37=c", "p-37=x", 1), "unknown attribute test 'p-37=x'"),
        ("a :- b.\nb :- a.\n", "recursive definition"),
    ],
)
def test_the_kbann_bench_reports_a_bad_theory_in_one_line(
    tmp_path: Path, theory: bytes | str, message: str
) -> None:
    done = bench(tmp_path, theory)
    assert done.returncode == 2, done.stderr[-2000:]
    assert done.stdout == "" and "Traceback" not in done.stderr
    assert done.stderr.startswith(f"error: {tmp_path / 'data' / 'promoters.theory'}: ")
    assert message in done.stderr and done.stderr.count("\n") == 1
