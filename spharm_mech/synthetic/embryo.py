"""A deterministic synthetic fly blastoderm: the embedded default for demo and tests.

An egg-shaped SH outline in the canonical frame (x a-p with anterior at −x,
y l-r, z d-v with ventral at −z), about 460 × 176 × 184 µm, a-p asymmetric
(``C^x_20``) and dorsally flattened (``C^z_20``) as described in
Supplementary Note 7; ~6,000 nuclei spread over it with a minimum spacing
(Poisson-disk thinning, like real nuclei); and smooth gene fields placed where
the biology puts them: sna/twi in a ventral band, hkb at both poles, dl as a
ventral-high gradient, Dfd an anterior stripe, eve and ftz seven pair-rule
stripes each (ftz offset by half a period).

Gene patterns are defined as functions of the canonical a-p fraction
``s ∈ [0, 1]`` (0 = anterior pole) and the angle ``α ∈ [0, π]`` from the
ventral midline, so nuclei values and SH fields come from the same functions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from spharm_mech.conventions import CANONICAL_AXES, coefficient_index
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.mesh import face_areas
from spharm_mech.surface.shape import SHShape
from spharm_mech.surface.triangulate import icosphere, unit_vectors_to_angles
from spharm_mech.synthetic.config import SyntheticConfig

GENES = ("sna", "twi", "hkb", "dl", "Dfd", "eve", "ftz")
_SQRT3 = np.sqrt(3.0)


@dataclass(frozen=True)
class SyntheticEmbryo:
    """Output of :func:`synthetic_embryo`.

    Attributes
    ----------
    shape : SHShape
        Outline and gene fields (canonical frame, µm).
    nuclei : pandas.DataFrame
        Columns ``x, y, z`` (µm) and one column per gene (values in [0, 1]).
    """

    shape: SHShape
    nuclei: pd.DataFrame


def egg_outline(
    lmax: int = 36,
    *,
    half_length: float = 230.0,
    half_width_lr: float = 88.0,
    half_width_dv: float = 92.0,
    ap_asymmetry: float = -9.0,
    dv_asymmetry: float = 7.0,
    pole_taper: float = -4.0,
) -> NDArray[np.float64]:
    """Coordinate coefficients ``((lmax+1)², 3)`` of an egg-shaped outline (µm).

    The L = 1 coefficients set the half-axes; ``ap_asymmetry`` is ``C^x_20``
    (a blunter posterior), ``dv_asymmetry`` ``C^z_20`` (a flatter dorsal side),
    ``pole_taper`` ``C^x_30``.
    """
    c = np.zeros(((lmax + 1) ** 2, 3))
    c[coefficient_index(1, 0), 0] = half_length / _SQRT3
    c[coefficient_index(1, -1), 1] = half_width_lr / _SQRT3
    c[coefficient_index(1, 1), 2] = half_width_dv / _SQRT3
    c[coefficient_index(2, 0), 0] = ap_asymmetry
    c[coefficient_index(2, 0), 2] = dv_asymmetry
    c[coefficient_index(3, 0), 0] = pole_taper
    return c


def _logistic(t: NDArray) -> NDArray:
    return 0.5 * (1.0 + np.tanh(0.5 * t))


def gene_patterns(
    position: NDArray[np.float64], x_range: tuple[float, float]
) -> dict[str, NDArray[np.float64]]:
    """Gene values in [0, 1] at canonical positions.

    Parameters
    ----------
    position : (..., 3) float
        Points on the outline (µm, canonical frame).
    x_range : (float, float)
        a-p extent (anterior pole x, posterior pole x).

    Returns
    -------
    dict of str to (...) float
    """
    x, y, z = position[..., 0], position[..., 1], position[..., 2]
    s = (x - x_range[0]) / (x_range[1] - x_range[0])
    alpha = np.arccos(np.clip(-z / np.maximum(np.hypot(y, z), 1e-12), -1.0, 1.0))
    pi = np.pi

    def band(half_angle: float, s0: float, s1: float) -> NDArray:
        return (
            _logistic((half_angle - alpha) / (0.04 * pi))
            * _logistic((s - s0) / 0.02)
            * _logistic((s1 - s) / 0.02)
        )

    def stripes(first: float) -> NDArray:
        centres = first + 0.075 * np.arange(7)
        return np.exp(-(((s[..., None] - centres) / 0.016) ** 2)).sum(axis=-1)

    patterns = {
        "sna": band(0.26 * pi, 0.14, 0.86),
        "twi": band(0.30 * pi, 0.10, 0.90),
        "hkb": np.exp(-((s / 0.07) ** 2)) + np.exp(-(((1.0 - s) / 0.09) ** 2)),
        "dl": np.exp(-((alpha / (0.33 * pi)) ** 2)),
        "Dfd": np.exp(-(((s - 0.30) / 0.025) ** 2))
        * (0.6 + 0.4 * _logistic((alpha - 0.3 * pi) / 0.3)),
        "eve": stripes(0.34),
        "ftz": stripes(0.34 + 0.0375),
    }
    return {k: np.clip(v, 0.0, 1.0) for k, v in patterns.items()}


def _poisson_disk_on_shape(
    shape: SHShape, n_target: int, rng: np.random.Generator
) -> tuple[NDArray, NDArray, NDArray]:
    """~n_target points on the SH surface with a minimum spacing, as (θ, φ, xyz)."""
    tri = shape.triangulate(level=5)
    tri_area = face_areas(tri.verts, tri.faces)
    total_area = tri_area.sum()
    n_candidates = 5 * n_target
    pick = rng.choice(len(tri_area), size=n_candidates, p=tri_area / total_area)
    r1, r2 = rng.random(n_candidates), rng.random(n_candidates)
    flip = r1 + r2 > 1.0
    r1, r2 = np.where(flip, 1.0 - r1, r1), np.where(flip, 1.0 - r2, r2)
    sphere, _ = icosphere(5)
    corners = sphere[tri.faces[pick]]
    u = corners[:, 0] + r1[:, None] * (corners[:, 1] - corners[:, 0])
    u += r2[:, None] * (corners[:, 2] - corners[:, 0])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    theta, phi = unit_vectors_to_angles(u)
    xyz = shape.positions(theta, phi)
    # Poisson-disk thinning: hexagonal packing at n_target points has spacing ≈ 1.07·sqrt(A/N)
    radius = 0.72 * np.sqrt(total_area / n_target)
    neighbours = cKDTree(xyz).query_ball_point(xyz, r=radius)
    keep = np.zeros(n_candidates, dtype=bool)
    blocked = np.zeros(n_candidates, dtype=bool)
    for i in range(n_candidates):  # sequential by nature (greedy dart throwing), not a hot path
        if not blocked[i]:
            keep[i] = True
            blocked[neighbours[i]] = True
    idx = np.flatnonzero(keep)
    if idx.size > n_target:
        idx = np.sort(rng.choice(idx, size=n_target, replace=False))
    return theta[idx], phi[idx], xyz[idx]


def synthetic_embryo(
    *,
    lmax: int = SyntheticConfig.lmax,
    n_nuclei: int = SyntheticConfig.n_nuclei,
    seed: int = SyntheticConfig.seed,
    noise: float = SyntheticConfig.noise,
) -> SyntheticEmbryo:
    """Build the synthetic embryo.

    Parameters
    ----------
    lmax : int
        Degree of the SH outline and fields.
    n_nuclei : int
        Target number of nuclei (the result has at most this many, usually ~97 %).
    seed : int
        Seed of the random generator (same seed → identical output).
    noise : float
        Standard deviation of the multiplicative-free additive noise on nucleus gene
        values (clipped to [0, 1]).

    Returns
    -------
    SyntheticEmbryo
    """
    rng = np.random.default_rng(seed)
    outline = SHShape(egg_outline(lmax))
    grid = SHGrid(lmax)
    position = grid.synthesize(outline.coeffs)
    x_range = (float(position[..., 0].min()), float(position[..., 0].max()))
    fields = {
        name: grid.analyze(values) for name, values in gene_patterns(position, x_range).items()
    }
    metadata = {
        "frame": dict(CANONICAL_AXES),
        "frame_note": "canonical (x a-p, y l-r, z d-v); anterior at -x, ventral at -z",
        "provenance": {
            "generator": "spharm_mech.synthetic.synthetic_embryo",
            "seed": seed,
            "lmax": lmax,
            "n_nuclei": n_nuclei,
            "synthetic": True,
        },
    }
    shape = SHShape(outline.coeffs, fields, metadata)
    _, _, xyz = _poisson_disk_on_shape(outline, n_nuclei, rng)
    genes = gene_patterns(xyz, x_range)
    table = pd.DataFrame(xyz, columns=["x", "y", "z"])
    for name in GENES:
        table[name] = np.clip(genes[name] + rng.normal(0.0, noise, size=len(xyz)), 0.0, 1.0)
    return SyntheticEmbryo(shape, table)
