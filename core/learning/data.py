"""Locate and load the vendored data sets (promoter sequences and domain theory)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict

from core.errors import ProjectError

#: Environment variable that overrides the data directory.
DATA_ENV = "MICROPSI_DATA_DIR"

#: Promoter positions in sequence order: p-50 .. p-1, p1 .. p7 (there is no p0).
PROMOTER_POSITIONS: tuple[str, ...] = tuple(
    [f"p{i}" for i in range(-50, 0)] + [f"p{i}" for i in range(1, 8)]
)
NUCLEOTIDES: tuple[str, ...] = ("a", "c", "g", "t")


class DataError(ProjectError, ValueError):
    """A data file is missing or malformed."""


def data_dir() -> Path:
    """The data directory: ``$MICROPSI_DATA_DIR`` or the package's own ``datasets/`` folder."""
    override = os.environ.get(DATA_ENV)
    if override:
        return Path(override)
    return Path(__file__).resolve().parent / "datasets"


class Dataset(BaseModel):
    """Binary input matrix with named features and 0/1 targets."""

    model_config = ConfigDict(arbitrary_types_allowed=True, frozen=True)

    features: tuple[str, ...]
    x: np.ndarray  # (n_examples, n_features) float64 in {0, 1}
    y: np.ndarray  # (n_examples,) float64 in {0, 1}


def promoter_features() -> tuple[str, ...]:
    """One-hot feature names ``p-37=c`` in sequence order, nucleotides a, c, g, t."""
    return tuple(f"{p}={n}" for p in PROMOTER_POSITIONS for n in NUCLEOTIDES)


def encode_sequences(sequences: list[str]) -> np.ndarray:
    """One-hot encode nucleotide strings of length 57 into a (n, 228) 0/1 matrix."""
    n_pos = len(PROMOTER_POSITIONS)
    index = {c: i for i, c in enumerate(NUCLEOTIDES)}
    x = np.zeros((len(sequences), n_pos * len(NUCLEOTIDES)))
    for row, seq in enumerate(sequences):
        seq = seq.strip().lower()
        if len(seq) != n_pos:
            raise DataError(f"sequence {row}: length {len(seq)}, expected {n_pos}")
        for pos, char in enumerate(seq):
            if char not in index:
                raise DataError(f"sequence {row}, position {pos}: bad nucleotide {char!r}")
            x[row, pos * len(NUCLEOTIDES) + index[char]] = 1.0
    return x


def load_promoters(path: Path | None = None) -> Dataset:
    """Load promoters.csv (columns ``class,sequence``; ``+`` is a promoter, target 1)."""
    path = path or data_dir() / "promoters.csv"
    if not path.is_file():
        raise DataError(f"promoter data not found at {path} (set {DATA_ENV})")
    lines = [ln for ln in _read(path).splitlines() if ln.strip()]
    if not lines or lines[0].strip().replace(" ", "") != "class,sequence":
        raise DataError(f"{path}: expected header 'class,sequence'")
    labels: list[float] = []
    seqs: list[str] = []
    for lineno, line in enumerate(lines[1:], start=2):
        cls, _, seq = line.partition(",")
        if cls.strip() not in ("+", "-"):
            raise DataError(f"{path}:{lineno}: bad class {cls.strip()!r}")
        labels.append(1.0 if cls.strip() == "+" else 0.0)
        seqs.append(seq)
    return Dataset(features=promoter_features(), x=encode_sequences(seqs), y=np.array(labels))


def promoter_theory_path() -> Path:
    """Where the promoter theory is read from (``$MICROPSI_DATA_DIR`` or the package's)."""
    return data_dir() / "promoters.theory"


def promoter_theory_text(path: Path | None = None) -> str:
    """The text of promoters.theory."""
    path = path or promoter_theory_path()
    if not path.is_file():
        raise DataError(f"promoter theory not found at {path} (set {DATA_ENV})")
    return _read(path)


def _read(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read file ({exc.strerror or exc})") from None
