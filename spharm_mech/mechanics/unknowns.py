"""The unknowns of a solve: which SH coefficients the optimiser moves (docs/architecture.md,
"Mechanics"), and the map between the free vector and full coefficient arrays."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from spharm_mech.sh.basis import degree_order
from spharm_mech.surface.align import mirror_mask


class FreeCoefficients:
    """Which coefficients the optimiser moves, and the map to full coefficient arrays.

    Parameters
    ----------
    base : (ncoef, 3) float
        Full coefficients; entries that are not free keep these values.
    lmax_fit : int, optional
        Highest degree that is free (default: all).
    mirror : bool
        Keep only the sagittal-mirror-symmetric coefficients free (canonical frame),
        the others fixed at their (zero, for a symmetric start) base values.

    Notes
    -----
    The translation ``c₀₀`` is never free: with it free the volume drifts through
    quadrature error and the shape can wander off (defect 3 of the original).
    """

    def __init__(
        self, base: NDArray[np.float64], *, lmax_fit: int | None = None, mirror: bool = False
    ):
        self.base = np.array(base, dtype=float)
        lmax = int(round(np.sqrt(self.base.shape[0]))) - 1
        degree, _ = degree_order(lmax)
        mask = np.repeat((degree >= 1)[:, None], 3, axis=1)
        if lmax_fit is not None:
            mask &= (degree <= lmax_fit)[:, None]
        if mirror:
            keep = mirror_mask(lmax)
            mask &= keep
            self.base = np.where(keep, self.base, 0.0)  # a mirror-symmetric start
        self.mask = mask
        self.mirror = mirror

    @property
    def size(self) -> int:
        """Number of free coefficients."""
        return int(self.mask.sum())

    def full(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Full ``(ncoef, 3)`` coefficients from the free vector ``x``."""
        out = self.base.copy()
        out[self.mask] = x
        return out

    def free(self, coeffs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Free vector of full coefficients."""
        return np.asarray(coeffs)[self.mask].copy()

    def restrict(self, gradient: NDArray[np.float64]) -> NDArray[np.float64]:
        """Gradient w.r.t. the free vector from a full-coefficient gradient."""
        return gradient[self.mask]
