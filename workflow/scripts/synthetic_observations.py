"""Synthetic tracks (plain + TrackMate CSV) and cells from a known deformed shape.

Calls :func:`spharm_mech.stages.analysis.make_synthetic`
(``spharm-mech synthetic-observations``) with the rule's ``observations`` block. The truth
must be a different run from the one the observations are compared with; every output
says source = synthetic.
"""

from pathlib import Path

from _common import load_params, mirror_param, run_script


def run(reference: str, truth: str, out_dir: str, params: dict, log=print) -> None:
    from spharm_mech.analysis.config import ObservationsConfig
    from spharm_mech.stages.analysis import make_synthetic
    from spharm_mech.stages.config import config_from, given

    mirror = mirror_param(params)
    rest = {k: v for k, v in params.items() if k != "mirror"}
    config = config_from(ObservationsConfig, rest, "observations")
    make_synthetic(reference, truth, out_dir, **given(config), mirror=mirror, log=log)


def _args(p):
    p.add_argument("reference", help="undeformed shape (a scenario's activity.shp3)")
    p.add_argument("truth", help="the deformed shape the observations follow")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--params", help='JSON object or file, e.g. {"n_tracks": 300}')


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.reference, a.truth, a.output, load_params(a.params), log),
    lambda s, log: run(
        s.input.reference,
        s.input.truth,
        str(Path(s.output.tracks).parent),
        {**s.params.observations, "mirror": s.params.mirror},
        log,
    ),
    globals(),
)
