"""Predicted tissue flow: displacement and velocity of material points (Fig. 3a).

Material points are fixed parameter angles (θ, φ): the point ``S̄(θ, φ)`` of
the undeformed (reference) surface moves to ``S(θ, φ)`` of a simulated γ step,
so the displacement is ``d = S − S̄``. It is split on the *undeformed* outward
normal ``n̄`` into a normal part ``(d·n̄) n̄`` and a tangential part
``d − (d·n̄) n̄`` (the flow in the tissue plane that Fig. 3 plots). The
velocity is ``d / Δt``; the paper's simulation spans the first ~10 min of
gastrulation, so ``Δt`` defaults to 10 min.

Fields are available on the reference quadrature grid, on a triangulation,
and at arbitrary query points, which are first projected to the closest point
of the undeformed surface (:func:`project_to_surface`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

# DEFAULT_DT: minutes between the undeformed shape and a simulated step, stated once there
from spharm_mech.analysis.config import DEFAULT_DT
from spharm_mech.sh.transform import SHGrid, evaluate_many
from spharm_mech.surface.geometry import SurfaceGeometry
from spharm_mech.surface.registration import distances_to_mesh
from spharm_mech.surface.rings import ring_triangulation
from spharm_mech.surface.shape import SHShape, Triangulation
from spharm_mech.surface.triangulate import angles_to_unit_vectors, unit_vectors_to_angles

#: Points closer than this (rad) to a parameter pole are nudged off it (S_φ = 0 there).
POLE_EPS = 1e-6


@dataclass
class FlowField:
    """Displacement of material points between two shapes.

    Arrays share a leading shape ``(...)`` (``(N,)`` for point sets,
    ``(nθ, nφ)`` on a grid); lengths in µm, time in minutes.

    Attributes
    ----------
    theta, phi : (...) float
        Material coordinates (radians).
    position : (..., 3) float
        Undeformed position ``S̄(θ, φ)``.
    normal : (..., 3) float
        Undeformed outward unit normal ``n̄``.
    displacement : (..., 3) float
        ``S(θ, φ) − S̄(θ, φ)``.
    dt : float
        Time (min) the displacement takes.
    """

    theta: NDArray[np.float64]
    phi: NDArray[np.float64]
    position: NDArray[np.float64]
    normal: NDArray[np.float64]
    displacement: NDArray[np.float64]
    dt: float = DEFAULT_DT

    @property
    def normal_displacement(self) -> NDArray[np.float64]:
        """(...) float: signed normal part ``d·n̄`` (µm, + outward)."""
        return np.einsum("...k,...k->...", self.displacement, self.normal)

    @property
    def tangential_displacement(self) -> NDArray[np.float64]:
        """(..., 3) float: ``d − (d·n̄) n̄`` (µm)."""
        return self.displacement - self.normal_displacement[..., None] * self.normal

    @property
    def velocity(self) -> NDArray[np.float64]:
        """(..., 3) float: ``d / Δt`` (µm/min)."""
        return self.displacement / self.dt

    @property
    def tangential_velocity(self) -> NDArray[np.float64]:
        """(..., 3) float: tangential part of the velocity (µm/min)."""
        return self.tangential_displacement / self.dt

    @property
    def speed(self) -> NDArray[np.float64]:
        """(...) float: ``|tangential velocity|`` (µm/min), the speed of Fig. 3c."""
        return np.linalg.norm(self.tangential_velocity, axis=-1)

    def ravel(self) -> FlowField:
        """The same field with the leading shape flattened to ``(N,)``."""
        return FlowField(
            self.theta.ravel(),
            self.phi.ravel(),
            self.position.reshape(-1, 3),
            self.normal.reshape(-1, 3),
            self.displacement.reshape(-1, 3),
            self.dt,
        )


def _coeffs(shape: SHShape | NDArray) -> NDArray[np.float64]:
    return shape.coeffs if isinstance(shape, SHShape) else np.asarray(shape, dtype=float)


def _pad(coeffs: NDArray, n: int) -> NDArray:
    if coeffs.shape[0] >= n:
        return coeffs[:n] if coeffs.shape[0] > n else coeffs
    return np.concatenate([coeffs, np.zeros((n - coeffs.shape[0], 3))])


def pair_on_grid(
    reference: SHShape | NDArray, deformed: SHShape | NDArray, grid: SHGrid | None = None
) -> tuple[NDArray[np.float64], SHGrid, SurfaceGeometry]:
    """A reference/deformed pair at one degree, with the reference's geometry on a grid.

    Both series are zero-padded to the larger degree (a shape of lower degree is the same
    surface), so the deformed surface is synthesised on the reference's grid.

    Parameters
    ----------
    reference, deformed : SHShape or ((L+1)², 3) float
        Undeformed and deformed outline (µm), same material parameterisation.
    grid : SHGrid, optional
        Default: the padded reference's default grid.

    Returns
    -------
    deformed : (n, 3) float
        The deformed coefficients at the common degree.
    grid : SHGrid
    geometry : SurfaceGeometry
        The reference's on ``grid``.
    """
    ref, dfm = _coeffs(reference), _coeffs(deformed)
    n = max(ref.shape[0], dfm.shape[0])
    shape = SHShape(_pad(ref, n))
    grid = grid or shape.grid()
    return _pad(dfm, n), grid, shape.geometry(grid)


def _orientation(coeffs: NDArray) -> int:
    return SHShape(coeffs).geometry().orientation


def surface_frame_at(
    coeffs: NDArray[np.float64], theta: NDArray, phi: NDArray, orientation: int | None = None
) -> dict[str, NDArray[np.float64]]:
    """Position, first derivatives and outward unit normal at arbitrary (θ, φ).

    Parameters
    ----------
    coeffs : (ncoef, 3) float
    theta, phi : (N,) float
        Parameter angles (radians); θ within :data:`POLE_EPS` of a pole is nudged off it.
    orientation : {+1, −1}, optional
        Handedness of the parameterisation (computed when omitted).

    Returns
    -------
    dict
        ``value``, ``theta``, ``phi``, ``normal``: (N, 3) float.
    """
    theta = np.clip(np.ravel(theta), POLE_EPS, np.pi - POLE_EPS)
    d = evaluate_many(coeffs, theta, np.ravel(phi), ("value", "theta", "phi"))
    if orientation is None:
        orientation = _orientation(coeffs)
    cross = np.cross(d["theta"], d["phi"])
    d["normal"] = orientation * cross / np.linalg.norm(cross, axis=-1, keepdims=True)
    return d


#: Above this many points :func:`flow_at` interpolates from a fine grid (``method="auto"``).
GRID_METHOD_THRESHOLD = 20_000


def _grid_interpolants(coeffs_list: list[NDArray], oversampling: float = 4.0):
    """Linear interpolants in (θ, φ) of S (each shape) and the first shape's normal.

    The values come from a fast grid synthesis (Gauss nodes, padded with exact
    pole rows and a periodic φ column); the error is O(h²·S'') with
    h ≈ π / (4(L+1)), far below a micron on an embryo.
    """
    from scipy.interpolate import RegularGridInterpolator

    n = max(c.shape[0] for c in coeffs_list)
    coeffs_list = [_pad(c, n) for c in coeffs_list]
    lmax = int(round(np.sqrt(n))) - 1
    n_theta = max(int(np.ceil(oversampling * (lmax + 1))), 128)
    grid = SHGrid(lmax, n_theta=n_theta, n_phi=2 * n_theta)
    theta = np.concatenate([[0.0], grid.theta, [np.pi]])
    phi = np.concatenate([grid.phi, [2 * np.pi]])
    geo = SHShape(coeffs_list[0]).geometry(grid)
    pole_t = np.repeat([POLE_EPS, np.pi - POLE_EPS], grid.n_phi)
    pole_p = np.tile(grid.phi, 2)

    def padded(values: NDArray, poles: NDArray) -> NDArray:
        out = np.concatenate([poles[: grid.n_phi][None], values, poles[grid.n_phi :][None]], 0)
        return np.concatenate([out, out[:, :1]], axis=1)

    frame = surface_frame_at(coeffs_list[0], pole_t, pole_p, geo.orientation)
    stacks = [padded(geo.normal, frame["normal"])]
    for c in coeffs_list:
        poles = evaluate_many(c, pole_t, pole_p, ("value",))["value"]
        stacks.append(padded(grid.synthesize(c), poles))
    data = np.concatenate(stacks, axis=-1)
    return RegularGridInterpolator((theta, phi), data, method="linear")


def flow_at(
    reference: SHShape | NDArray,
    deformed: SHShape | NDArray,
    theta: NDArray,
    phi: NDArray,
    dt: float = DEFAULT_DT,
    *,
    method: str = "auto",
) -> FlowField:
    """Flow at material points (θ, φ) ``(N,)``.

    Parameters
    ----------
    reference, deformed : SHShape or (ncoef, 3) float
        Undeformed and deformed coordinate coefficients (µm); their degrees may differ.
    theta, phi : (N,) float
    dt : float
        Minutes between the two shapes.
    method : {"auto", "exact", "grid"}
        ``"exact"`` sums the series at every point (cost O(N·L²)); ``"grid"``
        interpolates linearly from a fast synthesis on a 4×-oversampled grid
        (sub-0.01 µm error on an embryo, ~100× faster for 10⁵ points at L = 36);
        ``"auto"`` uses the grid above :data:`GRID_METHOD_THRESHOLD` points.
    """
    ref, dfm = _coeffs(reference), _coeffs(deformed)
    theta = np.clip(np.ravel(theta), POLE_EPS, np.pi - POLE_EPS)
    phi = np.ravel(phi)
    if method == "auto":
        method = "grid" if theta.size > GRID_METHOD_THRESHOLD else "exact"
    if method == "grid":
        interp = _grid_interpolants([ref, dfm])
        vals = interp(np.column_stack([theta, np.mod(phi, 2 * np.pi)]))
        normal = vals[:, :3] / np.linalg.norm(vals[:, :3], axis=1, keepdims=True)
        position, moved = vals[:, 3:6], vals[:, 6:9]
        return FlowField(theta, phi, position, normal, moved - position, dt)
    if method != "exact":
        raise ValueError(f"method must be 'auto', 'exact' or 'grid', got {method!r}")
    frame = surface_frame_at(ref, theta, phi)
    moved = evaluate_many(dfm, theta, phi, ("value",))["value"]
    return FlowField(theta, phi, frame["value"], frame["normal"], moved - frame["value"], dt)


def flow_on_grid(
    reference: SHShape | NDArray,
    deformed: SHShape | NDArray,
    dt: float = DEFAULT_DT,
    grid: SHGrid | None = None,
) -> FlowField:
    """Flow on a quadrature grid (default: the reference shape's default grid).

    Returns
    -------
    FlowField
        Arrays ``(nθ, nφ[, 3])``.
    """
    dfm, grid, geo = pair_on_grid(reference, deformed, grid)
    moved = grid.synthesize(dfm)
    theta, phi = grid.mesh()
    return FlowField(theta, phi, geo.position, geo.normal, moved - geo.position, dt)


def flow_on_triangulation(
    reference: SHShape | NDArray,
    deformed: SHShape | NDArray,
    level: int = 5,
    dt: float = DEFAULT_DT,
) -> tuple[FlowField, Triangulation]:
    """Flow at the vertices of the reference shape's icosphere triangulation.

    Returns
    -------
    flow : FlowField
        Arrays ``(V[, 3])``.
    mesh : Triangulation
        The undeformed mesh (its ``verts`` equal ``flow.position`` up to rounding).
    """
    ref = SHShape(_coeffs(reference))
    mesh = ref.triangulate(level)
    return flow_at(ref, deformed, mesh.theta, mesh.phi, dt), mesh


@dataclass
class Projection:
    """Closest points of a surface to query points.

    Attributes
    ----------
    theta, phi : (N,) float
        Material coordinates of the closest points (radians).
    closest : (N, 3) float
        Closest points on the triangulated surface (µm).
    distance : (N,) float
        Distance from each query point to its closest point (µm).
    """

    theta: NDArray[np.float64]
    phi: NDArray[np.float64]
    closest: NDArray[np.float64]
    distance: NDArray[np.float64]


#: Edge length (rad on the parameter sphere) of the default projection mesh: ~2.3 µm on an
#: embryo. On the L = 36 egg outline the projected material point is within 0.08 µm of
#: the exact one (0.09 µm with the level-6 icosphere it replaces; cells are ~5 µm).
PROJECTION_SPACING = 1.0 / 64.0


def projection_mesh(shape: SHShape | NDArray, level: int | None = None) -> Triangulation:
    """The triangulation that :func:`project_to_surface` uses by default.

    A ring triangulation (:func:`~spharm_mech.surface.rings.ring_triangulation`):
    exact vertex positions from one Legendre table per row of constant θ, ~15x
    faster to build than the icosphere of :meth:`SHShape.triangulate` at the
    same resolution. Fields are not evaluated.

    Parameters
    ----------
    shape : SHShape or (ncoef, 3) float
    level : int, optional
        Mean edge length of the icosphere of that level; default
        :data:`PROJECTION_SPACING` (a little finer than level 6).
    """
    geometry_only = SHShape(_coeffs(shape))
    if level is None:
        return ring_triangulation(geometry_only, spacing=PROJECTION_SPACING)
    return ring_triangulation(geometry_only, level)


def project_to_surface(
    shape: SHShape | NDArray,
    points: NDArray[np.float64],
    level: int | None = None,
    mesh: Triangulation | None = None,
) -> Projection:
    """Project points to the closest point of a shape and read off its (θ, φ).

    The shape is triangulated (:func:`projection_mesh`), the closest triangle and
    barycentric coordinates come from
    :func:`~spharm_mech.surface.registration.distances_to_mesh` (open3d's
    raycasting scene), and the vertices' parameter unit vectors are interpolated
    barycentrically and renormalised. The parameter error is O(edge²·curvature):
    ≤ 0.08 µm on the surface for an embryo-sized outline with the default mesh.

    Parameters
    ----------
    shape : SHShape or (ncoef, 3) float
    points : (N, 3) float
        Query points (µm, in the shape's frame).
    level : int, optional
        Resolution of the projection mesh (see :func:`projection_mesh`).
    mesh : Triangulation, optional
        A precomputed triangulation of ``shape`` with the parameter angles of its
        vertices (overrides ``level``).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    if mesh is None:
        mesh = projection_mesh(shape, level)
    distance, tri, bary = distances_to_mesh(points, mesh.verts, mesh.faces)
    corners = mesh.faces[tri]  # (N, 3)
    u = angles_to_unit_vectors(mesh.theta, mesh.phi)
    u_q = np.einsum("nc,nck->nk", bary, u[corners])
    u_q /= np.linalg.norm(u_q, axis=1, keepdims=True)
    theta, phi = unit_vectors_to_angles(u_q)
    closest = np.einsum("nc,nck->nk", bary, mesh.verts[corners])
    return Projection(theta, phi, closest, distance)


def flow_at_points(
    reference: SHShape | NDArray,
    deformed: SHShape | NDArray,
    points: NDArray[np.float64],
    dt: float = DEFAULT_DT,
    level: int | None = None,
) -> tuple[FlowField, Projection]:
    """Flow at the material points closest to query points ``(N, 3)`` (µm)."""
    proj = project_to_surface(reference, points, level)
    return flow_at(reference, deformed, proj.theta, proj.phi, dt), proj


__all__ = [
    "DEFAULT_DT",
    "FlowField",
    "Projection",
    "flow_at",
    "flow_at_points",
    "flow_on_grid",
    "flow_on_triangulation",
    "PROJECTION_SPACING",
    "project_to_surface",
    "projection_mesh",
    "surface_frame_at",
]
