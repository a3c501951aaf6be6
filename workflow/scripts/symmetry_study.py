"""The symmetry study (paper Fig. 4): reduced and a-p mirrored outlines x replicates, with
the rule's ``symmetry`` block, ``dt`` (``analysis.dt``) and a scenario's mechanics passed
in memory (the stage records them in symmetry/simulation.yaml). Writes replicates.csv,
summary.csv, summary.json, symmetry.png.

Stage :func:`spharm_mech.stages.analysis.run_symmetry_study`; by hand
``spharm-mech symmetry`` (the mechanics from ``--config``, a simulation.yaml).
"""

from _common import output_folder, run_script


def _smk(s, log) -> None:
    from spharm_mech.analysis.config import SymmetryConfig
    from spharm_mech.stages.analysis import run_symmetry_study
    from spharm_mech.stages.config import config_from, given

    config = given(config_from(SymmetryConfig, dict(s.params.symmetry), "symmetry"))
    options = {"simulation": dict(s.params.simulation), "dt": float(s.params.dt)}
    out_dir = output_folder(s.output.summary)
    summary = run_symmetry_study(s.input.shape, out_dir, **options, **config, log=log)
    log(summary.to_string())


run_script(__doc__, "symmetry", _smk, globals())
