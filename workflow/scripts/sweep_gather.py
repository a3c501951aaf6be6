"""A sweep's table (all points, one row per gamma step), heatmaps, depth vs active area
and one verdict line per stiffness reading (spharm_mech.analysis.sweep)."""

from _common import load_params, run_script


def run(tables, out: dict, params: dict, log=print) -> None:
    from pathlib import Path

    from spharm_mech.analysis.sweep import (
        add_lmax_change,
        gather,
        plot_depth_vs_width,
        plot_heatmaps,
        verdicts,
    )

    axes = list(params.get("axes", []))
    plot = dict(params.get("plot") or {})
    table = add_lmax_change(gather(tables), axes)
    Path(out["table"]).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out["table"], index=False)
    plot_heatmaps(table, axes, out["heatmap"], x=plot.get("x"), y=plot.get("y"))
    plot_depth_vs_width(table, axes, out["depth"])
    lines = verdicts(table, axes)
    Path(out["verdict"]).write_text("\n".join(lines) + "\n")
    for line in lines:
        log(line)
    log(f"sweep: {len(tables)} points, {len(table)} rows -> {out['table']}")


def _args(p):
    p.add_argument("tables", nargs="+", help="the points' tables (CSV)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--params", help='JSON: {"axes": [...], "plot": {"x": ..., "y": ...}}')


def _from_args(a, log):
    import os

    names = {"table": "table.csv", "heatmap": "heatmap.png", "depth": "depth_vs_width.png"}
    out = {k: os.path.join(a.output, v) for k, v in names.items()}
    out["verdict"] = os.path.join(a.output, "verdict.txt")
    run(a.tables, out, load_params(a.params), log)


def _smk(s, log):
    out = {k: s.output[k] for k in ("table", "heatmap", "depth", "verdict")}
    params = {"axes": list(s.params.axes), "plot": dict(s.params.plot)}
    run(list(s.input.tables), out, params, log)


run_script(__doc__, _args, _from_args, _smk, globals())
