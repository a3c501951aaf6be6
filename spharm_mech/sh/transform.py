"""Fast separable SH transforms on a Gauss–Legendre × uniform-φ grid.

Synthesis is a batched Legendre matrix product per order K followed by a real
FFT over φ; analysis (quadrature projection) is the reverse. Both cost
``O(nθ·Lmax² + nθ·nφ·log nφ)`` per field instead of the dense
``O(nθ·nφ·Lmax²)`` of a (points × coefficients) matrix product.

Coefficients are flat arrays ``(ncoef, ...)`` in the index order ``L² + L + K``
(:mod:`spharm_mech.conventions`); trailing axes are independent fields
(e.g. x, y, z), transformed together.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.fft
from numpy.typing import NDArray

from spharm_mech.conventions import n_coefficients
from spharm_mech.sh import _spectrum
from spharm_mech.sh.basis import degree_order, legendre

#: Derivative names accepted by :meth:`SHGrid.synthesize`: (θ order, φ order).
DERIVATIVES: dict[str, tuple[int, int]] = {
    "value": (0, 0),
    "theta": (1, 0),
    "phi": (0, 1),
    "theta2": (2, 0),
    "thetaphi": (1, 1),
    "phi2": (0, 2),
}

#: Default oversampling of the quadrature grid relative to Lmax + 1: the
#: nonlinear integrands (areas, curvatures, energies) need well over the
#: L + 1 nodes that suffice for exact projection of band-limited functions.
DEFAULT_OVERSAMPLING = 3.0
#: Floor on the number of θ nodes so low-Lmax shapes still integrate to ~1e-12.
MIN_THETA_NODES = 48


def grid_size(lmax: int, oversampling: float = DEFAULT_OVERSAMPLING) -> tuple[int, int]:
    """Number of θ and φ nodes for a series of degree ``lmax``.

    ``nθ = max(ceil(oversampling·(Lmax+1)), MIN_THETA_NODES)`` Gauss–Legendre
    nodes in cos θ and ``nφ ≥ 2·nθ`` (the next fast FFT length) uniform nodes in φ, which keeps the
    projection exact (``nθ ≥ Lmax+1``, ``nφ ≥ 2·Lmax+2``) for any oversampling ≥ 1.
    """
    if oversampling < 1.0:
        raise ValueError(f"oversampling must be >= 1, got {oversampling}")
    n_theta = max(math.ceil(oversampling * (lmax + 1)), MIN_THETA_NODES)
    # an FFT length with small prime factors only (222 = 2·3·37 is 3x slower than 224)
    return n_theta, 2 * scipy.fft.next_fast_len(n_theta)


@dataclass(frozen=True)
class SHGrid:
    """Quadrature grid and fast transforms for series up to degree ``lmax``.

    Parameters
    ----------
    lmax : int
        Largest SH degree transformed on this grid.
    n_theta, n_phi : int, optional
        Grid size; default from :func:`grid_size`.

    Attributes
    ----------
    theta : (nθ,) float
        Polar angles of the Gauss–Legendre nodes (radians, increasing).
    phi : (nφ,) float
        Uniform azimuths ``2πk/nφ``.
    weights : (nθ,) float
        Gauss–Legendre weights in cos θ; ``∮ f dΩ ≈ Σ_jk weights_j Δφ f_jk``.
    """

    lmax: int
    n_theta: int = 0
    n_phi: int = 0
    oversampling: float = DEFAULT_OVERSAMPLING
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        n_theta, n_phi = grid_size(self.lmax, self.oversampling)
        if self.n_theta == 0:
            object.__setattr__(self, "n_theta", n_theta)
        if self.n_phi == 0:
            object.__setattr__(self, "n_phi", max(n_phi, 2 * self.lmax + 2))
        if self.n_theta < self.lmax + 1 or self.n_phi < 2 * self.lmax + 2:
            raise ValueError(
                f"grid {self.n_theta}x{self.n_phi} too small for Lmax={self.lmax}: "
                f"need n_theta >= {self.lmax + 1} and n_phi >= {2 * self.lmax + 2}"
            )

    # -- grid ----------------------------------------------------------------
    @cached_property
    def _nodes(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        x, w = np.polynomial.legendre.leggauss(self.n_theta)
        order = np.argsort(-x)  # θ increasing ⇔ cos θ decreasing
        return x[order], w[order]

    @property
    def cos_theta(self) -> NDArray[np.float64]:
        """(nθ,) float: cos θ at the nodes."""
        return self._nodes[0]

    @property
    def weights(self) -> NDArray[np.float64]:
        """(nθ,) float: Gauss–Legendre weights in cos θ."""
        return self._nodes[1]

    @cached_property
    def theta(self) -> NDArray[np.float64]:
        """(nθ,) float: polar angles (radians)."""
        return np.arccos(self.cos_theta)

    @cached_property
    def sin_theta(self) -> NDArray[np.float64]:
        """(nθ,) float: sin θ at the nodes (never zero on a Gauss grid)."""
        return np.sqrt(1.0 - self.cos_theta**2)

    @cached_property
    def phi(self) -> NDArray[np.float64]:
        """(nφ,) float: azimuths (radians)."""
        return 2.0 * np.pi * np.arange(self.n_phi) / self.n_phi

    @property
    def dphi(self) -> float:
        """Azimuthal step (radians)."""
        return 2.0 * np.pi / self.n_phi

    @cached_property
    def solid_angle_weights(self) -> NDArray[np.float64]:
        """(nθ, nφ) float: quadrature weights of ``dΩ = sinθ dθ dφ`` (sum 4π)."""
        return np.broadcast_to((self.weights * self.dphi)[:, None], (self.n_theta, self.n_phi))

    @cached_property
    def parameter_weights(self) -> NDArray[np.float64]:
        """(nθ, nφ) float: quadrature weights of ``dθ dφ`` (for ∫ f |S_θ × S_φ| dθ dφ)."""
        return self.solid_angle_weights / self.sin_theta[:, None]

    def mesh(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(nθ, nφ) arrays of θ and φ at every grid point."""
        return np.meshgrid(self.theta, self.phi, indexing="ij")

    def integrate(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """``∮ f dΩ`` of grid values ``(nθ, nφ, ...)`` → ``(...)``."""
        return np.tensordot(self.solid_angle_weights, values, axes=([0, 1], [0, 1]))

    # -- basis tables ----------------------------------------------------------
    def _legendre_table(self, derivative: int) -> NDArray[np.float64]:
        """(Lmax+1 orders K, nθ, Lmax+1 degrees L) table of θ-derivative ``derivative``."""
        key = ("legendre", derivative)
        if key not in self._cache:
            tables = legendre(self.lmax, self.cos_theta, derivatives=max(derivative, 0))
            for d, table in enumerate(tables):
                # [K, j, L] layout: one contiguous (nθ × L) matrix per order K for batched matmul
                self._cache[("legendre", d)] = np.ascontiguousarray(table.transpose(2, 0, 1))
        return self._cache[key]

    def _legendre_table_t(self, derivative: int) -> NDArray[np.float64]:
        """(K, L, nθ) contiguous transpose of :meth:`_legendre_table` (for analysis/adjoint)."""
        key = ("legendre_t", derivative)
        if key not in self._cache:
            table = self._legendre_table(derivative)
            self._cache[key] = np.ascontiguousarray(table.transpose(0, 2, 1))
        return self._cache[key]

    @cached_property
    def _index(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        degree, order = degree_order(self.lmax)
        return degree, np.abs(order), order >= 0

    # -- coefficient layout ----------------------------------------------------
    def _split(self, coeffs: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """Flat ``(ncoef, F)`` → cos and sin parts ``(K, L, F)`` (zeros where undefined)."""
        return split_cos_sin(coeffs, self.lmax)

    def _merge(self, cos_part: NDArray, sin_part: NDArray) -> NDArray[np.float64]:
        """Inverse of :meth:`_split`."""
        degree, absk, is_cos = self._index
        out = np.empty((degree.size, cos_part.shape[2]))
        out[is_cos] = cos_part[absk[is_cos], degree[is_cos]]
        out[~is_cos] = sin_part[absk[~is_cos], degree[~is_cos]]
        return out

    def _as_2d(self, coeffs: NDArray[np.float64]) -> tuple[NDArray[np.float64], tuple[int, ...]]:
        coeffs = np.asarray(coeffs, dtype=float)
        ncoef = coeffs.shape[0]
        expected = n_coefficients(self.lmax)
        if ncoef > expected:
            raise ValueError(f"{ncoef} coefficients exceed Lmax={self.lmax} ({expected})")
        if ncoef < expected:  # a lower-degree series: pad with zeros
            pad = np.zeros((expected - ncoef, *coeffs.shape[1:]))
            coeffs = np.concatenate([coeffs, pad], axis=0)
        trailing = coeffs.shape[1:]
        return coeffs.reshape(expected, -1), trailing

    # -- transforms --------------------------------------------------------------
    def synthesize(self, coeffs: NDArray[np.float64], derivative: str = "value") -> NDArray:
        """Grid values of an SH series or one of its partial derivatives.

        Parameters
        ----------
        coeffs : (ncoef, ...) float
            Flat coefficients (``ncoef ≤ (Lmax+1)²``; missing degrees are zero).
        derivative : str
            One of :data:`DERIVATIVES` (``"value"``, ``"theta"``, ``"phi"``,
            ``"theta2"``, ``"thetaphi"``, ``"phi2"``).

        Returns
        -------
        (nθ, nφ, ...) float
        """
        return self.synthesize_many(coeffs, (derivative,))[derivative]

    def synthesize_many(
        self, coeffs: NDArray[np.float64], derivatives: tuple[str, ...]
    ) -> dict[str, NDArray[np.float64]]:
        """Several derivatives of the same series, each ``(nθ, nφ, ...)``.

        Views into one :meth:`synthesize_stack` result (one Legendre product per
        θ-derivative order and one stacked FFT for all of them).
        """
        trailing = np.shape(coeffs)[1:]
        stack = self.synthesize_stack(coeffs, derivatives)  # (D, F, nθ, nφ)
        return {
            d: np.moveaxis(stack[i], 0, -1).reshape(self.n_theta, self.n_phi, *trailing)
            for i, d in enumerate(derivatives)
        }

    def synthesize_stack(
        self, coeffs: NDArray[np.float64], derivatives: tuple[str, ...]
    ) -> NDArray[np.float64]:
        """Several derivatives of a series as one component-major array.

        Parameters
        ----------
        coeffs : (ncoef, F) or (ncoef,) float
        derivatives : tuple of str
            Names from :data:`DERIVATIVES`.

        Returns
        -------
        (D, F, nθ, nφ) float
            C-contiguous, so each field ``[d, f]`` is a contiguous grid (fast pointwise
            arithmetic, FFTs along the last axis).
        """
        flat, _ = self._as_2d(coeffs)
        cos_part, sin_part = self._split(flat)
        stacked = np.concatenate([cos_part, sin_part], axis=2)  # (K, L, 2F)
        orders, slot, phi_order = _spectrum.slots(tuple(DERIVATIVES[d] for d in derivatives))
        sums = np.empty((len(orders), self.lmax + 1, self.n_theta, stacked.shape[2]))
        for i, t in enumerate(orders):
            np.matmul(self._legendre_table(t), stacked, out=sums[i])  # (K, j, 2F)
        n = self.n_phi
        spectrum = np.empty((len(derivatives), flat.shape[1], self.n_theta, n // 2 + 1), complex)
        _spectrum.fill_spectrum(sums, slot, phi_order, self._spectrum_scale, spectrum)
        return scipy.fft.irfft(spectrum, n=n, axis=-1, overwrite_x=True)

    @cached_property
    def _spectrum_scale(self) -> NDArray[np.float64]:
        """(Lmax+1,) factors turning cos/sin amplitudes into irfft half-spectrum entries."""
        scale = np.full(self.lmax + 1, 0.5 * self.n_phi)
        scale[0] = self.n_phi
        return scale

    def analyze(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Quadrature projection of grid values onto the basis.

        Exact for band-limited functions of degree ≤ Lmax (Gauss–Legendre
        nodes ≥ Lmax+1, φ nodes ≥ 2·Lmax+2); for others it is the
        L2-orthogonal projection up to aliasing of degrees beyond the grid.

        Parameters
        ----------
        values : (nθ, nφ, ...) float

        Returns
        -------
        (ncoef, ...) float
        """
        values = np.asarray(values, dtype=float)
        trailing = values.shape[2:]
        flat = values.reshape(self.n_theta, self.n_phi, -1)
        # ∮ f y_LK dΩ / 4π with ∫ f cos Kφ dφ ≈ Δφ Re X_K and ∫ f sin Kφ dφ ≈ −Δφ Im X_K
        spectrum = scipy.fft.rfft(flat, axis=1)[:, : self.lmax + 1]  # (j, K, F)
        weighted = spectrum * (self.weights * self.dphi / (4.0 * np.pi))[:, None, None]
        weighted = weighted.transpose(1, 0, 2)  # (K, j, F)
        table = self._legendre_table_t(0)  # (K, L, j)
        cos_part = table @ weighted.real
        sin_part = -(table @ weighted.imag)
        return self._merge(cos_part, sin_part).reshape(-1, *trailing)

    def synthesize_adjoint(self, grid_values: NDArray[np.float64], derivative: str = "value"):
        """Transpose of :meth:`synthesize`: ``∂/∂c Σ_jk g_jk (D f)_jk`` for ``f = Σ c y``.

        Used to turn a gradient with respect to grid values into one with
        respect to coefficients (energies are sums over grid points).

        Parameters
        ----------
        grid_values : (nθ, nφ, ...) float
        derivative : str
            As in :meth:`synthesize`.

        Returns
        -------
        ((Lmax+1)², ...) float
        """
        return self.synthesize_adjoint_many({derivative: grid_values})

    def synthesize_adjoint_many(self, grid_values: dict[str, NDArray[np.float64]]) -> NDArray:
        """Sum of :meth:`synthesize_adjoint` over several derivatives, with one stacked FFT.

        Parameters
        ----------
        grid_values : dict of str to (nθ, nφ, ...) float
            All with the same trailing shape.
        """
        names = tuple(grid_values)
        trailing = np.shape(grid_values[names[0]])[2:]
        stack = np.stack(
            [
                np.moveaxis(
                    np.asarray(grid_values[d], dtype=float).reshape(self.n_theta, self.n_phi, -1),
                    -1,
                    0,
                )
                for d in names
            ]
        )
        return self.synthesize_adjoint_stack(stack, names).reshape(-1, *trailing)

    def synthesize_adjoint_stack(
        self, grid_values: NDArray[np.float64], derivatives: tuple[str, ...]
    ) -> NDArray[np.float64]:
        """Transpose of :meth:`synthesize_stack`.

        Parameters
        ----------
        grid_values : (D, F, nθ, nφ) float
            ``∂E/∂(D_d S_f)`` on the grid for each name of ``derivatives``.
        derivatives : tuple of str

        Returns
        -------
        (ncoef, F) float
        """
        n_f = grid_values.shape[1]
        spectrum = scipy.fft.rfft(grid_values, axis=-1)  # (D, F, j, nφ/2+1)
        orders, slot, phi_order = _spectrum.slots(tuple(DERIVATIVES[d] for d in derivatives))
        by_order = np.zeros((len(orders), self.lmax + 1, self.n_theta, 2 * n_f))
        _spectrum.gather_spectrum(spectrum, slot, phi_order, by_order)
        total = self._legendre_table_t(orders[0]) @ by_order[0]
        for t, part in zip(orders[1:], by_order[1:], strict=True):
            total += self._legendre_table_t(t) @ part  # one Legendre product per θ order
        return self._merge(total[:, :, :n_f], total[:, :, n_f:])

    # -- mirror-symmetric series (φ → −φ) ------------------------------------------------------
    @cached_property
    def half_multiplicity(self) -> NDArray[np.float64]:
        """(nφ/2 + 1,) float: how many nodes each column of φ ∈ [0, π] stands for under the
        mirror φ → −φ (1 on the mirror plane φ = 0, π; 2 elsewhere)."""
        if self.n_phi % 2:
            raise ValueError(f"a mirror half grid needs an even n_phi, got {self.n_phi}")
        count = np.full(self.n_phi // 2 + 1, 2.0)
        count[[0, -1]] = 1.0
        return count

    def _mirror_plan(self, derivatives: tuple[str, ...], field_even: tuple[bool, ...]):
        pairs_key = ("mirror", derivatives, field_even)
        if pairs_key not in self._cache:
            orders, slot, phi_order = _spectrum.slots(tuple(DERIVATIVES[d] for d in derivatives))
            pairs = _spectrum.mirror_pairs(tuple(DERIVATIVES[d] for d in derivatives), field_even)
            self._cache[pairs_key] = (orders, slot, phi_order, pairs, np.array(field_even))
        return self._cache[pairs_key]

    def _mirror_layout(self, field_even: tuple[bool, ...]) -> tuple[NDArray, NDArray]:
        """Flat positions ``(source in (ncoef, F), destination in (K, L, F))`` of the
        coefficients a mirror-symmetric series keeps: cos for even fields, sin for odd."""
        key = ("mirror_layout", field_even)
        if key not in self._cache:
            degree, absk, is_cos = self._index
            n_f = len(field_even)
            rows = [np.flatnonzero(is_cos == even) for even in field_even]
            source = np.concatenate([r * n_f + f for f, r in enumerate(rows)])
            dest = np.concatenate(
                [(absk[r] * (self.lmax + 1) + degree[r]) * n_f + f for f, r in enumerate(rows)]
            )
            self._cache[key] = (source, dest)
        return self._cache[key]

    def synthesize_stack_mirror(
        self,
        coeffs: NDArray[np.float64],
        derivatives: tuple[str, ...],
        field_even: tuple[bool, ...],
    ) -> NDArray[np.float64]:
        """:meth:`synthesize_stack` of a mirror-symmetric series on the half grid φ ∈ [0, π].

        Each field ``f`` is even (``field_even[f]``: only its K ≥ 0, cos, coefficients are
        read) or odd (only K < 0, sin) under φ → −φ; the other half of the grid is the
        mirror image. Even and odd outputs are paired into one FFT each (see
        :mod:`spharm_mech.sh._spectrum`), so this costs about half a full synthesis.

        Parameters
        ----------
        coeffs : (ncoef, F) float
        derivatives : tuple of str
        field_even : tuple of F bool

        Returns
        -------
        (D, F, nθ, nφ/2 + 1) float
            Equal to ``synthesize_stack(coeffs)[..., : nφ/2 + 1]`` for such a series.
        """
        flat, _ = self._as_2d(coeffs)
        n_f = flat.shape[1]
        if len(field_even) != n_f:
            raise ValueError(f"field_even has {len(field_even)} entries for {n_f} fields")
        source, dest = self._mirror_layout(tuple(field_even))
        parts = np.zeros((self.lmax + 1, self.lmax + 1, n_f))  # (K, L, F): the kept part
        parts.reshape(-1)[dest] = flat.reshape(-1)[source]
        orders, slot, phi_order, pairs, even = self._mirror_plan(derivatives, tuple(field_even))
        sums = np.empty((len(orders), self.lmax + 1, self.n_theta, n_f))
        for i, t in enumerate(orders):
            np.matmul(self._legendre_table(t), parts, out=sums[i])
        n = self.n_phi
        spectrum = np.empty((pairs.shape[0], self.n_theta, n // 2 + 1), complex)
        _spectrum.fill_mirror_spectrum(
            sums, pairs, slot, phi_order, even, self._spectrum_scale, spectrum
        )
        h = scipy.fft.irfft(spectrum, n=n, axis=-1, overwrite_x=True)
        out = np.empty((len(derivatives), n_f, self.n_theta, n // 2 + 1))
        _spectrum.split_mirror_pairs(h, pairs, out.reshape(-1, self.n_theta, n // 2 + 1))
        return out

    def synthesize_adjoint_stack_mirror(
        self,
        grid_values: NDArray[np.float64],
        derivatives: tuple[str, ...],
        field_even: tuple[bool, ...],
    ) -> NDArray[np.float64]:
        """Transpose of :meth:`synthesize_stack_mirror`: the gradient with respect to the
        mirror-symmetric coefficients of ``Σ_half g · (D f)``.

        Parameters
        ----------
        grid_values : (D, F, nθ, nφ/2 + 1) float
            Gradients on the half grid, each node off the mirror plane counted for itself
            and its mirror image (weights × :attr:`half_multiplicity`); odd outputs on the
            plane are ignored (they are zero there).
        derivatives : tuple of str
        field_even : tuple of F bool

        Returns
        -------
        (ncoef, F) float
            Zero at the coefficients the symmetry excludes.
        """
        n_d, n_f = grid_values.shape[:2]
        orders, slot, phi_order, pairs, even = self._mirror_plan(derivatives, tuple(field_even))
        n = self.n_phi
        sequence = np.empty((pairs.shape[0], self.n_theta, n))
        _spectrum.join_mirror_pairs(
            np.ascontiguousarray(grid_values).reshape(n_d * n_f, self.n_theta, -1),
            pairs,
            sequence,
        )
        spectrum = scipy.fft.rfft(sequence, axis=-1, overwrite_x=True)
        by_order = np.zeros((len(orders), self.lmax + 1, self.n_theta, n_f))
        _spectrum.gather_mirror_spectrum(spectrum, pairs, slot, phi_order, even, by_order)
        total = self._legendre_table_t(orders[0]) @ by_order[0]
        for t, part in zip(orders[1:], by_order[1:], strict=True):
            total += self._legendre_table_t(t) @ part
        source, dest = self._mirror_layout(tuple(field_even))
        out = np.zeros((n_coefficients(self.lmax), n_f))
        out.reshape(-1)[source] = total.reshape(-1)[dest]
        return out


def _orders(n_orders: int) -> NDArray[np.float64]:
    return np.arange(n_orders, dtype=float)[:, None, None]


def _phi_derivative(a: NDArray, b: NDArray, order: int) -> tuple[NDArray, NDArray]:
    """φ-derivative of ``a_K cos Kφ + b_K sin Kφ`` in terms of new (a, b)."""
    k = _orders(a.shape[0])
    for _ in range(order):
        a, b = k * b, -k * a
    return a, b


def split_cos_sin(flat: NDArray[np.float64], lmax: int) -> tuple[NDArray, NDArray]:
    """Flat ``(ncoef, F)`` coefficients → cos and sin parts ``(K, L, F)`` (zero where K > L)."""
    degree, order = degree_order(lmax)
    absk, is_cos = np.abs(order), order >= 0
    cos_part = np.zeros((lmax + 1, lmax + 1, flat.shape[1]))
    sin_part = np.zeros_like(cos_part)
    cos_part[absk[is_cos], degree[is_cos]] = flat[is_cos]
    sin_part[absk[~is_cos], degree[~is_cos]] = flat[~is_cos]
    return cos_part, sin_part


def evaluate_many(
    coeffs: NDArray[np.float64],
    theta: NDArray[np.float64],
    phi: NDArray[np.float64],
    derivatives: tuple[str, ...] = ("value",),
    *,
    chunk: int = 1024,
) -> dict[str, NDArray[np.float64]]:
    """Values (and partial derivatives) of an SH series at arbitrary (θ, φ).

    Separable like the grid synthesis: a Legendre sum per order K, then
    ``Σ_K a_K cos Kφ + b_K sin Kφ``; cost ``O(N·Lmax²·F)``, memory bounded by
    ``chunk``.

    Parameters
    ----------
    coeffs : (ncoef, ...) float
    theta, phi : (N,) float
        Points on the parameter sphere (radians).
    derivatives : tuple of str
        Names from :data:`DERIVATIVES`.
    chunk : int
        Points per chunk (memory ~ chunk·(Lmax+1)²·8 bytes per θ-derivative order).

    Returns
    -------
    dict of str to (N, ...) float
    """
    from spharm_mech.conventions import lmax_from_count

    coeffs = np.asarray(coeffs, dtype=float)
    lmax = lmax_from_count(coeffs.shape[0])
    flat = coeffs.reshape(coeffs.shape[0], -1)
    cos_part, sin_part = split_cos_sin(flat, lmax)
    theta = np.ravel(theta)
    phi = np.ravel(phi)
    orders = np.arange(lmax + 1)
    max_theta_order = max(DERIVATIVES[d][0] for d in derivatives)
    out = {d: np.empty((theta.size, flat.shape[1])) for d in derivatives}
    for start in range(0, theta.size, chunk):
        sl = slice(start, start + chunk)
        tables = legendre(
            lmax, np.cos(theta[sl]), sin_theta=np.sin(theta[sl]), derivatives=max_theta_order
        )
        mphi = (orders[:, None] * phi[sl][None, :])[..., None]
        cos_m, sin_m = np.cos(mphi), np.sin(mphi)
        sums = {}
        for d in derivatives:
            t_order, p_order = DERIVATIVES[d]
            if t_order not in sums:
                table = tables[t_order].transpose(2, 0, 1)  # (K, n, L)
                sums[t_order] = (table @ cos_part, table @ sin_part)
            a, b = _phi_derivative(*sums[t_order], p_order)
            out[d][sl] = (a * cos_m + b * sin_m).sum(axis=0)
    return {d: v.reshape(theta.size, *coeffs.shape[1:]) for d, v in out.items()}


def evaluate(
    coeffs: NDArray[np.float64],
    theta: NDArray[np.float64],
    phi: NDArray[np.float64],
    *,
    chunk: int = 1024,
) -> NDArray[np.float64]:
    """Values ``(N, ...)`` of an SH series at arbitrary (θ, φ); see :func:`evaluate_many`."""
    return evaluate_many(coeffs, theta, phi, ("value",), chunk=chunk)["value"]
