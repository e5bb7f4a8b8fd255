"""Locate and read the reference data sets used for validation (dam break, wedge slamming).

The reference CSVs ship inside the package (``warpsph/data/reference``, with the README that gives
each file's provenance), so ``warpsph validate`` works wherever the package is installed; the
environment variable ``WARPSPH_REFERENCE`` points at another copy instead. Every file starts with
``#`` comment lines (source, units, caveats), then one header row, then numeric rows.

Public API (other modules depend on these exact names and signatures):

* :func:`reference_dir` -> :class:`pathlib.Path`
* :func:`load_csv` ``(name: str) -> dict[str, np.ndarray]``
* :func:`read_comments` ``(name: str) -> list[str]``
* :func:`load_csv_path` ``(path) -> dict[str, np.ndarray]`` (same parser, explicit path)
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

ENV_VAR = "WARPSPH_REFERENCE"

PACKAGED_DIR = Path(__file__).resolve().parents[1] / "data" / "reference"


def reference_dir() -> Path:
    """The directory holding the reference CSVs: ``$WARPSPH_REFERENCE`` if set (it must then
    exist: an explicit setting that is wrong fails loudly rather than falling back to other data),
    else the copy shipped in the package.

    Raises:
        FileNotFoundError: naming the setting or the package directory.
    """
    env = os.environ.get(ENV_VAR)
    if env:
        path = Path(env).expanduser()
        if path.is_dir():
            return path
        raise FileNotFoundError(
            f"{ENV_VAR} is set to {str(path)!r}, which is not an existing directory."
        )
    if PACKAGED_DIR.is_dir():
        return PACKAGED_DIR
    raise FileNotFoundError(
        f"The reference data shipped with warpsph is missing ({PACKAGED_DIR}): reinstall the "
        f"package, or set {ENV_VAR} to a directory holding the reference CSVs."
    )


def _resolve(name: str) -> Path:
    """Path of reference file `name` (``.csv`` may be omitted), or a clear FileNotFoundError."""
    directory = reference_dir()
    path = directory / name
    if not path.is_file() and not name.endswith(".csv"):
        path = directory / f"{name}.csv"
    if not path.is_file():
        raise FileNotFoundError(
            f"Reference file {name!r} not found in directory {str(directory)!r} "
            f"(directory chosen via {ENV_VAR} or the default search)."
        )
    return path


def _split_lines(path: Path) -> tuple[list[str], list[str]]:
    """Split a file into (comment lines without the leading '#', other non-blank lines)."""
    comments: list[str] = []
    body: list[str] = []
    with open(path, newline="", encoding="utf-8") as handle:
        for raw in handle:
            line = raw.rstrip("\r\n")
            if line.lstrip().startswith("#"):
                comments.append(line.lstrip()[1:].strip())
            elif line.strip():
                body.append(line)
    return comments, body


def _column_to_array(values: list[str]) -> np.ndarray:
    """Numeric column -> float array (empty cells -> NaN); anything non-numeric stays as str."""
    try:
        return np.array([float(v) if v.strip() else np.nan for v in values], dtype=float)
    except ValueError:
        return np.array([v.strip() for v in values], dtype=str)


def load_csv_path(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Parse a reference-format CSV at an explicit path into ``{column name: array}``.

    Comment lines (starting with ``#``) and blank lines are skipped; the first remaining line is
    the header. Short rows are padded with NaN so ragged digitisations still load.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"CSV file {str(path)!r} not found.")
    _, body = _split_lines(path)
    if not body:
        raise ValueError(f"CSV file {str(path)!r} has no header row.")
    rows = list(csv.reader(body))
    header = [h.strip() for h in rows[0]]
    data = rows[1:]
    columns: dict[str, np.ndarray] = {}
    for j, key in enumerate(header):
        cells = [row[j] if j < len(row) else "" for row in data]
        columns[key] = _column_to_array(cells)
    return columns


def load_csv(name: str) -> dict[str, np.ndarray]:
    """Load reference file `name` from :func:`reference_dir` as ``{column name: numpy array}``.

    Raises:
        FileNotFoundError: naming the file and the directory searched.
    """
    return load_csv_path(_resolve(name))


def read_comments(name: str) -> list[str]:
    """The ``#`` comment lines of reference file `name` (leading ``#`` and whitespace removed).

    These carry each data set's provenance, units and caveats; keep them next to any result.
    """
    comments, _ = _split_lines(_resolve(name))
    return comments
