"""Simple read-outs and figures of a simulation: ventral furrow depth and cross-sections."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.io.figures import save_figure
from spharm_mech.surface.shape import SHShape


def normal_displacement(
    reference: SHShape, deformed_coeffs: NDArray[np.float64], level: int = 6
) -> dict[str, NDArray[np.float64]]:
    """Displacement of material points along the undeformed outward normal (µm).

    Returns
    -------
    dict
        ``verts`` (V, 3) undeformed vertices, ``normal_displacement`` (V,) (negative =
        inward), ``displacement`` (V, 3), ``theta``, ``phi`` of an icosphere triangulation.
    """
    outline = SHShape(reference.coeffs)
    tri = outline.triangulate(level)
    normals = outline.normals_at(tri.theta, tri.phi)
    moved = SHShape(deformed_coeffs).positions(tri.theta, tri.phi)
    displacement = moved - tri.verts
    return {
        "verts": tri.verts,
        "faces": tri.faces,
        "displacement": displacement,
        "normal_displacement": np.einsum("ij,ij->i", displacement, normals),
        "theta": tri.theta,
        "phi": tri.phi,
    }


def ventral_midline_depth(
    reference: SHShape,
    deformed_coeffs: NDArray[np.float64],
    *,
    half_width: float = 3.0,
    ap_fraction: float = 0.7,
) -> dict[str, float]:
    """How far the ventral midline moved inward (canonical frame: ventral = −z, midline y = 0).

    Parameters
    ----------
    half_width : float
        |y| (µm) within which undeformed points count as on the midline.
    ap_fraction : float
        Central fraction of the a-p length considered (the poles are excluded).

    Returns
    -------
    dict
        ``max_inward`` (µm, ≥ 0: largest inward normal displacement on the midline),
        ``median_normal`` (µm, signed), ``n_points``.
    """
    d = normal_displacement(reference, deformed_coeffs)
    x, y, z = d["verts"].T
    centre = 0.5 * (x.max() + x.min())
    half_length = 0.5 * ap_fraction * (x.max() - x.min())
    on_midline = (np.abs(y) < half_width) & (z < 0) & (np.abs(x - centre) < half_length)
    un = d["normal_displacement"][on_midline]
    return {
        "max_inward": float(max(-un.min(), 0.0)),
        "median_normal": float(np.median(un)),
        "n_points": int(on_midline.sum()),
    }


def plot_cross_sections(
    reference: SHShape,
    deformed: dict[str, NDArray[np.float64]],
    path: str | Path,
    *,
    fractions: tuple[float, ...] = (0.3, 0.5, 0.7),
    slab: float = 1.5,
) -> Path:
    """Transverse cross-sections (y–z, at a-p fractions) of the undeformed and deformed shells.

    Material points within ``slab`` µm of each plane x = x0 of the *undeformed* shape are
    followed to their deformed positions, so a furrow shows as the ventral points moving in.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = normal_displacement(reference, reference.coeffs)
    x = base["verts"][:, 0]
    x0s = [x.min() + f * (x.max() - x.min()) for f in fractions]
    fig, axes = plt.subplots(1, len(x0s), figsize=(4.2 * len(x0s), 4.2), squeeze=False)
    moved = {name: SHShape(c).positions(base["theta"], base["phi"]) for name, c in deformed.items()}
    for ax, x0, frac in zip(axes[0], x0s, fractions, strict=True):
        sel = np.abs(x - x0) < slab
        ax.scatter(base["verts"][sel, 1], base["verts"][sel, 2], s=2, c="0.6", label="undeformed")
        for name, points in moved.items():
            ax.scatter(points[sel, 1], points[sel, 2], s=2, label=name)
        ax.set_aspect("equal")
        ax.set_title(f"a-p fraction {frac:.1f} (x = {x0:.0f} um)")
        ax.set_xlabel("y (l-r, um)")
        ax.set_ylabel("z (d-v, um; ventral down)")
    axes[0][0].legend(markerscale=4, fontsize=8, loc="upper right")
    return save_figure(fig, path, tight_layout=True, dpi=110)
