"""Synthetic tracks (plain + TrackMate CSV) and cells from a known deformed shape.

Calls :func:`spharm_mech.stages.analysis.make_synthetic`
(``spharm-mech synthetic-observations``) with the rule's ``observations`` block. The truth
must be a different run from the one the observations are compared with; every output
says source = synthetic.
"""

from _common import REFERENCE, output_folder, pop_mirror, positional_script


def run(reference: str, truth: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.analysis.config import ObservationsConfig
    from spharm_mech.stages.analysis import make_synthetic
    from spharm_mech.stages.config import config_from, given

    mirror, rest = pop_mirror(params)
    config = config_from(ObservationsConfig, rest, "observations")
    make_synthetic(reference, truth, out_dir, **given(config), mirror=mirror, log=log)


def _smk(s, log) -> None:
    params = {**s.params.observations, "mirror": s.params.mirror}
    run(s.input.reference, s.input.truth, output_folder(s.output.tracks), params, log)


positional_script(
    __doc__,
    run,
    [REFERENCE, ("truth", "the deformed shape the observations follow")],
    _smk,
    globals(),
    params_help='JSON object or file, e.g. {"n_tracks": 300}',
)
