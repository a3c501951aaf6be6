"""Predicted fields of a simulated step: flow (displacement / dt) and a-p anisotropy.

Writes fields.csv, indicators.json, flow.png and anisotropy.png into the output folder.
"""

from pathlib import Path

from _common import load_params, mirror_param, run_script


def run(reference: str, deformed: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.stages.analysis import predict_fields

    predict_fields(
        reference,
        deformed,
        out_dir,
        dt=float(params.get("dt", 10.0)),
        level=int(params.get("level", 5)),
        mirror=mirror_param(params),
        log=log,
    )


def _args(p):
    p.add_argument("reference", help="undeformed shape (a scenario's activity.shp3)")
    p.add_argument("deformed", help="a gamma step's shape.shp3")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument(
        "--params",
        help='JSON object or file, e.g. {"dt": 10, "level": 5}; optional key: mirror '
        "(true/false: the simulation imposed sagittal mirror symmetry; default: as the "
        "step's sidecar says)",
    )


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.reference, a.deformed, a.output, load_params(a.params), log),
    lambda s, log: run(
        s.input.reference,
        s.input.deformed,
        str(Path(s.output.fields).parent),
        dict(s.params),
        log,
    ),
    globals(),
)
