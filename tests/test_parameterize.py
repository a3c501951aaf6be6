"""Tests of stage 3, spherical parameterisation.

Truths used here do not come from the code under test: test meshes are built
with open3d / scikit-image (or analytic radial functions), orientation is
checked by an independent signed-volume computation ``a · (b × c)`` on the
sphere, area shares are recomputed from the mesh and the sphere, and the
identity test uses an SVD Procrustes rotation.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
from conftest import require_data
from skimage.measure import marching_cubes

from spharm_mech.bench.parameterize import benchmark_parameterize
from spharm_mech.parameterize import map_quality, parameterize_sphere, sphere_angles
from spharm_mech.parameterize.mobius import boost, mobius_normalize

DATA = Path(__file__).parents[1] / ".." / "shared" / "data"
LIGHTSHEET = DATA / "meshes" / "drosophila_CAAX-mCherry_mesh_remeshed.obj"


# ----------------------------------------------------------------- test meshes
def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere from open3d (outward oriented)."""
    m = o3d.geometry.TriangleMesh.create_icosahedron(1.0).subdivide_midpoint(subdivisions)
    v = np.asarray(m.vertices)
    return v / np.linalg.norm(v, axis=1, keepdims=True), np.asarray(m.triangles, dtype=np.int64)


def marching_cubes_mesh(sdf, lo, hi, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Isosurface sdf = 0 (sdf < 0 inside) with Lewiner marching cubes, outward faces."""
    # Offset the grid by an irrational fraction so no grid node lies on the surface.
    axes = [np.arange(a - 2 * h, b + 2 * h, h) + 0.1234567 * h for a, b in zip(lo, hi, strict=True)]
    grid = np.meshgrid(*axes, indexing="ij")
    v, f, _, _ = marching_cubes(sdf(*grid), 0.0, spacing=(h, h, h), method="lewiner")
    v = v + np.array([ax[0] for ax in axes])
    f = f.astype(np.int64)
    if signed_volumes(v - v.mean(0), f).sum() < 0:
        f = f[:, ::-1].copy()
    return v, f


def fan_fill_holes(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Close each boundary loop with a fan around a new vertex at the loop's centroid."""
    src, dst = f.ravel(), np.roll(f, -1, axis=1).ravel()
    directed = set(zip(src.tolist(), dst.tolist(), strict=True))
    nxt = {a: b for a, b in zip(src.tolist(), dst.tolist(), strict=True) if (b, a) not in directed}
    verts, faces, seen = [v], [f], set()
    n = len(v)
    for start in list(nxt):
        if start in seen:
            continue
        loop, cur = [start], nxt[start]
        seen.add(start)
        while cur != start:
            loop.append(cur)
            seen.add(cur)
            cur = nxt[cur]
        lp = np.array(loop)
        verts.append(v[lp].mean(axis=0, keepdims=True))
        # boundary edge a→b belongs to a face; the fan triangle uses b→a
        faces.append(np.column_stack([np.roll(lp, -1), lp, np.full(len(lp), n)]))
        n += 1
    return np.concatenate(verts), np.concatenate(faces)


# ------------------------------------------------------- independent measures
def signed_volumes(x: np.ndarray, f: np.ndarray) -> np.ndarray:
    """6 × signed volume of (0, a, b, c), written out component-wise."""
    a, b, c = x[f[:, 0]], x[f[:, 1]], x[f[:, 2]]
    bxc = np.stack(
        [
            b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1],
            b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2],
            b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0],
        ],
        axis=1,
    )
    return (a * bxc).sum(axis=1)


def n_flipped(x: np.ndarray, f: np.ndarray) -> int:
    return int(np.count_nonzero(signed_volumes(x, f) <= 0))


def area_log_ratio_p95(v: np.ndarray, f: np.ndarray, x: np.ndarray) -> float:
    """95th percentile of |log(sphere area share / mesh area share)| (chordal areas)."""

    def areas(p):
        e1, e2 = p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]
        return 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)

    am, asph = areas(v), areas(x)
    return float(np.percentile(np.abs(np.log((asph / asph.sum()) / (am / am.sum()))), 95))


