"""2D angular maps (θ, φ charts) of fields on an SH shape, like the paper's Fig. S3h.

Values are synthesised on the shape's Gauss–Legendre × uniform-φ quadrature
grid and drawn with Gouraud shading over θ (vertical, 0° at the top) and φ
(horizontal, −180°…180°). In the canonical frame (:mod:`spharm_mech.conventions`)
the parameter polar axis is the a-p axis and ``x = a cos θ`` with a > 0, so
θ = 0° is the posterior pole (+x) and θ = 180° the anterior pole (−x, the BDTNP
convention); ``z = c sinθ cosφ``, so φ = 0° is dorsal (+z) and φ = ±180° ventral.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.io.figures import save_figure
from spharm_mech.surface.shape import SHShape

#: Quantities drawable besides the shape's own fields.
DERIVED_QUANTITIES = ("mean_curvature", "gaussian_curvature", "x", "y", "z")
_UNITS = {
    "mean_curvature": "1/µm",
    "gaussian_curvature": "1/µm²",
    "x": "µm",
    "y": "µm",
    "z": "µm",
}


def grid_values(shape: SHShape, name: str) -> tuple[NDArray, NDArray, NDArray]:
    """A field or derived quantity on the shape's quadrature grid.

    Returns
    -------
    theta, phi : (nθ,), (nφ,) float
        Grid angles (radians).
    values : (nθ, nφ) float
    """
    grid = shape.grid()
    if name in shape.fields:
        values = grid.synthesize(shape.fields[name])
    elif name in ("x", "y", "z"):
        values = grid.synthesize(shape.coeffs)[..., "xyz".index(name)]
    elif name in ("mean_curvature", "gaussian_curvature"):
        values = getattr(shape.geometry(grid), name)
    else:
        raise KeyError(f"no field {name!r}; fields are {shape.field_names} or {DERIVED_QUANTITIES}")
    return grid.theta, grid.phi, np.asarray(values)


def is_canonical(shape: SHShape) -> bool:
    """True if the shape's metadata says it is in the canonical embryo frame."""
    return "frame" in shape.metadata and "canonical" in str(shape.metadata.get("frame_note", ""))


def draw_angular_map(ax, shape: SHShape, name: str, *, cmap: str | None = None):
    """Draw one (φ, θ) chart on a matplotlib axis; returns the mappable."""
    theta, phi, values = grid_values(shape, name)
    # periodic in φ: repeat the first column at +360° (grid φ starts at 0)
    phi_deg = np.degrees(np.concatenate([phi, [phi[0] + 2 * np.pi]]))
    vals = np.concatenate([values, values[:, :1]], axis=1)
    # show φ in [−180°, 180°): roll the grid so the seam is at the back (±180°)
    shift = phi_deg >= 180.0
    phi_show = np.where(shift, phi_deg - 360.0, phi_deg)
    order = np.argsort(phi_show, kind="stable")
    phi_show, vals = phi_show[order], vals[:, order]
    if cmap is None:
        cmap = "RdBu_r" if name in ("mean_curvature", "gaussian_curvature") else "viridis"
    mesh = ax.pcolormesh(phi_show, np.degrees(theta), vals, shading="gouraud", cmap=cmap)
    ax.set_xlim(-180, 180)
    ax.set_ylim(180, 0)
    ax.set_xticks([-180, -90, 0, 90, 180])
    ax.set_yticks([0, 45, 90, 135, 180])
    ax.set_xlabel("φ (°)")
    ax.set_ylabel("θ (°)")
    if is_canonical(shape):
        ax.set_xlabel("φ (°)   0 = dorsal, ±180 = ventral")
        ax.set_ylabel("θ (°)   0 = posterior, 180 = anterior")
    ax.set_title(name)
    return mesh


def plot_angular_maps(
    shape: SHShape,
    names: Sequence[str],
    path: str | os.PathLike,
    *,
    ncols: int = 2,
) -> Path:
    """Angular maps of several fields in one PNG.

    Parameters
    ----------
    shape : SHShape
    names : sequence of str
        Field names or :data:`DERIVED_QUANTITIES`.
    path : path-like
        Output PNG.
    ncols : int
        Panels per row.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(names)
    ncols = max(1, min(ncols, len(names)))
    nrows = -(-len(names) // ncols)
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(5.2 * ncols, 3.2 * nrows), dpi=130, squeeze=False
    )
    for ax, name in zip(axes.ravel(), names, strict=False):
        mappable = draw_angular_map(ax, shape, name)
        fig.colorbar(mappable, ax=ax, label=_UNITS.get(name, "expression"))
    for ax in axes.ravel()[len(names) :]:
        ax.set_visible(False)
    return save_figure(fig, path, tight_layout=True)


__all__ = ["DERIVED_QUANTITIES", "draw_angular_map", "grid_values", "plot_angular_maps"]
