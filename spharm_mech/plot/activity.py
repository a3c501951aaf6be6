"""Figures of activity maps: a 2D angular (θ, φ) chart and a 3D view on the embryo (PNG, Agg).

Both accept either grid values ``(nθ, nφ)`` on ``shape.grid()`` (the exact
map, e.g. :attr:`~spharm_mech.activity.ActivityResult.values_grid`) or SH coefficients
``((Lmax+1)²,)`` (e.g. the stored field, which shows its Gibbs ringing). The 3D panels are
drawn like every 3D view of the package (:func:`spharm_mech.plot.view3d.draw_shaded`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.io.figures import save_figure
from spharm_mech.plot.view3d import draw_shaded
from spharm_mech.sh.transform import SHGrid, evaluate
from spharm_mech.surface.shape import SHShape


def _grid_values(shape: SHShape, values: NDArray, grid: SHGrid | None) -> tuple[NDArray, SHGrid]:
    """Coefficients or grid values → (grid values, grid)."""
    values = np.asarray(values, dtype=float)
    grid = grid or shape.grid()
    if values.ndim == 1:
        return grid.synthesize(values), grid
    if values.shape != (grid.n_theta, grid.n_phi):
        raise ValueError(
            f"grid values {values.shape} do not match grid {grid.n_theta}x{grid.n_phi}; "
            "pass the grid they were computed on"
        )
    return values, grid


def plot_activity_chart(
    shape: SHShape,
    values: NDArray[np.float64],
    path: str | os.PathLike,
    *,
    grid: SHGrid | None = None,
    title: str | None = None,
    cmap: str = "magma",
    contour: float | None = None,
) -> Path:
    """Save a 2D angular chart of a map over the parameter sphere (θ, φ) as PNG.

    Parameters
    ----------
    shape : SHShape
    values : (nθ, nφ) or ((Lmax+1)²,) float
        Grid values on ``grid`` (default ``shape.grid()``) or SH coefficients.
    path : path-like
        Output PNG.
    grid : SHGrid, optional
    title : str, optional
    cmap : str
    contour : float, optional
        Draw this level as a contour; default 0.5 for a binary map (≥ 90 % of
        values exactly 0 or 1), none otherwise.

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")  # headless: figures go to files only
    import matplotlib.pyplot as plt

    vals, grid = _grid_values(shape, values, grid)
    if contour is None and np.isin(vals, (0.0, 1.0)).mean() > 0.9:  # a (cell-edged) binary map
        contour = 0.5
    theta, phi = np.degrees(grid.theta), np.degrees(grid.phi)
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    mesh = ax.pcolormesh(phi, theta, vals, shading="nearest", cmap=cmap)
    if contour is not None and vals.min() < contour < vals.max():
        ax.contour(phi, theta, vals, levels=[contour], colors="c", linewidths=0.8)
    ax.set_xlabel("φ (deg)")
    ax.set_ylabel("θ (deg)")
    ax.invert_yaxis()  # θ = 0 (the +u_z pole, posterior in the canonical pose) at the top
    ax.set_xlim(0, 360)
    ax.set_title(title or "activity on the parameter sphere")
    fig.colorbar(mesh, ax=ax, label="activity")
    return save_figure(fig, path, dpi=120)


def _vertex_values(
    shape: SHShape, values: NDArray, theta: NDArray, phi: NDArray, grid: SHGrid | None
) -> NDArray[np.float64]:
    """Map values at mesh vertices: SH evaluation, or nearest grid node for grid values."""
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        return evaluate(values, theta, phi)
    vals, grid = _grid_values(shape, values, grid)
    i = np.clip(np.searchsorted(grid.theta, theta), 1, grid.n_theta - 1)
    i -= (theta - grid.theta[i - 1]) < (grid.theta[i] - theta)  # nearer of the two rows
    j = np.rint(np.mod(phi, 2 * np.pi) / grid.dphi).astype(int) % grid.n_phi
    return vals[i, j]


def plot_activity_3d(
    shape: SHShape,
    coeffs_or_values: NDArray[np.float64],
    path: str | os.PathLike,
    *,
    grid: SHGrid | None = None,
    level: int = 5,
    title: str | None = None,
    cmap: str = "YlOrRd",
    views: tuple[tuple[float, float], ...] = ((-90.0, -90.0), (0.0, -90.0), (90.0, -90.0)),
) -> Path:
    """Save 3D views of a map painted on the surface as PNG.

    Parameters
    ----------
    shape : SHShape
        Outline (µm).
    coeffs_or_values : ((Lmax+1)²,) or (nθ, nφ) float
        SH coefficients or grid values on ``grid`` (nearest node per vertex).
    path : path-like
    grid : SHGrid, optional
    level : int
        Icosphere level of the triangulation (5 → 20,480 faces).
    views : tuple of (elevation, azimuth) in degrees
        One panel per view (matplotlib ``view_init``); the defaults look
        from −z, −y and +z: ventral, lateral and dorsal views in the
        canonical pose (x a-p, z d-v with ventral at −z).

    Returns
    -------
    Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tri = shape.triangulate(level)
    vals = _vertex_values(shape, coeffs_or_values, tri.theta, tri.phi, grid)
    face_vals = vals[tri.faces].mean(axis=1)
    lo, hi = float(np.min(face_vals)), float(np.max(face_vals))
    norm = plt.Normalize(min(lo, 0.0), max(hi, 1.0) if hi <= 1.0 else hi)
    colours = plt.get_cmap(cmap)(norm(face_vals))

    n_views = len(views)
    fig = plt.figure(figsize=(7, 2.1 * n_views + 0.5))
    top = 1.0 - 0.5 / fig.get_figheight()  # room for the title
    for n, (elev, azim) in enumerate(views):
        # explicit panel boxes: constrained layout mis-sizes 3D axes
        h = top / n_views
        ax = fig.add_axes((0.0, top - (n + 1) * h, 0.86, h), projection="3d")
        draw_shaded(ax, tri.verts, tri.faces, colours, elev, azim, seamless=True)
        ax.text2D(0.02, 0.9, f"elev {elev:g}°, azim {azim:g}°", transform=ax.transAxes, fontsize=9)
    sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, cax=fig.add_axes((0.88, 0.25, 0.03, 0.5)), label="activity")
    fig.suptitle(title or "activity on the surface")
    return save_figure(fig, path, dpi=110)


__all__ = ["plot_activity_3d", "plot_activity_chart"]
