"""Parser for propositional Horn-clause domain theories.

Grammar (Prolog-like)::

    theory  := clause*
    clause  := NAME [":-" literal ("," literal)*] "."
    literal := ["not" | "\\+"] atom | "not" "(" atom ")"
    atom    := NAME ["=" VALUE]          # e.g. minus_35, p-12=t

``%`` and ``#`` start comments that run to the end of the line; only ``\n`` and ``\r\n``
end a line (a vertical tab, form feed or U+2028 is white space, as in Prolog's layout).
Several clauses with the same head are a disjunction. Heads may not be attribute tests and may
not depend on themselves. Errors carry the 1-based line and column of the offending token.
"""

from __future__ import annotations

import re
from collections.abc import Iterator

from pydantic import BaseModel, ConfigDict

from core.errors import ProjectError

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*")
_VALUE = re.compile(r"[A-Za-z0-9_\-+]+")


_LINE_BREAK = re.compile(r"\r?\n")


class TheoryError(ProjectError, ValueError):
    """Malformed or inconsistent theory; names the file (``source``, when known), the line and
    the column (when the problem has a place)."""

    def __init__(
        self,
        message: str,
        line: int | None = None,
        column: int | None = None,
        source: str | None = None,
    ) -> None:
        super().__init__(message, line, column, source)
        self.message = message
        self.line = line
        self.column = column
        self.source = source

    def _message(self) -> str:
        where = f"{self.source}: " if self.source else ""
        if self.line is not None:
            where += f"line {self.line}, column {self.column}: "
        return where + self.message


def theory_lines(text: str) -> list[str]:
    r"""The lines of a theory: only ``\n`` and ``\r\n`` end one (str.splitlines would also
    split at vertical tabs, form feeds and U+2028, shifting line numbers and ending comments)."""
    lines = _LINE_BREAK.split(text)
    return lines[:-1] if len(lines) > 1 and lines[-1] == "" else lines


class Literal(BaseModel):
    """One antecedent: an atom, possibly negated. ``atom`` is the full text (``p-12=t``)."""

    model_config = ConfigDict(frozen=True)

    atom: str
    negated: bool = False
    line: int = 0
    column: int = 0

    @property
    def attribute(self) -> str | None:
        """The attribute of a test ``attr=value``, else None."""
        return self.atom.split("=", 1)[0] if "=" in self.atom else None


class Clause(BaseModel):
    """``head :- body.``; an empty body is a fact (always true)."""

    model_config = ConfigDict(frozen=True)

    head: str
    body: tuple[Literal, ...]
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        lits = ", ".join(("not " if lit.negated else "") + lit.atom for lit in self.body)
        return f"{self.head} :- {lits}." if lits else f"{self.head}."


class Theory(BaseModel):
    """A parsed domain theory."""

    model_config = ConfigDict(frozen=True)

    clauses: tuple[Clause, ...]

    @property
    def heads(self) -> list[str]:
        """Derived propositions in order of first definition."""
        return list(dict.fromkeys(c.head for c in self.clauses))

    @property
    def inputs(self) -> list[str]:
        """Atoms that are never heads (the precedents), in order of first use."""
        heads = set(self.heads)
        atoms = (lit.atom for c in self.clauses for lit in c.body)
        return [a for a in dict.fromkeys(atoms) if a not in heads]

    @property
    def outputs(self) -> list[str]:
        """Heads that no clause uses as an antecedent (the top of the hierarchy)."""
        used = {lit.atom for c in self.clauses for lit in c.body}
        return [h for h in self.heads if h not in used]

    def rules_for(self, head: str) -> list[Clause]:
        """All clauses with this head."""
        return [c for c in self.clauses if c.head == head]

    def evaluate(self, assignment: dict[str, bool]) -> dict[str, bool]:
        """Truth value of every head under an assignment of the inputs (the exact semantics)."""
        values = dict(assignment)
        rules: dict[str, list[Clause]] = {}
        for c in self.clauses:  # once, not per head: a theory of thousands of clauses
            rules.setdefault(c.head, []).append(c)
        for head in self.head_order():
            values[head] = any(
                all(values[lit.atom] != lit.negated for lit in c.body) for c in rules[head]
            )
        return {h: values[h] for h in self.heads}

    def head_order(self) -> list[str]:
        """Heads in dependency order (antecedents first); depth-first with an explicit stack,
        so a chain of thousands of clauses needs no deep recursion."""
        heads = set(self.heads)
        rules: dict[str, list[Clause]] = {}
        for c in self.clauses:
            rules.setdefault(c.head, []).append(c)
        order: list[str] = []
        state: dict[str, int] = {}  # 1 = on the stack, 2 = done
        for clause in self.clauses:
            if state.get(clause.head) == 2:
                continue
            state[clause.head] = 1
            # each frame: a head and the iterator over the derived antecedents still to visit
            stack = [(clause.head, iter(self._derived(rules, clause.head, heads)))]
            while stack:
                head, todo = stack[-1]
                lit = next(todo, None)
                if lit is None:
                    stack.pop()
                    state[head] = 2
                    order.append(head)
                elif state.get(lit.atom) == 1:
                    raise TheoryError(f"recursive definition of {lit.atom!r}", lit.line, lit.column)
                elif state.get(lit.atom) != 2:
                    state[lit.atom] = 1
                    stack.append((lit.atom, iter(self._derived(rules, lit.atom, heads))))
        return order

    @staticmethod
    def _derived(rules: dict[str, list[Clause]], head: str, heads: set[str]) -> list[Literal]:
        return [lit for c in rules[head] for lit in c.body if lit.atom in heads]


