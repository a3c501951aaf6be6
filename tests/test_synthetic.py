"""The synthetic embryo: deterministic, realistic size, genes where the biology puts them."""

from __future__ import annotations

import numpy as np
import pytest

from spharm_mech.synthetic.embryo import GENES, synthetic_embryo


@pytest.fixture(scope="module")
def embryo():
    return synthetic_embryo(seed=0)


def test_deterministic():
    a, b = (
        synthetic_embryo(lmax=8, n_nuclei=800, seed=3),
        synthetic_embryo(lmax=8, n_nuclei=800, seed=3),
    )
    assert a.nuclei.equals(b.nuclei)
    assert np.array_equal(a.shape.coeffs, b.shape.coeffs)
    c = synthetic_embryo(lmax=8, n_nuclei=800, seed=4)
    assert not a.nuclei.equals(c.nuclei)


def test_size_and_nuclei(embryo):
    xyz = embryo.nuclei[["x", "y", "z"]].to_numpy()
    extent = xyz.max(axis=0) - xyz.min(axis=0)
    assert 400 <= extent[0] <= 500 and 160 <= extent[1] <= 200 and 160 <= extent[2] <= 200
    assert 5000 <= len(xyz) <= 6000
    assert set(GENES) <= set(embryo.nuclei.columns) and set(GENES) <= set(embryo.shape.fields)
    assert abs(embryo.shape.measure()["total_gaussian_curvature"] - 1) < 1e-9


def _centroid(nuclei, gene):
    w = nuclei[gene].to_numpy()
    return (nuclei[["x", "y", "z"]].to_numpy() * w[:, None]).sum(axis=0) / w.sum()


def test_gene_placement(embryo):
    n = embryo.nuclei
    x = n["x"].to_numpy()
    span = x.max() - x.min()
    for g in ("sna", "twi", "dl"):
        assert _centroid(n, g)[2] < -40, g  # ventral = −z
    assert _centroid(n, "Dfd")[0] < x.min() + 0.4 * span  # anterior = −x
    hkb = n["hkb"].to_numpy() > 0.5
    s = (x[hkb] - x.min()) / span
    assert np.all((s < 0.15) | (s > 0.85)) and (s < 0.5).any() and (s > 0.5).any()  # both poles
    # seven stripes each for eve and ftz along the a-p axis
    for g in ("eve", "ftz"):
        bins = np.linspace(x.min(), x.max(), 200)
        profile = np.array(
            [n[g][(x >= lo) & (x < hi)].mean() for lo, hi in zip(bins[:-1], bins[1:], strict=True)]
        )
        high = np.nan_to_num(profile) > 0.5
        assert np.count_nonzero(np.diff(high.astype(int)) == 1) == 7, g
