"""Predicted fields of a simulated step: flow (displacement / dt) and a-p anisotropy.

Calls :func:`spharm_mech.stages.analysis.predict_fields` (``spharm-mech predict``) with
the rule's ``analysis`` block. Writes fields.csv, indicators.json, flow.png and
anisotropy.png into the output folder.
"""

from pathlib import Path

from _common import load_params, mirror_param, run_script


def run(reference: str, deformed: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.analysis.config import PredictConfig
    from spharm_mech.stages.analysis import predict_fields
    from spharm_mech.stages.config import config_from, given

    mirror = mirror_param(params)
    config = config_from(PredictConfig, {k: v for k, v in params.items() if k != "mirror"})
    predict_fields(reference, deformed, out_dir, **given(config), mirror=mirror, log=log)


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
        {**s.params.analysis, "mirror": s.params.mirror},
        log,
    ),
    globals(),
)
