"""Predicted flow of a simulated step vs tracked cells (TrackMate spots or plain CSV).

Writes metrics.csv (tidy, per region), points.csv, report.json and the figures
(regions, flow, speed_histograms, rose, observed_interpolated) into the output folder.
"""

from pathlib import Path

from _common import alignment_transform, load_params, run_script, started_from

KEYS = ("t0", "t1", "use_frames", "minutes_per_unit", "max_distance", "n_boot", "seed")


def run(reference: str, deformed: str, tracks: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.stages.analysis import compare_tracks

    mirror = bool(params.get("mirror", False))
    with (
        started_from(reference, mirror, out_dir) as ref,
        alignment_transform(
            params.get("sidecar"), out_dir, bool(params.get("canonical", False))
        ) as transform,
    ):
        table = compare_tracks(
            ref,
            deformed,
            tracks,
            out_dir,
            transform_path=params.get("transform") or transform,
            dt_sim=float(params.get("dt", 10.0)),
            **{k: params[k] for k in KEYS if k in params},
            log=log,
        )
    log(table.to_string())


def _args(p):
    p.add_argument("reference", help="undeformed shape (a scenario's activity.shp3)")
    p.add_argument("deformed", help="a gamma step's shape.shp3")
    p.add_argument("tracks", help="tracks CSV (TrackMate spots or track_id,t,x,y,z)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument(
        "--params",
        help='JSON object or file, e.g. {"t0": 0, "t1": 10}; optional keys: '
        "transform (a rigid transform JSON for the observations), sidecar (a shape's "
        ".shp3.json: the alignment that put its points in the canonical frame) or "
        "canonical (true: the observations are in the canonical frame already)",
    )


def _from_snakemake(s, log):
    params = dict(s.params.compare)
    params["dt"] = s.params.dt
    params["mirror"] = s.params.mirror
    params["sidecar"] = getattr(s.input, "sidecar", None)
    params["canonical"] = s.params.canonical
    run(
        s.input.reference,
        s.input.deformed,
        s.input.tracks,
        str(Path(s.output.metrics).parent),
        params,
        log,
    )


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.reference, a.deformed, a.tracks, a.output, load_params(a.params), log),
    _from_snakemake,
    globals(),
)
