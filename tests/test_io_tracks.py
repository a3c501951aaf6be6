"""Track readers on small hand-written files of every format (spharm_mech.io.tracks)."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pytest

from spharm_mech.errors import InputError
from spharm_mech.io.cells import read_cells
from spharm_mech.io.tracks import (
    ObservationWarning,
    check_tracks_for_comparison,
    frame_minutes,
    parse_columns,
    parse_scale,
    read_tracks,
    track_info,
    track_options,
)

# TrackMate >= 7 spots CSV: keys, names, short names, units; positions in nm, time in s
TRACKMATE_V7 = """LABEL,ID,TRACK_ID,QUALITY,POSITION_X,POSITION_Y,POSITION_Z,POSITION_T,FRAME
Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame
Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame
,,,(quality),(nm),(nm),(nm),(s),
ID0,0,0,1.0,10000,20000,30000,0,0
ID1,1,0,1.0,12000,20000,30500,30,1
ID2,2,1,1.0,-5000,1000,2000,0,0
ID3,3,1,1.0,-5000,3000,2000,30,1
"""

# the older export: one header line, no units
TRACKMATE_OLD = """LABEL,ID,TRACK_ID,QUALITY,POSITION_X,POSITION_Y,POSITION_Z,POSITION_T,FRAME
ID0,0,0,1.0,10,20,30,0,0
ID1,1,0,1.0,12,20,30.5,30,1
"""

# "export to IJ tables" saved as .xls: tab separated, ImageJ's blank-named row index first
TRACKMATE_TSV = (
    " \tLabel\tID\tTRACK_ID\tQUALITY\tPOSITION_X\tPOSITION_Y\tPOSITION_Z\tPOSITION_T\tFRAME\n"
    "1\tID0\t0\t0\t1.0\t10.0\t20.0\t30.0\t0.0\t0\n"
    "2\tID1\t1\t0\t1.0\t11.0\t20.0\t30.0\t2.0\t1\n"
    "3\tID2\t2\t1\t1.0\t-4.0\t5.0\t6.0\t0.0\t0\n"
    "4\tID3\t3\t1\t1.0\t-4.0\t6.5\t6.0\t2.0\t1\n"
)


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_trackmate_v7_csv_units_are_converted(tmp_path):
    df = read_tracks(_write(tmp_path, "spots.csv", TRACKMATE_V7))
    info = track_info(df)
    assert info["format"] == "TrackMate CSV (v7 header)"
    assert info["units"] == {"length": "nm", "time": "s"}
    # 12000 nm = 12 um, 30500 nm = 30.5 um, 30 s = 0.5 min
    assert df[["x", "y", "z"]].to_numpy()[1] == pytest.approx([12.0, 20.0, 30.5])
    assert df["t"].tolist() == pytest.approx([0.0, 0.5, 0.0, 0.5])
    assert df["frame"].tolist() == [0, 1, 0, 1]
    assert frame_minutes(df) == pytest.approx(0.5)  # t = frame * 0.5 min
    assert info["dimensions"] == 3
    check_tracks_for_comparison(df, "spots.csv", use_frames=False)  # physical units: accepted


def test_old_single_header_csv_has_unknown_units(tmp_path):
    df = read_tracks(_write(tmp_path, "old.csv", TRACKMATE_OLD))
    info = track_info(df)
    assert info["format"] == "TrackMate CSV" and info["units"]["length"] == "unknown"
    assert df["x"].tolist() == [10.0, 12.0]  # left in file units
    with pytest.raises(InputError, match="old.csv: lengths are in 'unknown'.*--scale"):
        check_tracks_for_comparison(df, "old.csv", use_frames=False)
    # a scale makes lengths physical; times still need a time scale (or frames)
    scaled = read_tracks(tmp_path / "old.csv", scale=0.5)
    assert scaled["x"].tolist() == [5.0, 6.0]
    with pytest.raises(InputError, match="times are in 'unknown'.*--time-scale"):
        check_tracks_for_comparison(scaled, "old.csv", use_frames=False)
    check_tracks_for_comparison(scaled, "old.csv", use_frames=True)
    both = read_tracks(tmp_path / "old.csv", scale=0.5, time_scale=1 / 60)
    assert both["t"].tolist() == pytest.approx([0.0, 0.5])
    check_tracks_for_comparison(both, "old.csv", use_frames=False)


def test_tsv_with_index_column(tmp_path):
    df = read_tracks(_write(tmp_path, "spots.xls", TRACKMATE_TSV))
    info = track_info(df)
    assert info["format"] == "TrackMate TSV"
    assert df["track_id"].tolist() == [0, 0, 1, 1]
    assert df["y"].tolist() == [20.0, 20.0, 5.0, 6.5]
    assert df["t"].tolist() == [0.0, 2.0, 0.0, 2.0]
    # the same rows with the index column but no name for it in the header
    lines = TRACKMATE_TSV.splitlines(keepends=True)
    headless = lines[0].split("\t", 1)[1] + "".join(lines[1:])
    df2 = read_tracks(_write(tmp_path, "spots.tsv", headless))
    pd.testing.assert_frame_equal(df2, df)


def test_comment_line_in_tsv_and_semicolons(tmp_path):
    text = "# exported\n" + TRACKMATE_OLD.replace(",", ";")
    df = read_tracks(_write(tmp_path, "semi.csv", text))
    assert df["z"].tolist() == [30.0, 30.5]
    spaced = read_tracks(_write(tmp_path, "plain.txt", "track_id  t x y z\n3 0 1 2 3\n3 5 1 2 4\n"))
    assert spaced["track_id"].tolist() == [3, 3] and spaced["z"].tolist() == [3.0, 4.0]


TRACKMATE_XML = """<?xml version="1.0" encoding="UTF-8"?>
<TrackMate version="7.11.1">
  <Model spatialunits="nm" timeunits="sec">
    <AllSpots nspots="8">
      <SpotsInFrame frame="0">
        <Spot ID="10" name="a0" POSITION_X="1000" POSITION_Y="2000" POSITION_Z="3000"
              POSITION_T="0.0" FRAME="0" QUALITY="1" />
        <Spot ID="20" name="b0" POSITION_X="-1000" POSITION_Y="0" POSITION_Z="500"
              POSITION_T="0.0" FRAME="0" QUALITY="1" />
        <Spot ID="99" name="lonely" POSITION_X="0" POSITION_Y="0" POSITION_Z="0"
              POSITION_T="0.0" FRAME="0" QUALITY="1" />
      </SpotsInFrame>
      <SpotsInFrame frame="1">
        <Spot ID="11" name="a1" POSITION_X="1500" POSITION_Y="2000" POSITION_Z="3000"
              POSITION_T="120.0" FRAME="1" QUALITY="1" />
        <Spot ID="21" name="b1" POSITION_X="-1000" POSITION_Y="600" POSITION_Z="500"
              POSITION_T="120.0" FRAME="1" QUALITY="1" />
      </SpotsInFrame>
      <SpotsInFrame frame="2">
        <Spot ID="12" name="a2 daughter 1" POSITION_X="2000" POSITION_Y="1000" POSITION_Z="3000"
              POSITION_T="240.0" FRAME="2" QUALITY="1" />
        <Spot ID="13" name="a2 daughter 2" POSITION_X="2000" POSITION_Y="3000" POSITION_Z="3000"
              POSITION_T="240.0" FRAME="2" QUALITY="1" />
        <Spot ID="30" name="filtered out" POSITION_X="5" POSITION_Y="5" POSITION_Z="5"
              POSITION_T="240.0" FRAME="2" QUALITY="1" />
      </SpotsInFrame>
    </AllSpots>
    <AllTracks>
      <Track name="Track_0" TRACK_ID="0" NUMBER_SPOTS="4">
        <Edge SPOT_SOURCE_ID="10" SPOT_TARGET_ID="11" LINK_COST="1.0" />
        <Edge SPOT_SOURCE_ID="11" SPOT_TARGET_ID="12" LINK_COST="1.0" />
        <Edge SPOT_SOURCE_ID="13" SPOT_TARGET_ID="11" LINK_COST="1.0" />
      </Track>
      <Track name="Track_1" TRACK_ID="1" NUMBER_SPOTS="2">
        <Edge SPOT_SOURCE_ID="20" SPOT_TARGET_ID="21" LINK_COST="1.0" />
      </Track>
      <Track name="Track_2" TRACK_ID="2" NUMBER_SPOTS="2">
        <Edge SPOT_SOURCE_ID="99" SPOT_TARGET_ID="30" LINK_COST="1.0" />
      </Track>
    </AllTracks>
    <FilteredTracks>
      <TrackID TRACK_ID="0" />
      <TrackID TRACK_ID="1" />
    </FilteredTracks>
  </Model>
  <Settings>
    <ImageData filename="embryo.tif" pixelwidth="0.5" timeinterval="120.0" />
  </Settings>
