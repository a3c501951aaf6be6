"""Re-run sweep points of the regime map at a higher Lmax: does the furrow class hold?

The regime map (config/regime.yaml) runs at L = 20. This script takes points of its
tables, re-runs each at L = 36 (the paper's degree; the data's own) and L = 48 (the
L = 36 outline zero-padded: the same shape, more free degrees and a finer grid), and
writes one row per point, step and Lmax with the furrow read-outs, so a reader sees how
much the indicator moves with L. Usage (from the repository root, after the sweep)::

    .venv/bin/python docs/validation/regime_convergence.py \
        results/paper_L20/sweep OUT.csv --lmax 36 48 [--points p123 p456 ...] [--work DIR]

Without ``--points`` it takes every point near a class boundary (see :func:`near_boundary`)
and the paper's own points (8-cell band and mesoderm, h = 0.5 µm, λ = 20, both readings).
Each point's simulation config is read back from its run folder (``run/simulation.yaml``),
so the re-run differs from the sweep's only in Lmax. Without the sweep's folders (a fresh
machine), give the committed tables and the configs the sweep ran with instead: the
points' configs are then rebuilt as the workflow builds them (the config files merged in
order, the schema's defaults filled, ``sweep_config.sweep_points``)::

    .venv/bin/python docs/validation/regime_convergence.py \
        docs/validation/regime/L36_regime36_table.csv OUT.csv --lmax 48 \
        --configfile config/config.yaml config/paper.yaml config/regime_L36.yaml \
        --points p123 ...
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import yaml

from spharm_mech.analysis.indicators import FURROW_CONCAVE_FRACTION, FURROW_DEPTH
from spharm_mech.fit.config import ReconstructConfig
from spharm_mech.stages.from_shape import from_shape
from spharm_mech.stages.sweep import run_point
from spharm_mech.sweep_config import sweep_points
from spharm_mech.threads import limit_threads
from spharm_mech.workflow_config import scenario_config

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
SHAPE = DATA / "spharm_mech_original" / "vfi_result.shp3"
COLUMNS = (
    "sweep",
    "point",
    "reading",
    "thickness",
    "stiffness_ratio",
    "activity",
    "reference_curvature",
    "gamma",
    "lmax",
    "furrow_depth",
    "concave_fraction",
    "furrow",
    "status",
    "evaluations",
    "wall_time",
)


def near_boundary(row: dict) -> bool:
    """A step whose class could flip: depth within ±40 % of the threshold, or a depth
    above it with a concave fraction within ±0.2 of the threshold."""
    try:
        depth = float(row["furrow_depth"])
        concave = float(row["concave_fraction"])
    except (TypeError, ValueError):
        return False
    if abs(depth - FURROW_DEPTH) <= 0.4 * FURROW_DEPTH:
        return True
    return depth >= FURROW_DEPTH and abs(concave - FURROW_CONCAVE_FRACTION) <= 0.2


def paper_point(row: dict) -> bool:
    """The paper's parameters (h = 0.5 µm, λ = 20) with the 8-cell band or the mesoderm."""
    return (
        float(row["thickness"]) == 0.5
        and float(row["stiffness_ratio"]) == 20.0
        and row["activity"] in ("band8", "meso")
        and row["reference_curvature"] in ("", "None")
    )


def read_rows(sweep_dir: Path) -> list[dict]:
    rows = []
    # the points' own tables (complete points only: the gathered table needs all of them)
    tables = [sweep_dir] if sweep_dir.is_file() else sorted(sweep_dir.glob("*/points/*/table.csv"))
    for table in tables:
        with open(table, newline="") as handle:
            rows.extend(csv.DictReader(handle))
    return rows


