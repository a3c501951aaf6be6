"""The projection mesh (ring triangulation) and closest-point projection on analytic shapes."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.analysis.compare import bootstrap_sums
from spharm_mech.analysis.flow import project_to_surface, projection_mesh
from spharm_mech.conventions import coefficient_index
from spharm_mech.surface.rings import ring_triangulation
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import egg_outline

A, B, C = 250.0, 90.0, 95.0  # embryo-like semi-axes (µm): a-p, l-r, d-v


def ellipsoid_shape(a=A, b=B, c=C, flip_y=False):
    """x = a cos θ, y = ±b sin θ sin φ, z = c sin θ cos φ, exactly an L = 1 series."""
    co = np.zeros((4, 3))
    co[coefficient_index(1, 0), 0] = a / np.sqrt(3.0)
    co[coefficient_index(1, -1), 1] = (-b if flip_y else b) / np.sqrt(3.0)
    co[coefficient_index(1, 1), 2] = c / np.sqrt(3.0)
    return SHShape(co)


def ellipsoid_point(theta, phi):
    """The analytic surface point and outward unit normal (∝ (x/a², y/b², z/c²))."""
    x = np.column_stack(
        [A * np.cos(theta), B * np.sin(theta) * np.sin(phi), C * np.sin(theta) * np.cos(phi)]
    )
    n = x / np.array([A, B, C]) ** 2
    return x, n / np.linalg.norm(n, axis=1, keepdims=True)


def _edges(faces):
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


@pytest.mark.parametrize("flip_y", [False, True])
def test_ring_mesh_is_a_closed_outward_surface_through_exact_points(flip_y):
    shape = SHShape(egg_outline(12)) if not flip_y else ellipsoid_shape(flip_y=True)
    mesh = ring_triangulation(shape, 4)
    directed = _edges(mesh.faces)
    undirected, counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    assert set(counts.tolist()) == {2}  # closed, every edge in two triangles
    assert len(np.unique(directed, axis=0)) == len(directed)  # consistently oriented
    assert len(mesh.verts) - len(undirected) + len(mesh.faces) == 2  # a sphere
    assert abs(len(mesh.verts) - (10 * 4**4 + 2)) < 0.02 * len(mesh.verts)  # like level 4
    v = mesh.verts
    f = mesh.faces
    volume = np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6
    assert volume == pytest.approx(shape.measure()["volume"], rel=5e-3)  # > 0: outward
    assert np.abs(shape.positions(mesh.theta, mesh.phi) - v).max() < 1e-9  # exact vertices


def test_projection_recovers_analytic_material_points_on_an_ellipsoid():
    # points at known (θ, φ) pushed along the analytic normal by |d| ≤ 4 µm, well inside
    # the smallest radius of curvature (B²/A ≈ 32 µm): their closest point is S(θ, φ)
    rng = np.random.default_rng(1)
    theta = np.concatenate([np.arccos(rng.uniform(-1, 1, 3000)), [1e-3, 0.02, np.pi - 0.02]])
    phi = np.concatenate([rng.uniform(0, 2 * np.pi, 3000), [0.3, 2 * np.pi - 1e-3, 0.0]])
    x, n = ellipsoid_point(theta, phi)
    d = rng.uniform(-4.0, 4.0, len(theta))
    shape = ellipsoid_shape()
    errors = {}
    for name, mesh in (("ring", projection_mesh(shape)), ("icosphere", shape.triangulate(6))):
        proj = project_to_surface(shape, x + d[:, None] * n, mesh=mesh)
        back, _ = ellipsoid_point(proj.theta, proj.phi)
        err = np.linalg.norm(back - x, axis=1)  # µm on the surface
        errors[name] = (err.max(), err.mean(), np.abs(proj.distance - np.abs(d)).max())
    ring, ico = errors["ring"], errors["icosphere"]
    assert ring[0] < 0.1 and ring[1] < 0.02 and ring[2] < 0.02  # cells are ~5 µm
    # the default mesh is no less accurate than the level-6 icosphere it replaces
    assert ring[0] <= ico[0] and ring[1] <= ico[1] and ring[2] <= ico[2]


def test_bootstrap_sums_are_sums_over_resamples():
    rng = np.random.default_rng(0)
    terms = rng.normal(size=(257, 4))
    sums = bootstrap_sums(terms, 7, np.random.default_rng(3), max_indices=600)  # 4 batches
    idx_rng = np.random.default_rng(3)
    expected = [
        terms[idx_rng.integers(0, 257, size=(k, 257), dtype=np.int32)].sum(axis=1)
        for k in (2, 2, 2, 1)
    ]
    assert sums == pytest.approx(np.concatenate(expected), abs=1e-10)
