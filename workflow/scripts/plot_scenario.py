"""Figures of one scenario: the activity map(s) and the last step coloured by displacement.

The displacement is taken from the shape the simulation started from, as for every
analysis (:func:`spharm_mech.analysis.reference.simulation_reference`: the sagittal
mirror projection of activity.shp3 when the run imposed mirror symmetry;
``--mirror/--no-mirror``, default as the step's sidecar says).
"""

import argparse

from _common import mirror_param, run_script


def run(
    activity: str,
    final: str,
    activity_png: str,
    displacement_png: str,
    level: int,
    mirror: bool | None = None,
    log=print,
):
    import numpy as np

    from spharm_mech.analysis.reference import steps_reference
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.plot.maps import plot_angular_maps
    from spharm_mech.plot.view3d import plot_embryo_3d

    ref = read_shp3(activity)
    names = [n for n in ref.field_names if n.startswith("activity_")]
    plot_angular_maps(ref, names, activity_png)  # the maps as given
    deformed = read_shp3(final)
    ref, _ = steps_reference(ref, [deformed], mirror, activity, log)
    grid = deformed.grid()
    d = grid.synthesize(deformed.coeffs - ref.truncate(deformed.lmax).coeffs)
    magnitude = grid.analyze(np.linalg.norm(d, axis=-1))
    shown = deformed.with_fields({"displacement_um": magnitude})
    plot_embryo_3d(shown, "displacement_um", displacement_png, level=level, cmap="magma")
    log(f"figures {activity_png}, {displacement_png} (max |u| {np.abs(d).max():.3g} um)")


def _args(p):
    p.add_argument("activity", help="the scenario's activity.shp3 (undeformed + maps)")
    p.add_argument("final", help="the last gamma step's shape.shp3")
    p.add_argument("--activity-png", required=True)
    p.add_argument("--displacement-png", required=True)
    p.add_argument("--level", type=int, default=4)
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
