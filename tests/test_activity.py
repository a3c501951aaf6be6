"""Activity maps (Supplementary Note 8): area targeting, dorsal band, gradients, events, plots."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import require_data
from numpy.typing import NDArray
from scipy.integrate import quad

from spharm_mech.activity import (
    EXPONENT_FLOOR,
    ActivityEvent,
    activity_map,
    apply_activity,
    band_length,
    cephalic_furrow_event,
    find_gene_field,
    mesoderm_event,
    normalise_values,
    ventral_furrow_event,
    weighted_percentile,
)
from spharm_mech.conventions import coefficient_index, n_coefficients
from spharm_mech.errors import InputError
from spharm_mech.io.shp3 import read_shp3, write_shp3
from spharm_mech.plot.activity import plot_activity_3d, plot_activity_chart
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import synthetic_embryo

SQRT3 = np.sqrt(3.0)


def ellipsoid(a: float, b: float, c: float, lmax: int = 12, fields=None) -> SHShape:
    """x = a u_z (long axis), y = b u_y, z = c u_x: the canonical layout, exactly degree 1."""
    coeffs = np.zeros((n_coefficients(lmax), 3))
    coeffs[coefficient_index(1, 0), 0] = a / SQRT3
    coeffs[coefficient_index(1, -1), 1] = b / SQRT3
    coeffs[coefficient_index(1, 1), 2] = c / SQRT3
    return SHShape(coeffs, fields or {})


#: A generic direction (parameter-sphere components u_x, u_y, u_z): a field n·u has no
#: exact ties on the grid, unlike u_x (mirror pairs φ ↔ −φ) or u_z (whole rows).
DIRECTION = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])


def sphere_with_height_field(radius: float = 10.0, lmax: int = 12) -> tuple[SHShape, NDArray]:
    """Sphere with field 'zf' = height along a generic unit vector n (µm), and n in object space.

    The sphere is x = R u_z, y = R u_y, z = R u_x, so the object direction of
    parameter direction (u_x, u_y, u_z) is (u_z, u_y, u_x).
    """
    field = np.zeros(n_coefficients(lmax))
    for (degree, order), comp in zip(((1, 1), (1, -1), (1, 0)), DIRECTION, strict=True):
        field[coefficient_index(degree, order)] = radius * comp / SQRT3
    shape = ellipsoid(radius, radius, radius, lmax, {"zf": field})
    return shape, DIRECTION[::-1].copy()


@pytest.fixture(scope="module")
def embryo() -> SHShape:
    return synthetic_embryo(lmax=24, n_nuclei=200).shape


# -- area targeting against an analytic cap ----------------------------------------------
@pytest.mark.parametrize("fraction", [0.05, 0.16, 0.5])
def test_polar_cap_area_matches_archimedes(fraction):
    # On a sphere the cap z > z0 has area fraction (1 − z0/R)/2 (Archimedes); with
    # Ī = (z + R)/2R the threshold ε on Ī is a cap with fraction exactly 1 − ε.
    radius = 10.0
    shape, n = sphere_with_height_field(radius)
    event = ActivityEvent(
        "cap", kind="expression", genes={"zf": 1.0}, repressor=None, target_fraction=fraction
    )
    # a fine grid: the quadrature of a binary map has an O(grid step) boundary error
    res = activity_map(shape, event, grid=SHGrid(shape.lmax, oversampling=10.0))
    assert abs(res.area_fraction - fraction) / fraction < 5e-3
    z0 = 2.0 * radius * res.threshold - radius
    assert abs((1.0 - z0 / radius) / 2.0 - fraction) / fraction < 5e-3
    assert res.total_area == pytest.approx(4 * np.pi * radius**2, rel=1e-9)
    assert res.area == pytest.approx(fraction * 4 * np.pi * radius**2, rel=5e-3)
    # the cap's centroid is at height (R + z0)/2 along n
    np.testing.assert_allclose(res.centroid, 0.5 * (radius + z0) * n, atol=0.01 * radius)


def test_weighted_percentiles_of_height_on_sphere():
    # area is uniform in z on a sphere (Archimedes), so the q-th area percentile of z is R(2q − 1)
    radius = 3.0
    shape, _ = sphere_with_height_field(radius)
    grid = shape.grid()
    z = grid.synthesize(shape.fields["zf"])
    w = shape.geometry(grid).area_weights
    q = np.array([10.0, 25.0, 50.0, 90.0])
    np.testing.assert_allclose(
        weighted_percentile(z, w, q), radius * (2 * q / 100 - 1), atol=2e-3 * radius
    )
    norm = normalise_values(z, w, percentiles=(10.0, 90.0))
    assert norm.min() == 0.0 and norm.max() == 1.0
    # between the percentiles the map is linear: z = 0 ↦ 0.5
    inside = np.abs(z) < 0.5 * radius
    np.testing.assert_allclose(norm[inside], 0.5 + z[inside] / (1.6 * radius), atol=2e-3)
    assert normalise_values(np.full((4, 8), 3.0)).max() == 0.0  # constant field → zeros


def test_minmax_normalisation_bounds(embryo):
    grid = embryo.grid()
    values = grid.synthesize(embryo.fields["dl"]) * 250.0 + 7.0  # BDTNP-like 0–255 scale
    norm = normalise_values(values)
    assert norm.min() == 0.0 and norm.max() == 1.0


# -- grid independence ----------------------------------------------------------------------
def test_threshold_is_grid_independent(embryo):
    event = mesoderm_event()
    coarse = activity_map(embryo, event, grid=SHGrid(embryo.lmax, oversampling=2.0))
    for oversampling in (3.0, 4.5, 8.0):
        grid = SHGrid(embryo.lmax, oversampling=oversampling)
        # the ε found on the coarse grid gives the same area on a finer one
        fine = activity_map(embryo, event, grid=grid, threshold=coarse.threshold)
        assert abs(fine.area_fraction - 0.16) / 0.16 < 0.005
        solved = activity_map(embryo, event, grid=grid)
        assert abs(solved.threshold - coarse.threshold) < 0.005 * coarse.threshold
        # within a quarter of a cell: the coarse grid's rows are ~12 µm apart along a-p
        np.testing.assert_allclose(solved.centroid, coarse.centroid, atol=1.5)


# -- the synthetic embryo ---------------------------------------------------------------------
def test_mesoderm_map_is_ventral_and_avoids_poles(embryo):
    res = activity_map(embryo, mesoderm_event())
    assert abs(res.area_fraction - 0.16) / 0.16 < 5e-3
    # only boundary nodes are fractional (their cell's covered part)
    assert np.mean((res.values_grid > 0) & (res.values_grid < 1)) < 0.03
    sharp = activity_map(embryo, mesoderm_event(edge="sharp"))
    assert set(np.unique(sharp.values_grid)) == {0.0, 1.0}
    assert abs(sharp.area_fraction - 0.16) / 0.16 < 5e-3
    geo = embryo.geometry()
    assert res.centroid[2] < -0.5 * geo.position[..., 2].max()  # ventral (−z), well off-centre
    x = geo.position[..., 0]
    s = (x - x.min()) / (x.max() - x.min())  # a-p fraction, 0 = anterior pole
    polar = (s < 0.07) | (s > 0.93)
    assert res.values_grid[polar].sum() == 0
    assert res.genes == {"sna": "sna", "twi": "twi", "hkb": "hkb"}


def test_negative_exponent_acts_as_written(embryo):
    plus = activity_map(embryo, mesoderm_event(genes={"sna": 1.0, "twi": 0.0}))
    minus = activity_map(embryo, mesoderm_event(genes={"sna": -1.0, "twi": 0.0}))
    overlap = (plus.values_grid * minus.values_grid).sum() / plus.values_grid.sum()
    assert overlap < 0.05  # 1/sna marks where sna is low: a different map
    assert plus.centroid[2] < 0 < minus.centroid[2]  # ventral vs dorsal
    assert np.isfinite(minus.signal).all()
    assert minus.signal.max() <= 1.0 / EXPONENT_FLOOR * (1 + 1e-12)
    assert abs(minus.area_fraction - 0.16) / 0.16 < 5e-3


def test_dorsal_band_width_in_cells(embryo):
    res = activity_map(embryo, ventral_furrow_event())
    meso = activity_map(embryo, mesoderm_event())
    width = 8 * res.event.nuclear_spacing
    # area = band_cells × spacing × band length, to within one bisection step
    assert res.area == pytest.approx(width * res.band_length, rel=0.02)
    assert res.mean_width < meso.mean_width
    assert res.area < meso.area
    assert res.centroid[2] < 0
    wider = activity_map(embryo, ventral_furrow_event(band_cells=12))
    assert wider.area > res.area
    fixed = activity_map(embryo, ventral_furrow_event(target_fraction=0.1))
    assert abs(fixed.area_fraction - 0.1) < 1e-3


def test_band_length_is_midline_arc_length():
    # region |x| < 120 µm on the ventral side of an ellipsoid (250, 100, 100): its
    # midline is the ellipse arc x = 250 cos t, z = −100 sin t between x = ±120.
    shape = ellipsoid(250.0, 100.0, 100.0, lmax=16)
    geo = shape.geometry()
    x, y, z = np.moveaxis(geo.position, -1, 0)
    active = ((np.abs(x) < 120.0) & (z < 0) & (np.abs(y) < 40.0)).astype(float)
    t0, t1 = np.arccos(120.0 / 250.0), np.arccos(-120.0 / 250.0)
    truth, _ = quad(lambda t: np.hypot(250.0 * np.sin(t), 100.0 * np.cos(t)), t0, t1)
    length = band_length(active, geo, np.array([1.0, 0.0, 0.0]), bin_width=4.0)
    # the per-slice centroid sits slightly inside the surface (a chord of the band)
    assert length == pytest.approx(truth, rel=0.03)


def test_gradient_mode_is_continuous(embryo):
    res = activity_map(embryo, ActivityEvent("grad", kind="gradient"))
    assert np.isnan(res.threshold)
    assert res.values_grid.min() == 0.0 and res.values_grid.max() == 1.0
    assert np.unique(res.values_grid).size > 1000
    raw = activity_map(embryo, ActivityEvent("grad", kind="gradient", rescale=False))
    np.testing.assert_allclose(raw.values_grid, raw.signal)
    assert res.centroid[2] < 0


# -- events, lookup, storage --------------------------------------------------------------------
def test_gene_aliases_and_missing_gene_message():
    lmax = 2
    f = np.zeros(n_coefficients(lmax))
    shape = ellipsoid(3, 2, 1, lmax, {"sna__6": f, "dorsal": f, "dorsal_s": f, "hbP__6]": f})
    assert find_gene_field(shape, "sna") == "sna__6"
    assert find_gene_field(shape, "dl") == "dorsal"
    assert find_gene_field(shape, "dorsal") == "dorsal"
    assert find_gene_field(shape, "hbP") == "hbP__6]"
    with pytest.raises(InputError) as err:
        find_gene_field(shape, "twi")
    message = str(err.value)
    assert "'twi'" in message and "sna__6" in message and "dorsal_s" in message
    with pytest.raises(InputError, match="hkb"):  # the default repressor is missing too
        activity_map(shape, ActivityEvent("x", kind="expression", genes={"sna": 1.0}))
    both = shape.with_fields({"sna__5": f})
    with pytest.raises(InputError, match="ambiguous"):
        find_gene_field(both, "sna")


def test_event_validation_and_round_trip():
    ev = ventral_furrow_event(gamma=2.0, stiffness_ratio=5.0)
    assert ActivityEvent.from_dict(ev.to_dict()) == ev
    assert ev.field_name == "activity_vf"
    with pytest.raises(InputError, match="kind"):
        ActivityEvent("bad", kind="nope")
    with pytest.raises(InputError, match="one gene"):
        ActivityEvent("bad", kind="expression", genes={"a": 1, "b": 1})
    with pytest.raises(InputError, match="unknown keys"):
        ActivityEvent.from_dict({"name": "x", "colour": 1})
    with pytest.raises(InputError, match="target_fraction"):
        mesoderm_event(target_fraction=1.5)


def test_several_events_stored_as_fields(embryo, tmp_path):
    events = [ventral_furrow_event(gamma=20.0), cephalic_furrow_event(stiffness_ratio=10.0)]
    shape, results = apply_activity(embryo, events)
    assert {"activity_vf", "activity_cf"} <= set(shape.fields)
    assert "activity_vf" not in embryo.fields  # input untouched
    cf = results["cf"]
    assert abs(cf.area_fraction - 0.05) < 1e-3
    assert cf.genes == {"Dfd": "Dfd"}
    assert shape.metadata["activity"]["cf"]["stiffness_ratio"] == 10.0
    # the stored field is the SH projection of the exact grid map: close in L2, ringing at edges
    grid = results["vf"].grid
    projected = grid.synthesize(shape.fields["activity_vf"])
    exact = results["vf"].values_grid
    w = grid.solid_angle_weights
    rms = np.sqrt((w * (projected - exact) ** 2).sum() / (w * exact).sum())
    assert rms < 0.35
    assert projected.max() > 1.0  # Gibbs overshoot: why the exact map is kept too
    path = write_shp3(shape, tmp_path / "with_activity.shp3")
    back = read_shp3(path)
    np.testing.assert_allclose(back.fields["activity_vf"], shape.fields["activity_vf"], atol=1e-9)
    with pytest.raises(InputError, match="unique"):
        apply_activity(embryo, [mesoderm_event(), mesoderm_event()])


def test_plots_are_written(embryo, tmp_path):
    res = activity_map(embryo, mesoderm_event())
    chart = plot_activity_chart(embryo, res.values_grid, tmp_path / "chart.png")
    chart_c = plot_activity_chart(embryo, res.coeffs, tmp_path / "chart_c.png")
    view = plot_activity_3d(embryo, res.values_grid, tmp_path / "view.png", level=3)
    view_c = plot_activity_3d(embryo, res.coeffs, tmp_path / "view_c.png", level=3)
    for p in (chart, chart_c, view, view_c):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
    with pytest.raises(ValueError, match="grid"):
        plot_activity_chart(embryo, np.zeros((5, 7)), tmp_path / "bad.png")


# -- the real embryo -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def vfi(original_dir):
    path = original_dir / "vfi_result.shp3"
    require_data(path)
    from spharm_mech.surface.align import canonical_alignment

    aligned, _ = canonical_alignment(
        read_shp3(path), ventral_field="sna__6", anterior_field="Dfd__6"
    )
    return aligned


@pytest.mark.realdata
def test_vfi_mesoderm_and_dorsal_band(vfi):
    meso = activity_map(vfi, mesoderm_event())
    assert abs(meso.area_fraction - 0.16) < 0.005
    assert meso.genes == {"sna": "sna__6", "twi": "twi__6", "hkb": "hkb__6"}
    geo = vfi.geometry()
    half_dv = geo.position[..., 2].max()
    assert meso.centroid[2] < -0.5 * half_dv
    band = activity_map(vfi, ventral_furrow_event())
    assert band.genes["dl"] == "dorsal"
    assert band.centroid[2] < -0.5 * half_dv
    assert band.area < meso.area
    assert band.mean_width < meso.mean_width
    assert band.mean_width == pytest.approx(8 * band.event.nuclear_spacing, rel=0.02)


@pytest.mark.realdata
def test_a_wide_band_is_the_same_band_on_a_finer_grid(vfi):
    """A 16-cell band on the paper's embryo: 24 % of the area with the band's width, on the
    solver grid of L = 36 and on the finer one of L = 48 (the outline zero-padded). There
    the mean width reaches the target a second time, at 46 % of the area (a band round
    both poles); the band is the smallest elongated region with the width, on both grids."""
    from spharm_mech.mechanics.settings import SimulationConfig
    from spharm_mech.mechanics.simulate import solver_grid
    from spharm_mech.surface.align import symmetrize

    event = ActivityEvent(name="band16", kind="dorsal_band", band_cells=16.0)
    base = symmetrize(vfi)
    fractions = []
    for lmax in (36, 48):
        shape = base.truncate(lmax)  # zero-padded above the data's 36: the same surface
        grid = solver_grid(lmax, SimulationConfig())
        band = activity_map(shape, event, grid=grid)
        assert band.mean_width == pytest.approx(16 * event.nuclear_spacing, rel=0.01)
        assert band.band_length > 2.0 * band.mean_width
        fractions.append(band.area_fraction)
    assert fractions[0] == pytest.approx(0.24, abs=0.01)
    assert fractions[1] == pytest.approx(fractions[0], abs=0.01)
