"""Predicted a-p anisotropy of a simulated step vs segmented cells (centroid + axes CSV).

Writes metrics.csv (tidy), cells.csv, report.json and anisotropy.png into the output folder.
"""

from pathlib import Path

from _common import alignment_transform, load_params, run_script, started_from

KEYS = ("max_distance", "n_boot", "seed")


def run(reference: str, deformed: str, cells: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.stages.analysis import compare_cells

    mirror = bool(params.get("mirror", False))
    with (
        started_from(reference, mirror, out_dir) as ref,
        alignment_transform(
            params.get("sidecar"), out_dir, bool(params.get("canonical", False))
        ) as transform,
    ):
        table = compare_cells(
            ref,
            deformed,
            cells,
            out_dir,
            transform_path=params.get("transform") or transform,
            **{k: params[k] for k in KEYS if k in params},
            log=log,
        )
    log(table.to_string())


def _args(p):
    p.add_argument("reference", help="undeformed shape (a scenario's activity.shp3)")
    p.add_argument("deformed", help="a gamma step's shape.shp3")
    p.add_argument("cells", help="cells CSV (centroids + semi-axes or covariance)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument(
        "--params",
        help='JSON object or file, e.g. {"n_boot": 200}; optional keys: '
        "transform (a rigid transform JSON for the observations), sidecar (a shape's "
        ".shp3.json: the alignment that put its points in the canonical frame) or "
        "canonical (true: the observations are in the canonical frame already)",
    )


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.reference, a.deformed, a.cells, a.output, load_params(a.params), log),
    lambda s, log: run(
        s.input.reference,
        s.input.deformed,
        s.input.cells,
        str(Path(s.output.metrics).parent),
        {
            **s.params.compare,
            "mirror": s.params.mirror,
            "sidecar": getattr(s.input, "sidecar", None),
            "canonical": s.params.canonical,
        },
        log,
    ),
    globals(),
)
