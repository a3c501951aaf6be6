"""Synthetic tracks (plain + TrackMate CSV) and cells from a known deformed shape, with
the rule's ``observations`` block. The truth must be a different run from the one the
observations are compared with; every output says source = synthetic.

Stage :func:`spharm_mech.stages.analysis.make_synthetic`; by hand
``spharm-mech synthetic-observations``.
"""

from _common import mirror_param, output_folder, run_script


def _smk(s, log) -> None:
    from spharm_mech.analysis.config import ObservationsConfig
    from spharm_mech.stages.analysis import make_synthetic
    from spharm_mech.stages.config import config_from, given

    config = given(config_from(ObservationsConfig, dict(s.params.observations), "observations"))
    files = (s.input.reference, s.input.truth, output_folder(s.output.tracks))
    make_synthetic(*files, **config, mirror=mirror_param(dict(s.params)), log=log)


run_script(__doc__, "synthetic-observations", _smk, globals())
