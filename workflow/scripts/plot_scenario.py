"""Figures of one scenario: the activity map(s) and the last step coloured by displacement.

Calls :func:`spharm_mech.stages.scenario.plot_scenario` (``spharm-mech plot-scenario``).
The displacement is taken from the shape the simulation started from, as for every
analysis (the sagittal mirror projection of activity.shp3 when the run imposed mirror
symmetry; ``--mirror/--no-mirror``, default as the step's sidecar says).
"""

import argparse

from _common import mirror_param, run_script

from spharm_mech.stages.config import PlotConfig  # import-light: no numpy yet


def run(activity, final, activity_png, displacement_png, level, mirror=None, log=print):
    from spharm_mech.stages.scenario import plot_scenario

    plot_scenario(
        activity, final, activity_png, displacement_png, level=level, mirror=mirror, log=log
    )


def _args(p):
    p.add_argument("activity", help="the scenario's activity.shp3 (undeformed + maps)")
    p.add_argument("final", help="the last gamma step's shape.shp3")
    p.add_argument("--activity-png", required=True)
    p.add_argument("--displacement-png", required=True)
    p.add_argument("--level", type=int, default=PlotConfig.level)
    p.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the run had mirror: true/false (default: as the step's sidecar says)",
    )


run_script(
    __doc__,
    _args,
    lambda a, log: run(
        a.activity, a.final, a.activity_png, a.displacement_png, a.level, a.mirror, log
    ),
    lambda s, log: run(
        s.input.activity,
        s.input.final,
        s.output.activity,
        s.output.displacement,
        int(s.params.level),
        mirror_param(dict(s.params)),
        log,
    ),
    globals(),
)
