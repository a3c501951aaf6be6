"""Convergence of the SH series with Lmax (the paper's Fig. S2d).

For one parameterised mesh, fit every Lmax of a list from a single assembly
of the normal equations (the Gram matrix of a truncated basis is a sub-block
of the full one) and report, against the mesh itself:

- ``area_error_pct`` = 100 (A_SH − A_mesh) / A_mesh,
- ``volume_error_pct`` = 100 (V_SH − V_mesh) / V_mesh,
- ``mean_distance_um``: mean distance from the mesh vertices to a fine
  triangulation of the SH outline, and ``mean_distance_pct`` = 100 ×
  that / R_eq with R_eq = (3 V_mesh / 4π)^{1/3} the equal-volume radius (a
  scale-free "percent error" of position, as in Fig. S2d).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spharm_mech.fit.lsq import DEFAULT_SMOOTHING, normal_equations, solve_normal_equations
from spharm_mech.io.figures import save_figure

#: Lmax values of the default study (4…36 in steps of 2).
DEFAULT_LMAXES = tuple(range(4, 37, 2))


def convergence_study(
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    theta: NDArray[np.float64],
    phi: NDArray[np.float64],
    *,
    lmaxes: Sequence[int] = DEFAULT_LMAXES,
    smoothing: float = DEFAULT_SMOOTHING,
    level: int = 5,
) -> pd.DataFrame:
    """Errors of area, volume and position of the SH fit vs Lmax.

    Parameters
    ----------
    verts : (V, 3) float
        Closed outward mesh, µm.
    faces : (F, 3) int
    theta, phi : (V,) float
        Its spherical parameterisation (radians).
    lmaxes : sequence of int
        Degrees to fit (each ≥ 1).
    smoothing : float
        Tikhonov weight λ (:mod:`spharm_mech.fit.lsq`).
    level : int
        Icosphere level of the SH triangulation used for distances.

    Returns
    -------
    pandas.DataFrame
        One row per Lmax: ``lmax``, ``n_coefficients``, ``area_um2``,
        ``volume_um3``, ``area_error_pct``, ``volume_error_pct``,
        ``mean_distance_um``, ``mean_distance_pct``, ``max_distance_um``,
        ``residual_rms_um``; the mesh's own area/volume in ``attrs``.
    """
    from spharm_mech.fit.pipeline import outline_mesh
    from spharm_mech.surface.mesh import mesh_area, signed_volume, vertex_areas
    from spharm_mech.surface.registration import distances_to_mesh
    from spharm_mech.surface.shape import SHShape

    lmaxes = sorted({int(x) for x in lmaxes})
    if not lmaxes or lmaxes[0] < 1:
        raise ValueError(f"lmaxes must be >= 1, got {lmaxes}")
    area0, volume0 = mesh_area(verts, faces), signed_volume(verts, faces)
    r_eq = np.cbrt(3.0 * volume0 / (4.0 * np.pi))
    eq = normal_equations(lmaxes[-1], theta, phi, verts, vertex_areas(verts, faces))
    rows = []
    for lmax in lmaxes:
        coeffs, rms = solve_normal_equations(eq, lmax=lmax, smoothing=smoothing)
        shape = SHShape(coeffs)
        m = shape.measure()
        sv, sf = outline_mesh(shape, level)
        d = distances_to_mesh(verts, sv, sf)[0]
        rows.append(
            {
                "lmax": lmax,
                "n_coefficients": int(coeffs.shape[0]),
                "area_um2": m["area"],
                "volume_um3": m["volume"],
                "area_error_pct": 100.0 * (m["area"] - area0) / area0,
                "volume_error_pct": 100.0 * (m["volume"] - volume0) / volume0,
                "mean_distance_um": float(d.mean()),
                "mean_distance_pct": float(100.0 * d.mean() / r_eq),
                "max_distance_um": float(d.max()),
                "residual_rms_um": float(np.sqrt(np.sum(rms**2))),
            }
        )
    table = pd.DataFrame(rows)
    table.attrs.update(mesh_area_um2=area0, mesh_volume_um3=volume0, r_eq_um=float(r_eq))
    return table


def plot_convergence(table: pd.DataFrame, path: str | os.PathLike, *, title: str = "") -> Path:
    """Percent error of area, volume and mean distance vs Lmax (log scale), as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4.0), dpi=150)
    floor = 1e-4  # |error| below this is shown on the floor of the log axis
    for col, label, marker in (
        ("area_error_pct", "area", "o"),
        ("volume_error_pct", "volume", "s"),
        ("mean_distance_pct", "mean distance / $R_{eq}$", "^"),
    ):
        ax.semilogy(
            table["lmax"], np.maximum(np.abs(table[col]), floor), marker=marker, label=label
        )
    ax.set_xlabel("$L_{max}$")
    ax.set_ylabel("|error| (%)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    ax.set_title(title or "SH series convergence vs input mesh")
    return save_figure(fig, path, tight_layout=True)


__all__ = ["DEFAULT_LMAXES", "convergence_study", "plot_convergence"]
