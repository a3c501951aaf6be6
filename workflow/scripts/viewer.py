"""Interactive 3D viewer of one scenario: one self-contained HTML page (plotly.js inline).

Calls :func:`spharm_mech.stages.scenario.write_scenario_viewer` (``spharm-mech viewer``):
the undeformed shape (the scenario's activity.shp3, with its gene and activity fields;
or its sagittal mirror projection when the simulation imposed mirror symmetry:
``--mirror/--no-mirror``, default as the steps' sidecars say) and every gamma step's
shape.shp3, in step order.
"""

import argparse

from _common import mirror_param, run_script

from spharm_mech.stages.config import PlotConfig  # import-light: no numpy yet


def run(reference, steps, output, level, mirror=None, title="", log=print) -> None:
    from spharm_mech.stages.scenario import write_scenario_viewer

    write_scenario_viewer(
        reference, steps, output, level=level, mirror=mirror, title=title, log=log
    )


def _args(p):
    p.add_argument("reference", help="the undeformed .shp3 with fields (activity.shp3)")
    p.add_argument("steps", nargs="*", help="the gamma steps' shape.shp3, in order")
    p.add_argument("-o", "--output", required=True, help="output .html")
    p.add_argument("--level", type=int, default=PlotConfig.level, help="icosphere level")
    p.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the run had mirror: true/false (default: as the steps' sidecars say)",
    )
    p.add_argument("--title", default="", help="page title")


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.reference, a.steps, a.output, a.level, a.mirror, a.title, log),
    lambda s, log: run(
        s.input.reference,
        list(s.input.steps),
        s.output.html,
        int(s.params.level),
        mirror_param(dict(s.params)),
        f"{s.wildcards.sample} / {s.wildcards.scenario}",
        log,
    ),
    globals(),
)
