"""Delimited text tables of points and genes: file checks, parsing, numeric columns.

The separator is taken from the first line: tab, else comma, else runs of whitespace.
Each parsed table remembers the file line of every data row (``df.attrs["lines"]``) so
that messages name the line (``file:17: column 'x' has non-numeric value 'a'``).
Shared by the point readers (:mod:`spharm_mech.io.points`) and ``spharm-mech inspect``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from spharm_mech.errors import InputError

__all__ = ["COORD_ALIASES", "check_file", "coord_columns", "numeric_column", "read_table"]

#: Accepted header spellings of the coordinate columns (lower-cased).
COORD_ALIASES: dict[str, tuple[str, ...]] = {
    "x": ("x", "xcoord", "position_x", "pos_x"),
    "y": ("y", "ycoord", "position_y", "pos_y"),
    "z": ("z", "zcoord", "position_z", "pos_z"),
}

PathLike = str | os.PathLike


def coord_columns(columns: Iterable[str]) -> dict[str, str | None]:
    """The column of each axis ``x, y, z`` (first accepted spelling, any case), or None.

    Parameters
    ----------
    columns : iterable of str
        A table's header.

    Returns
    -------
    dict of str -> str or None
        Keys ``x, y, z`` in that order.
    """
    lower = {c.lower(): c for c in columns}
    return {
        axis: next((lower[a] for a in aliases if a in lower), None)
        for axis, aliases in COORD_ALIASES.items()
    }


def check_file(path: PathLike) -> Path:
    """``path`` as a :class:`~pathlib.Path`; InputError if it is a folder or missing."""
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p}: is a directory, not a points or gene table file")
    if not p.is_file():
        raise InputError(f"{p}: file not found")
    return p


def _sniff_sep(path: Path) -> str:
    with open(path, encoding="utf-8", errors="replace") as fh:
        first = fh.readline()
    if "\t" in first:
        return "\t"
    if "," in first:
        return ","
    return r"\s+"


def read_table(path: Path) -> pd.DataFrame:
    """The table at ``path`` (header row, sniffed separator, stripped column names).

    Returns
    -------
    pandas.DataFrame
        With ``attrs["lines"]``: (rows,) int, the file line of each row (1-based).

    Raises
    ------
    InputError
        The file cannot be parsed as a table.
    """
    sep = _sniff_sep(path)
    try:
        df = pd.read_csv(path, sep=sep, engine="python" if sep == r"\s+" else "c")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: cannot parse table ({msg})") from None
    df.columns = [str(c).strip() for c in df.columns]
    df.attrs["lines"] = _data_lines(path, len(df))
    return df


def _data_lines(path: Path, n_rows: int) -> np.ndarray:
    """File line (1-based, the header is line 1) of each data row.

    pandas skips blank lines, so row i is not always line i + 2: count the
    non-blank lines after the header. If that does not match the row count
    (quoted newlines, say), fall back to i + 2.
    """
    with open(path, encoding="utf-8", errors="replace") as fh:
        text = fh.read().splitlines()
    header = next((k for k, line in enumerate(text) if line.strip()), 0)
    lines = np.array([k + 1 for k in range(header + 1, len(text)) if text[k].strip()])
    return lines if len(lines) == n_rows else np.arange(n_rows) + header + 2


def numeric_column(df: pd.DataFrame, col: str, path: Path) -> np.ndarray:
    """Column ``col`` of ``df`` as (rows,) float (empty cells NaN); InputError naming the
    file line of the first text value."""
    values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
    # Coercion turns text into NaN; report that as non-numeric, not as NaN data.
    text = values != values
    text &= df[col].notna().to_numpy()
    if text.any():
        i = int(np.flatnonzero(text)[0])
        line = int(df.attrs["lines"][i]) if "lines" in df.attrs else i + 2
        raise InputError(f"{path}:{line}: column '{col}' has non-numeric value {df[col].iloc[i]!r}")
    return values
