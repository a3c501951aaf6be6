"""Predicted flow of a simulated step vs tracked cells (TrackMate spots or plain CSV), with
the rule's ``compare`` block, ``dt`` (``analysis.dt``) and the samples table's ``tracks_*``
columns. Writes metrics.csv (tidy, per region), points.csv, report.json and the figures
(regions, flow, speed_histograms, rose, observed_interpolated).

Stage :func:`spharm_mech.stages.compare.compare_tracks`; by hand
``spharm-mech compare-tracks``.
"""

from _common import comparison_files, registration, run_script


def _smk(s, log) -> None:
    from spharm_mech.analysis.config import CompareConfig
    from spharm_mech.stages.compare import compare_tracks
    from spharm_mech.stages.config import config_from, given

    config = given(config_from(CompareConfig, dict(s.params.compare), "compare"))
    read = dict(s.params.tracks)  # columns, scale, time_scale, allow_2d (or none)
    files, dt = comparison_files(s, "tracks"), float(s.params.dt)
    table = compare_tracks(*files, **config, **registration(s), **read, dt_sim=dt, log=log)
    log(table.to_string())


run_script(__doc__, "compare-tracks", _smk, globals())
