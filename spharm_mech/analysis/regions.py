"""Embryo coordinates, the tangent frame for flow directions, and analysis regions (Fig. 3b).

Canonical frame (:mod:`spharm_mech.conventions`): x a-p with anterior at −x,
y l-r, z d-v with ventral at −z. On that frame we define

* the a-p fraction ``s = (x − x_min) / (x_max − x_min)`` ∈ [0, 1], 0 at the
  anterior pole, 1 at the posterior pole (extent of the outline's own x);
* the d-v angle ``α`` ∈ [0°, 180°] around the a-p axis, measured from the
  ventral midline (0°) over either flank to the dorsal midline (180°):
  ``α = atan2(|y|, −z)``; left and right flanks are pooled, as the
  simulation is mirror symmetric;
* a local tangent frame ``(e_ap, e_dv, n)`` per point: ``e_ap`` the
  posterior direction (+x) projected into the tangent plane, ``e_dv`` the
  in-plane direction of increasing α (towards the dorsal midline), so a flow
  angle ``ψ = atan2(v·e_dv, v·e_ap)`` reads 0° posterior-ward, +90°
  dorsal-ward, −90° ventral-ward (towards the furrow), ±180° anterior-ward.
  Near the poles, where +x is almost normal, ``e_dv`` is global dorsal (+z)
  projected into the plane and ``e_ap = e_dv × n``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from spharm_mech.errors import InputError

#: |+x projected into the tangent plane| below which the pole frame is used.
POLE_FRAME_THRESHOLD = 0.3


@dataclass(frozen=True)
class Region:
    """A region of the embryo in canonical coordinates.

    Parameters
    ----------
    name : str
    ap_range : (float, float)
        Range of the a-p fraction s (0 anterior pole, 1 posterior pole).
    dv_range : (float, float)
        Range of the d-v angle α in degrees (0 ventral midline, 180 dorsal midline).
    """

    name: str
    ap_range: tuple[float, float]
    dv_range: tuple[float, float] = (0.0, 180.0)

    def __post_init__(self) -> None:
        lo, hi = self.ap_range
        if not 0.0 <= lo < hi <= 1.0:
            raise InputError(f"region {self.name!r}: ap_range must satisfy 0 <= lo < hi <= 1")
        lo, hi = self.dv_range
        if not 0.0 <= lo < hi <= 180.0:
            raise InputError(f"region {self.name!r}: dv_range must satisfy 0 <= lo < hi <= 180")

    def contains(self, s: NDArray, alpha: NDArray) -> NDArray[np.bool_]:
        """Mask of points with a-p fraction ``s`` and d-v angle ``alpha`` (deg) inside."""
        return (
            (s >= self.ap_range[0])
            & (s <= self.ap_range[1])
            & (alpha >= self.dv_range[0])
            & (alpha <= self.dv_range[1])
        )

    @classmethod
    def from_dict(cls, data: Mapping) -> Region:
        """From ``{"name", "ap_range", "dv_range"}``; bad keys are an :class:`InputError`."""
        unknown = set(data) - {"name", "ap_range", "dv_range"}
        if unknown or "name" not in data or "ap_range" not in data:
            raise InputError(f"region {dict(data)}: needs name, ap_range[, dv_range]")
        return cls(
            str(data["name"]),
            tuple(float(v) for v in data["ap_range"]),
            tuple(float(v) for v in data.get("dv_range", (0.0, 180.0))),
        )


#: The three regions of Fig. 3b with striking directed flows (our reading of the figure).
DEFAULT_REGIONS: tuple[Region, ...] = (
    Region("lateral-anterior", (0.10, 0.40), (60.0, 130.0)),
    Region("ventro-lateral", (0.35, 0.75), (25.0, 80.0)),
    Region("posterior", (0.85, 1.0), (0.0, 180.0)),
)


def regions_from_config(data: Sequence[Mapping] | None) -> tuple[Region, ...]:
    """Regions from a list of mappings (None → :data:`DEFAULT_REGIONS`)."""
    if not data:
        return DEFAULT_REGIONS
    return tuple(Region.from_dict(d) for d in data)


@dataclass(frozen=True)
class EmbryoCoordinates:
    """Canonical coordinates of points; ``(N,)`` arrays.

    Attributes
    ----------
    s : a-p fraction (0 anterior, 1 posterior).
    alpha : d-v angle (deg, 0 ventral midline … 180 dorsal midline).
    side : +1 right (y ≥ 0), −1 left.
    """

    s: NDArray[np.float64]
    alpha: NDArray[np.float64]
    side: NDArray[np.float64]


def embryo_coordinates(
    points: NDArray[np.float64], x_extent: tuple[float, float]
) -> EmbryoCoordinates:
    """a-p fraction and d-v angle of canonical points ``(N, 3)`` (µm).

    Parameters
    ----------
    points : (N, 3) float
    x_extent : (float, float)
        ``(x_min, x_max)`` of the outline (e.g. of its triangulation).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    x0, x1 = x_extent
    s = np.clip((points[:, 0] - x0) / (x1 - x0), 0.0, 1.0)
    alpha = np.degrees(np.arctan2(np.abs(points[:, 1]), -points[:, 2]))
    side = np.where(points[:, 1] >= 0.0, 1.0, -1.0)
    return EmbryoCoordinates(s, alpha, side)