def assert_valid_map(result, v: np.ndarray, f: np.ndarray) -> None:
    x = result.sphere_xyz
    assert x.shape == v.shape
    np.testing.assert_allclose(np.linalg.norm(x, axis=1), 1.0, atol=1e-12)
    assert n_flipped(x, f) == 0
    assert result.quality["flipped_triangles"] == 0
    assert result.quality["covering_degree"] == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(np.cos(result.theta), x[:, 2], atol=1e-12)
    assert np.all((result.phi >= -np.pi) & (result.phi < np.pi))
    np.testing.assert_allclose(np.sin(result.theta) * np.cos(result.phi), x[:, 0], atol=1e-9)
    np.testing.assert_allclose(np.sin(result.theta) * np.sin(result.phi), x[:, 1], atol=1e-9)
    json.dumps(result.quality)  # sidecar-ready


# ----------------------------------------------------------------------- tests
def test_sphere_angles_convention():
    pts = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [0, 0, -1.0], [-1.0, 0, 0]])
    theta, phi = sphere_angles(pts)
    np.testing.assert_allclose(theta, [np.pi / 2, np.pi / 2, 0, np.pi, np.pi / 2])
    np.testing.assert_allclose(phi[:2], [0, np.pi / 2])
    assert phi[4] == -np.pi  # φ ∈ [−π, π): the negative x axis is −π


def test_map_quality_identity_and_flips():
    v, f = icosphere(3)
    q = map_quality(v, f, v)
    assert q["flipped_triangles"] == 0
    assert q["area_log_ratio_abs_max"] < 5e-3  # geodesic vs chordal shares differ slightly
    assert q["conformal_distortion_mean"] == pytest.approx(1.0, abs=1e-9)
    assert q["angle_log_ratio_abs_p95"] == pytest.approx(0.0, abs=1e-9)
    assert q["covering_degree"] == pytest.approx(1.0, abs=1e-12)
    mirrored = v * np.array([-1.0, 1.0, 1.0])
    assert map_quality(v, f, mirrored)["flipped_triangles"] == len(f)
    assert map_quality(v, f, mirrored)["covering_degree"] == pytest.approx(-1.0, abs=1e-12)
    swapped = v.copy()
    swapped[[0, 1]] = swapped[[1, 0]]
    assert map_quality(v, f, swapped)["flipped_triangles"] == n_flipped(swapped, f) > 0


def test_mobius_boost_is_a_sphere_automorphism():
    v, _ = icosphere(2)
    c = np.array([0.3, -0.2, 0.5])
    out = boost(np.vstack([v, c / np.linalg.norm(c)]), c)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-12)
    # points crowd toward c's direction before; the boost spreads them out
    crowded = boost(v, -c)
    w = np.ones(len(v))
    balanced, _ = mobius_normalize(crowded, w)
    assert np.linalg.norm(crowded.mean(0)) > 0.1
    assert np.linalg.norm(balanced.mean(0)) < 1e-8


def test_icosphere_maps_to_itself_up_to_rotation():
    v, f = icosphere(4)
    res = parameterize_sphere(v, f)
    assert_valid_map(res, v, f)
    x = res.sphere_xyz
    u, _, vt = np.linalg.svd(x.T @ v)
    d = np.sign(np.linalg.det(u @ vt))
    rot = u @ np.diag([1.0, 1.0, d]) @ vt  # proper rotation: orientation is kept
    assert d > 0
    assert np.abs(v @ rot.T - x).max() < 5e-3
    assert res.quality["area_log_ratio_abs_p95"] < 0.01
    assert area_log_ratio_p95(v, f, x) < 0.01


def test_icosphere_ellipsoid_area_correction():
    v, f = icosphere(5)
    v = v * np.array([250.0, 100.0, 100.0])  # µm, strongly elongated
    conformal = parameterize_sphere(v, f, area_iterations=0)
    relaxed = parameterize_sphere(v, f)
    assert_valid_map(conformal, v, f)
    assert_valid_map(relaxed, v, f)
    p95_conf = area_log_ratio_p95(v, f, conformal.sphere_xyz)
    p95_relax = area_log_ratio_p95(v, f, relaxed.sphere_xyz)
    assert p95_relax < 0.2
    assert p95_relax < 0.1 * p95_conf
    assert relaxed.quality["area_log_ratio_abs_p95"] < 0.2
    # Möbius-balanced: the mesh-area-weighted centroid of the map is the origin
    m = np.zeros(len(v))
    e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    np.add.at(m, f.ravel(), np.repeat(np.linalg.norm(np.cross(e1, e2), axis=1), 3))
    for res in (conformal, relaxed):
        assert np.linalg.norm(m @ res.sphere_xyz / m.sum()) < 1e-3


