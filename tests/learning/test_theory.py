"""Parser tests: the promoter theory, syntax variants and errors with line and column."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from core.learning.data import promoter_theory_text
from core.learning.theory import Clause, Literal, Theory, TheoryError, parse_theory


def test_promoter_theory_parses() -> None:
    theory = parse_theory(promoter_theory_text())
    assert len(theory.clauses) == 14
    assert theory.heads == ["promoter", "contact", "minus_35", "minus_10", "conformation"]
    assert theory.outputs == ["promoter"]
    assert [len(theory.rules_for(h)) for h in theory.heads] == [1, 1, 4, 4, 4]
    assert len(theory.rules_for("conformation")[0].body) == 17
    first = theory.rules_for("minus_35")[0].body[0]
    assert (first.atom, first.attribute, first.negated) == ("p-37=c", "p-37", False)
    assert all("=" in a for a in theory.inputs)
    assert len(theory.inputs) == 52  # distinct attribute tests in the 12 leaf rules
    assert theory.head_order() == ["minus_35", "minus_10", "contact", "conformation", "promoter"]


def test_negation_forms_comments_and_layout() -> None:
    text = "% a comment\n# another\na :- b,   # trailing\n   not c, \\+ d, not(e).\nf.\n"
    theory = parse_theory(text)
    a = theory.clauses[0]
    assert [(lit.atom, lit.negated) for lit in a.body] == [
        ("b", False),
        ("c", True),
        ("d", True),
        ("e", True),
    ]
    assert (a.line, a.column) == (3, 1)
    assert (a.body[1].line, a.body[1].column) == (4, 4)
    assert theory.clauses[1] == Clause(head="f", body=(), line=5, column=1)
    assert theory.inputs == ["b", "c", "d", "e"]
    assert str(a) == "a :- b, not c, not d, not e."


@pytest.mark.parametrize(
    ("text", "line", "column", "fragment"),
    [
        ("a :- b c.", 1, 8, "expected ',' or '.', found 'c'"),
        ("a :- .", 1, 6, "expected a proposition name, found '.'"),
        ("a :- b,\n  $.", 2, 3, "unexpected character '$'"),
        ("a :- b", 1, 7, "found end of input"),
        ("a :- b.\nb :- a.", 2, 6, "recursive definition of 'a'"),
        ("p-1=a :- b.", 1, 1, "a head cannot be an attribute test"),
        ("a :- p=.", 1, 8, "expected an attribute value"),
        ("a :- b, b.", 1, 9, "duplicate antecedent 'b'"),
        ("a :- not.", 1, 9, "expected a proposition name"),
        ("a :- not(b.", 1, 11, "expected ')'"),
        ("a :- x=1.\nx :- c.", 1, 6, "attribute 'x' is also a derived proposition"),
        ("a b.", 1, 3, "expected ':-' or '.'"),
    ],
)
def test_errors_name_line_and_column(text: str, line: int, column: int, fragment: str) -> None:
    with pytest.raises(TheoryError) as err:
        parse_theory(text)
    assert (err.value.line, err.value.column) == (line, column)
    assert str(err.value).startswith(f"line {line}, column {column}: ")
    assert fragment in str(err.value)


def test_evaluate_is_the_exact_semantics() -> None:
    theory = parse_theory("a :- b, not c.\nd :- a.\nd :- not b.")
    assert theory.evaluate({"b": True, "c": False}) == {"a": True, "d": True}
    assert theory.evaluate({"b": True, "c": True}) == {"a": False, "d": False}
    assert theory.evaluate({"b": False, "c": True}) == {"a": False, "d": True}


_names = st.sampled_from(["a", "b", "c", "x_1", "p-3=g", "q-10=t", "n2"])


@st.composite
def _theories(draw: st.DrawFn) -> Theory:
    heads = draw(st.lists(st.sampled_from(["h1", "h2", "h3"]), min_size=1, max_size=5))
    clauses = []
    for k, head in enumerate(heads):
        body_atoms = draw(st.lists(_names, max_size=4, unique=True))
        # Only earlier heads may be used, so the theory is never recursive.
        earlier = sorted({h for h in heads[:k] if h != head} - {head})
        if earlier and draw(st.booleans()):
            body_atoms.append(draw(st.sampled_from(earlier)))
        if any(h in body_atoms for h in heads[k:]) and head in body_atoms:
            body_atoms.remove(head)
        body = tuple(Literal(atom=a, negated=draw(st.booleans())) for a in body_atoms)
        clauses.append(Clause(head=head, body=body))
    return Theory(clauses=tuple(clauses))


@given(_theories())
def test_printing_and_reparsing_round_trips(theory: Theory) -> None:
    try:
        theory.head_order()
    except TheoryError:
        return  # generated a cycle through heads defined twice; not a valid theory
    text = "\n".join(str(c) for c in theory.clauses)
    reparsed = parse_theory(text)
    strip = [(c.head, [(lit.atom, lit.negated) for lit in c.body]) for c in reparsed.clauses]
    assert strip == [(c.head, [(lit.atom, lit.negated) for lit in c.body]) for c in theory.clauses]
