"""Fuzzing every reader (hypothesis): random bytes, truncations and mutations of valid files
give either a correct read (finite numbers only) or an InputError, never another exception.

Budget: about 15 s for the whole file on this machine (``max_examples`` per test below).
"""

from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_io_tracks import TRACKMATE_OLD, TRACKMATE_TSV, TRACKMATE_V7, TRACKMATE_XML

from spharm_mech.errors import InputError
from spharm_mech.io.cells import read_cells
from spharm_mech.io.points import read_gene_table, read_table_points
from spharm_mech.io.shp3 import read_shp3
from spharm_mech.io.tracks import read_tracks

#: ``FUZZ_EXAMPLES=2000`` (and ``FUZZ_RANDOM=1`` for new examples each run) hunts longer.
FUZZ = settings(
    max_examples=int(os.environ.get("FUZZ_EXAMPLES", "100")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=not os.environ.get("FUZZ_RANDOM"),  # by default the same examples every run
    database=None,
)

SIMPLE_XML = """<?xml version="1.0"?>
<Tracks nTracks="1" spaceUnits="micron" frameInterval="30.0" timeUnits="sec">
  <particle nSpots="2"><detection t="0" x="1" y="2" z="3"/><detection t="1" x="2" y="2" z="3"/>
  </particle>
</Tracks>
"""
PLAIN = "track_id,t,x,y,z\n0,0,1,2,3\n0,10,2,2,4\n1,0,5,5,5\n1,10,5,6,5\n"
MAPPED = "cell,time,px,py,plane\n7,0,10,20,3\n7,4,12,20,4\n"
CELLS = (
    "cell_id,x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz\n"
    "0,1,2,3,4,0,0,1,0,1\n1,5,2,3,4,1,0,2,0,1\n"
)


def _points_table() -> str:
    u = np.linspace(0.1, np.pi - 0.1, 11)
    v = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    th, ph = (a.ravel() for a in np.meshgrid(u, v))
    xyz = np.column_stack([200 * np.sin(th) * np.cos(ph), 80 * np.sin(th) * np.sin(ph)])
    xyz = np.column_stack([xyz, 80 * np.cos(th)])
    rows = [f"{x:.3f},{y:.3f},{z:.3f},{(x > 0) * 1.0:.1f}" for x, y, z in xyz]
    return "x,y,z,sna\n" + "\n".join(rows) + "\n"


POINTS = _points_table()
GENES = "sna\ttwi\tDfd\n" + "".join(f"{i / 10:.2f}\t{1 - i / 10:.2f}\t0.5\n" for i in range(10))


def _shp3() -> str:
    rows = np.zeros((9, 4))
    rows[1, 1] = rows[2, 2] = rows[3, 0] = 57.735  # x, y, z of an L = 1 sphere (original order)
    rows[0, 3] = 1.0  # a constant field
    body = "\n".join("\t".join(f"{v:.6e}" for v in r) for r in rows)
    return f"n_shapes = 1\nL_max = 2\nn_components = 4\nx\ty\tz\tsna\n{body}\n"


SHP3 = _shp3()

#: Tokens that break naive parsers: separators, quotes, huge or undefined numbers, markup.
NASTY = [
    ",", "\t", ";", "\n", "\r\n", '"', "#", " ", "", "nan", "NaN", "inf", "-inf", "1e400",
    "-1e400", "1e-400", "9" * 30, "0x1F", "-", ".", "e", "()", "(pixel)", "(nm)", "<", ">",
    "</Model>", "<Spot ID='1'/>", "&amp;", "&bogus;", "\x00", "\xff", "é", "µm", "TRACK_ID",
    "POSITION_X", "track_id", "x", "L_max = 99", "n_components = -1",
]


@st.composite
def mutated(draw, sample: str) -> bytes:
    """``sample`` with a few edits (replace / insert / delete) or truncated."""
    data = sample.encode("utf-8")
    if draw(st.booleans()):
        return data[: draw(st.integers(0, len(data)))]
    for _ in range(draw(st.integers(1, 4))):
        pos = draw(st.integers(0, len(data)))
        end = min(len(data), pos + draw(st.integers(0, 12)))
        token = draw(st.sampled_from(NASTY)).encode("utf-8")
        if draw(st.booleans()):
            token = draw(st.binary(max_size=8))
        data = data[:pos] + token + data[end if draw(st.booleans()) else pos :]
    return data


def _write(data: bytes, suffix: str) -> Path:
    fd, name = tempfile.mkstemp(suffix=suffix, dir=_TMP.name)
    with open(fd, "wb") as fh:
        fh.write(data)
    return Path(name)


_TMP = tempfile.TemporaryDirectory(prefix="fuzz_readers_")


def _finite_frame(df: pd.DataFrame) -> None:
    numeric = df.select_dtypes(include="number").to_numpy(float)
    assert np.isfinite(numeric).all(), "NaN/inf in a result"


def _check(read, data: bytes, suffix: str, verify) -> None:
    path = _write(data, suffix)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # readers warn with counts; not under test here
            result = read(path)
    except InputError as exc:
        assert "\n" not in str(exc).strip(), "an InputError message must be one line"
        return
    finally:
        path.unlink(missing_ok=True)
    verify(result)


TRACK_SAMPLES = {
    "v7.csv": TRACKMATE_V7,
    "old.csv": TRACKMATE_OLD,
    "spots.xls": TRACKMATE_TSV,
    "model.xml": TRACKMATE_XML,
    "simple.xml": SIMPLE_XML,
    "plain.csv": PLAIN,
}


def test_samples_read_cleanly():
    """The unmutated samples are valid (otherwise every fuzz case would be an error)."""
    for name, text in TRACK_SAMPLES.items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert len(read_tracks(_write(text.encode(), name))) > 0
    assert len(read_table_points(_write(POINTS.encode(), ".csv"))) == 132
    assert len(read_gene_table(_write(GENES.encode(), ".tsv"))) == 3
    assert read_shp3(_write(SHP3.encode(), ".shp3")).lmax == 2
    assert len(read_cells(_write(CELLS.encode(), ".csv"))[0]) == 2
    from spharm_mech.io.mesh import read_mesh_fields

    fields = read_mesh_fields(_write(PLY.encode(), ".ply"), 120)
    assert list(fields) == ["sna"] and (fields["sna"] == 0.5).all()


@pytest.mark.parametrize("name", sorted(TRACK_SAMPLES))
@FUZZ
@given(data=st.data())
def test_fuzz_tracks(name, data):
    blob = data.draw(mutated(TRACK_SAMPLES[name]))
    _check(read_tracks, blob, Path(name).suffix, _finite_frame)


@FUZZ
@given(blob=mutated(MAPPED))
def test_fuzz_mapped_tracks(blob):
    def read(path):
        return read_tracks(path, columns="track=cell,t=time,x=px,y=py,z=plane", scale="0.5")

    _check(read, blob, ".csv", _finite_frame)


@FUZZ
@given(blob=st.binary(max_size=600))
def test_fuzz_random_bytes_every_reader(blob):
    _check(read_tracks, blob, ".csv", _finite_frame)
    _check(read_tracks, b"<" + blob, ".xml", _finite_frame)
    _check(read_cells, blob, ".csv", lambda r: _finite_frame(r[0]))
    _check(lambda p: read_table_points(p, min_points=1), blob, ".csv", _points_ok)
    _check(read_gene_table, blob, ".txt", _genes_ok)
    _check(read_shp3, blob, ".shp3", _shape_ok)


def _points_ok(cloud) -> None:
    assert np.isfinite(cloud.xyz).all()
    assert all(np.isfinite(v).all() for v in cloud.genes.values())


def _genes_ok(genes) -> None:
    assert all(np.isfinite(v).all() for v in genes.values())


def _shape_ok(shape) -> None:
    assert np.isfinite(shape.coeffs).all()
    assert all(np.isfinite(v).all() for v in shape.fields.values())


#: Reader, sample, suffix and check of the formats fuzzed alike.
FORMATS = {
    "points_table": (read_table_points, POINTS, ".csv", _points_ok),
    "gene_table": (read_gene_table, GENES, ".tsv", _genes_ok),
    "shp3": (read_shp3, SHP3, ".shp3", _shape_ok),
}


@pytest.mark.parametrize("name", sorted(FORMATS))
@FUZZ
@given(data=st.data())
def test_fuzz_format(name, data):
    read, sample, suffix, verify = FORMATS[name]
    _check(read, data.draw(mutated(sample)), suffix, verify)


@FUZZ
@given(blob=mutated(CELLS))
def test_fuzz_cells(blob):
    def ok(result):
        table, tensors = result
        _finite_frame(table)
        assert np.isfinite(tensors).all()

    _check(read_cells, blob, ".csv", ok)


def _ply() -> str:
    verts = np.random.default_rng(0).normal(size=(120, 3)) * 50
    head = [
        "ply", "format ascii 1.0", "element vertex 120", "property float x", "property float y",
        "property float z", "property float sna", "element face 2",
        "property list uchar int vertex_indices", "end_header",
    ]
    rows = [f"{x:.3f} {y:.3f} {z:.3f} 0.5" for x, y, z in verts]
    return "\n".join([*head, *rows, "3 0 1 2", "3 1 2 3"]) + "\n"


PLY = _ply()


@FUZZ
@given(blob=mutated(PLY))
def test_fuzz_ply_points_mesh_and_vertex_fields(blob):
    """open3d (points, mesh) and meshio (vertex properties; it loops forever on a header
    without end_header and calls sys.exit on some errors unless guarded)."""
    from spharm_mech.io.mesh import read_mesh_fields
    from spharm_mech.reconstruct.mesh import load_mesh

    _check(lambda p: read_table_points_ply(p), blob, ".ply", _points_ok)
    _check(load_mesh, blob, ".ply", lambda r: np.testing.assert_array_equal(
        np.isfinite(r[0]), True))
    _check(lambda p: read_mesh_fields(p, 120), blob, ".ply", _genes_ok)


def read_table_points_ply(path):
    from spharm_mech.io.points import read_ply_points

    return read_ply_points(path, min_points=3)
