"""Least-squares SH fitting, field transfer, convergence and plots: against known answers.

Reference values come from analytic shapes (ellipsoids of docs/architecture.md,
"Reference values"), from the
project's reference basis ``real_sh`` (itself tested against scipy), from
randomly drawn band-limited coefficients, and from linear algebra identities.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from spharm_mech.conventions import coefficient_index, n_coefficients
from spharm_mech.errors import InputError
from spharm_mech.fit.convergence import convergence_study, plot_convergence
from spharm_mech.fit.design import design_matrix, order_major_permutation
from spharm_mech.fit.fields import transfer_fields
from spharm_mech.fit.lsq import fit_sh, normal_equations, solve_normal_equations, solve_spd
from spharm_mech.fit.pipeline import fit_mesh, resolve_field, rotate_fields
from spharm_mech.sh.basis import degree_order, real_sh
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.align import rotate_parameters
from spharm_mech.surface.mesh import vertex_areas
from spharm_mech.surface.shape import SHShape
from spharm_mech.surface.triangulate import icosphere, unit_vectors_to_angles
from spharm_mech.synthetic.embryo import egg_outline

RNG = np.random.default_rng(1234)


def random_angles(n, rng=RNG):
    u = rng.normal(size=(n, 3))
    return unit_vectors_to_angles(u / np.linalg.norm(u, axis=1, keepdims=True))


@pytest.mark.parametrize("lmax", [0, 1, 5, 20])
def test_design_matrix_equals_reference_basis(lmax):
    theta, phi = random_angles(300)
    theta[:2] = [0.0, np.pi]  # the poles
    assert np.allclose(design_matrix(lmax, theta, phi), real_sh(lmax, theta, phi)["y"], atol=1e-12)
    perm = order_major_permutation(lmax)
    assert np.array_equal(np.sort(perm), np.arange(n_coefficients(lmax)))


def test_fit_recovers_random_band_limited_coefficients():
    lmax = 10
    truth = RNG.normal(size=(n_coefficients(lmax), 3))
    theta, phi = random_angles(1500)
    values = real_sh(lmax, theta, phi)["y"] @ truth
    coeffs, rms = fit_sh(lmax, theta, phi, values, RNG.uniform(0.5, 2, 1500), smoothing=0.0)
    assert np.abs(coeffs - truth).max() < 1e-10
    assert np.all(rms < 1e-6 * np.sqrt((values**2).mean(axis=0)))


def test_smoothing_is_the_documented_spectral_filter():
    # exact quadrature samples: the data term is Σ (c − ĉ)², so c = ĉ / (1 + λ [L(L+1)]²)
    lmax, lam = 6, 1e-3
    grid = SHGrid(lmax)
    theta, phi = grid.mesh()
    weights = np.broadcast_to(grid.solid_angle_weights, theta.shape).ravel()
    truth = RNG.normal(size=n_coefficients(lmax))
    values = real_sh(lmax, theta.ravel(), phi.ravel())["y"] @ truth
    coeffs, _ = fit_sh(lmax, theta.ravel(), phi.ravel(), values, weights, smoothing=lam)
    degree, _ = degree_order(lmax)
    expected = truth / (1.0 + lam * (degree * (degree + 1.0)) ** 2)
    assert np.allclose(coeffs[:, 0], expected, atol=1e-12)


def test_truncated_subproblem_equals_direct_fit():
    theta, phi = random_angles(800)
    values = RNG.normal(size=(800, 2))
    eq = normal_equations(12, theta, phi, values)
    sub, _ = solve_normal_equations(eq, lmax=5, smoothing=1e-6)
    direct, _ = fit_sh(5, theta, phi, values, smoothing=1e-6)
    assert np.allclose(sub, direct, atol=1e-10)
    # against plain lstsq (no smoothing): same minimiser
    a = real_sh(5, theta, phi)["y"]
    ref = np.linalg.lstsq(a, values, rcond=None)[0]
    assert np.allclose(solve_normal_equations(eq, lmax=5, smoothing=0.0)[0], ref, atol=1e-10)


def test_solve_spd_matches_lapack_also_when_ill_conditioned():
    q = np.linalg.qr(RNG.normal(size=(60, 60)))[0]
    for cond in (5.0, 1e12):  # the second forces the Cholesky fallback
        m = q @ np.diag(np.geomspace(1.0, cond, 60)) @ q.T
        b = RNG.normal(size=(60, 4))
        ref = scipy.linalg.solve(m, b, assume_a="pos")
        assert np.allclose(solve_spd(m, b), ref, rtol=1e-6, atol=1e-9 * np.abs(ref).max())


@pytest.mark.parametrize(("abc", "area"), [((3, 2, 1), 48.8821463), ((250, 100, 100), 261518.3638)])
def test_fit_mesh_of_an_ellipsoid_is_exactly_degree_one(abc, area):
    # vertices on x = a sinθcosφ, ... parameterised by their own sphere directions
    sphere, faces = icosphere(4)
    theta, phi = unit_vectors_to_angles(sphere)
    verts = sphere * np.asarray(abc, float)
    shape, report = fit_mesh(verts, faces, theta, phi, lmax=6, smoothing=0.0)
    expected = np.zeros_like(shape.coeffs)
    expected[coefficient_index(1, 1), 0] = abc[0] / np.sqrt(3)
    expected[coefficient_index(1, -1), 1] = abc[1] / np.sqrt(3)
    expected[coefficient_index(1, 0), 2] = abc[2] / np.sqrt(3)
    assert np.abs(shape.coeffs - expected).max() < 1e-9 * max(abc)
    assert shape.measure()["area"] == pytest.approx(area, rel=1e-7)
    assert report["residual_max_um"] < 1e-8 * max(abc)


def test_vertex_areas_sum_to_mesh_area():
    sphere, faces = icosphere(3)
    a = vertex_areas(sphere * [2.0, 1.0, 1.0], faces)
    v = (sphere * [2.0, 1.0, 1.0])[faces]
    total = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum()
    assert a.sum() == pytest.approx(total, rel=1e-12)
    assert np.all(a > 0)


def test_area_weighting_removes_sampling_bias():
    # sample a sphere 10x more densely on one hemisphere: unweighted, the fit of a
    # field f = u_z tilts toward that side; with cell areas as weights it is exact
    lmax = 3
    theta, phi = random_angles(20000)
    keep = (np.cos(theta) > 0) | (RNG.random(theta.size) < 0.1)
    theta, phi = theta[keep], phi[keep]
    # Voronoi-like weights: inverse local density
    density = np.where(np.cos(theta) > 0, 1.0, 0.1)
    f = np.cos(theta) + 0.3 * np.cos(theta) ** 2
    truth = np.zeros(n_coefficients(lmax))
    truth[coefficient_index(0, 0)] = 0.1
    truth[coefficient_index(1, 0)] = 1 / np.sqrt(3)
    truth[coefficient_index(2, 0)] = 0.3 * 2 / (3 * np.sqrt(5))
    weighted, _ = fit_sh(lmax, theta, phi, f, 1.0 / density, smoothing=0.0)
    assert np.allclose(weighted[:, 0], truth, atol=1e-10)  # exactly representable either way
    # with noise, the weighting decides what "best" means; unweighted is biased
    noisy = f + np.where(np.cos(theta) > 0, 0.2, 0.0)  # offset only on the dense side
    w_fit, _ = fit_sh(0, theta, phi, noisy, 1.0 / density, smoothing=0.0)
    u_fit, _ = fit_sh(0, theta, phi, noisy, None, smoothing=0.0)
    true_mean = 0.1 + 0.1  # area mean of f (0.1) plus half the sphere offset by 0.2
    assert abs(w_fit[0, 0] - true_mean) < 0.03
    assert abs(u_fit[0, 0] - true_mean) > 0.05


def test_transfer_fields_constant_linear_and_nearest():
    pts = RNG.uniform(-10, 10, size=(3000, 3))
    targets = RNG.uniform(-8, 8, size=(200, 3))
    fields, report = transfer_fields(
        pts, {"one": np.ones(3000), "x": pts[:, 0]}, targets, k=8, sigma=1.0
    )
    assert np.allclose(fields["one"], 1.0)
    # a weighted average of a linear function is off by at most the neighbourhood radius
    assert np.abs(fields["x"] - targets[:, 0]).max() < 3.0
    assert report["sigma_um"] == 1.0
    near, _ = transfer_fields(pts, {"x": pts[:, 0]}, pts[:50] + 1e-6, k=8, sigma=1e-3)
    assert np.allclose(near["x"], pts[:50, 0], atol=1e-9)


def test_rotate_fields_matches_rotate_parameters():
    lmax = 8
    q = np.linalg.qr(RNG.normal(size=(3, 3)))[0]
    shape = SHShape(egg_outline(lmax), {"a": RNG.normal(size=81), "b": RNG.normal(size=81)})
    ref = rotate_parameters(shape, q)
    ours = rotate_fields(shape.fields, q, lmax)
    for name in ("a", "b"):
        assert np.allclose(ours[name], ref.fields[name], atol=1e-11)


def test_resolve_field_rules():
    names = ["Twi", "sna__6", "Dfd"]
    assert resolve_field(names, "auto", ("sna", "twi"), "d-v") == "sna__6"
    assert resolve_field(["TWI", "x"], "auto", ("sna", "twi"), "d-v") == "TWI"
    assert resolve_field(names, None, ("sna",), "d-v") is None
    assert resolve_field(["x"], "auto", ("sna",), "d-v") is None
    with pytest.raises(InputError, match="no field 'zen'"):
        resolve_field(names, "zen", ("sna",), "d-v")


def egg_mesh(level=5, lmax=8):
    shape = SHShape(egg_outline(lmax))
    tri = shape.triangulate(level)
    return tri.verts, tri.faces, tri.theta, tri.phi


def test_convergence_study_and_figure(tmp_path):
    verts, faces, theta, phi = egg_mesh()
    table = convergence_study(verts, faces, theta, phi, lmaxes=[1, 2, 4, 8, 12])
    assert list(table["lmax"]) == [1, 2, 4, 8, 12]
    # the egg is exactly degree 3 in its own parameterisation: from L = 4 on the series
    # reproduces the mesh up to the mesh's own chord error (area of a 10k-vertex mesh
    # of a smooth surface is ~0.03 % below the surface's)
    err = table.set_index("lmax")
    assert abs(err.loc[1, "area_error_pct"]) > 0.5
    for lmax in (4, 8, 12):
        assert abs(err.loc[lmax, "area_error_pct"]) < 0.1
        assert abs(err.loc[lmax, "volume_error_pct"]) < 0.1
        assert err.loc[lmax, "mean_distance_um"] < 0.05
    assert err.loc[1, "mean_distance_um"] > 10 * err.loc[8, "mean_distance_um"]
    png = plot_convergence(table, tmp_path / "c.png")
    assert png.stat().st_size > 10_000


def test_angular_map_and_3d_view_png(tmp_path):
    from spharm_mech.plot.maps import grid_values, plot_angular_maps
    from spharm_mech.plot.view3d import plot_embryo_3d

    lmax = 4
    field = np.zeros(n_coefficients(lmax))
    field[coefficient_index(1, 0)] = 1.0  # = √3 cos θ
    shape = SHShape(egg_outline(lmax), {"g": field})
    theta, phi, values = grid_values(shape, "g")
    assert np.allclose(values, np.sqrt(3) * np.cos(theta)[:, None] * np.ones(phi.size))
    p1 = plot_angular_maps(shape, ["g", "mean_curvature"], tmp_path / "m.png")
    p2 = plot_embryo_3d(shape, "g", tmp_path / "v.png", level=3)
    import matplotlib.image

    for p in (p1, p2):
        img = matplotlib.image.imread(p)
        assert img.shape[0] > 200 and img.shape[1] > 400
        assert img[..., :3].std() > 0.05  # not blank
