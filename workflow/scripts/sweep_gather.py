"""A sweep's table (all points, one row per gamma step), heatmaps, depth vs active area
and one verdict line per stiffness reading.

Stage :func:`spharm_mech.stages.sweep.gather_sweep`; by hand ``spharm-mech sweep-gather``.
"""

from _common import run_script


def _smk(s, log) -> None:
    from spharm_mech.stages.sweep import gather_sweep

    out = [s.output[k] for k in ("table", "heatmap", "depth", "verdict")]
    axes, plot = list(s.params.axes), dict(s.params.plot or {})
    gather_sweep(list(s.input.tables), *out, axes=axes, plot=plot, log=log)


run_script(__doc__, "sweep-gather", _smk, globals())
