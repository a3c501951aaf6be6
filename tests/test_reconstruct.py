"""Surfacing points into genus-0 meshes (spharm_mech.reconstruct).

Reference numbers come from geometry (sphere/ellipsoid area and volume, the table of
docs/architecture.md, "Reference values"), from the paper (BDTNP outline: 0.1492 mm², 4.38e-3 mm³),
and from the data README (light-sheet mesh: 34 boundary edges).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import require_data

from spharm_mech.errors import InputError
from spharm_mech.io.points import read_points
from spharm_mech.reconstruct import (
    MeshCheckError,
    check_genus0,
    close_holes,
    estimate_normals,
    load_mesh,
    mesh_area,
    orient_outward,
    reconstruct_surface,
    repair_mesh,
    signed_volume,
    surface_from_points,
)
from spharm_mech.reconstruct.mesh import boundary_loops, relax_tangential
from spharm_mech.reconstruct.rbf import (
    evaluate_pu_rbf,
    fit_pu_rbf,
    off_surface_constraints,
    wendland_c2,
)
from spharm_mech.surface.mesh import triangle_quality

# Paper, Supplementary Note 10: BDTNP outline through cell centres.
PAPER_AREA_UM2 = 0.1492e6
PAPER_VOLUME_UM3 = 4.38e-3 * 1e9
# docs/architecture.md, "Reference values": ellipsoid (250, 100, 100).
ELLIPSOID_AREA = 261518.3638


def ellipsoid_points(a: float, b: float, c: float, n: int, seed: int = 0) -> np.ndarray:
    """Points uniformly distributed by area on an ellipsoid (rejection sampling)."""
    rng = np.random.default_rng(seed)
    out, gmin, have = [], min(a * b, a * c, b * c), 0
    while have < n:
        u = rng.normal(size=(4 * n, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        g = np.sqrt((b * c * u[:, 0]) ** 2 + (a * c * u[:, 1]) ** 2 + (a * b * u[:, 2]) ** 2)
        keep = rng.random(len(u)) < gmin / g
        out.append(u[keep] * [a, b, c])
        have += int(keep.sum())
    return np.concatenate(out)[:n]


def bent_capsule(rc: float = 60.0, r: float = 20.0, theta: float = 1.5 * np.pi,
                 n: int = 4000, seed: int = 0):
    """Points, analytic normals, area and volume of a tube of radius r around a
    circular arc (radius rc, angle theta) closed by hemispheres: genus 0 but not
    star-shaped about its centroid. Area 2πr·rc·θ + 4πr², volume πr²·rc·θ + 4πr³/3
    (Pappus)."""
    rng = np.random.default_rng(seed)
    a_tube, a_caps = 2 * np.pi * r * rc * theta, 4 * np.pi * r * r
    nt = int(n * a_tube / (a_tube + a_caps))
    nc = n - nt
    t, a = rng.uniform(0, theta, 4 * nt), rng.uniform(0, 2 * np.pi, 4 * nt)
    keep = rng.random(4 * nt) < (rc + r * np.cos(a)) / (rc + r)  # area element
    t, a = t[keep][:nt], a[keep][:nt]
    radial = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
    nrm = np.cos(a)[:, None] * radial + np.sin(a)[:, None] * np.array([0.0, 0.0, 1.0])
    x = rc * radial + r * nrm
    u = rng.normal(size=(nc, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    ends = [(np.array([rc, 0.0, 0.0]), np.array([0.0, -1.0, 0.0])),
            (rc * np.array([np.cos(theta), np.sin(theta), 0.0]),
             np.array([-np.sin(theta), np.cos(theta), 0.0]))]
    xs, ns = [x], [nrm]
    for (c, tangent), uu in zip(ends, (u[: nc // 2], u[nc // 2 :]), strict=True):
        uu = np.where((uu @ tangent)[:, None] < 0, -uu, uu)
        xs.append(c + r * uu)
        ns.append(uu)
    area = a_tube + a_caps
    vol = np.pi * r * r * rc * theta + 4 / 3 * np.pi * r**3
    return np.vstack(xs), np.vstack(ns), area, vol


def point_to_mesh(verts: np.ndarray, faces: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Exact point-to-triangle-mesh distances (open3d ray-casting scene)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(verts.astype(np.float32), faces.astype(np.uint32))
    return scene.compute_distance(x.astype(np.float32)).numpy()


def icosphere(subdiv: int = 2, radius: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    import open3d as o3d

    m = o3d.geometry.TriangleMesh.create_icosahedron(radius).subdivide_loop(subdiv)
    v, f = np.asarray(m.vertices), np.asarray(m.triangles).astype(np.int64)
    v = radius * v / np.linalg.norm(v, axis=1, keepdims=True)
    return v, orient_outward(v, f)


@pytest.fixture(scope="module")
def bdtnp_cloud(data_dir: Path):
    path = data_dir / "bdtnp" / "geometry.txt"
    require_data(path)
    return read_points(path)


@pytest.fixture(scope="module")
def lightsheet_path(data_dir: Path) -> Path:
    path = data_dir / "meshes" / "drosophila_CAAX-mCherry_mesh_remeshed.obj"
    require_data(path)
    return path


# --------------------------------------------------------------------------- normals, RBF


def test_normals_outward_on_ellipsoid():
    a, b, c = 250.0, 100.0, 100.0
    x = ellipsoid_points(a, b, c, 3000, seed=1) + [40.0, -20.0, 10.0]  # off-origin
    n = estimate_normals(x)
    g = (x - [40.0, -20.0, 10.0]) / np.array([a, b, c]) ** 2  # analytic gradient
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    cos = np.einsum("ij,ij->i", n, g)
    assert cos.min() > 0.8 and np.median(cos) > 0.99
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-9)


def test_normals_and_surface_non_star_shaped():
    x, n_true, area, vol = bent_capsule()
    # A centroid-radial orientation would get many of these wrong.
    assert (np.einsum("ij,ij->i", x - x.mean(axis=0), n_true) < 0).sum() > 500
    n = estimate_normals(x)
    assert np.einsum("ij,ij->i", n, n_true).min() > 0.9
    rep = reconstruct_surface(x, spacing=2.0).checks
    assert rep["ok"] and rep["euler"] == 2
    assert rep["area"] == pytest.approx(area, rel=0.01)
    assert rep["volume"] == pytest.approx(vol, rel=0.01)


def test_wendland_weight():
    t = np.array([0.0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(wendland_c2(t), [1.0, 0.5**4 * 3.0, 0.0, 0.0])


def test_pu_rbf_interpolates_and_is_smooth():
    # Unit sphere: f = 0 on it, f = ±d at the off-surface points, and the
    # blended function is smooth across ball boundaries (no seams).
    x = ellipsoid_points(1, 1, 1, 1500, seed=2)
    n = x.copy()
    cen, val = off_surface_constraints(x, n, 0.05)
    model = fit_pu_rbf(cen, val, x, patch_size=120, overlap=2.0)
    assert len(model.patches) > 10
    f, w = evaluate_pu_rbf(model, cen)
    assert (w > 0).all()
    np.testing.assert_allclose(f, val, atol=1e-8)
    # Along a great circle at radius 1.02, f ≈ 0.02 (approximate signed
    # distance). Seams would show as jumps or kinks: the finite-difference
    # second derivative would then grow under refinement (as 1/h² or 1/h);
    # for a C² blend it converges.
    curv = []
    for m in (2001, 8001):
        s = np.linspace(0, 2 * np.pi, m)
        ring = 1.02 * np.column_stack([np.cos(s), np.sin(s), np.zeros_like(s)])
        fr, _ = evaluate_pu_rbf(model, ring)
        assert np.abs(fr - 0.02).max() < 0.004
        curv.append(np.abs(np.diff(fr, 2)).max() / (s[1] - s[0]) ** 2)
    assert curv[0] < 5.0 and curv[1] == pytest.approx(curv[0], rel=0.05)


# --------------------------------------------------------------------------- analytic shapes


@pytest.mark.parametrize("method", ["rbf", "poisson"])
def test_ellipsoid_area_volume(method: str):
    a, b, c = 250.0, 100.0, 100.0
    x = ellipsoid_points(a, b, c, 4000, seed=3)
    res = reconstruct_surface(x, method=method, spacing=3.0)
    rep = res.checks
    assert rep["ok"] and rep["euler"] == 2
    assert rep["area"] == pytest.approx(ELLIPSOID_AREA, rel=0.01)
    assert rep["volume"] == pytest.approx(4 / 3 * np.pi * a * b * c, rel=0.01)
    # Vertices lie on the ellipsoid: |(x/a)²+(y/b)²+(z/c)² − 1| small.
    r = np.sqrt(((res.verts / [a, b, c]) ** 2).sum(axis=1))
    assert np.abs(r - 1).max() < 0.02
    assert np.median(triangle_quality(res.verts, res.faces)) > 0.75


def test_sphere_unit_scale():
    x = ellipsoid_points(1, 1, 1, 2000, seed=4)
    v, f = surface_from_points(x, spacing=0.03, target_triangles=5000)
    assert len(f) == 5000
    assert mesh_area(v, f) == pytest.approx(4 * np.pi, rel=0.01)
    assert signed_volume(v, f) == pytest.approx(4 / 3 * np.pi, rel=0.01)


# --------------------------------------------------------------------------- checks


def test_check_genus0_passes_icosphere():
    v, f = icosphere(2)
    rep = check_genus0(v, f)
    assert rep["ok"] and rep["euler"] == 2 and rep["n_components"] == 1
    assert rep["volume"] > 0 and rep["area"] == pytest.approx(4 * np.pi, rel=0.03)


def _torus(nu: int = 24, nv: int = 12) -> tuple[np.ndarray, np.ndarray]:
    u, w = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    th, ph = 2 * np.pi * u / nu, 2 * np.pi * w / nv
    v = np.stack([(2 + np.cos(ph)) * np.cos(th), (2 + np.cos(ph)) * np.sin(th), np.sin(ph)], -1)
    i = (u * nv + w).ravel()
    i1 = (((u + 1) % nu) * nv + w).ravel()
    i2 = (u * nv + (w + 1) % nv).ravel()
    i3 = (((u + 1) % nu) * nv + (w + 1) % nv).ravel()
    f = np.concatenate([np.column_stack([i, i1, i3]), np.column_stack([i, i3, i2])])
    return v.reshape(-1, 3), orient_outward(v.reshape(-1, 3), f)


def _bad_meshes() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    v, f = icosphere(1)
    out = {}
    out["connected"] = (np.vstack([v, v + 5]), np.vstack([f, f + len(v)]))
    out["closed"] = (v, f[1:])
    out["euler"] = _torus()
    out["outward"] = (v, f[:, ::-1])
    f_bad = f.copy()
    f_bad[0] = f_bad[0, [1, 0, 2]]
    out["oriented"] = (v, f_bad)
    vs = v.copy()
    vs[0] = -1.8 * vs[0]  # pull one vertex through the far side
    out["self_intersection"] = (vs, f)
    out["unreferenced_vertices"] = (np.vstack([v, [[9.0, 9.0, 9.0]]]), f)
    return out


@pytest.mark.parametrize(
    "check",
    ["connected", "closed", "euler", "outward", "oriented", "self_intersection",
     "unreferenced_vertices"],
)
def test_check_genus0_names_failed_check(check: str):
    v, f = _bad_meshes()[check]
    with pytest.raises(MeshCheckError, match=f"'{check}' failed") as exc:
        check_genus0(v, f, name="toy")
    assert exc.value.check == check and "toy" in str(exc.value)
    rep = check_genus0(v, f, raise_on_fail=False)
    assert not rep["ok"] and rep["checks"][check] is False


def test_nonmanifold_edge_detected():
    v, f = icosphere(1)
    extra = np.vstack([v, [[3.0, 0.0, 0.0]]])
    e = f[0, :2]
    rep = check_genus0(extra, np.vstack([f, [[e[0], e[1], len(v)]]]), raise_on_fail=False)
    assert rep["checks"]["edge_manifold"] is False and rep["n_nonmanifold_edges"] == 1


def test_close_holes_small_and_large():
    v, f = icosphere(3)
    # Remove a cap of triangles (a large hole) and one triangle (a 3-edge hole).
    cen = v[f].mean(axis=1)
    cap = cen[:, 2] > 0.85
    far = np.flatnonzero(cen[:, 2] < -0.5)[0]
    keep = ~cap
    keep[far] = False
    fo = f[keep]
    used = np.unique(fo)  # drop the cap's now-unused vertices
    remap = np.full(len(v), -1)
    remap[used] = np.arange(len(used))
    v, fo, f = v[used], remap[fo], None
    assert sorted(len(lp) for lp in boundary_loops(fo))[0] == 3
    vc, fc = close_holes(v, fo)
    rep = check_genus0(vc, orient_outward(vc, fc))
    assert rep["ok"]
    assert mesh_area(vc, fc) == pytest.approx(4 * np.pi, rel=0.02)


def test_relax_tangential_keeps_shape():
    v, f = icosphere(3)
    rng = np.random.default_rng(0)
    vj = v + 0.01 * rng.normal(size=v.shape)
    vj /= np.linalg.norm(vj, axis=1, keepdims=True)
    vr = relax_tangential(vj, f, iterations=10)
    assert np.abs(np.linalg.norm(vr, axis=1) - 1).max() < 0.01
    assert triangle_quality(vr, f).min() > triangle_quality(vj, f).min()


def test_load_mesh_errors(tmp_path: Path):
    with pytest.raises(InputError, match="nope.obj: file not found"):
        load_mesh(tmp_path / "nope.obj")


# --------------------------------------------------------------------------- real data


@pytest.mark.realdata
@pytest.mark.parametrize("method", ["rbf", "poisson"])
def test_bdtnp_surface(bdtnp_cloud, method: str):
    res = reconstruct_surface(bdtnp_cloud, method=method)
    rep = res.checks
    assert rep["ok"] and rep["euler"] == 2 and rep["checks"]["self_intersection"]
    d = point_to_mesh(res.verts, res.faces, bdtnp_cloud.xyz)
    assert np.median(d) < 1.0 and np.percentile(d, 95) < 2.0
    # reached: area +0.88 %, volume +0.54 % (rbf; poisson +0.87 %, +0.53 %); allowed 1.5 %
    assert rep["area"] == pytest.approx(PAPER_AREA_UM2, rel=0.015)
    assert rep["volume"] == pytest.approx(PAPER_VOLUME_UM3, rel=0.015)


@pytest.mark.realdata
def test_lightsheet_mesh_hole_filling(lightsheet_path: Path):
    v, f = load_mesh(lightsheet_path)
    assert len(v) == 8109 and len(f) == 16184
    with pytest.raises(MeshCheckError, match="34 boundary edges") as exc:
        check_genus0(v, f, self_intersection=False)
    assert exc.value.check == "closed"
    vc, fc = close_holes(v, f, max_loop=100)
    fc = orient_outward(vc, fc)
    rep = check_genus0(vc, fc)
    assert rep["ok"] and rep["euler"] == 2
    # Closing two small holes changes area by well under 1 %.
    assert rep["area"] == pytest.approx(mesh_area(v, f), rel=0.01)
    # The original vertices are untouched.
    np.testing.assert_array_equal(vc[: len(v)], v)
    # One-call repair gives the same result and reports what it did.
    vr, fr, rep2 = repair_mesh(v, f, name=lightsheet_path.name)
    assert rep2["ok"] and rep2["n_holes_closed"] == 2 and rep2["n_boundary_edges_in"] == 34
    assert rep2["volume"] == pytest.approx(rep["volume"], rel=1e-9)


def test_benchmark_surfacing_reports_ratios():
    from spharm_mech.bench.surfacing import benchmark_surfacing

    x = ellipsoid_points(250.0, 100.0, 100.0, 1500, seed=5)
    out = benchmark_surfacing(x, dense_subset=400, n_eval=2000)
    assert out["dense_extrapolated"] and "extrapolated" in out["note"]
    assert out["dense_n_centres"] <= 1200
    for key in ("ours_s", "poisson_s", "dense_fit_s", "dense_fit_full_s", "dense_vs_ours",
                "poisson_vs_ours", "ours_peak_rss_mb"):
        assert np.isfinite(out[key]) and out[key] > 0
    assert out["ours_area"] == pytest.approx(ELLIPSOID_AREA, rel=0.02)
