"""Reading and checking tracks and cells; the comparison end to end on a known deformation."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

from spharm_mech.analysis.compare import compare_anisotropy, compare_flow
from spharm_mech.analysis.observations import attach_to_surface, map_cells, track_displacements
from spharm_mech.analysis.synthetic import synthetic_cells, synthetic_tracks, write_trackmate_csv
from spharm_mech.errors import InputError
from spharm_mech.io.cells import read_cells
from spharm_mech.io.tracks import ObservationWarning, read_tracks
from spharm_mech.io.transform import transform_from_dict
from spharm_mech.surface.registration import RigidTransform
from spharm_mech.surface.shape import SHShape
from spharm_mech.synthetic.embryo import egg_outline

TRACKMATE = """LABEL,ID,TRACK_ID,QUALITY,POSITION_X,POSITION_Y,POSITION_Z,POSITION_T,FRAME,RADIUS
Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame,Radius
Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame,R
,,,(quality),(micron),(micron),(micron),(sec),,(micron)
ID1,1,0,5.0,10.0,20.0,30.0,0.0,0,3
ID2,2,0,5.0,11.0,20.5,30.0,60.0,1,3
ID3,3,1,5.0,-10.0,5.0,1.0,0.0,0,3
ID4,4,1,5.0,-9.0,5.0,2.0,60.0,1,3
ID5,5,,5.0,0.0,0.0,0.0,0.0,0,3
ID6,6,2,5.0,1.0,1.0,1.0,0.0,0,3
"""


@pytest.fixture(scope="module")
def egg_pair():
    """An egg outline and a known smooth deformation of it (not a simulation)."""
    egg = SHShape(egg_outline(8))
    c, s = np.cos(0.02), np.sin(0.02)
    rot = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    moved = egg.coeffs @ rot.T
    moved[:, 0] *= 1.01  # plus a small a-p stretch
    return egg, SHShape(moved)


def test_trackmate_with_header_rows(tmp_path):
    path = tmp_path / "spots.csv"
    path.write_text(TRACKMATE)
    with pytest.warns(ObservationWarning, match="1 spots belong to no track"):
        df = read_tracks(path)
    assert len(df) == 5 and df["frame"].tolist() == [0, 1, 0, 1, 0]
    assert df.loc[1, "x"] == 11.0 and df.loc[1, "t"] == 1.0  # stated (sec) -> minutes
    with pytest.warns(ObservationWarning, match="1 tracks have a single time point"):
        obs = track_displacements(df, 0, 1, use_frames=True, minutes_per_unit=1.0)
    assert obs.track_id.tolist() == [0, 1]
    assert obs.displacement[0] == pytest.approx([1.0, 0.5, 0.0])
    assert obs.report["tracks_single_time_point"] == 1
    # the same with times (read as minutes)
    obs_t = track_displacements(df, 0.0, 1.0)
    assert obs_t.dt == pytest.approx(1.0)


def test_trackmate_writer_round_trip(tmp_path, egg_pair):
    egg, moved = egg_pair
    tracks = synthetic_tracks(egg, moved, 20, noise=0.0)
    write_trackmate_csv(tracks, tmp_path / "tm.csv")
    back = read_tracks(tmp_path / "tm.csv")
    assert (back["source"] == "synthetic").all()  # the extra source column survives
    assert back[["x", "y", "z"]].to_numpy() == pytest.approx(tracks[["x", "y", "z"]].to_numpy())


def test_plain_csv_and_missing_columns(tmp_path):
    good = tmp_path / "plain.csv"
    pd.DataFrame({"track_id": [0, 0], "t": [0, 10], "x": [0, 1], "y": [0, 0], "z": [0, 0]}).to_csv(
        good, index=False
    )
    assert len(read_tracks(good)) == 2
    bad = tmp_path / "bad.csv"
    pd.DataFrame({"id": [0], "t": [0], "x": [0], "y": [0]}).to_csv(bad, index=False)
    with pytest.raises(InputError, match="missing columns"):
        read_tracks(bad)
    with pytest.raises(InputError, match="no such"):
        read_tracks(tmp_path / "absent.csv")
    garbage = tmp_path / "garbage.csv"
    garbage.write_text("track_id,t,x,y,z\n0,0,1,2,3\n0,1,abc,2,3\n")
    with pytest.raises(InputError, match="non-numeric"):
        read_tracks(garbage)


def test_typed_and_text_reading_of_tracks_agree(tmp_path, monkeypatch):
    """Clean files are read as numbers by pandas' C reader; a file it cannot take
    (here a comment line above the header, a value that is not a number) goes
    through the text path, with the same table or the same one-line error."""
    from spharm_mech.io import tracks as observations

    clean, commented = tmp_path / "clean.csv", tmp_path / "commented.csv"
    clean.write_text(TRACKMATE)
    commented.write_text("# exported by hand\n" + TRACKMATE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObservationWarning)
        slow = read_tracks(commented)
        with monkeypatch.context() as m:
            m.setattr(observations, "_read_text", None)  # must not be needed
            fast = read_tracks(clean)
    pd.testing.assert_frame_equal(fast, slow)
    bad = tmp_path / "bad.csv"
    bad.write_text("track_id,t,x,y,z\n0,0,1,2,3\n0,1,abc,2,3\n0,2,1,2,x3\n")
    with pytest.raises(InputError, match=r"2 rows with non-numeric coordinates .*lines \[3, 4\]"):
        read_tracks(bad)
    top = tmp_path / "top.csv"  # a plain file has no label rows: its first row is line 2
    top.write_text("track_id,t,x,y,z\nq,0,abc,2,3\n0,1,1,2,3\n")
    with pytest.raises(InputError, match=r"lines \[2\]"):
        read_tracks(top)


def test_missing_time_point_and_no_usable_tracks(tmp_path):
    df = pd.DataFrame(
        {"track_id": [0, 0, 1, 1], "t": [0, 10, 0, 5], "x": [0, 1, 2, 3], "y": 0.0, "z": 0.0}
    )
    with pytest.warns(ObservationWarning, match="1 tracks lack t 0 or 10"):
        obs = track_displacements(df, 0, 10)
    assert obs.track_id.tolist() == [0]
    with pytest.raises(InputError, match="no track has both"):
        track_displacements(df, 0, 7)


def test_units_off_by_1000_is_an_error(egg_pair):
    egg, moved = egg_pair
    tracks = synthetic_tracks(egg, moved, 50, noise=0.0)
    tracks[["x", "y", "z"]] *= 1000.0  # nm
    obs = track_displacements(tracks, 0.0, 10.0)
    with pytest.raises(InputError, match="units look wrong"):
        attach_to_surface(obs, egg, transform={"rotation": np.eye(3)}, level=4)


def test_far_tracks_are_flagged_and_counted(egg_pair):
    egg, moved = egg_pair
    tracks = synthetic_tracks(egg, moved, 40, noise=0.0)
    far = tracks["track_id"] < 3
    tracks.loc[far, ["x", "y", "z"]] *= 1.5  # pushed far outside
    obs = track_displacements(tracks, 0.0, 10.0)
    with pytest.warns(ObservationWarning, match="3 of 40 tracks start"):
        att = attach_to_surface(obs, egg, transform={"rotation": np.eye(3)}, level=4)
    assert (~att.near_surface).sum() == 3 and att.report["tracks_far_from_surface"] == 3


def test_registration_recovers_the_frame(egg_pair):
    egg, moved = egg_pair
    c, s = np.cos(0.5), np.sin(0.5)
    raw = RigidTransform(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]), np.array([30.0, -5, 7]))
    tracks = synthetic_tracks(egg, moved, 400, noise=0.2, raw_transform=raw, seed=4)
    obs = track_displacements(tracks, 0.0, 10.0)
    truth = synthetic_tracks(egg, moved, 400, noise=0.2, seed=4)
    truth0 = truth[truth["t"] == 0.0][["x", "y", "z"]].to_numpy()
    # a rough inverse (3 deg and 4 um off) refined by ICP onto the outline
    inv = raw.matrix.T
    c3, s3 = np.cos(np.radians(3)), np.sin(np.radians(3))
    rough = {
        "rotation": np.array([[1, 0, 0], [0, c3, -s3], [0, s3, c3]]) @ inv,
        "translation": -inv @ raw.translation + [4.0, 0, 0],
    }
    att = attach_to_surface(obs, egg, transform=rough, refine=True, level=5)
    assert att.report["registration"] == "given+icp"
    before = transform_from_dict(rough).apply(obs.start)
    err_before = np.median(np.linalg.norm(before - truth0, axis=1))
    err_after = np.median(np.linalg.norm(att.start - truth0, axis=1))
    # point-to-vertex ICP on a smooth egg slides along its weak directions: a few µm
    assert err_after < 0.7 * err_before and err_after < 4.0
    # by shape alone: runs, and warns that the pose may be ambiguous
    with pytest.warns(ObservationWarning, match="flipped"):
        alone = attach_to_surface(obs, egg, level=5)
    assert np.median(alone.projection.distance) < 1.0


def test_comparison_end_to_end_on_known_deformation(egg_pair):
    egg, moved = egg_pair
    # noise-free tracks of the same known field: deviation 0, inner product 1
    tracks = synthetic_tracks(egg, moved, 500, noise=0.0, seed=2)
    obs = attach_to_surface(
        track_displacements(tracks, 0.0, 10.0), egg, transform={"rotation": np.eye(3)}
    )
    assert obs.synthetic
    res = compare_flow(egg, moved, obs, n_boot=20)
    overall = res.table[res.table["region"] == "all"].set_index("metric")["value"]
    assert overall["mean_angular_deviation"] < 0.5
    assert overall["inner_product"] > 0.999
    assert overall["fve"] > 0.998
    assert (res.table["source"] == "synthetic").all()
    assert {"lateral-anterior", "ventro-lateral", "posterior"} <= set(res.table["region"])
    # against a different deformation (rotation the other way) the agreement breaks down
    flipped = SHShape(egg.coeffs + (egg.coeffs - moved.coeffs))
    res2 = compare_flow(egg, flipped, obs, n_boot=0)
    o2 = res2.table[res2.table["region"] == "all"].set_index("metric")["value"]
    assert o2["inner_product"] < -0.99 and o2["mean_angular_deviation"] > 170


def test_cells_anisotropy_end_to_end(tmp_path, egg_pair):
    egg, moved = egg_pair
    cells = synthetic_cells(egg, moved, 400, noise=0.0, seed=1)
    cells.to_csv(tmp_path / "cells.csv", index=False)
    table, tensors = read_cells(tmp_path / "cells.csv")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObservationWarning)  # pole cells: NaN, counted
        mapped = map_cells(table, tensors, egg, transform={"rotation": np.eye(3)}, surface=moved)
    assert mapped.synthetic and mapped.report["cells_at_poles_no_anisotropy"] > 0
    res = compare_anisotropy(egg, moved, mapped, n_boot=20)
    ok = np.isfinite(res.cells["ap_elongation"])
    # noise-free synthetic cells equal the strain's own elongation (1 % a-p stretch)
    assert res.cells["ap_elongation"][ok].to_numpy() == pytest.approx(
        res.cells["sim_ap_elongation"][ok].to_numpy(), rel=2e-3
    )
    ventral = res.cells[ok & (res.cells["alpha"] < 30) & res.cells["s"].between(0.3, 0.7)]
    assert ventral["sim_ap_elongation"].to_numpy() == pytest.approx(1.01, abs=2e-3)


def test_bad_cells_inputs(tmp_path, egg_pair):
    egg, _ = egg_pair
    p = tmp_path / "c.csv"
    pd.DataFrame({"x": [0.0], "y": [0.0], "z": [0.0]}).to_csv(p, index=False)
    with pytest.raises(InputError, match="either"):
        read_cells(p)
    cov = pd.DataFrame(
        {
            "x": [0.0, 230.0],
            "y": [0.0, 0.0],
            "z": [-92.0, 0.0],
            "cov_xx": [4.0, 1],
            "cov_xy": 0.0,
            "cov_xz": 0.0,
            "cov_yy": [1.0, -3],
            "cov_yz": 0.0,
            "cov_zz": 1.0,
        }
    )
    cov.to_csv(p, index=False)
    with pytest.raises(InputError, match="not positive semi-definite"):
        read_cells(p)
    cov.loc[1, "cov_yy"] = 1.0
    cov.loc[1, ["x", "y", "z"]] = [0.0, 0.0, -160.0]  # 68 µm below the ventral surface
    cov.to_csv(p, index=False)
    table, tensors = read_cells(p)
    with pytest.warns(ObservationWarning, match="1 of 2 cells are > 20"):
        mapped = map_cells(table, tensors, egg, transform={"rotation": np.eye(3)}, level=4)
    assert mapped.table["near_surface"].tolist() == [True, False]
    assert mapped.table["ap_elongation"].iloc[0] == pytest.approx(2.0, rel=0.02)