</TrackMate>
"""


def test_trackmate_xml_two_tracks_a_branch_and_units(tmp_path):
    path = _write(tmp_path, "model.xml", TRACKMATE_XML)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        df = read_tracks(path)
    messages = " ".join(str(w.message) for w in caught)
    assert "1 tracks not in FilteredTracks" in messages
    assert "2 spots belong to no track" in messages  # 99 and 30 (track 2 filtered out)
    info = track_info(df)
    assert info["format"] == "TrackMate XML"
    assert info["units"] == {"length": "nm", "time": "sec"}
    assert info["n_branches"] == 1  # spot 11 has two successors (one edge written backwards)
    assert info["n_merges"] == 0
    assert info["frame_interval_min"] == pytest.approx(2.0)  # 120 s
    assert df.groupby("track_id").size().to_dict() == {0: 4, 1: 2}
    by_id = df.set_index(["track_id", "frame"]).sort_index()
    # nm -> um and s -> min
    assert by_id.loc[(0, 1), ["x", "y", "z"]].to_numpy(float) == pytest.approx([1.5, 2.0, 3.0])
    assert by_id.loc[(1, 1), "t"] == pytest.approx(2.0)
    daughters = by_id.loc[(0, 2), "y"].to_numpy(float)
    assert sorted(daughters) == pytest.approx([1.0, 3.0])
    assert (df["source"] == "observed").all()


def test_trackmate_xml_and_csv_of_the_same_model_agree(tmp_path):
    """The XML above and the spots CSV TrackMate would export for it (written by hand)."""
    csv = (
        "LABEL,ID,TRACK_ID,QUALITY,POSITION_X,POSITION_Y,POSITION_Z,POSITION_T,FRAME\n"
        "Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame\n"
        "Label,Spot ID,Track ID,Quality,X,Y,Z,T,Frame\n"
        ",,,(quality),(nm),(nm),(nm),(sec),\n"
        "a0,10,0,1,1000,2000,3000,0,0\n"
        "a1,11,0,1,1500,2000,3000,120,1\n"
        "a2 daughter 1,12,0,1,2000,1000,3000,240,2\n"
        "a2 daughter 2,13,0,1,2000,3000,3000,240,2\n"
        "b0,20,1,1,-1000,0,500,0,0\n"
        "b1,21,1,1,-1000,600,500,120,1\n"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObservationWarning)
        from_xml = read_tracks(_write(tmp_path, "m.xml", TRACKMATE_XML))
    from_csv = read_tracks(_write(tmp_path, "m.csv", csv))
    key = ["track_id", "frame", "y"]
    a = from_xml.sort_values(key).reset_index(drop=True)
    b = from_csv.sort_values(key).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_like=True)


def test_trackmate_xml_bad_edge_and_bad_xml(tmp_path):
    broken = TRACKMATE_XML.replace('SPOT_TARGET_ID="21"', 'SPOT_TARGET_ID="77"')
    with pytest.raises(InputError, match="edge to spot ID 77, not in AllSpots"):
        read_tracks(_write(tmp_path, "b.xml", broken))
    with pytest.raises(InputError, match="not a readable XML"):
        read_tracks(_write(tmp_path, "t.xml", TRACKMATE_XML[:300]))
    with pytest.raises(InputError, match="neither TrackMate nor Tracks"):
        read_tracks(_write(tmp_path, "o.xml", "<svg></svg>"))


def test_simple_tracks_xml(tmp_path):
    text = """<?xml version="1.0" encoding="UTF-8"?>
