"""Structure-aware mutations of the files the program reads.

A JSON (or TOML) document is parsed, one to three edits are made to its tree -- a value
replaced by one of another type or at a boundary, a key deleted or added, a list item copied
or dropped, a value copied from elsewhere in the same document (so references such as uids
point at other things), nesting made deep -- and it is written back. Some mutants are edited as
text instead (truncated, a span doubled or dropped, a stray character). Theories are mutated
token by token. Everything is driven by one ``random.Random``, so a seed replays a run.
"""

from __future__ import annotations

import json
import math
import random
import re
from typing import Any

# Values that the writer turns into JSON text no json.dumps can write.
INF = "\x00inf\x00"
NAN = "\x00nan\x00"
BIG = "\x00big\x00"
_TEXT_FOR = {INF: "1e999", NAN: "NaN", BIG: "9" * 5000}

NUMBERS: list[Any] = [
    0, 1, -1, 2, 0.5, -0.5, 1.0, 0.0, -0.0, 3.0, 1e-320, 1e-9, 1e6, -1e6, 1e30, 1e308,
    -1e308, 2**31, 2**53 + 1, 2**63, 2**64, -(2**63) - 1, 10**30, True, False, None, "1",
    "1.0", "", INF, NAN, BIG,
]  # fmt: skip
STRINGS: list[Any] = [
    "", " ", "x", "root", "\ud800", "\udfff", "é", "日本", "a\nb", "a/b", ".", "..", "$", "\x00",
    "x" * 300, "x" * 100_000, 0, 1, True, None, [], {},
]  # fmt: skip


def deep(levels: int, kind: str = "list") -> Any:
    """A value nested ``levels`` deep (lists or objects); past 50 levels a marker that the
    writers expand as text (json.dumps and the TOML writer would recurse too deep)."""
    if levels > 50:
        return f"\x00deep:{kind}:{levels}\x00"
    value: Any = 0
    for _ in range(levels):
        value = [value] if kind == "list" else {"a": value}
    return value


def _places(tree: Any) -> list[tuple[Any, Any]]:
    """Every (container, key) of the tree, iteratively (mutants can be deep)."""
    return [p for level in _levels(tree) for p in level]


def _levels(tree: Any) -> list[list[tuple[Any, Any]]]:
    """The (container, key) places of the tree by depth: top-level entries first."""
    levels: list[list[tuple[Any, Any]]] = []
    stack = [(tree, 0)]
    n = 0
    while stack:
        node, depth = stack.pop()
        items = node.items() if isinstance(node, dict) else enumerate(node)
        for k, v in items:
            while len(levels) <= depth:
                levels.append([])
            levels[depth].append((node, k))
            n += 1
            if isinstance(v, dict | list) and n < 200_000:
                stack.append((v, depth + 1))
    return levels


def _pick_place(rng: random.Random, tree: Any) -> tuple[Any, Any]:
    """A place to edit: a depth first, then a place at that depth, so the few top-level
    fields (seed, format_version, name) are edited as often as the many deep ones."""
    levels = _levels(tree)
    return rng.choice(rng.choice(levels))


def _values(tree: Any) -> list[Any]:
    return [c[k] for c, k in _places(tree)]


def _interesting(rng: random.Random, old: Any, tree: Any) -> Any:
    r = rng.random()
    if r < 0.25:  # another value from the same document: a reference to something else
        vals = [v for v in _values(tree) if not isinstance(v, dict | list)]
        if vals:
            return rng.choice(vals)
    if isinstance(old, bool) or isinstance(old, int | float) or old is None:
        if rng.random() < 0.3 and isinstance(old, int | float) and not isinstance(old, bool):
            x = float(old)
            tweak = rng.choice([x + 1, -x, x * 1000, x / 1000, x - 1, math.nextafter(x, math.inf)])
            return int(tweak) if isinstance(old, int) and rng.random() < 0.5 else tweak
        return rng.choice(NUMBERS)
    if isinstance(old, str):
        if rng.random() < 0.3 and old:
            i = rng.randrange(len(old) + 1)
            return old[:i] + rng.choice(["x", "\ud800", "/", " ", "\n", "é", ""]) + old[i:]
        return rng.choice(STRINGS)
    if isinstance(old, list):
        return rng.choice([[], [old], old + old, deep(rng.choice([3, 70, 300]))])
    if isinstance(old, dict):
        return rng.choice([{}, [], None, deep(rng.choice([3, 70, 300]), "dict"), 1])
    return None