def test_marching_cubes_ellipsoid():
    a, b, c = 250.0, 100.0, 100.0

    def sdf(x, y, z):
        return np.sqrt((x / a) ** 2 + (y / b) ** 2 + (z / c) ** 2) - 1.0

    v, f = marching_cubes_mesh(sdf, (-a, -b, -c), (a, b, c), h=9.0)
    conformal = parameterize_sphere(v, f, area_iterations=0)
    relaxed = parameterize_sphere(v, f)
    assert_valid_map(relaxed, v, f)
    assert n_flipped(conformal.sphere_xyz, f) == 0
    p95_relax = area_log_ratio_p95(v, f, relaxed.sphere_xyz)
    assert p95_relax < 0.2
    assert p95_relax < 0.1 * area_log_ratio_p95(v, f, conformal.sphere_xyz)
    # the long axis ends up along a great circle through antipodal points
    tips = relaxed.sphere_xyz[[np.argmin(v[:, 0]), np.argmax(v[:, 0])]]
    assert tips[0] @ tips[1] < -0.95


def test_peanut_radial_shape():
    """Star-shaped dumbbell with a narrow waist (radius 0.35 vs 1.45 at the lobes)."""
    u, f = icosphere(4)
    r = 1.0 + 0.55 * np.cos(2.0 * np.arccos(u[:, 2])) - 0.1 * u[:, 2] ** 4
    v = u * r[:, None] * np.array([1.0, 0.8, 1.0])
    res = parameterize_sphere(v, f)
    assert_valid_map(res, v, f)
    assert res.quality["area_log_ratio_abs_p95"] < 0.2


def capsule_sdf(arc_r: float, tube_r: float, half_angle_deg: float):
    """Signed distance to a tube of radius tube_r around a circular arc (genus 0)."""
    half = np.deg2rad(half_angle_deg)
    ends = [arc_r * np.array([np.cos(s * half), np.sin(s * half)]) for s in (-1, 1)]

    def sdf(x, y, z):
        on_arc = np.abs(np.arctan2(y, x)) <= half
        d_arc = np.hypot(np.hypot(x, y) - arc_r, z)
        d_end = np.minimum(*[np.sqrt((x - e[0]) ** 2 + (y - e[1]) ** 2 + z**2) for e in ends])
        return np.where(on_arc, d_arc, d_end) - tube_r

    return sdf


def test_banana_non_star_shaped():
    """An embryo-proportioned bent tube (100° arc of radius 1.6, tube radius 0.6)."""
    sdf = capsule_sdf(1.6, 0.6, 50.0)
    v, f = marching_cubes_mesh(sdf, (-0.2, -2.0, -0.7), (2.4, 2.0, 0.7), h=0.06)
    conformal = parameterize_sphere(v, f, area_iterations=0)
    res = parameterize_sphere(v, f)
    assert_valid_map(res, v, f)
    p95 = area_log_ratio_p95(v, f, res.sphere_xyz)
    assert p95 < 0.2
    assert p95 < 0.1 * area_log_ratio_p95(v, f, conformal.sphere_xyz)


def test_long_bent_capsule_stays_bijective():
    """Stress case: a thin 240° tube (length/diameter ≈ 8). The conformal map
    squeezes its ends by ~e^-10; the relaxation must stay flip-free and
    bijective and remove most of that, even if it does not fully converge."""
    v, f = marching_cubes_mesh(
        capsule_sdf(1.6, 0.5, 120.0), (-2.2, -2.2, -0.6), (2.2, 2.2, 0.6), 0.07
    )
    conformal = parameterize_sphere(v, f, area_iterations=0)
    res = parameterize_sphere(v, f)
    assert_valid_map(res, v, f)
    assert area_log_ratio_p95(v, f, res.sphere_xyz) < 0.5 * area_log_ratio_p95(
        v, f, conformal.sphere_xyz
    )


def test_rejects_meshes_that_are_not_closed_genus0():
    v, f = icosphere(2)
    with pytest.raises(ValueError, match="not closed"):
        parameterize_sphere(v, f[1:])
    with pytest.raises(ValueError, match="inward"):
        parameterize_sphere(v, f[:, ::-1])
    # torus (genus 1) from a periodic grid
    n, m = 24, 12
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    t, p = 2 * np.pi * i.ravel() / n, 2 * np.pi * j.ravel() / m
    tv = np.column_stack([(2 + np.cos(p)) * np.cos(t), (2 + np.cos(p)) * np.sin(t), np.sin(p)])
    idx = (i * m + j).ravel()
    right = (((i + 1) % n) * m + j).ravel()
    up = (i * m + (j + 1) % m).ravel()
    diag = (((i + 1) % n) * m + (j + 1) % m).ravel()
    tf = np.concatenate([np.column_stack([idx, right, diag]), np.column_stack([idx, diag, up])])
    with pytest.raises(ValueError, match="Euler characteristic is 0"):
        parameterize_sphere(tv, tf)