<Tracks nTracks="2" spaceUnits="micron" frameInterval="30.0" timeUnits="sec" from="TrackMate">
  <particle nSpots="2">
    <detection t="0" x="1.0" y="2.0" z="3.0" />
    <detection t="1" x="1.5" y="2.0" z="3.0" />
  </particle>
  <particle nSpots="2">
    <detection t="0" x="-1.0" y="0.0" z="0.0" />
    <detection t="1" x="-1.0" y="0.5" z="0.0" />
  </particle>
</Tracks>
"""
    df = read_tracks(_write(tmp_path, "simple.xml", text))
    assert track_info(df)["format"] == "TrackMate tracks XML"
    assert df["track_id"].tolist() == [0, 0, 1, 1]
    assert df["t"].tolist() == pytest.approx([0.0, 0.5, 0.0, 0.5])  # 30 s frames
    assert frame_minutes(df) == pytest.approx(0.5)


def test_plain_csv_is_um_and_minutes(tmp_path):
    path = _write(tmp_path, "plain.csv", "track_id,t,x,y,z\n0,0,1,2,3\n0,10,2,2,4\n")
    df = read_tracks(path)
    assert track_info(df)["units"] == {"length": "um", "time": "min"}
    assert df["t"].tolist() == [0.0, 10.0] and df["z"].tolist() == [3.0, 4.0]
    check_tracks_for_comparison(df, "plain.csv", use_frames=False)


def test_column_mapping_scale_and_time_scale(tmp_path):
    # a lineage table in pixels (0.5 um in x, y) and planes (2 um), time in frames of 30 s
    path = _write(
        tmp_path,
        "lineage.csv",
        "cell,time,px,py,plane,extra\n7,0,10,20,3,a\n7,4,12,20,4,b\n8,0,0,0,1,c\n8,4,0,2,1,d\n",
    )
    with pytest.raises(InputError, match="missing columns"):
        read_tracks(path)
    df = read_tracks(
        path, columns="track=cell,t=time,x=px,y=py,z=plane", scale="0.5,0.5,2", time_scale=0.5
    )
    info = track_info(df)
    assert info["format"] == "mapped table"
    assert info["columns"] == {"track": "cell", "t": "time", "x": "px", "y": "py", "z": "plane"}
    assert df["track_id"].tolist() == [7, 7, 8, 8]
    assert df.loc[1, ["x", "y", "z"]].tolist() == [6.0, 10.0, 8.0]
    assert df["t"].tolist() == [0.0, 2.0, 0.0, 2.0]
    check_tracks_for_comparison(df, "lineage.csv", use_frames=False)
    with pytest.raises(InputError, match=r"mapped columns \['nope'\] not in the file"):
        read_tracks(path, columns="track=cell,t=time,x=nope,y=py")
    with pytest.raises(InputError, match="needs track, x, y and t or frame"):
        read_tracks(path, columns="x=px,y=py,t=time")


def test_options_from_yaml_and_bad_options(tmp_path):
    yml = _write(
        tmp_path,
        "map.yaml",
        "columns: {track: cell, time: time, x: px, y: py, z: plane}\nscale: [0.5, 0.5, 2]\n"
        "time_scale: 0.5\n",
    )
    opts = track_options(str(yml), time_scale="2")
    assert opts.columns == {"track": "cell", "t": "time", "x": "px", "y": "py", "z": "plane"}
    assert opts.scale == (0.5, 0.5, 2.0) and opts.time_scale == 2.0  # explicit wins
    with pytest.raises(InputError, match="unknown role 'colour'"):
        parse_columns("colour=red")
    with pytest.raises(InputError, match="is not ROLE=COLUMN"):
        parse_columns("track")
    for bad in ("0", "-1", "nan", "1,2", "abc"):
        with pytest.raises(InputError, match="--scale"):
            parse_scale(bad)
    with pytest.raises(InputError, match="unknown keys"):
        track_options(str(_write(tmp_path, "x.yaml", "colums: {}\n")))


def test_2d_tracks_refused_unless_allowed(tmp_path):
    text = TRACKMATE_V7.replace(",30000,", ",0,").replace(",30500,", ",0,")
    text = text.replace(",2000,0", ",0,0").replace("2000,30,1", "0,30,1")
    df = read_tracks(_write(tmp_path, "flat.csv", text))
    assert (df["z"] == 0).all() and track_info(df)["dimensions"] == 2
    with pytest.raises(InputError, match="2D.*--allow-2d"):
        check_tracks_for_comparison(df, "flat.csv", use_frames=False)
    check_tracks_for_comparison(df, "flat.csv", use_frames=False, allow_2d=True)
    # a plain table without z is 2D too
    no_z = read_tracks(_write(tmp_path, "xy.csv", "track_id,t,x,y\n0,0,1,2\n0,1,2,2\n"))
    assert no_z["z"].tolist() == [0.0, 0.0] and track_info(no_z)["dimensions"] == 2


def test_pixel_units_refused_without_scale(tmp_path):
    text = TRACKMATE_V7.replace("(nm)", "(pixel)")
    df = read_tracks(_write(tmp_path, "px.csv", text))
    assert track_info(df)["units"]["length"] == "pixel"
    with pytest.raises(InputError, match="lengths are in pixels"):
        check_tracks_for_comparison(df, "px.csv", use_frames=False)
    scaled = read_tracks(tmp_path / "px.csv", scale=0.25)
    assert scaled.loc[1, "x"] == pytest.approx(3000.0)  # 12000 px * 0.25 um


def test_bad_values_are_one_line_errors(tmp_path):
    cases = {
        "text in x": ("track_id,t,x,y,z\n0,0,1,2,3\n0,1,abc,2,3\n", "non-numeric coordinates"),
        "fractional id": ("track_id,t,x,y,z\n0.5,0,1,2,3\n", "non-integer track id"),
        "inf time": ("track_id,t,x,y,z\n0,inf,1,2,3\n", "non-numeric t"),
        "empty": ("", "not a readable table"),
    }
    for name, (text, match) in cases.items():
        with pytest.raises(InputError, match=match):
            read_tracks(_write(tmp_path, f"{name}.csv", text))


def test_cells_reader_scale(tmp_path):
    rows = "x,y,z,cov_xx,cov_xy,cov_xz,cov_yy,cov_yz,cov_zz\n1,2,3,4,0,0,1,0,1\n"
    path = _write(tmp_path, "cells.tsv", rows.replace(",", "\t"))
    table, tensors = read_cells(path, scale=2.0)
    assert table[["x", "y", "z"]].to_numpy()[0] == pytest.approx([2.0, 4.0, 6.0])
    assert np.diag(tensors[0]) == pytest.approx([16.0, 4.0, 4.0])  # covariance scales by s^2


def _trackmate_xml(tracks: pd.DataFrame, nm_per_um: float = 1000.0, s_per_min: float = 60.0):
    """A TrackMate XML of plain tracks (µm, min) in nm and s, edges between successive spots."""
    times = np.sort(tracks["t"].unique())
    spots, edges = [], {}
    for sid, row in enumerate(tracks.itertuples()):
        frame = int(np.searchsorted(times, row.t))
        spots.append(
            f'<Spot ID="{sid}" POSITION_X="{row.x * nm_per_um!r}"'
            f' POSITION_Y="{row.y * nm_per_um!r}" POSITION_Z="{row.z * nm_per_um!r}"'
            f' POSITION_T="{row.t * s_per_min!r}" FRAME="{frame}" />'
        )
        edges.setdefault(int(row.track_id), []).append(sid)
    tracks_xml = "".join(
        f'<Track TRACK_ID="{tid}">'
        + "".join(
            f'<Edge SPOT_SOURCE_ID="{a}" SPOT_TARGET_ID="{b}" />'
            for a, b in zip(ids, ids[1:], strict=False)
        )
        + "</Track>"
        for tid, ids in edges.items()
    )
    return (
        '<?xml version="1.0"?><TrackMate version="7"><Model spatialunits="nm" timeunits="sec">'
        f"<AllSpots><SpotsInFrame>{''.join(spots)}</SpotsInFrame></AllSpots>"
        f"<AllTracks>{tracks_xml}</AllTracks></Model></TrackMate>"
    )


def test_comparison_same_from_xml_in_nm_and_seconds_as_from_plain_csv(tmp_path, capsys):
    from spharm_mech.analysis.synthetic import synthetic_tracks
    from spharm_mech.cli import main
    from spharm_mech.io.shp3 import write_shp3
    from spharm_mech.stages.analysis import compare_tracks
    from spharm_mech.surface.shape import SHShape
    from spharm_mech.synthetic.embryo import egg_outline

    egg = SHShape(egg_outline(8))
    moved = SHShape(egg.coeffs * np.array([1.01, 1.0, 0.99]))  # a known small deformation
    write_shp3(egg, tmp_path / "ref.shp3")
    write_shp3(moved, tmp_path / "step.shp3")
    tracks = synthetic_tracks(egg, moved, 80, noise=0.1, seed=3).drop(columns="source")
    tracks.to_csv(tmp_path / "plain.csv", index=False)
    (tmp_path / "model.xml").write_text(_trackmate_xml(tracks))
    identity = tmp_path / "identity.json"
    identity.write_text('{"rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [0,0,0]}')
    common = dict(t0=0.0, t1=10.0, transform_path=identity, n_boot=10, figures=False, mirror=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = compare_tracks(tmp_path / "ref.shp3", tmp_path / "step.shp3",
                               tmp_path / "plain.csv", tmp_path / "a", **common)
        xml = compare_tracks(tmp_path / "ref.shp3", tmp_path / "step.shp3",
                             tmp_path / "model.xml", tmp_path / "b", **common)
    pd.testing.assert_frame_equal(xml, plain, check_exact=False, rtol=1e-9, atol=1e-12)
    # the same tracks flattened to z = 0, or stated in pixels: refused with one line, exit 2
    flat = tracks.assign(z=0.0)
    flat.to_csv(tmp_path / "flat.csv", index=False)
    args = ["compare-tracks", str(tmp_path / "ref.shp3"), str(tmp_path / "step.shp3")]
    opts = ["--t0", "0", "--t1", "10", "--transform", str(identity), "--n-boot", "5"]
    assert main([*args, str(tmp_path / "flat.csv"), "-o", str(tmp_path / "c"), *opts]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "2D" in err[0] and "--allow-2d" in err[0]
    px = _trackmate_xml(tracks, 1.0, 60.0).replace('spatialunits="nm"', 'spatialunits="pixel"')
    (tmp_path / "px.xml").write_text(px)
    assert main([*args, str(tmp_path / "px.xml"), "-o", str(tmp_path / "d"), *opts]) == 2
    assert "lengths are in pixels" in capsys.readouterr().err
    # ... and accepted with the scale (1 um per pixel here)
    out = tmp_path / "e"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main([*args, str(tmp_path / "px.xml"), "-o", str(out), *opts, "--scale", "1"])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert report["tracks_read"]["units"]["length"] == "pixel"
