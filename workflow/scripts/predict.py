"""Predicted fields of a simulated step: flow (displacement / dt) and a-p anisotropy, with
the rule's ``analysis`` block. Writes fields.csv, indicators.json, flow.png and
anisotropy.png into the output folder.

Stage :func:`spharm_mech.stages.analysis.predict_fields`; by hand ``spharm-mech predict``.
"""

from _common import mirror_param, output_folder, run_script


def _smk(s, log) -> None:
    from spharm_mech.analysis.config import PredictConfig
    from spharm_mech.stages.analysis import predict_fields
    from spharm_mech.stages.config import config_from, given

    config = given(config_from(PredictConfig, dict(s.params.analysis)))
    files = (s.input.reference, s.input.deformed, output_folder(s.output.fields))
    predict_fields(*files, **config, mirror=mirror_param(dict(s.params)), log=log)


run_script(__doc__, "predict", _smk, globals())