def _unit(v: NDArray) -> NDArray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def tangent_frame(
    points: NDArray[np.float64], normals: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The local embryo frame ``(e_ap, e_dv)`` (each ``(N, 3)``) of the module docstring.

    Parameters
    ----------
    points : (N, 3) float
        Canonical positions (µm).
    normals : (N, 3) float
        Unit outward normals there.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    normals = np.asarray(normals, dtype=float).reshape(-1, 3)

    def proj(v: NDArray) -> NDArray:
        return v - np.einsum("nk,nk->n", v, normals)[:, None] * normals

    x_hat = np.broadcast_to([1.0, 0.0, 0.0], points.shape)
    px = proj(x_hat)
    tx = np.linalg.norm(px, axis=1)
    e_ap = _unit(px)
    side = np.where(points[:, 1] >= 0.0, 1.0, -1.0)
    rho = np.hypot(points[:, 1], points[:, 2])
    rho = np.where(rho > 0, rho, 1.0)
    circ = np.column_stack([np.zeros(len(points)), -side * points[:, 2], np.abs(points[:, 1])])
    circ /= rho[:, None]
    e_dv = np.cross(normals, e_ap)
    e_dv *= np.where(np.einsum("nk,nk->n", e_dv, circ) < 0, -1.0, 1.0)[:, None]
    pole = tx < POLE_FRAME_THRESHOLD
    if pole.any():
        z_hat = np.broadcast_to([0.0, 0.0, 1.0], (int(pole.sum()), 3))
        n_p = normals[pole]
        dv_p = _unit(z_hat - np.einsum("nk,nk->n", z_hat, n_p)[:, None] * n_p)
        e_dv[pole] = dv_p
        e_ap[pole] = np.cross(dv_p, n_p)
    return e_ap, e_dv


def flow_angles(
    vectors: NDArray[np.float64], e_ap: NDArray[np.float64], e_dv: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Flow angle ψ (deg, (−180, 180]) of tangent vectors ``(N, 3)`` in the embryo frame."""
    return np.degrees(
        np.arctan2(np.einsum("nk,nk->n", vectors, e_dv), np.einsum("nk,nk->n", vectors, e_ap))
    )


def region_masks(
    coords: EmbryoCoordinates, regions: Sequence[Region] = DEFAULT_REGIONS
) -> dict[str, NDArray[np.bool_]]:
    """``{"all": all points, region.name: mask}`` for each region."""
    out = {"all": np.ones(coords.s.shape, dtype=bool)}
    for region in regions:
        out[region.name] = region.contains(coords.s, coords.alpha)
    return out
