"""Interactive 3D viewer of one scenario: one self-contained HTML page (plotly.js inline).

The undeformed shape (the scenario's activity.shp3, with its gene and activity
fields; or, as for every analysis, its sagittal mirror projection when the
simulation imposed mirror symmetry: ``--mirror/--no-mirror``, default as the steps'
sidecars say; :func:`spharm_mech.analysis.reference.steps_reference`) and every
gamma step's shape.shp3, in step order.
"""

import argparse

from _common import mirror_param, run_script


def step_label(path: str) -> str:
    """``.../step01_gamma20/shape.shp3`` -> ``γ = 20 (step 1)``."""
    import re
    from pathlib import Path

    m = re.fullmatch(r"step(\d+)_gamma(.+)", Path(path).parent.name)
    return f"γ = {m.group(2)} (step {int(m.group(1))})" if m else Path(path).parent.name


def run(
    reference: str,
    steps: list[str],
    output: str,
    level: int = 4,
    mirror: bool | None = None,
    title: str = "",
    log=print,
) -> None:
    from spharm_mech.analysis.reference import steps_reference
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.viewer import write_viewer

    shapes = {step_label(p): read_shp3(p) for p in steps}
    ref, _ = steps_reference(read_shp3(reference), list(shapes.values()), mirror, reference, log)
    write_viewer(ref, shapes, output, level=level, title=title)
    log(f"viewer {output}: {len(shapes)} steps, level {level}, fields of {reference}")


def _args(p):
    p.add_argument("reference", help="the undeformed .shp3 with fields (activity.shp3)")
    p.add_argument("steps", nargs="*", help="the gamma steps' shape.shp3, in order")
    p.add_argument("-o", "--output", required=True, help="output .html")
    p.add_argument("--level", type=int, default=4, help="icosphere level (4: 2,562 vertices)")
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
