"""Ring triangulations of SH shapes: rows of constant θ, synthesised row by row.

The vertices sit on rows of constant polar angle, uniformly spaced in θ with
a single vertex at each pole, and each row holds a number of vertices
proportional to ``sin θ`` (a "reduced" latitude–longitude grid). They are
spread over the parameter sphere about as evenly as an icosphere's, with the
same mean edge length for the same ``level``; consecutive rows are zipped
into triangles.

The vertex positions are the exact series values: one Legendre table per
*row* (``O(rows·Lmax²)``) and a Fourier sum per vertex (``O(V·Lmax)``),
instead of the Legendre table per *vertex* (``O(V·Lmax²)``) of
:meth:`SHShape.triangulate <spharm_mech.surface.shape.SHShape.triangulate>`.
At Lmax = 36 and level 6 (~41,000 vertices) this is ~20x faster, which is
what makes projecting 10⁵ tracked points onto an outline cheap
(:func:`spharm_mech.analysis.flow.project_to_surface`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.conventions import lmax_from_count
from spharm_mech.sh.basis import legendre
from spharm_mech.sh.transform import split_cos_sin
from spharm_mech.surface.shape import SHShape, Triangulation
from spharm_mech.surface.triangulate import angles_to_unit_vectors


def icosphere_spacing(level: int) -> float:
    """Mean edge length (rad) of a unit icosphere of ``level`` (``10·4^level + 2`` vertices).

    An equilateral triangulation of the unit sphere with ``V`` vertices has
    area ``4π/V = (√3/2) h²`` per vertex, so ``h = sqrt(8π / (√3 V))``.
    """
    n_verts = 10 * 4**level + 2
    return float(np.sqrt(8.0 * np.pi / (np.sqrt(3.0) * n_verts)))


def ring_layout(spacing: float) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray]:
    """Rows of a ring mesh with edge length ``spacing`` (rad) on the unit sphere.

    Returns
    -------
    theta_rows : (R,) float
        Polar angle of each row, ``0`` and ``π`` included (one vertex each).
    counts : (R,) int
        Vertices per row, ``≈ 2π sin θ / spacing`` (at least 3 off the poles).
    offsets : (R,) float
        Azimuthal offset of each row in units of its own step (0 or ½,
        alternating, so that the triangles between equal rows are near equilateral).
    """
    if not spacing > 0:
        raise ValueError(f"spacing must be > 0, got {spacing}")
    n_rows = max(2, int(round(np.pi / (spacing * np.sqrt(3.0) / 2.0))))
    theta_rows = np.pi * np.arange(n_rows + 1) / n_rows
    counts = np.maximum(3, np.round(2.0 * np.pi * np.sin(theta_rows) / spacing)).astype(np.int64)
    counts[[0, -1]] = 1
    offsets = 0.5 * (np.arange(n_rows + 1) % 2)
    offsets[[0, -1]] = 0.0
    return theta_rows, counts, offsets


def _zip_rings(start_a: int, m: int, off_a: float, start_b: int, n: int, off_b: float) -> NDArray:
    """Triangles ``(m + n, 3)`` between ring A (m vertices) and ring B (n vertices).

    A merge of the two rings' edges by their midpoint angles: each edge of one
    ring is joined to the vertex of the other ring that is current when the
    edge comes up in the merge (the nearest one in azimuth). Ties go to A
    first, so both rings see the same order and the strip has no gap or overlap.
    """
    mid_a = (np.arange(m) + off_a + 0.5) / m  # in turns, within (0, 1]
    mid_b = (np.arange(n) + off_b + 0.5) / n
    b_of_a = np.searchsorted(mid_b, mid_a, side="left") % n
    a_of_b = np.searchsorted(mid_a, mid_b, side="right") % m
    ia = np.arange(m)
    ib = np.arange(n)
    tri_a = np.column_stack([start_a + ia, start_a + (ia + 1) % m, start_b + b_of_a])
    tri_b = np.column_stack([start_b + (ib + 1) % n, start_b + ib, start_a + a_of_b])
    return np.concatenate([tri_a, tri_b])


def ring_values(
    coeffs: NDArray[np.float64],
    theta_rows: NDArray[np.float64],
    counts: NDArray[np.int64],
    offsets: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Exact values of SH series at the vertices of a ring layout (:func:`ring_layout`).

    Row ``r`` holds ``counts[r]`` vertices at ``φ_i = 2π (i + offsets[r]) / counts[r]``.
    Per row the series is ``Σ_K a_K(θ_r) cos Kφ + b_K(θ_r) sin Kφ`` (one Legendre
    product per row); rows with more than ``2·Lmax`` vertices sum it by an inverse
    real FFT of the row's own length, shorter ones (near the poles) directly.

    Parameters
    ----------
    coeffs : (ncoef, ...) float
    theta_rows, counts, offsets : (R,) arrays
        As returned by :func:`ring_layout`.

    Returns
    -------
    (sum(counts), ...) float
        Rows one after another, θ increasing.
    """
    import scipy.fft

    coeffs = np.asarray(coeffs, dtype=float)
    flat = coeffs.reshape(coeffs.shape[0], -1)
    lmax = lmax_from_count(flat.shape[0])
    cos_part, sin_part = split_cos_sin(flat, lmax)  # (K, L, F)
    p = legendre(lmax, np.cos(theta_rows), sin_theta=np.sin(theta_rows))[0]  # (R, L, K)
    ab = np.einsum("rlk,klf->rkf", p, cos_part) - 1j * np.einsum("rlk,klf->rkf", p, sin_part)
    orders = np.arange(lmax + 1)
    out = np.empty((int(counts.sum()), flat.shape[1]))
    start = 0
    for r, n in enumerate(counts):
        n = int(n)
        # f(φ) = Re Σ_K (a_K − i b_K) e^{iKφ};  φ_i = 2π(i + o)/n
        c = ab[r] * np.exp(2j * np.pi * orders * offsets[r] / n)[:, None]  # (K, F)
        if n > 2 * lmax:
            spectrum = np.zeros((n // 2 + 1, flat.shape[1]), dtype=complex)
            spectrum[: lmax + 1] = 0.5 * n * c
            spectrum[0] = n * c[0].real
            out[start : start + n] = scipy.fft.irfft(spectrum, n=n, axis=0)
        else:
            phase = np.exp(2j * np.pi * np.outer(np.arange(n), orders) / n)  # (n, K)
            out[start : start + n] = (phase @ c).real
        start += n
    return out.reshape(out.shape[0], *coeffs.shape[1:])


def ring_triangulation(
    shape: SHShape, level: int = 5, *, spacing: float | None = None
) -> Triangulation:
    """Surface mesh on a ring layout of the parameter sphere, faces outward.

    Parameters
    ----------
    shape : SHShape
        Coordinates and fields (every field is evaluated at the vertices).
    level : int
        Resolution: the same mean edge length on the parameter sphere as the
        icosphere of this level (6 → ~41,000 vertices, ~82,000 triangles).
    spacing : float, optional
        Edge length (rad) on the parameter sphere; overrides ``level``.

    Returns
    -------
    Triangulation
        Vertices sorted by row (θ increasing, φ in [0, 2π)); ``theta``/``phi``
        are their exact parameter angles.
    """
    theta_rows, counts, offsets = ring_layout(spacing or icosphere_spacing(level))
    starts = np.r_[0, np.cumsum(counts)[:-1]]
    row = np.repeat(np.arange(counts.size), counts)
    local = np.arange(row.size) - starts[row]
    phi = 2.0 * np.pi * (local + offsets[row]) / counts[row]
    theta = theta_rows[row]
    faces = np.concatenate(
        [
            _zip_rings(
                starts[j], counts[j], offsets[j], starts[j + 1], counts[j + 1], offsets[j + 1]
            )
            for j in range(counts.size - 1)
        ]
    )
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])]
    faces = faces[(faces[:, 0] != faces[:, 2])]
    # counter-clockwise seen from outside the parameter sphere ...
    u = angles_to_unit_vectors(theta, phi)
    triple = np.einsum("ij,ij->i", u[faces[:, 0]], np.cross(u[faces[:, 1]], u[faces[:, 2]]))
    faces[triple < 0] = faces[triple < 0][:, ::-1]
    values = ring_values(shape.all_coefficients(), theta_rows, counts, offsets)
    verts = values[:, :3]
    # ... and outward on the surface (a left-handed parameterisation flips them all)
    signed = np.einsum(
        "ij,ij->i", verts[faces[:, 0]], np.cross(verts[faces[:, 1]], verts[faces[:, 2]])
    ).sum()
    if signed < 0:
        faces = faces[:, ::-1]
    point_fields = {name: values[:, 3 + i] for i, name in enumerate(shape.fields)}
    return Triangulation(verts, np.ascontiguousarray(faces), theta, phi, point_fields)


__all__ = ["icosphere_spacing", "ring_layout", "ring_triangulation", "ring_values"]