def _tokens(text: str) -> Iterator[tuple[str, str, int, int]]:
    """Yield (kind, text, line, column); kinds: name, value, punct."""
    for lineno, raw in enumerate(theory_lines(text), start=1):
        line = re.split(r"[%#]", raw, maxsplit=1)[0]
        col = 0
        after_eq = False
        while col < len(line):
            ch = line[col]
            if ch.isspace():
                col += 1
                continue
            if line.startswith(":-", col) or line.startswith("\\+", col):
                yield "punct", line[col : col + 2], lineno, col + 1
                col += 2
                continue
            if ch in ".,=()":
                yield "punct", ch, lineno, col + 1
                after_eq = ch == "="
                col += 1
                continue
            match = (_VALUE if after_eq else _NAME).match(line, col)
            if not match:
                raise TheoryError(f"unexpected character {ch!r}", lineno, col + 1)
            yield ("value" if after_eq else "name"), match.group(), lineno, col + 1
            after_eq = False
            col = match.end()


class _Parser:
    def __init__(self, text: str) -> None:
        self.toks = list(_tokens(text))
        self.pos = 0
        lines = theory_lines(text) or [""]
        self.end = ("eof", "", len(lines), len(lines[-1]) + 1)

    def peek(self) -> tuple[str, str, int, int]:
        return self.toks[self.pos] if self.pos < len(self.toks) else self.end

    def take(self, kind: str, text: str | None = None, what: str | None = None):
        tok = self.peek()
        if tok[0] != kind or (text is not None and tok[1] != text):
            found = "end of input" if tok[0] == "eof" else repr(tok[1])
            raise TheoryError(f"expected {what or repr(text)}, found {found}", tok[2], tok[3])
        self.pos += 1
        return tok

    def atom(self) -> tuple[str, int, int]:
        _, name, line, col = self.take("name", what="a proposition name")
        if self.peek()[:2] == ("punct", "="):
            self.pos += 1
            value = self.take("value", what="an attribute value")[1]
            return f"{name}={value}", line, col
        return name, line, col

    def literal(self) -> Literal:
        tok = self.peek()
        negated = tok[:2] in (("name", "not"), ("punct", "\\+"))
        if negated:
            self.pos += 1
            if self.peek()[:2] == ("punct", "("):
                self.pos += 1
                atom, _, _ = self.atom()
                self.take("punct", ")")
                return Literal(atom=atom, negated=True, line=tok[2], column=tok[3])
        atom, line, col = self.atom()
        if atom == "not":
            raise TheoryError("'not' must be followed by a proposition", line, col)
        return Literal(atom=atom, negated=negated, line=tok[2], column=tok[3])

    def clause(self) -> Clause:
        head, line, col = self.atom()
        if "=" in head:
            raise TheoryError(f"a head cannot be an attribute test: {head!r}", line, col)
        body: list[Literal] = []
        if self.peek()[:2] == ("punct", ":-"):
            self.pos += 1
            body.append(self.literal())
            while self.peek()[:2] == ("punct", ","):
                self.pos += 1
                body.append(self.literal())
        self.take("punct", ".", what="',' or '.'" if body else "':-' or '.'")
        seen: set[str] = set()
        for lit in body:
            if lit.atom in seen:
                raise TheoryError(f"duplicate antecedent {lit.atom!r}", lit.line, lit.column)
            seen.add(lit.atom)
        return Clause(head=head, body=tuple(body), line=line, column=col)

    def theory(self) -> Theory:
        clauses: list[Clause] = []
        while self.peek()[0] != "eof":
            clauses.append(self.clause())
        theory = Theory(clauses=tuple(clauses))
        heads = set(theory.heads)
        for clause in clauses:
            for lit in clause.body:
                if lit.attribute in heads:
                    raise TheoryError(
                        f"attribute {lit.attribute!r} is also a derived proposition",
                        lit.line,
                        lit.column,
                    )
        theory.head_order()  # raises on recursion
        return theory


def parse_theory(text: str, source: str | None = None) -> Theory:
    """Parse a domain theory; raises :class:`TheoryError` with line and column (and
    ``source``, the file's name, when given)."""
    try:
        return _Parser(text).theory()
    except TheoryError as exc:
        if source is None:
            raise
        raise TheoryError(exc.message, exc.line, exc.column, source) from None