def mutate_tree(rng: random.Random, tree: Any) -> Any:
    """One edit of a parsed document, in place where possible; returns the new root."""
    places = _places(tree) if isinstance(tree, dict | list) else []
    if not places or rng.random() < 0.02:
        return rng.choice([[], None, 1, "x", deep(rng.choice([70, 300, 1500])), [tree]])
    container, key = _pick_place(rng, tree) if rng.random() < 0.7 else rng.choice(places)
    op = rng.random()
    if op < 0.55:
        container[key] = _interesting(rng, container[key], tree)
    elif op < 0.67:  # drop the entry
        del container[key]
    elif op < 0.75:  # add an entry
        if isinstance(container, dict):
            container[rng.choice(["extra", "x", "uid", "name", "seed", key])] = _interesting(
                rng, container[key], tree
            )
        else:
            container.insert(rng.randrange(len(container) + 1), container[key])
    elif op < 0.85:  # copy a subtree from elsewhere
        donor, dkey = rng.choice(places)
        container[key] = json.loads(json.dumps(donor[dkey]))
    elif op < 0.92 and isinstance(container, list) and len(container) > 1:
        rng.shuffle(container)
    else:  # nest the value deeper
        container[key] = deep(rng.choice([1, 2, 70, 300]), rng.choice(["list", "dict"]))
        if rng.random() < 0.5:
            inner = container[key]
            while isinstance(inner, list) and inner and isinstance(inner[0], list):
                inner = inner[0]
            if isinstance(inner, list):
                inner[0] = 1
    return tree


def to_json(tree: Any, rng: random.Random) -> str:
    text = json.dumps(tree, indent=rng.choice([None, 1]), ensure_ascii=rng.random() < 0.7)
    for marker, literal in _TEXT_FOR.items():
        text = text.replace(json.dumps(marker), literal)
    return _DEEP.sub(_deep_text, text)


_DEEP_MARK = re.compile("\x00deep:(list|dict):(\\d+)\x00")
_DEEP = re.compile(r'"\\u0000deep:(list|dict):(\d+)\\u0000"')


def _deep_text(m: re.Match[str]) -> str:
    n = int(m.group(2))
    return "[" * n + "0" + "]" * n if m.group(1) == "list" else '{"a": ' * n + "0" + "}" * n


def mutate_text(rng: random.Random, text: str) -> str:
    """A text-level edit: what an editor, a truncated copy or a bad encoding leaves."""
    if not text:
        return rng.choice(["", " ", "{", "\ufeff{}"])
    i = rng.randrange(len(text))
    j = min(len(text), i + rng.randrange(1, 40))
    op = rng.randrange(8)
    if op == 0:
        return text[:i]
    if op == 1:
        return text[:i] + text[j:]
    if op == 2:
        return text[:j] + text[i:]
    if op == 3:
        return (
            text[:i]
            + rng.choice(["\u2028", "\x0b", "\x0c", "\r", "\x00", "'", '"', "\\"])
            + text[i:]
        )
    if op == 4:
        return "\ufeff" + text
    if op == 5:
        return rng.choice(["", "   ", "null", "[]", "{}", "1", '"x"'])
    if op == 6:
        return text.replace("\n", rng.choice(["\r\n", "\r", "\u2028"]))
    return text[:i] + str(rng.choice(NUMBERS[:20])) + text[j:]