def test_benchmark_reports_time_and_quality():
    v, f = icosphere(3)
    out = benchmark_parameterize(v * 7.0, f)
    assert out["wall_time_s"] > 0
    assert out["n_faces"] == len(f)
    assert out["quality"]["flipped_triangles"] == 0
    json.dumps(out)


@pytest.mark.realdata
def test_lightsheet_mesh_hole_filled():
    require_data(LIGHTSHEET)
    m = o3d.io.read_triangle_mesh(str(LIGHTSHEET))
    v, f = fan_fill_holes(np.asarray(m.vertices), np.asarray(m.triangles, dtype=np.int64))
    if signed_volumes(v - v.mean(0), f).sum() < 0:  # the file's faces wind inward
        f = f[:, ::-1].copy()
    res = parameterize_sphere(v, f)
    assert_valid_map(res, v, f)
    q = res.quality
    assert q["area_log_ratio_abs_p95"] < 0.1
    assert q["area_log_ratio_abs_p95"] == pytest.approx(
        area_log_ratio_p95(v, f, res.sphere_xyz), abs=0.01
    )
    for key in (
        "area_ratio_median",
        "area_ratio_p05",
        "area_ratio_p95",
        "area_log_ratio_abs_max",
        "angle_log_ratio_abs_mean",
        "conformal_distortion_p95",
    ):
        assert isinstance(q[key], float) and np.isfinite(q[key])


@pytest.mark.parametrize("maker", ["create_tetrahedron", "create_octahedron", "create_box"])
def test_tiny_polyhedra_get_equal_area_maps(maker):
    """Few-vertex meshes whose faces all have equal area must map to equal solid angles."""
    m = getattr(o3d.geometry.TriangleMesh, maker)()
    v = np.asarray(m.vertices)
    v = v - v.mean(axis=0)
    f = np.asarray(m.triangles, dtype=np.int64)
    res = parameterize_sphere(v, f)
    assert n_flipped(res.sphere_xyz, f) == 0
    # independent solid angles (Van Oosterom–Strackee), each should be 4π / F
    a, b, c = (res.sphere_xyz[f[:, k]] for k in range(3))
    num = signed_volumes(res.sphere_xyz, f)
    den = 1 + (a * b).sum(1) + (b * c).sum(1) + (c * a).sum(1)
    omega = 2 * np.arctan2(num, den)
    np.testing.assert_allclose(omega, 4 * np.pi / len(f), rtol=1e-3)


def test_uniform_weight_fallback_is_flip_free():
    from spharm_mech.parameterize.conformal import conformal_map

    v, f = icosphere(4)
    v = v * np.array([250.0, 100.0, 100.0])
    x, info = conformal_map(v, f, weights="uniform")
    assert n_flipped(x, f) == 0
    np.testing.assert_allclose(np.linalg.norm(x, axis=1), 1.0, atol=1e-12)


def test_area_energy_gradient_matches_finite_differences():
    from spharm_mech.parameterize.area import _Energy, _tangent

    u, f = icosphere(2)
    rng = np.random.default_rng(0)
    x = u + 0.02 * rng.normal(size=u.shape)
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    en = _Energy(u * np.array([3.0, 1.0, 1.0]), f, conformal_weight=0.05)
    g = en.grad(x, en.state(x))
    d = _tangent(x, rng.normal(size=x.shape))
    h = 1e-6
    e_plus = en.value(x + h * d, en.state(x + h * d))[0]
    e_minus = en.value(x - h * d, en.state(x - h * d))[0]
    assert (e_plus - e_minus) / (2 * h) == pytest.approx(float(np.sum(g * d)), rel=1e-6)


@pytest.mark.slow
@pytest.mark.realdata
def test_bdtnp_reconstructed_surface():
    """End to end on the surface stage's mesh of the 6,078 BDTNP nuclei (~20k triangles)."""
    geometry = DATA / "bdtnp" / "geometry.txt"
    require_data(geometry)
    reconstruct = pytest.importorskip("spharm_mech.reconstruct")
    xyz = np.loadtxt(geometry, skiprows=1)
    v, f = reconstruct.surface_from_points(xyz, target_triangles=20000)
    res = parameterize_sphere(v, f)
    assert_valid_map(res, v, f)
    assert area_log_ratio_p95(v, f, res.sphere_xyz) < 0.05
