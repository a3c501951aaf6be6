"""Predicted fields of a simulated step: flow (displacement / dt) and a-p anisotropy.

Calls :func:`spharm_mech.stages.analysis.predict_fields` (``spharm-mech predict``) with
the rule's ``analysis`` block. Writes fields.csv, indicators.json, flow.png and
anisotropy.png into the output folder.
"""

from _common import REFERENCE, STEP, output_folder, pop_mirror, positional_script


def run(reference: str, deformed: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.analysis.config import PredictConfig
    from spharm_mech.stages.analysis import predict_fields
    from spharm_mech.stages.config import config_from, given

    mirror, rest = pop_mirror(params)
    config = config_from(PredictConfig, rest)
    predict_fields(reference, deformed, out_dir, **given(config), mirror=mirror, log=log)


def _smk(s, log) -> None:
    params = {**s.params.analysis, "mirror": s.params.mirror}
    run(s.input.reference, s.input.deformed, output_folder(s.output.fields), params, log)


positional_script(
    __doc__,
    run,
    [REFERENCE, STEP],
    _smk,
    globals(),
    params_help='JSON object or file, e.g. {"dt": 10, "level": 5}; optional key: mirror '
    "(true/false: the simulation imposed sagittal mirror symmetry; default: as the "
    "step's sidecar says)",
)
