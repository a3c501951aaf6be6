"""Interactive 3D viewer of one scenario: one self-contained HTML page (plotly.js inline)
with the undeformed shape (the scenario's activity.shp3, with its gene and activity fields;
or its sagittal mirror projection when the run imposed mirror symmetry) and every gamma
step's shape.shp3, in step order.

Stage :func:`spharm_mech.stages.scenario.write_scenario_viewer`; by hand
``spharm-mech viewer``.
"""

from _common import mirror_param, run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.scenario import write_scenario_viewer

    title = f"{s.wildcards.sample} / {s.wildcards.scenario}"
    options = {"level": int(s.params.level), "mirror": mirror_param(dict(s.params))}
    steps = list(s.input.steps)
    write_scenario_viewer(s.input.reference, steps, s.output.html, **options, title=title, log=log)


run_script(__doc__, "viewer", _smk, globals())
