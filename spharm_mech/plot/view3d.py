"""3D view of an SH embryo coloured by a field (matplotlib Poly3DCollection, PNG)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.io.figures import save_figure
from spharm_mech.surface.shape import SHShape

#: (title, elevation, azimuth) of the default panels; in the canonical frame
#: they look along +y (from the −y side), from below (the ventral side, −z), and obliquely.
DEFAULT_VIEWS = (("lateral", 0.0, -90.0), ("ventral", -90.0, -90.0), ("oblique", 25.0, -60.0))


def vertex_values(shape: SHShape, name: str, theta: NDArray, phi: NDArray) -> NDArray:
    """A field (or ``mean_curvature``/``gaussian_curvature``/``x``/``y``/``z``) at (θ, φ)."""
    if name in shape.fields:
        return shape.field_values(name, theta, phi)
    if name in ("x", "y", "z"):
        return shape.positions(theta, phi)[:, "xyz".index(name)]
    if name in ("mean_curvature", "gaussian_curvature"):
        return shape.local_geometry_at(theta, phi)[name]
    raise KeyError(f"no field {name!r}; fields are {shape.field_names}")


def draw_shaded(
    ax,
    verts: NDArray[np.float64],
    faces: NDArray[np.int64],
    face_colours: NDArray[np.float64],
    elev: float,
    azim: float,
    *,
    seamless: bool = False,
) -> None:
    """Draw a triangle mesh on a 3D axis, Lambert-shaded by a headlight, in true proportions.

    Parameters
    ----------
    ax : matplotlib 3D axis
    verts : (V, 3) float
        Vertex positions (µm).
    faces : (F, 3) int
    face_colours : (F, 4) float
        RGBA per face before shading.
    elev, azim : float
        View (degrees, matplotlib ``view_init``); the light comes from the viewer.
    seamless : bool
        Draw edges in the face colour, which hides the anti-aliasing seams between faces.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    corners = verts[faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    # Lambert shading with a headlight: light along the viewing direction, so curvature reads
    e, a = np.radians(elev), np.radians(azim)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    shade = 0.35 + 0.65 * np.clip(normals @ eye, 0.0, 1.0)
    colours = np.array(face_colours, dtype=float)
    colours[:, :3] *= shade[:, None]
    if seamless:
        edges = {"edgecolors": colours, "linewidths": 0.2, "antialiased": False}
    else:
        edges = {"edgecolors": "none", "linewidths": 0}
    ax.add_collection3d(Poly3DCollection(corners, facecolors=colours, **edges))
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    for setter, a_, b_ in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo, hi, strict=True):
        setter(a_, b_)
    ax.set_box_aspect(hi - lo)  # true proportions, µm equal on all axes
    ax.view_init(elev=elev, azim=azim)
    ax.set_axis_off()  # the tick labels of a 3D box only clutter an orthographic-ish view


def plot_embryo_3d(
    shape: SHShape,
    name: str,
    path: str | os.PathLike,
    *,
    level: int = 4,
    views=DEFAULT_VIEWS,
    cmap: str = "viridis",
) -> Path:
    """Shaded 3D views of the outline, faces coloured by field ``name``.

    Parameters
    ----------
    shape : SHShape
    name : str
        Field to colour by (or a derived quantity, see :func:`vertex_values`).
    path : path-like
        Output PNG.
    level : int
        Icosphere level of the triangulation (4 → 5,120 triangles).
    views : sequence of (title, elevation, azimuth)
    cmap : str
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import colors

    tri = SHShape(shape.coeffs).triangulate(level)
    verts, faces = tri.verts, tri.faces
    values = vertex_values(shape, name, tri.theta, tri.phi)
    face_values = values[faces].mean(axis=1)
    norm = colors.Normalize(vmin=float(values.min()), vmax=float(values.max()))
    base = plt.get_cmap(cmap)(norm(face_values))
    lo, hi = verts.min(axis=0), verts.max(axis=0)

    fig = plt.figure(figsize=(4.6 * len(views) + 0.8, 3.6), dpi=130)
    for i, (title, elev, azim) in enumerate(views):
        ax = fig.add_subplot(1, len(views), i + 1, projection="3d")
        draw_shaded(ax, verts, faces, base, elev, azim)
        ax.set_title(f"{title} (elev {elev:.0f}°, azim {azim:.0f}°)", fontsize=9)
    mappable = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(mappable, ax=fig.axes, shrink=0.6, fraction=0.02, pad=0.01, label=name)
    extent = hi - lo
    fig.suptitle(
        f"{name}; outline {extent[0]:.0f} × {extent[1]:.0f} × {extent[2]:.0f} µm (x × y × z)",
        fontsize=10,
    )
    return save_figure(fig, path, bbox_inches="tight")


__all__ = ["DEFAULT_VIEWS", "draw_shaded", "plot_embryo_3d", "vertex_values"]
