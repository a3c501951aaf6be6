"""Angular (theta, phi) maps and 3D views of a shape, one PNG pair per field.

Calls :func:`spharm_mech.stages.reconstruct.plot_shape` (``spharm-mech plot``)."""

from _common import run_script

from spharm_mech.stages.config import PlotConfig  # import-light: no numpy yet


def run(shape: str, outdir: str, fields: list[str], level: int, log=print) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from spharm_mech.stages.reconstruct import plot_shape

    for path in plot_shape(shape, outdir, fields=fields, level=level):
        log(f"figure: {path}")


def _args(p):
    p.add_argument("shape", help="a .shp3 file")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--field", nargs="+", required=True, help="fields to draw")
    p.add_argument("--level", type=int, default=PlotConfig.level, help="icosphere level (3D view)")


def _smk(s, log):
    import os

    outdir = os.path.dirname(s.output[0])
    run(s.input.shape, outdir, list(s.params.fields), int(s.params.level), log)
    missing = [p for p in s.output if not os.path.exists(p)]
    if missing:
        raise RuntimeError(f"plot_shape did not write {missing}")


run_script(
    __doc__,
    _args,
    lambda a, log: run(a.shape, a.output, a.field, a.level, log),
    _smk,
    globals(),
)
