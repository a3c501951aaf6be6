"""A sweep's table (all points, one row per gamma step), heatmaps, depth vs active area
and one verdict line per stiffness reading.

Calls :func:`spharm_mech.stages.sweep.gather_sweep` (``spharm-mech sweep-gather`` too).
"""

from _common import load_params, run_script


def run(tables, out: dict, params: dict, log=print) -> None:
    from spharm_mech.stages.sweep import gather_sweep

    gather_sweep(
        tables,
        out["table"],
        out["heatmap"],
        out["depth"],
        out["verdict"],
        axes=list(params.get("axes", [])),
        plot=dict(params.get("plot") or {}),
        log=log,
    )


def _args(p):
    p.add_argument("tables", nargs="+", help="the points' tables (CSV)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--params", help='JSON: {"axes": [...], "plot": {"x": ..., "y": ...}}')


def _from_args(a, log):
    import os

    from spharm_mech.stages.sweep import GATHERED

    out = {k: os.path.join(a.output, v) for k, v in GATHERED.items()}
    run(a.tables, out, load_params(a.params), log)


def _smk(s, log):
    out = {k: s.output[k] for k in ("table", "heatmap", "depth", "verdict")}
    params = {"axes": list(s.params.axes), "plot": dict(s.params.plot)}
    run(list(s.input.tables), out, params, log)


run_script(__doc__, _args, _from_args, _smk, globals())
