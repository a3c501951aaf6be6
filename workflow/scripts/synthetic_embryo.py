"""Write the embedded synthetic embryo: the true shape (.shp3 + sidecar) and its nuclei
CSV, with the rule's ``synthetic`` block; the nuclei are the workflow's input to
reconstruct, the shape is the truth to compare with.

Stage :func:`spharm_mech.stages.shapes.write_synthetic_embryo`; by hand
``spharm-mech synthetic`` (embryo.shp3 and nuclei.csv in one folder).
"""

from _common import run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.config import SyntheticConfig, config_from
    from spharm_mech.stages.shapes import write_synthetic_embryo

    config = config_from(SyntheticConfig, dict(s.params.synthetic), "synthetic")
    write_synthetic_embryo(s.output.shape, s.output.nuclei, config, log=log)


run_script(__doc__, "synthetic", _smk, globals())