def mutate_json(rng: random.Random, text: str) -> str:
    """A structure-aware mutant of a JSON document (sometimes a text-level one)."""
    if rng.random() < 0.12:
        return mutate_text(rng, text)
    tree = json.loads(text)
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        tree = mutate_tree(rng, tree)
    return to_json(tree, rng)


# ------------------------------------------------------------------------------ TOML
def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v == INF:
        return "inf"
    if v == NAN:
        return "nan"
    if v == BIG:
        return "9" * 5000
    if isinstance(v, int | float):
        return repr(v) if not isinstance(v, float) or math.isfinite(v) else str(v)
    if isinstance(v, str):
        m = _DEEP_MARK.fullmatch(v)
        if m:
            n = int(m.group(2))
            return "[" * n + "0" + "]" * n if m.group(1) == "list" else "{a = " * n + "0" + "}" * n
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v if x is not None) + "]"
    if isinstance(v, dict):
        items = [f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items() if x is not None]
        return "{" + ", ".join(items) + "}"
    return '""'


def to_toml(tree: Any) -> str:
    """A document as TOML: one ``"key" = value`` line per entry, inline tables below (nulls,
    which TOML lacks, are left out; a non-table root becomes a stray line)."""
    if not isinstance(tree, dict):
        return _toml_value(tree) + "\n"
    return "".join(
        f"{json.dumps(k)} = {_toml_value(v)}\n" for k, v in tree.items() if v is not None
    )


def mutate_toml(rng: random.Random, tree: Any) -> str:
    """A mutant of a TOML document given as its parsed tree."""
    tree = json.loads(json.dumps(tree))
    for _ in range(rng.choice([1, 1, 2])):
        tree = mutate_tree(rng, tree)
    text = to_toml(tree)
    return mutate_text(rng, text) if rng.random() < 0.1 else text


# ------------------------------------------------------------------------------ theories
_TOKEN = re.compile(r":-|\\\+|[A-Za-z0-9_\-+]+|[=.,()%#]|\s+|.", re.S)
_INSERTS = [
    ":-", ",", ".", "not", "\\+", "(", ")", "=", "%", "#", "\x0b", "\x0c", "\u2028", "\r\n",
    "\n", " ", "a", "b", "x=1", "p-1=a", "promoter", "9", "_", "-", "é", "$", "x" * 300,
]  # fmt: skip


def mutate_theory(rng: random.Random, text: str) -> str:
    """Token-level mutants of a Horn-clause theory, plus whole-clause and chain edits."""
    op = rng.random()
    if op < 0.08:  # a long chain: deep recursion in any recursive reader
        n = rng.choice([50, 1500, 3000])  # past Python's recursion limit of 1,000
        chain = "".join(f"h{i} :- h{i + 1}.\n" for i in range(n)) + f"h{n} :- x.\n"
        return chain if rng.random() < 0.5 else text + chain
    if op < 0.14:  # a cycle through existing heads
        heads = re.findall(r"^\s*([A-Za-z_][\w\-]*)\s*:-", text, re.M)
        if heads:
            a, b = rng.choice(heads), rng.choice(heads)
            return text + f"\n{a} :- {b}.\n{b} :- {a}.\n"
    if op < 0.2:
        return mutate_text(rng, text)
    toks = _TOKEN.findall(text)
    for _ in range(rng.choice([1, 1, 2, 3])):
        if not toks:
            toks = [rng.choice(_INSERTS)]
            continue
        i = rng.randrange(len(toks))
        k = rng.random()
        if k < 0.3:
            del toks[i]
        elif k < 0.6:
            toks.insert(i, rng.choice(_INSERTS))
        elif k < 0.8:
            toks[i] = rng.choice(toks)
        else:
            j = min(len(toks), i + rng.randrange(1, 12))
            toks[i:i] = toks[i:j]
    return "".join(toks)
