"""Contact of the shell: a fast exact signed distance to the vitelline membrane, self-contact.

Membrane distance
-----------------
The membrane is the undeformed outline ``X0`` offset outward by the gap ``g`` along its
normals, so (for gaps below the outline's smallest concave radius) the signed distance to
it is ``d_M(p) = d_X0(p) − g``. :class:`MembraneDistance` tabulates ``d_M`` once per
simulation on a regular grid (spacing ``h``, default 2.5 µm) in a band around the membrane
and interpolates it with a tricubic B-spline: C² smooth, with an exact gradient of the
interpolant, and a pure function of the query point (no caches, no history).

Why this method (measured on the BDTNP embryo at L = 36, this 2-core machine):

* exact closest-point queries (open3d, 81,920 triangles) cost 0.3–0.5 s per evaluation for
  ~50k points, 26 µs per query, and their float32 closest points carry ~1e-5 µm noise;
* a parametric closest-point projection on the SH surface needs the SH series at moving
  (θ, φ): 20 µs per point per Newton iteration (``evaluate_many``), again 0.1–1 s;
* the spline costs 0.95 ms for 12,432 points, value and gradient
  (:mod:`spharm_mech.mechanics._spline`), and is exact to ~1e-5 µm in its valid band.

Node values: the closest point on ``X0`` of each node from a local quadratic (osculating
paraboloid, exact second fundamental form of the SH surface) at the nearest of ~40k outline
samples, refined by Newton on that paraboloid. The cubic remainder is ~|∇κ| r³/6 with r the
distance to the nearest sample (≤ ~1.5 µm): ≲1e-5 µm. Away from the band the values are
clipped; a B-spline's response to that kink decays by 0.268 per node, and the band is
:data:`BAND_NODES` nodes wider than the valid range on each side, which keeps it below 1e-4 µm.

Valid range: ``−valid_inside ≤ d_M ≤ valid_outside``. Queries whose spline value lies
above it (far outside, e.g. a wild line-search trial) or outside the table fall back to the
closest facet plane of the triangulated membrane (open3d): deterministic, rarely used.
Points deeper inside get a value ≤ −valid_inside (enough for a one-sided penalty).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.spatial import cKDTree

from spharm_mech.mechanics._pairs import any_moved, facing_pairs, moved_beyond, sample_frames
from spharm_mech.mechanics._paraboloid import project
from spharm_mech.mechanics._spline import tricubic
from spharm_mech.mechanics.energy import mirror_expand, mirror_fold
from spharm_mech.surface.geometry import local_geometry, parameterisation_orientation

#: Nodes by which the tabulated band extends beyond the valid range on each side.
BAND_NODES = 8


class OutlineSamples:
    """Points of an SH outline with outward normals and local quadratic forms.

    Parameters
    ----------
    coeffs : (ncoef, 3) float
        The outline (µm).
    level : int
        Sample count as an icosphere of this level would have (6 → about 40,962 samples,
        on grid nodes).

    Attributes
    ----------
    points, normal, e1, e2 : (S, 3) float
        Sample positions (µm), outward unit normals and an orthonormal tangent frame.
    quad : (S, 2, 2) float
        Second fundamental form in the (e1, e2) frame (1/µm): the outline near a sample is
        ``p + x e1 + y e2 + ½ [x y] quad [x y]ᵀ n`` (negative along n where convex).
    """

    def __init__(self, coeffs: NDArray[np.float64], level: int = 6) -> None:
        from spharm_mech.sh.transform import SHGrid

        # the nodes of a Gauss–Legendre × uniform-φ grid with about as many points as the
        # icosphere of ``level``: one fast synthesis (0.1 s) instead of the Legendre
        # functions at 40,962 scattered directions (5–6 s at L = 36, measured here); the
        # grid is finer near the poles, never on them (Gauss nodes), so S_θ stays a frame
        lmax = int(round(np.sqrt(coeffs.shape[0]))) - 1
        n_samples = 10 * 4**level + 2
        n_theta = max(int(np.ceil(np.sqrt(n_samples / 2.0))), lmax + 1)
        grid = SHGrid(lmax, oversampling=max(n_theta / (lmax + 1), 1.0))
        names = ("value", "theta", "phi", "theta2", "thetaphi", "phi2")
        stack = grid.synthesize_stack(coeffs, names)  # (6, 3, nθ, nφ)
        d = {name: stack[k].reshape(3, -1).T for k, name in enumerate(names)}  # (S, 3)
        orientation = parameterisation_orientation(
            *(np.moveaxis(stack[k], 0, -1) for k in range(3)), grid
        )
        geo = local_geometry(
            d["theta"], d["phi"], d["theta2"], d["thetaphi"], d["phi2"], orientation
        )
        n_points = d["value"].shape[0]
        normal = geo["normal"]
        e1 = d["theta"] / np.linalg.norm(d["theta"], axis=1, keepdims=True)
        e2 = np.cross(normal, e1)
        # A maps parameter increments (dθ, dφ) to frame coordinates (x, y)
        a = np.empty((n_points, 2, 2))
        a[:, 0, 0] = np.einsum("ij,ij->i", e1, d["theta"])
        a[:, 0, 1] = np.einsum("ij,ij->i", e1, d["phi"])
        a[:, 1, 0] = np.einsum("ij,ij->i", e2, d["theta"])
        a[:, 1, 1] = np.einsum("ij,ij->i", e2, d["phi"])
        second = np.empty_like(a)
        second[:, 0, 0] = geo["L"]
        second[:, 0, 1] = second[:, 1, 0] = geo["M"]
        second[:, 1, 1] = geo["N"]
        a_inv = np.linalg.inv(a)
        self.quad = np.einsum("nji,njk,nkl->nil", a_inv, second, a_inv)
        self.points = np.ascontiguousarray(d["value"])
        self.normal, self.e1, self.e2 = (np.ascontiguousarray(v) for v in (normal, e1, e2))
        self.tree = cKDTree(self.points)

    def _project(
        self, points: NDArray[np.float64], nearest: NDArray[np.int64], iterations: int = 6
    ) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        """Newton on the osculating paraboloid of sample ``nearest`` (N,) for ``points`` (N, 3).

        Returns the point's frame coordinates ``p`` (N, 2) and height ``pz`` (N,), and the
        foot point's ``w`` (N, 2), ``Q w`` (N, 2) and height (N,) on the paraboloid.
        """
        # compiled (mechanics/_paraboloid.py): the table's ~0.7M band nodes, twice per build
        frame = (self.points, self.e1, self.e2, self.normal, self.quad)
        return project(points, nearest, *frame, iterations)

    def foot_points(
        self, points: NDArray[np.float64], nearest: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        """Closest points (N, 3) on the paraboloid of sample ``nearest`` (N,) to ``points``."""
        _, _, w, _, height = self._project(points, nearest)
        return (
            self.points[nearest]
            + w[:, :1] * self.e1[nearest]
            + w[:, 1:] * self.e2[nearest]
            + height[:, None] * self.normal[nearest]
        )

    def signed_distance(
        self, points: NDArray[np.float64], nearest: NDArray[np.int64]
    ) -> NDArray[np.float64]:
        """Signed distance (µm, > 0 outside) of ``points`` (N, 3) to the outline.

        Newton on the osculating paraboloid of the sample ``nearest`` (N,) of each point.
        """
        p, pz, w, qw, height = self._project(points, nearest)
        offset = np.concatenate([p - w, (pz - height)[:, None]], axis=1)
        normal = np.concatenate([-qw, np.ones((len(w), 1))], axis=1)
        sign = np.sign(np.einsum("ni,ni->n", offset, normal))
        return sign * np.linalg.norm(offset, axis=1)


class MembraneDistance:
    """Tabulated signed distance to the membrane (µm, > 0 outside) with its gradient.

    Parameters
    ----------
    coeffs : (ncoef, 3) float
        The undeformed outline (µm).
    gap : float
        Membrane offset (µm).
    spacing : float
        Node spacing of the table (µm).
    valid_inside, valid_outside : float
        The range of ``d_M`` (µm) where the spline is exact (see the module docstring).
    level : int
        Icosphere level of the outline samples.
    fallback : callable, optional
        ``fallback(points (M, 3)) -> (distance (M,), normal (M, 3))`` for queries above
        the valid range or outside the table (the facet-plane distance of
        :class:`~spharm_mech.mechanics.constraints.VitellineMembrane`).
    """

    def __init__(
        self,
        coeffs: NDArray[np.float64],
        gap: float,
        *,
        spacing: float = 2.5,
        valid_inside: float = 1.0,
        valid_outside: float = 4.0,
        level: int = 6,
        fallback=None,
    ) -> None:
        self.gap = float(gap)
        self.spacing = float(spacing)
        self.valid_inside = float(valid_inside)
        self.valid_outside = float(valid_outside)
        self.fallback = fallback
        samples = OutlineSamples(np.asarray(coeffs, dtype=float), level)
        band = BAND_NODES * self.spacing
        low, high = -self.valid_inside - band, self.valid_outside + band  # in d_M
        membrane_points = samples.points + self.gap * samples.normal
        pad = high + 3.0 * self.spacing
        self.origin = membrane_points.min(axis=0) - pad
        shape = np.ceil((membrane_points.max(axis=0) + pad - self.origin) / self.spacing)
        self.shape = tuple(int(n) + 1 for n in shape)
        # band nodes: a Euclidean distance transform from the nodes nearest to the outline's
        # samples (0.3 s) bounds |d_X0| to within a node; only band nodes get exact values
        marked = np.zeros(self.shape, dtype=bool)
        hit = np.rint((samples.points - self.origin) / self.spacing).astype(np.int64)
        marked[hit[:, 0], hit[:, 1], hit[:, 2]] = True
        sample_at = np.zeros(self.shape, dtype=np.int64)
        sample_at[hit[:, 0], hit[:, 1], hit[:, 2]] = np.arange(len(hit))
        node_distance, feature = ndimage.distance_transform_edt(~marked, return_indices=True)
        reach = max(abs(low + self.gap), abs(high + self.gap)) + 1.5 * self.spacing
        near = (node_distance * self.spacing <= reach).ravel()
        axes = [self.origin[k] + self.spacing * np.arange(self.shape[k]) for k in range(3)]
        nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)[near]
        # the sample to expand about: the one nearest to the node's foot point on X0. A
        # first foot point from the sample of the nearest marked node (the EDT's feature,
        # within ~a node of the nearest sample), then one k-d query *on* the surface,
        # cheap, where the query of ~0.7M band nodes up to 30 µm off it was not (the whole
        # build 2.2 s instead of 3.0 s at L = 36; distance errors unchanged, 7.8e-6 µm on
        # a sphere and 1.1e-4 µm on the 200/80/75 µm ellipsoid)
        first = sample_at[tuple(f.ravel()[near] for f in feature)]
        nearest = samples.tree.query(samples.foot_points(nodes, first), workers=-1)[1]
        values = np.full(marked.size, np.nan)
        values[near] = samples.signed_distance(nodes, nearest) - self.gap
        values = values.reshape(self.shape)
        # far nodes: outside if connected to the table's boundary, else inside
        far = ~np.isfinite(values)
        labels, _ = ndimage.label(far)
        boundary = np.unique(
            np.concatenate(
                [
                    labels[[0, -1]].ravel(),
                    labels[:, [0, -1]].ravel(),
                    labels[:, :, [0, -1]].ravel(),
                ]
            )
        )
        outside = np.isin(labels, boundary[boundary > 0])
        values[far & outside] = high
        values[far & ~outside] = low
        values = np.clip(values, low, high)
        self.coefficients = np.ascontiguousarray(
            ndimage.spline_filter(values, order=3, mode="mirror")
        )
        self.table_nodes = int(np.prod(self.shape))
        self.band_nodes = int(near.sum())

    def __call__(self, points: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """Signed distance (N,) and its gradient (N, 3) at ``points`` (N, 3) µm.

        The gradient is the outward unit normal of the membrane where the spline is used
        (to ~1e-5) and the closest facet's normal for fallback points.
        """
        points = np.asarray(points, dtype=float)
        index = (points - self.origin) / self.spacing
        upper = np.array(self.shape) - 2.0
        inside_table = np.all((index >= 1.0) & (index < upper), axis=1)
        value = np.empty(points.shape[0])
        gradient = np.empty((points.shape[0], 3))
        if inside_table.all():
            value, gradient = tricubic(self.coefficients, index)
        else:
            value[inside_table], gradient[inside_table] = tricubic(
                self.coefficients, index[inside_table]
            )
        gradient /= self.spacing
        use_fallback = ~inside_table | (value > self.valid_outside)
        if use_fallback.any():
            if self.fallback is None:
                raise ValueError(
                    f"{int(use_fallback.sum())} points lie beyond the tabulated membrane "
                    f"distance (> {self.valid_outside} um outside) and no fallback is set"
                )
            value[use_fallback], gradient[use_fallback] = self.fallback(points[use_fallback])
        return value, gradient


class ContactPenalty:
    """Quadratic penalties of membrane (and self-) contact on the energy's grid.

    A :data:`~spharm_mech.mechanics.energy.ContactTerm`: evaluated on the derivative stack
    the energy synthesises anyway, so contact costs no extra SH transforms.

    ``P = w_M Σ_ij ω_ij relu(d_M(S_ij) + margin)² / A0`` with ω the quadrature weights
    (half the grid with doubled weights for a mirror-symmetric shell, see
    :func:`~spharm_mech.mechanics.solve.membrane_weights`) and A0 the reference area (µm²).
    Points that moved less than ``gap − margin`` from their undeformed position lie within
    the offset shell, hence inside the membrane, and are not queried.

    Parameters
    ----------
    membrane : MembraneDistance
    reference_positions : (3, nθ, nφ) float
        Undeformed positions on the energy grid.
    weights : (nθ, nφ) float
    reference_area : float
    margin : float
        Penetration is counted from ``−margin`` (µm).
    self_contact : SelfContact, optional
    mirror : bool
        ``weights`` are the mirror half grid's (zero beyond φ = π): the term then also
        accepts the half-grid stack a mirror :class:`~spharm_mech.mechanics.energy.ShellEnergy`
        passes (its ``mirror`` attribute tells the energy so), queries the membrane there
        directly and mirrors the stack out to the full grid for the self-contact only.
    """

    def __init__(
        self,
        membrane: MembraneDistance | None,
        reference_positions: NDArray[np.float64],
        weights: NDArray[np.float64],
        reference_area: float,
        margin: float,
        self_contact: SelfContact | None = None,  # noqa: F821 (defined below)
        *,
        mirror: bool = False,
    ) -> None:
        self.membrane = membrane
        self.reference_positions = reference_positions
        self.weights = weights
        self.mirror = bool(mirror)
        self.n_phi = weights.shape[1]
        half = self.n_phi // 2 + 1
        if self.mirror and (self.n_phi % 2 or np.any(weights[:, half:])):
            raise ValueError("mirror contact weights must vanish beyond phi = pi")
        self._half = (reference_positions[..., :half].copy(), weights[:, :half].copy())
        self.reference_area = float(reference_area)
        self.margin = float(margin)
        self.self_contact = self_contact
        self.membrane_weight = 0.0
        #: diagnostics of the last evaluation (read by the solver's progress lines; they do
        #: not feed back into any value)
        self.max_distance = -np.inf

    def __call__(self, d: NDArray[np.float64], gradient: bool) -> tuple[float, NDArray | None]:
        """Penalty and its grid gradients ∂P/∂(S, S_θ, S_φ) (3, 3, nθ, ·) or None, on the
        full grid or (``mirror``) on the half grid ``d`` comes on."""
        half_grid = d.shape[-1] != self.n_phi
        if half_grid and not (self.mirror and d.shape[-1] == self.n_phi // 2 + 1):
            raise ValueError(f"contact term on a {self.n_phi}-column grid got {d.shape[-1]}")
        reference, weights = self._half if half_grid else (self.reference_positions, self.weights)
        pos = d[0]
        value = 0.0
        grads = None
        self.max_distance = -np.inf
        if self.membrane is not None:
            reach = self.membrane.gap - self.margin
            moved, count = moved_beyond(pos, reference, weights, reach * abs(reach))
            if count:
                dist, normal = self.membrane(pos[:, moved].T)
                self.max_distance = float(dist.max())
                excess = np.maximum(dist + self.margin, 0.0)
                if excess.any():
                    w = weights[moved] * (self.membrane_weight / self.reference_area)
                    value += float(np.sum(w * excess**2))
                    if gradient:
                        grads = np.zeros((3, *pos.shape))
                        grads[0][:, moved] = (2.0 * w * excess) * normal.T
        if self.self_contact is not None:
            # a fold meets its own mirror image across the midline: the whole grid
            full = mirror_expand(d, self.n_phi) if half_grid else d
            sc_value, sc_grads = self.self_contact(full, gradient)
            value += sc_value
            if sc_grads is not None:
                if half_grid:
                    sc_grads = mirror_fold(sc_grads)
                grads = sc_grads if grads is None else grads + sc_grads
        return value, grads


class SelfContact:
    """Repulsion between parts of the shell that are close in space but far apart on it.

    For a pair (i, j) of grid points closer than ``radius`` now but farther than
    ``exclusion`` apart in the undeformed shell, the one-sided gap of i in front of j's
    outer face is ``s_ij = (S_i − S_j)·n_j`` (n outward; a closing fold brings two outer
    faces together, so ``s > 0`` until they cross). The penalty is

    ``P = w Σ_pairs ω_i ω_j k(r_ij) [relu(δ − s_ij)² + relu(δ − s_ji)²] / A0²``

    with δ the contact distance, ω the points' reference areas (µm²), A0 the reference
    area and ``k = (1 − r²/2R²)²``, ``r² = |S_i − S_j|² + R² |n_i + n_j|²``, a kernel that
    is 1 for coincident points with opposite normals and lets pairs enter and leave
    smoothly (the penalty is C¹ in the shell): only *facing* sheets repel, so neighbours
    on one sheet (equal normals) never do. The gap is measured to the tangent plane, not
    to the point, so two sheets sampled a grid spacing apart still see each other;
    ``radius`` must therefore exceed the grid spacing.

    Pairs are searched (see :meth:`pairs`) only from points that moved at least
    ``(exclusion − radius)/2``: by the triangle inequality no other pair can be farther
    than ``exclusion`` apart undeformed, so a shell that has not moved much costs nothing.
    (scipy's cKDTree took 0.1–0.3 s per evaluation for this on the BDTNP grid, a plain
    3-D search enumerated ~650k same-sheet neighbour pairs within 7 µm; the compiled hash
    grid of :mod:`spharm_mech.mechanics._pairs` does it in milliseconds.)

    Parameters
    ----------
    reference_positions : (3, nθ, nφ) float
    area_weights : (nθ, nφ) float
        Reference area per grid point (µm²).
    orientation : {+1, −1}
        +1 if ``S_θ × S_φ`` points outward.
    contact_distance : float
        δ (µm): the fold may close up to this gap.
    radius : float
        R (µm).
    exclusion : float
        Pairs closer than this in the undeformed shell never repel (µm).
    sample : (M,) int, optional
        Flat grid indices of the points that take part (default: all), e.g. the grid thinned
        near the poles (:func:`uniform_sample`); ``area_weights`` are then the areas they
        stand for, (M,).
    """

    def __init__(
        self,
        reference_positions: NDArray[np.float64],
        area_weights: NDArray[np.float64],
        orientation: int,
        *,
        contact_distance: float,
        radius: float,
        exclusion: float,
        sample: NDArray[np.int64] | None = None,
    ) -> None:
        if not 0 < contact_distance < radius < exclusion:
            raise ValueError(
                "self-contact needs 0 < contact_distance < radius < exclusion, got "
                f"{contact_distance}, {radius}, {exclusion}"
            )
        n_grid = int(np.prod(reference_positions.shape[1:]))
        self.sample = np.arange(n_grid) if sample is None else np.asarray(sample, np.int64)
        self.reference = reference_positions.reshape(3, -1).T[self.sample].copy()  # (M, 3)
        self.omega = np.ravel(area_weights).copy()
        if self.omega.shape != self.sample.shape:
            raise ValueError("area_weights must have one value per sampled point")
        self.area = float(self.omega.sum())
        self.orientation = int(orientation)
        self.contact_distance = float(contact_distance)
        self.radius = float(radius)
        self.exclusion = float(exclusion)
        self.weight = 0.0
        #: diagnostics of the last evaluation (no influence on values)
        self.min_gap = np.inf
        self.n_pairs = 0
        self.last_pairs: NDArray[np.int64] = np.empty((0, 2), dtype=np.int64)
        self.last_points: NDArray[np.float64] = self.reference

    def pairs(self, points: NDArray[np.float64], normal: NDArray[np.float64]) -> NDArray[np.int64]:
        """Candidate pairs (M, 2), i < j, of ``points`` (N, 3) with unit ``normal`` (N, 3).

        A pair qualifies when ``|S_i − S_j|² + R²|n_i + n_j|² < 2R²`` (close *and* facing,
        see the class docstring) and the points lie farther than ``exclusion`` apart on
        the undeformed shell, found on a uniform hash grid of cell √2 R
        (:func:`~spharm_mech.mechanics._pairs.facing_pairs`): neighbours on one smooth
        sheet have nearly equal normals and are rejected before anything is stored.
        """
        movers = self.movers(points)
        if movers.size == 0:
            return np.empty((0, 2), dtype=np.int64)
        return facing_pairs(points, normal, self.reference, movers, self.radius, self.exclusion)

    def movers(self, points: NDArray[np.float64]) -> NDArray[np.int64]:
        """Indices of ``points`` (N, 3) that moved far enough to be in a qualifying pair."""
        moved = np.sum((points - self.reference) ** 2, axis=1)
        return np.flatnonzero(moved >= (0.5 * (self.exclusion - self.radius)) ** 2)

    def __call__(self, d: NDArray[np.float64], gradient: bool) -> tuple[float, NDArray | None]:
        """Penalty and its grid gradients ∂P/∂(S, S_θ, S_φ) (3, 3, nθ, nφ) or None."""
        grid_shape = d.shape[2:]
        sample = self.sample
        points = d[0].reshape(3, -1).T[sample]
        self.n_pairs, self.last_points, self.min_gap = 0, points, np.inf
        self.last_pairs = np.empty((0, 2), dtype=np.int64)
        reach = 0.5 * (self.exclusion - self.radius)
        if not any_moved(points, self.reference, reach * reach):
            return 0.0, None  # nothing folded (no movers, see movers()): skip the normals too
        points, s_t, s_p, normal, a_norm = sample_frames(d, sample, self.orientation)
        pairs = self.pairs(points, normal)
        self.n_pairs = len(pairs)
        self.last_pairs = pairs
        self.last_points = points
        self.min_gap = np.inf
        if len(pairs) == 0:
            return 0.0, None
        i, j = pairs[:, 0], pairs[:, 1]
        rel = points[i] - points[j]  # (M, 3)
        n_sum = normal[i] + normal[j]
        reach2 = 2.0 * self.radius**2
        r2 = np.sum(rel * rel, axis=1) + self.radius**2 * np.sum(n_sum * n_sum, axis=1)
        kernel_base = np.maximum(1.0 - r2 / reach2, 0.0)
        kernel = kernel_base**2
        s_ij = np.sum(rel * normal[j], axis=1)  # i in front of j
        s_ji = -np.sum(rel * normal[i], axis=1)  # j in front of i
        # the closest approach of facing sheets (normals > 120° apart): a strongly tilted
        # pair (the walls at a fold's bottom) can show a negative tangent-plane gap without
        # any crossing, and its kernel weight is small; the penalty levels read this value
        # (mechanics.finishing) and the step's report shows it
        facing = np.sum(normal[i] * normal[j], axis=1) < -0.5
        if facing.any():
            self.min_gap = float(min(s_ij[facing].min(), s_ji[facing].min()))
        short_ij = np.maximum(self.contact_distance - s_ij, 0.0)
        short_ji = np.maximum(self.contact_distance - s_ji, 0.0)
        scale = self.weight * self.omega[i] * self.omega[j] / self.area**2
        phi = short_ij**2 + short_ji**2
        value = float(np.sum(scale * kernel * phi))
        if not gradient or value == 0.0:
            return value, None
        n_points = points.shape[0]
        g_pos = np.zeros((n_points, 3))
        g_normal = np.zeros((n_points, 3))
        # kernel k = (1 − r²/2R²)² with r² = |rel|² + R²|n_i + n_j|²:
        # dk/d(rel) = −(2/R²)(1 − r²/2R²) rel, dk/dn_i = dk/dn_j = −2(1 − r²/2R²)(n_i + n_j)
        dk_base = scale * phi * kernel_base
        dk = ((-2.0 / self.radius**2) * dk_base)[:, None] * rel
        dk_normal = (-2.0 * dk_base)[:, None] * n_sum
        # φ: d/ds relu(δ − s)² = −2 relu(δ − s)
        c_ij = (-2.0 * scale * kernel * short_ij)[:, None]
        c_ji = (-2.0 * scale * kernel * short_ji)[:, None]
        d_rel = dk + c_ij * normal[j] - c_ji * normal[i]  # ∂P/∂rel, rel = S_i − S_j
        np.add.at(g_pos, i, d_rel)
        np.add.at(g_pos, j, -d_rel)
        np.add.at(g_normal, j, c_ij * rel + dk_normal)
        np.add.at(g_normal, i, -c_ji * rel + dk_normal)
        # n = a/|a|: ∂P/∂a = (I − n nᵀ) ∂P/∂n / |a|; a = ±S_θ × S_φ
        g_a = (g_normal - np.sum(g_normal * normal, axis=1)[:, None] * normal) / a_norm[:, None]
        g_a *= self.orientation
        grads = np.zeros((3, 3, int(np.prod(grid_shape))))
        grads[0][:, sample] = g_pos.T
        grads[1][:, sample] = np.cross(s_p, g_a).T  # ∂(g·(S_θ×S_φ))/∂S_θ
        grads[2][:, sample] = np.cross(g_a, s_t).T
        return value, grads.reshape(3, 3, *grid_shape)


def uniform_sample(
    positions: NDArray[np.float64], area_weights: NDArray[np.float64]
) -> tuple[NDArray[np.int64], NDArray[np.float64], float]:
    """Grid points thinned along φ near the poles to about the θ spacing.

    The Gauss–Legendre × uniform-φ grid crowds its nodes at the poles (224 per ring at
    L = 36); for contact a near-uniform sample does as well and costs a fraction.

    Parameters
    ----------
    positions : (3, nθ, nφ) float
    area_weights : (nθ, nφ) float

    Returns
    -------
    sample : (M,) int
        Flat grid indices.
    omega : (M,) float
        The area each sampled point stands for (the sum over its φ block, µm²).
    spacing : float
        The largest spacing between neighbouring sampled points (99th percentile, µm).
    """
    n_theta, n_phi = positions.shape[1:]
    step_theta = np.linalg.norm(np.diff(positions, axis=1), axis=0)  # (nθ−1, nφ)
    row_theta = np.empty(n_theta)
    row_theta[:-1] = step_theta.max(axis=1)
    row_theta[-1] = row_theta[-2]
    row_theta[1:-1] = np.maximum(row_theta[1:-1], step_theta[:-1].max(axis=1))
    row_phi = np.linalg.norm(positions - np.roll(positions, 1, axis=2), axis=0).max(axis=1)
    samples, omegas, spacings = [], [], []
    for row in range(n_theta):  # one entry per θ row (~100), not per point
        stride = int(max(1, np.floor(row_theta[row] / max(row_phi[row], 1e-12))))
        while n_phi % stride:  # blocks tile the ring exactly
            stride -= 1
        cols = np.arange(0, n_phi, stride)
        samples.append(row * n_phi + cols)
        omegas.append(area_weights[row].reshape(-1, stride).sum(axis=1))
        spacings.append(max(row_theta[row], stride * row_phi[row]))
    return (
        np.concatenate(samples),
        np.concatenate(omegas),
        float(np.percentile(spacings, 99)),
    )
