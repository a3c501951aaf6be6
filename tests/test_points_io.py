"""Point-cloud readers and their validation (spharm_mech.io.points)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import require_data

from spharm_mech.errors import InputError
from spharm_mech.io.points import (
    PointCloud,
    mirror_genes,
    read_bdtnp,
    read_points,
    validate_points,
)


@pytest.fixture(scope="module")
def bdtnp(data_dir: Path) -> tuple[Path, Path]:
    geo, dge = data_dir / "bdtnp" / "geometry.txt", data_dir / "bdtnp" / "dge.txt"
    require_data(geo, dge)
    return geo, dge


def _sphere(n: int = 500, r: float = 50.0, seed: int = 0) -> np.ndarray:
    u = np.random.default_rng(seed).normal(size=(n, 3))
    return r * u / np.linalg.norm(u, axis=1, keepdims=True)


def _write_table(path: Path, header: list[str], rows: np.ndarray, sep: str) -> Path:
    lines = [sep.join(header)] + [sep.join(f"{v:.6f}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


# --------------------------------------------------------------------------- good inputs


@pytest.mark.parametrize(("sep", "suffix"), [(",", ".csv"), ("\t", ".tsv"), (" ", ".txt")])
def test_table_roundtrip(tmp_path: Path, sep: str, suffix: str):
    xyz = _sphere()
    g = np.linspace(0, 1, len(xyz))
    path = _write_table(tmp_path / f"pts{suffix}", ["x", "y", "z", "sna"],
                        np.column_stack([xyz, g]), sep)
    pc = read_points(path)
    assert isinstance(pc, PointCloud)
    np.testing.assert_allclose(pc.xyz, xyz, atol=1e-6)
    assert pc.gene_names == ["sna"]
    np.testing.assert_allclose(pc.genes["sna"], g, atol=1e-6)
    assert str(path) in pc.source


def test_header_aliases_and_column_order(tmp_path: Path):
    xyz = _sphere()
    path = _write_table(tmp_path / "p.csv", ["twi", "Z", "POSITION_X", "ycoord"],
                        np.column_stack([xyz[:, 0] * 0, xyz[:, 2], xyz[:, 0], xyz[:, 1]]), ",")
    pc = read_points(path)
    np.testing.assert_allclose(pc.xyz, xyz, atol=1e-6)
    assert pc.gene_names == ["twi"]


def test_ply_with_scalar_property(tmp_path: Path):
    xyz = _sphere(200)
    g = np.arange(200) / 200.0
    head = ["ply", "format ascii 1.0", "element vertex 200", "property float x",
            "property float y", "property float z", "property float eve", "end_header"]
    body = [f"{a:.5f} {b:.5f} {c:.5f} {d:.5f}" for a, b, c, d in np.column_stack([xyz, g])]
    path = tmp_path / "p.ply"
    path.write_text("\n".join(head + body) + "\n")
    pc = read_points(path)
    np.testing.assert_allclose(pc.xyz, xyz, atol=1e-4)
    np.testing.assert_allclose(pc.genes["eve"], g, atol=1e-5)


def test_mirror_genes_toy():
    # Two nuclei with values on the y > 0 side; their mirror images get them.
    xyz = np.array([[0, 1, 0], [5, 2, 1], [5.1, -2, 1], [0, -1.1, 0]], dtype=float)
    genes, dist = mirror_genes(xyz, {"g": np.array([0.25, 0.75])})
    np.testing.assert_array_equal(genes["g"], [0.25, 0.75, 0.75, 0.25])
    np.testing.assert_allclose(dist, [0.1, 0.1], atol=1e-12)


def test_bdtnp_pair(bdtnp):
    geo, dge = bdtnp
    pc = read_bdtnp(geo, dge)
    assert pc.xyz.shape == (6078, 3)
    assert len(pc.genes) == 84 and {"sna", "twi", "hkb", "Dfd", "eve", "ftz"} <= set(pc.genes)
    # Extent from the data README: about 392 x 144 x 145 µm.
    np.testing.assert_allclose(np.ptp(pc.xyz, axis=0), [392, 144, 145], atol=2)
    # The first 3,039 rows are the file's values verbatim.
    raw = np.loadtxt(dge, skiprows=1, delimiter="\t")
    names = dge.read_text().splitlines()[0].split("\t")
    np.testing.assert_array_equal(pc.genes[names[0]][:3039], raw[:, 0])
    # Mirrored half: sna/twi are ventral (z < 0) on *both* sides of y = 0.
    for gene in ("sna", "twi"):
        hi = pc.genes[gene] > 0.5
        for side in (pc.xyz[:, 1] > 5, pc.xyz[:, 1] < -5):
            assert np.mean(pc.xyz[hi & side, 2] < 0) > 0.9
    # Left/right values of a symmetric pattern agree after mirroring.
    left, right = pc.xyz[:, 1] < -5, pc.xyz[:, 1] > 5
    assert abs(pc.genes["eve"][left].mean() - pc.genes["eve"][right].mean()) < 0.02


def test_read_points_with_genes_keyword(bdtnp):
    geo, dge = bdtnp
    pc = read_points(geo, genes=dge, min_points=1000)
    assert len(pc) == 6078 and str(geo) in pc.source and str(dge) in pc.source


# --------------------------------------------------------------------------- bad inputs


def _bad_cases(tmp: Path) -> dict[str, tuple[Path, str, dict]]:
    xyz = _sphere()
    cases: dict[str, tuple[Path, str, dict]] = {}
    nan = xyz.copy()
    nan[7, 1] = np.nan
    cases["nan"] = (_write_table(tmp / "nan.csv", ["x", "y", "z"], nan, ","), "NaN", {})
    inf = xyz.copy()
    inf[3, 0] = np.inf
    cases["inf"] = (_write_table(tmp / "inf.csv", ["x", "y", "z"], inf, ","), "inf", {})
    cases["few"] = (_write_table(tmp / "few.csv", ["x", "y", "z"], xyz[:50], ","),
                    "at least 100", {})
    dup = np.vstack([xyz, xyz[:1]])
    cases["duplicate"] = (_write_table(tmp / "dup.csv", ["x", "y", "z"], dup, ","),
                          "duplicate", {})
    flat = xyz.copy()
    flat[:, 2] = 0.0
    cases["planar"] = (_write_table(tmp / "flat.csv", ["x", "y", "z"], flat, ","),
                       "planar", {})
    cases["missing_column"] = (_write_table(tmp / "noz.csv", ["x", "y", "q"], xyz, ","),
                               "missing 'z'", {})
    txt = tmp / "text.csv"
    txt.write_text("x,y,z\n" + "1,2,abc\n" + "\n".join(",".join(map(str, r)) for r in xyz))
    cases["non_numeric"] = (txt, "non-numeric", {})
    cases["missing_file"] = (tmp / "nope.csv", "not found", {})
    return cases


@pytest.mark.parametrize(
    "case",
    ["nan", "inf", "few", "duplicate", "planar", "missing_column", "non_numeric", "missing_file"],
)
def test_bad_table_inputs(tmp_path: Path, case: str):
    path, fragment, kw = _bad_cases(tmp_path)[case]
    with pytest.raises(InputError) as exc:
        read_points(path, **kw)
    msg = str(exc.value)
    assert path.name in msg and fragment in msg and "\n" not in msg


def test_bad_gene_length(tmp_path: Path):
    xyz = _sphere(150)
    geo = _write_table(tmp_path / "geometry.txt", ["xcoord", "ycoord", "zcoord"], xyz, " ")
    dge = _write_table(tmp_path / "dge.txt", ["sna", "twi"], np.zeros((151, 2)), "\t")
    with pytest.raises(InputError, match=r"dge\.txt.*151 rows"):
        read_bdtnp(geo, dge)
    with pytest.raises(InputError, match=r"<mine>.*'g' has 3 values for 150"):
        validate_points(xyz, {"g": np.ones(3)}, source="<mine>")


def test_bad_gene_values_and_missing_gene_file(tmp_path: Path):
    xyz = _sphere(150)
    geo = _write_table(tmp_path / "geometry.txt", ["x", "y", "z"], xyz, " ")
    dge = tmp_path / "dge.txt"
    dge.write_text("sna\n" + "\n".join(["0.5"] * 149 + ["nan"]) + "\n")
    with pytest.raises(InputError, match=r"dge\.txt.*'sna'.*NaN"):
        read_bdtnp(geo, dge)
    with pytest.raises(InputError, match=r"absent\.txt: file not found"):
        read_bdtnp(geo, tmp_path / "absent.txt")


def test_bad_ply(tmp_path: Path):
    path = tmp_path / "empty.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                    "property float y\nproperty float z\nend_header\n")
    with pytest.raises(InputError, match="empty.ply"):
        read_points(path)


def test_collinear_and_min_points_keyword():
    line = np.column_stack([np.arange(200.0), 2 * np.arange(200.0), np.zeros(200)])
    with pytest.raises(InputError, match="<line>.*degenerate"):
        validate_points(line, source="<line>")
    pc = validate_points(_sphere(20), min_points=10)
    assert len(pc) == 20
