"""The SH shape: coordinates x, y, z plus named scalar fields, as SH coefficients."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from spharm_mech.conventions import lmax_from_count, n_coefficients
from spharm_mech.sh.transform import SHGrid, evaluate, evaluate_many
from spharm_mech.surface.geometry import (
    SurfaceGeometry,
    converged_measures,
    local_geometry,
    surface_geometry,
)
from spharm_mech.surface.triangulate import icosphere, unit_vectors_to_angles


@dataclass
class SHShape:
    """A genus-0 surface and fields on it, in the project's SH convention.

    Parameters
    ----------
    coeffs : ((Lmax+1)², 3) float
        Coefficients of x, y, z (µm), row index ``L² + L + K``.
    fields : mapping of str to ((Lmax+1)²,) float
        Scalar fields (gene expression, activity, ...) on the same basis.
    metadata : dict
        Units, frame, provenance; written to the JSON sidecar.
    """

    coeffs: NDArray[np.float64]
    fields: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.coeffs = np.array(self.coeffs, dtype=float)
        if self.coeffs.ndim != 2 or self.coeffs.shape[1] != 3:
            raise ValueError(f"coeffs must be (ncoef, 3), got {self.coeffs.shape}")
        lmax_from_count(self.coeffs.shape[0])
        fields = {}
        for name, values in dict(self.fields).items():
            values = np.array(values, dtype=float)
            if values.shape != (self.coeffs.shape[0],):
                raise ValueError(
                    f"field {name!r} has shape {values.shape}, expected ({self.coeffs.shape[0]},)"
                )
            fields[name] = values
        self.fields = fields

    # -- basic properties --------------------------------------------------------
    @property
    def lmax(self) -> int:
        """Degree of the series."""
        return lmax_from_count(self.coeffs.shape[0])

    @property
    def field_names(self) -> list[str]:
        """Names of the scalar fields, in file order."""
        return list(self.fields)

    def all_coefficients(self) -> NDArray[np.float64]:
        """``(ncoef, 3 + n_fields)`` array: x, y, z then the fields in order."""
        return np.column_stack([self.coeffs, *self.fields.values()]) if self.fields else self.coeffs

    def copy(self, **changes) -> SHShape:
        """A deep copy, optionally with attributes replaced."""
        base = {
            "coeffs": self.coeffs.copy(),
            "fields": {k: v.copy() for k, v in self.fields.items()},
            "metadata": dict(self.metadata),
        }
        base.update(changes)
        return replace(self, **base)

    def with_fields(self, fields: Mapping[str, NDArray[np.float64]]) -> SHShape:
        """A copy with ``fields`` added (or replaced)."""
        return self.copy(fields={**self.fields, **fields})

    def truncate(self, lmax: int) -> SHShape:
        """The series truncated (or zero-padded) to degree ``lmax``."""
        if lmax < 0:
            raise ValueError(f"lmax must be >= 0, got {lmax}")
        n_new = n_coefficients(lmax)

        def cut(a: NDArray) -> NDArray:
            if a.shape[0] >= n_new:
                return a[:n_new].copy()
            return np.concatenate([a, np.zeros((n_new - a.shape[0], *a.shape[1:]))])

        return self.copy(
            coeffs=cut(self.coeffs), fields={k: cut(v) for k, v in self.fields.items()}
        )

    # -- evaluation ----------------------------------------------------------------
    def grid(self, oversampling: float | None = None) -> SHGrid:
        """A quadrature grid sized for this shape (cached per size)."""
        if oversampling is None:
            return default_grid(self.lmax)
        return SHGrid(self.lmax, oversampling=oversampling)

    def geometry(self, grid: SHGrid | None = None) -> SurfaceGeometry:
        """Differential geometry on ``grid`` (default: :func:`default_grid`)."""
        return surface_geometry(self.coeffs, grid or self.grid())

    def measure(self, grid: SHGrid | None = None) -> dict:
        """Integral measures (area, volume, curvature integrals) plus ``lmax`` and ``fields``."""
        out = {"lmax": self.lmax, "fields": self.field_names}
        out.update(self.geometry(grid).measures())
        return out

    def measure_converged(self, **options) -> dict:
        """:meth:`measure` on a grid refined until the measures converge.

        Keyword arguments go to :func:`~spharm_mech.surface.geometry.converged_measures`
        (``rtol``, ``oversampling``, ``max_theta``); the result has a ``quadrature`` entry
        with the grid used (``n_theta``, ``n_phi``, ``oversampling``) and whether, and why
        not, the measures converged.
        """
        result = converged_measures(self.coeffs, self.lmax, **options)
        return {
            "lmax": self.lmax,
            "fields": self.field_names,
            **result.measures,
            "quadrature": result.quadrature(),
        }

    def positions(self, theta: NDArray, phi: NDArray) -> NDArray[np.float64]:
        """Surface points ``(N, 3)`` at parameter angles θ, φ ``(N,)`` (radians)."""
        return evaluate(self.coeffs, theta, phi)

    def local_geometry_at(self, theta: NDArray, phi: NDArray) -> dict[str, NDArray[np.float64]]:
        """Normals, fundamental forms and curvatures at arbitrary (θ, φ) ``(N,)``.

        Points within 1e-6 rad of a pole are nudged off it, where ``S_φ`` vanishes
        (curvature is continuous there, so the error is O(1e-6)).
        """
        theta = np.clip(np.ravel(theta), _POLE_NUDGE, np.pi - _POLE_NUDGE)
        phi = np.ravel(phi)
        orientation = self.geometry().orientation
        d = evaluate_many(self.coeffs, theta, phi, ("theta", "phi", "theta2", "thetaphi", "phi2"))
        return local_geometry(
            d["theta"], d["phi"], d["theta2"], d["thetaphi"], d["phi2"], orientation
        )

    def normals_at(self, theta: NDArray, phi: NDArray) -> NDArray[np.float64]:
        """Outward unit normals ``(N, 3)`` at arbitrary (θ, φ) ``(N,)``.

        First derivatives only: a third of the Legendre work of :meth:`local_geometry_at`
        (poles nudged off the same way).
        """
        theta = np.clip(np.ravel(theta), _POLE_NUDGE, np.pi - _POLE_NUDGE)
        d = evaluate_many(self.coeffs, theta, np.ravel(phi), ("theta", "phi"))
        return self._unit_normals(d["theta"], d["phi"])

    def _unit_normals(self, s_theta: NDArray, s_phi: NDArray) -> NDArray[np.float64]:
        """Outward unit normals ``(N, 3)`` from the tangents ``S_θ``, ``S_φ`` ``(N, 3)``."""
        cross = np.cross(s_theta, s_phi) * self.geometry().orientation
        return cross / np.linalg.norm(cross, axis=1, keepdims=True)

    def field_values(self, name: str, theta: NDArray, phi: NDArray) -> NDArray[np.float64]:
        """Values ``(N,)`` of field ``name`` at θ, φ ``(N,)``."""
        if name not in self.fields:
            raise KeyError(f"no field {name!r}; fields are {self.field_names}")
        return evaluate(self.fields[name], theta, phi)

    def triangulate(self, level: int = 5, *, normals: bool = False) -> Triangulation:
        """Surface mesh from an icosphere in parameter space, faces outward.

        Parameters
        ----------
        level : int
            Icosphere subdivision level (5 → 10,242 vertices, 20,480 triangles).
        normals : bool
            Also the outward unit normals at the vertices (:meth:`normals_at`, poles
            nudged the same way), from the same Legendre tables as the positions: one
            pass over the vertices instead of two (0.26 s less at level 6, L = 36).
        """
        sphere, faces = icosphere(level)
        theta, phi = unit_vectors_to_angles(sphere)
        coeffs = self.all_coefficients()
        vertex_normals = None
        if normals:
            nudged = np.clip(theta, _POLE_NUDGE, np.pi - _POLE_NUDGE)
            d = evaluate_many(coeffs, nudged, phi, ("value", "theta", "phi"))
            values = d["value"]
            at_pole = nudged != theta  # positions at the poles themselves, not nudged
            values[at_pole] = evaluate(coeffs, theta[at_pole], phi[at_pole])
            vertex_normals = self._unit_normals(d["theta"][:, :3], d["phi"][:, :3])
        else:
            values = evaluate(coeffs, theta, phi)
        verts = values[:, :3]
        signed = np.einsum(
            "ij,ij->i", verts[faces[:, 0]], np.cross(verts[faces[:, 1]], verts[faces[:, 2]])
        ).sum()
        if signed < 0:  # left-handed parameterisation: flip so faces point outward
            faces = faces[:, ::-1].copy()
        point_fields = {name: values[:, 3 + i] for i, name in enumerate(self.fields)}
        return Triangulation(verts, faces, theta, phi, point_fields, vertex_normals)


@dataclass
class Triangulation:
    """A triangle mesh of a shape with the parameter angles of its vertices.

    Attributes
    ----------
    verts : (V, 3) float
    faces : (F, 3) int
        Outward oriented.
    theta, phi : (V,) float
        Parameter angles of each vertex.
    point_fields : dict of str to (V,) float
    normals : (V, 3) float or None
        Outward unit normals of the surface at the vertices (``triangulate(normals=True)``).
    """

    verts: NDArray[np.float64]
    faces: NDArray[np.int64]
    theta: NDArray[np.float64]
    phi: NDArray[np.float64]
    point_fields: dict[str, NDArray[np.float64]]
    normals: NDArray[np.float64] | None = None


#: Points within this many radians of a pole are moved off it for derivatives, where
#: ``S_φ`` vanishes (the normal is continuous there, so the error is O(1e-6)).
_POLE_NUDGE = 1e-6


_GRIDS: dict[int, SHGrid] = {}


def default_grid(lmax: int) -> SHGrid:
    """The shared default quadrature grid for degree ``lmax`` (built once per process)."""
    if lmax not in _GRIDS:
        _GRIDS[lmax] = SHGrid(lmax)
    return _GRIDS[lmax]