def _merge(base: dict, overlay: dict) -> dict:
    """``overlay`` onto ``base`` key by key (nested mappings merged), as Snakemake merges
    its --configfile files."""
    out = dict(base)
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def configs_from_files(paths: list[Path]) -> dict[str, dict]:
    """Point id → simulation config of every sweep in the merged ``paths``, built as
    workflow/rules/sweep_common.smk builds them (the schema fills the defaults)."""
    from snakemake.utils import validate  # a validation script may use the workflow's tool

    config: dict = {}
    for path in paths:
        config = _merge(config, yaml.safe_load(Path(path).read_text()) or {})
    config["scenarios"] = {k: v for k, v in config["scenarios"].items() if v is not None}
    schema = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"
    validate(config, str(schema))
    out = {}
    for name, spec in (config.get("sweep") or {}).items():
        if spec is None:
            continue
        base = scenario_config(config, spec.get("scenario") or next(iter(config["scenarios"])))
        for point in sweep_points(base, spec, name):
            out[point["id"]] = point["simulation"]
    return out


def shape_at(lmax: int, work: Path) -> Path:
    """The canonical paper embryo at ``lmax`` (truncated, or zero-padded above 36)."""
    path = work / f"L{lmax}" / "shape.shp3"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        # from_shape truncates, or zero-pads after the alignment (as the workflow does)
        config = ReconstructConfig(lmax=lmax, ventral_field="sna__6", anterior_field="Dfd__6")
        from_shape(SHAPE, path, config=config)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "sweep_dir", type=Path, help="results/<sample>/sweep, or a gathered table.csv"
    )
    parser.add_argument("output", type=Path, help="CSV, one row per point, step and Lmax")
    parser.add_argument("--lmax", type=int, nargs="+", default=[36, 48])
    parser.add_argument("--points", nargs="*", help="point ids (default: near a boundary)")
    parser.add_argument("--work", type=Path, default=Path("results/regime_convergence"))
    parser.add_argument(
        "--last-gamma",
        type=float,
        help="end each re-run's γ path at this step (the earlier steps are the same path)",
    )
    parser.add_argument(
        "--configfile",
        type=Path,
        nargs="+",
        help="rebuild the points' configs from these config files (merged in order)",
    )
    args = parser.parse_args()
    limit_threads()  # as the CLI and the workflow jobs: one BLAS thread (spharm_mech.threads)
    rows = read_rows(args.sweep_dir)
    if args.points:
        chosen = list(dict.fromkeys(args.points))
    else:
        chosen = list(dict.fromkeys(r["point"] for r in rows if near_boundary(r) or paper_point(r)))
    by_point = {r["point"]: r for r in rows}
    configs = configs_from_files(args.configfile) if args.configfile else {}
    out = [
        {**{k: r.get(k) for k in COLUMNS}, "lmax": r.get("lmax")}
        for r in rows
        if r["point"] in chosen
    ]
    print(f"{len(chosen)} points: {' '.join(chosen)}", flush=True)
    for lmax in args.lmax:
        shape = shape_at(lmax, args.work)
        for pid in chosen:
            source = by_point[pid]
            if args.configfile:
                simulation = configs[pid]
            else:
                run_dir = args.sweep_dir / source["sweep"] / "points" / pid / "run"
                simulation = yaml.safe_load((run_dir / "simulation.yaml").read_text())
            if args.last_gamma is not None:
                path = [g for g in simulation["gamma_steps"] if g <= args.last_gamma]
                simulation["gamma_steps"] = path
            folder = args.work / f"L{lmax}" / pid
            table = folder / "table.csv"
            t0 = time.perf_counter()
            if not table.is_file():
                run_point(shape, folder / "run", table, simulation, labels={"point": pid})
            with open(table, newline="") as handle:
                for r in csv.DictReader(handle):
                    out.append({**{k: r.get(k) for k in COLUMNS}, "sweep": source["sweep"]})
            print(f"L={lmax} {pid} done in {time.perf_counter() - t0:.0f}s", flush=True)
            _write(args.output, out)
    _write(args.output, out)


def _write(path: Path, rows: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main()
