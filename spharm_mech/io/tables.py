"""Fast CSV writing of large tables (per-point outputs of ~10⁵ rows).

:meth:`pandas.DataFrame.to_csv` formats every value through its own
converters (about 1 µs a value: 2.3 s for a 100,000 × 25 points table);
:func:`write_csv` formats each column with one ``%``-format over a Python list
and joins the rows, 3–4× faster with ``%.9g`` floats. The file is what
``to_csv(path, index=False)`` writes, but for the float format: same header and
column order, ``True``/``False`` for booleans, an empty field for NaN / missing
values, text quoted only where it needs to be (``,``, ``"`` or a line break, as
:mod:`csv`'s minimal quoting), ``\\n`` line ends. It reads back with
:func:`pandas.read_csv` (and ParaView's CSV reader) to the same columns and
dtypes.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

#: Default float format: 9 significant digits (relative rounding ≤ 5e-9; the
#: shortest exact representation, ``float_format=None``, takes twice as long).
FLOAT_FORMAT = "%.9g"


def _quote(text: str) -> str:
    if any(ch in text for ch in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text


def _column(series: pd.Series, float_format: str) -> tuple[str, list]:
    """One column as a ``%``-spec of the row format and its values (see :func:`write_csv`)."""
    dtype = series.dtype
    if isinstance(dtype, np.dtype) and dtype.kind == "f":
        values = series.to_numpy()
        nan = np.isnan(values)
        if float_format == "%r" and dtype != np.float64:  # shortest repr of the narrow type
            out = values.astype(str).tolist()
        elif not nan.any():
            return float_format, values.tolist()
        else:
            out = [float_format % v for v in values.tolist()]
        for i in np.flatnonzero(nan).tolist():
            out[i] = ""
        return "%s", out
    if isinstance(dtype, np.dtype) and dtype.kind in "iub":
        return ("%s" if dtype.kind == "b" else "%d"), series.to_numpy().tolist()
    # text, nullable and other extension types: str() of each distinct value, "" when missing
    codes, uniques = pd.factorize(series, use_na_sentinel=True)
    text = np.array([_quote(str(v)) for v in uniques] + [""], dtype=object)
    return "%s", text[codes].tolist()  # code -1 (missing) picks the trailing ""


def write_csv(
    table: pd.DataFrame,
    path: str | os.PathLike,
    *,
    float_format: str | None = FLOAT_FORMAT,
) -> Path:
    """Write ``table`` (without its index) as CSV, fast; returns the path.

    Parameters
    ----------
    table : pandas.DataFrame
    path : path-like
    float_format : str or None
        ``%``-format of float columns (default ``%.9g``); None writes the shortest
        exact representation (``repr``, as pandas does by default).
    """
    path = Path(path)
    specs, columns = [], []
    for j in range(table.shape[1]):
        spec, values = _column(table.iloc[:, j], "%r" if float_format is None else float_format)
        specs.append(spec)
        columns.append(values)
    row = ",".join(specs)
    header = ",".join(_quote(str(c)) for c in table.columns)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(header + "\n")
        if len(table) and columns:
            fh.write("\n".join(map(row.__mod__, zip(*columns, strict=True))))
            fh.write("\n")
    return path
