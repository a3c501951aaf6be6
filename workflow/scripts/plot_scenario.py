"""Figures of one scenario: the activity map(s) and the last step coloured by displacement
(from the shape the simulation started from, as for every analysis: the sagittal mirror
projection of activity.shp3 when the run imposed mirror symmetry).

Stage :func:`spharm_mech.stages.scenario.plot_scenario`; by hand
``spharm-mech plot-scenario``.
"""

from _common import mirror_param, run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.scenario import plot_scenario

    inputs, outputs = (s.input.activity, s.input.final), (s.output.activity, s.output.displacement)
    mirror = mirror_param(dict(s.params))
    plot_scenario(*inputs, *outputs, level=int(s.params.level), mirror=mirror, log=log)


run_script(__doc__, "plot-scenario", _smk, globals())
