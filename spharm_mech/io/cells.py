"""Segmented cells: centroids and shape tensors, in µm.

A CSV (or tab/``;``-separated table) with ``x, y, z`` (centroid, µm by default) and
either the three ellipsoid semi-axis vectors ``axis1_x … axis3_z`` or the covariance
``cov_xx, cov_xy, cov_xz, cov_yy, cov_yz, cov_zz``; an optional ``cell_id``; an optional
``source`` column with the value ``synthetic``. ``scale`` (µm per unit of x, y, z)
converts other units: centroids and semi-axes scale with it, covariances with its square.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spharm_mech.errors import InputError
from spharm_mech.io.tracks import parse_scale, sniff_separator

PathLike = str | os.PathLike

AXIS_COLUMNS = tuple(f"axis{i}_{c}" for i in (1, 2, 3) for c in "xyz")
COV_COLUMNS = ("cov_xx", "cov_xy", "cov_xz", "cov_yy", "cov_yz", "cov_zz")


def _cell_ids(ids: pd.Series) -> np.ndarray:
    """Integer ids when every id is an integer, else the ids as text."""
    num = pd.to_numeric(ids.str.strip(), errors="coerce").to_numpy(float)
    if np.isfinite(num).all() and (num == np.round(num)).all() and (np.abs(num) < 2**62).all():
        return num.astype(np.int64)
    return ids.to_numpy()


def read_cells(path: PathLike, *, scale=None) -> tuple[pd.DataFrame, NDArray[np.float64]]:
    """Read a segmented-cells table.

    Parameters
    ----------
    path : path-like
    scale : float or (3,) float or str, optional
        µm per unit of x, y, z (default: the file is in µm).

    Returns
    -------
    table : pandas.DataFrame
        ``cell_id, x, y, z`` (µm), ``source``; ``attrs["cells"]`` has ``columns`` (role →
        file column), ``units``, ``dimensions``.
    tensors : (N, 3, 3) float
        Shape tensor per cell (µm²): ``Σ aᵢ aᵢᵀ`` of the semi-axis vectors, or the covariance.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such cells file")
    scale3 = np.asarray(parse_scale(scale) or (1.0, 1.0, 1.0))
    try:
        raw = pd.read_csv(path, sep=sniff_separator(path), comment="#", dtype=str)
    except (ValueError, OverflowError) as exc:  # pandas' parser errors are ValueErrors
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: not a readable CSV ({msg})") from None
    raw.columns = [str(c).strip() for c in raw.columns]
    if raw.columns.duplicated().any():
        dup = sorted(set(raw.columns[raw.columns.duplicated()]))
        raise InputError(f"{path}: duplicated column names {dup}")
    missing = [c for c in "xyz" if c not in raw]
    has_axes = all(c in raw for c in AXIS_COLUMNS)
    has_cov = all(c in raw for c in COV_COLUMNS)
    if missing or not (has_axes or has_cov):
        raise InputError(
            f"{path}: need columns x, y, z and either {list(AXIS_COLUMNS)} or {list(COV_COLUMNS)};"
            f" found {list(raw.columns)[:12]}"
        )
    use = list("xyz") + list(AXIS_COLUMNS if has_axes else COV_COLUMNS)
    values = raw[use].apply(lambda c: pd.to_numeric(c.str.strip(), errors="coerce"))
    v = values.to_numpy(float)
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        line = int(np.flatnonzero(bad)[0]) + 2
        raise InputError(
            f"{path}: {int(bad.sum())} cells with missing or non-numeric values "
            f"(first at line {line})"
        )
    if len(v) == 0:
        raise InputError(f"{path}: no cells")
    centroids = v[:, :3] * scale3
    if has_axes:
        axes = v[:, 3:].reshape(-1, 3, 3) * scale3  # (N, axis, xyz)
        tensors = np.einsum("nai,naj->nij", axes, axes)
    else:
        xx, xy, xz, yy, yz, zz = v[:, 3:].T
        tensors = np.stack(
            [np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1), np.stack([xz, yz, zz], -1)],
            axis=1,
        ) * np.outer(scale3, scale3)
    if not np.isfinite(tensors).all() or not np.isfinite(centroids).all():
        raise InputError(f"{path}: values too large (overflow in the shape tensors)")
    if not has_axes:
        eig = np.linalg.eigvalsh(tensors)
        negative = eig[:, 0] < -1e-9 * np.abs(eig).max(axis=1)
        if negative.any():
            raise InputError(
                f"{path}: {int(negative.sum())} covariances are not positive semi-definite"
            )
    table = pd.DataFrame(
        {
            "cell_id": _cell_ids(raw["cell_id"]) if "cell_id" in raw else np.arange(len(raw)),
            "x": centroids[:, 0],
            "y": centroids[:, 1],
            "z": centroids[:, 2],
        }
    )
    src = raw["source"].astype(str).str.strip().str.lower() if "source" in raw else None
    table["source"] = "synthetic" if src is not None and (src == "synthetic").any() else "observed"
    table.attrs["cells"] = {
        "format": "cells table (semi-axes)" if has_axes else "cells table (covariances)",
        "columns": {c: c for c in use},
        "units": {"length": "um" if scale is None else "scaled"},
        "length_scale_um": scale3.tolist(),
        "dimensions": 2 if np.ptp(centroids[:, 2]) == 0 else 3,
    }
    return table, tensors


__all__ = ["AXIS_COLUMNS", "COV_COLUMNS", "read_cells"]
