"""Predicted flow of a simulated step vs tracked cells (TrackMate spots or plain CSV).

Writes metrics.csv (tidy, per region), points.csv, report.json and the figures
(regions, flow, speed_histograms, rose, observed_interpolated) into the output folder.
"""

from _common import comparison_script

comparison_script(
    __doc__,
    globals(),
    stage="compare_tracks",
    observations=("tracks", "tracks CSV (TrackMate spots or track_id,t,x,y,z)"),
    example='{"t0": 0, "t1": 10}',
    keys=(
        "t0",
        "t1",
        "use_frames",
        "minutes_per_unit",
        "max_distance",
        "n_boot",
        "seed",
        # how to read the tracks file (samples table tracks_* columns)
        "columns",
        "scale",
        "time_scale",
        "allow_2d",
    ),
    extra=lambda params: {"dt_sim": float(params.get("dt", 10.0))},
    snakemake_extra=lambda s: {"dt": s.params.dt, **s.params.tracks},
)
