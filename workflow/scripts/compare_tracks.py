"""Predicted flow of a simulated step vs tracked cells (TrackMate spots or plain CSV).

Calls :func:`spharm_mech.stages.compare.compare_tracks` (``spharm-mech compare-tracks``)
with the rule's ``compare`` block, ``dt`` (``analysis.dt``) and the samples table's
``tracks_*`` columns. Writes metrics.csv (tidy, per region), points.csv, report.json and
the figures (regions, flow, speed_histograms, rose, observed_interpolated).
"""

from _common import comparison_script, registration_params

#: How to read the tracks file (the samples table's tracks_* columns).
READ_KEYS = ("columns", "scale", "time_scale", "allow_2d")


def run(reference: str, deformed: str, tracks: str, out_dir: str, params: dict, log) -> None:
    from spharm_mech.analysis.config import CompareConfig
    from spharm_mech.stages.compare import compare_tracks
    from spharm_mech.stages.config import config_from, given

    rest, registration = registration_params(params)
    read = {k: rest.pop(k) for k in READ_KEYS if k in rest}
    dt = {"dt_sim": float(rest.pop("dt"))} if "dt" in rest else {}
    config = config_from(CompareConfig, rest, "compare")
    table = compare_tracks(
        reference, deformed, tracks, out_dir, **given(config), **registration, **read, **dt, log=log
    )
    log(table.to_string())


comparison_script(
    __doc__,
    run,
    ("tracks", "tracks CSV (TrackMate spots or track_id,t,x,y,z)"),
    '{"t0": 0, "t1": 10}',
    globals(),
    extra=lambda s: {"dt": s.params.dt, **s.params.tracks},
)
