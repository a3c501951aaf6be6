"""Interactive 3D viewer of one scenario: one self-contained HTML page (plotly.js inline).

The undeformed shape (the scenario's activity.shp3, with its gene and activity
fields; ``--mirror``: its sagittal mirror projection, which is what the
simulation starts from) and every gamma step's shape.shp3, in step order.
"""

from _common import run_script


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
    mirror: bool = True,
    title: str = "",
    log=print,
) -> None:
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.viewer import write_viewer

    ref = read_shp3(reference)
    if mirror:
        from spharm_mech.surface.align import symmetrize

        ref = symmetrize(ref)
    shapes = {step_label(p): read_shp3(p) for p in steps}
    write_viewer(ref, shapes, output, level=level, title=title)
    log(f"viewer {output}: {len(shapes)} steps, level {level}, fields of {reference}")


def _args(p):
    p.add_argument("reference", help="the undeformed .shp3 with fields (activity.shp3)")
    p.add_argument("steps", nargs="*", help="the gamma steps' shape.shp3, in order")
    p.add_argument("-o", "--output", required=True, help="output .html")
    p.add_argument("--level", type=int, default=4, help="icosphere level (4: 2,562 vertices)")
    p.add_argument("--no-mirror", action="store_true", help="the run had mirror: false")
    p.add_argument("--title", default="", help="page title")


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.reference, a.steps, a.output, a.level, not a.no_mirror, a.title, log),
    lambda s, log: run(
        s.input.reference,
        list(s.input.steps),
        s.output.html,
        int(s.params.level),
        bool(s.params.mirror),
        f"{s.wildcards.sample} / {s.wildcards.scenario}",
        log,
    ),
    globals(),
)
