"""The regime map's deciding maps at L = 20, 36 and 48: does the furrow class hold?

Joins, per point and γ step, the L = 20 screening (``regime/regime_table.csv``,
``regime/regime_curvature_table.csv``: config/regime.yaml), the L = 36 map of the 8-cell
band and the mesoderm (``regime/L36_regime36_table.csv``,
``regime/L36_regime36_curvature_table.csv``: config/regime_L36.yaml, the same parameter
sets on the data's own degree) and the L = 48 re-runs of the L = 36 points near a class
boundary (``regime/L48_convergence.csv``:
docs/validation/regime_convergence.py on the L = 36 sweep folder, or on the committed
L = 36 tables with the configs rebuilt from the config files: ``--configfile``). Points
are matched by their id, a hash of the parameters that does not depend on the sample or
Lmax. Writes ``regime/resolution.csv`` (one row per point and step: depth, concave
fraction, class and status at each L, the depth's change with L and whether the class is
the same) and prints the class-change counts, the contrast table at L = 36, the steps
whose class changes with L and the band-width table (docs/validation/README.md prints them
as they come). Usage, from the repository root::

    .venv/bin/python docs/validation/regime_resolution.py
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from regime_convergence import near_boundary  # the sibling script's rule (same folder)

HERE = Path(__file__).resolve().parent / "regime"
KEEP = [
    "point",
    "reading",
    "thickness",
    "stiffness_ratio",
    "reference_curvature",
    "activity",
    "gamma",
]
READ = ["furrow_depth", "concave_fraction", "furrow", "status"]


def _load(names: list[str]) -> pd.DataFrame | None:
    """The committed tables ``names`` (those present) as one, or None if none is."""
    frames = [pd.read_csv(HERE / n) for n in names if (HERE / n).is_file()]
    if not frames:
        return None
    table = pd.concat(frames, ignore_index=True)
    table["furrow"] = table["furrow"].astype(str) == "True"
    curvature = table["reference_curvature"].astype(object)
    table["reference_curvature"] = curvature.where(curvature.notna(), "data").astype(str)
    return table


def _cell(row: pd.Series, lmax: int) -> str:
    depth = row.get(f"furrow_depth_L{lmax}")
    if pd.isna(depth):
        return ""
    mark = "F" if row[f"furrow_L{lmax}"] else "-"
    bad = "" if row[f"status_L{lmax}"] == "ok" else "✗"
    return f"{depth:.1f}/{row[f'concave_fraction_L{lmax}']:.2f} {mark}{bad}"


def _near_boundary_l36(row: pd.Series) -> bool:
    return near_boundary(
        {
            "furrow_depth": row["furrow_depth_L36"],
            "concave_fraction": row["concave_fraction_L36"],
        }
    )


def _held(rows: pd.DataFrame) -> int:
    """How many of ``rows`` keep their furrow class from L = 36 to 48."""
    return int((rows["same_class_L36_L48"] == "True").sum())


def main() -> None:
    l20 = _load(["regime_table.csv", "regime_curvature_table.csv"])
    l36 = _load(["L36_regime36_table.csv", "L36_regime36_curvature_table.csv"])
    reruns48 = _load(["L48_convergence.csv"])
    # the L = 48 map through the workflow (config/regime_L48.yaml), when committed: the
    # L = 48 source of every point it has (regime_convergence.py's re-runs are checked on
    # it); the re-runs stand for the points a partial map does not have yet
    map48 = _load(["L48_regime36_table.csv", "L48_regime36_curvature_table.csv"])
    l48 = reruns48
    if map48 is not None:
        rest = [] if reruns48 is None else [reruns48[~reruns48["point"].isin(map48["point"])]]
        l48 = pd.concat([map48, *rest], ignore_index=True)
    l20 = l20[l20["activity"].isin(l36["activity"].unique())]
    joined = l36[KEEP + READ].rename(columns={c: f"{c}_L36" for c in READ})
    joined = joined.merge(
        l20[["point", "gamma", *READ]].rename(columns={c: f"{c}_L20" for c in READ}),
        on=["point", "gamma"],
        how="left",
    )
    if l48 is not None:
        l48 = l48[l48["lmax"].astype(int) == 48]
        joined = joined.merge(
            l48[["point", "gamma", *READ]].rename(columns={c: f"{c}_L48" for c in READ}),
            on=["point", "gamma"],
            how="left",
        )
    joined["same_class_L20_L36"] = joined["furrow_L20"] == joined["furrow_L36"]
    # the sweep table's convention (analysis.sweep.add_lmax_change): this L minus the higher
    joined["furrow_depth_change_L20_L36"] = joined["furrow_depth_L20"] - joined["furrow_depth_L36"]
    if "furrow_L48" in joined:
        has48 = joined["furrow_depth_L48"].notna()
        joined["same_class_L36_L48"] = ""
        joined["furrow_depth_change_L36_L48"] = (
            joined["furrow_depth_L36"] - joined["furrow_depth_L48"]
        )
        joined.loc[has48, "same_class_L36_L48"] = (
            joined.loc[has48, "furrow_L36"] == joined.loc[has48, "furrow_L48"]
        ).astype(str)
    joined.to_csv(HERE / "resolution.csv", index=False)

    main_steps = joined[joined["gamma"].isin([2.0, 20.0, 100.0])]
    both = main_steps[main_steps["furrow_depth_L20"].notna()]
    change = (both["furrow_depth_L36"] - both["furrow_depth_L20"]).abs()
    print(
        f"L = 36: {l36['point'].nunique()} points, {len(l36)} rows, "
        f"{int((l36['status'] == 'ok').sum())} pass every check"
    )
    print(
        f"L = 20 vs 36 (gamma 2/20/100): {int((~both['same_class_L20_L36']).sum())} of "
        f"{len(both)} steps change class; |depth change| median {change.median():.2f} um, "
        f"quartiles {change.quantile(0.25):.2f} / {change.quantile(0.75):.2f}, "
        f"max {change.max():.1f}"
    )
    if "furrow_L48" in joined:
        with48 = main_steps[main_steps["furrow_depth_L48"].notna()]
        flips = with48[with48["same_class_L36_L48"] == "False"]
        change48 = with48["furrow_depth_change_L36_L48"].abs()
        print(
            f"L = 36 vs 48: {with48['point'].nunique()} points, {len(flips)} of "
            f"{len(with48)} steps change class; |depth change| median {change48.median():.2f} um, "
            f"quartiles {change48.quantile(0.25):.2f} / {change48.quantile(0.75):.2f}, "
            f"max {change48.max():.1f}"
        )
        # per map and γ: how many parameter sets were re-run at L = 48, how many changed
        for activity, gamma in [("band8", 20.0), ("meso", 100.0)]:
            rows = with48[(with48["activity"] == activity) & (with48["gamma"] == gamma)]
            print(
                f"  {activity} gamma = {gamma:g}: the class holds in {_held(rows)} of "
                f"{len(rows)} sets"
            )
        # the steps near a class boundary (regime_convergence.near_boundary) and how many
        # of them were re-run at L = 48
        near = main_steps[main_steps.apply(_near_boundary_l36, axis=1)]
        for (group, gamma), rows in near.groupby(
            [near["activity"].where(near["activity"].isin(["band8", "meso"]), "bands"), "gamma"]
        ):
            print(
                f"  near a boundary at L = 36, {group} gamma = {gamma:g}: "
                f"{int(rows['furrow_depth_L48'].notna().sum())} of {len(rows)} re-run at L = 48"
            )
        others = with48[~with48["activity"].isin(["band8", "meso"])]
        for gamma in (20.0, 100.0):
            rows = others[others["gamma"] == gamma]
            print(f"  bands of 4-16 cells gamma = {gamma:g}: holds in {_held(rows)} of {len(rows)}")
    if map48 is not None:
        _print_map48(map48, reruns48)
    print()
    print("Contrast at L = 36:")
    _print_contrast(l36)
    if map48 is not None:
        print()
        print("Contrast at L = 48 (the workflow's map):")
        _print_contrast(map48)

    print()
    print("| reading | h | λ | C_ref | map | γ | L = 20 | L = 36 | L = 48 |")
    print("|---|---|---|---|---|---|---|---|---|")
    # the steps whose class changes with L (between 20 and 36, or 36 and 48)
    flagged = main_steps[
        (~main_steps["same_class_L20_L36"] & main_steps["furrow_depth_L20"].notna())
        | (main_steps.get("same_class_L36_L48", pd.Series("", index=main_steps.index)) == "False")
    ]
    for _, row in flagged.iterrows():
        rc = row["reference_curvature"]
        rc = rc if rc == "data" else f"{float(rc):g}"
        print(
            f"| {row['reading']} | {row['thickness']:g} | {row['stiffness_ratio']:g} | {rc} | "
            f"{row['activity']} | {row['gamma']:g} | {_cell(row, 20)} | {_cell(row, 36)} | "
            f"{_cell(row, 48) if 'furrow_L48' in row else ''} |"
        )
    print()
    print("Band widths at L = 36:")
    _print_band_widths(l36)
    if map48 is not None:
        print()
        print("Band widths at L = 48 (the workflow's map):")
        _print_band_widths(map48)


def _print_contrast(table: pd.DataFrame) -> None:
    """One row per parameter set: band8 and the mesoderm at γ = 20 and 100, and whether the
    set shows the paper's contrast (band8 folds at γ = 20 and the mesoderm does not at
    γ = 100, both passing every check)."""
    print(
        "| reading | h (µm) | λ | C_ref | band8 γ=20 | band8 γ=100 | meso γ=20 | meso γ=100 "
        "| contrast |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    keys = ["reading", "thickness", "stiffness_ratio", "reference_curvature"]
    for key, group in table.groupby(keys, sort=True):

        def step(activity: str, gamma: float, group=group):
            rows = group[(group["activity"] == activity) & (group["gamma"] == gamma)]
            return rows.iloc[0] if len(rows) else None

        def show(row, activity: str, group=group) -> str:
            if not (group["activity"] == activity).any():
                return "not run"  # a partial map: the point's table is not there yet
            if row is None:
                return "—"
            bad = "" if row["status"] == "ok" else " ✗"
            return f"{row['furrow_depth']:.1f} {'**F**' if row['furrow'] else '–'}{bad}"

        b20, b100, m20, m100 = (
            step("band8", 20.0),
            step("band8", 100.0),
            step("meso", 20.0),
            step("meso", 100.0),
        )
        # the contrast fails on the band without a clean furrow at γ = 20, or on the
        # mesoderm without a clean γ = 100 step free of a furrow; in a partial map either
        # map alone can settle "no"
        band_fails = b20 is None or not bool(b20["furrow"]) or b20["status"] != "ok"
        meso_fails = m100 is None or bool(m100["furrow"]) or m100["status"] != "ok"
        contrast = not (band_fails or meso_fails)
        ran = {a: bool((group["activity"] == a).any()) for a in ("band8", "meso")}
        if all(ran.values()) or (ran["band8"] and band_fails) or (ran["meso"] and meso_fails):
            verdict = "yes" if contrast else "no"
        else:
            verdict = "not yet"
        rc = key[3] if key[3] == "data" else f"{float(key[3]):g}"
        print(
            f"| {key[0]} | {key[1]:g} | {key[2]:g} | {rc} | {show(b20, 'band8')} | "
            f"{show(b100, 'band8')} | {show(m20, 'meso')} | {show(m100, 'meso')} | {verdict} |"
        )


def _print_map48(map48: pd.DataFrame, reruns48: pd.DataFrame | None) -> None:
    """What the workflow's L = 48 map holds, and whether regime_convergence.py's re-runs of
    the same points and steps (the same code outside the workflow) give the same rows."""
    print(
        f"L = 48 map: {map48['point'].nunique()} of 128 points, {len(map48)} rows, "
        f"{int((map48['status'] == 'ok').sum())} pass every check (the L = 36 vs 48 rows "
        "above: the map's, and the re-runs' for the points it does not have)"
    )
    if reruns48 is None:
        return
    both = map48[["point", "gamma", *READ]].merge(
        reruns48[["point", "gamma", *READ]], on=["point", "gamma"], suffixes=("", "_rerun")
    )
    if both.empty:
        return
    depth = (both["furrow_depth"] - both["furrow_depth_rerun"]).abs()
    print(
        f"  re-runs of the same steps (L48_convergence.csv): {len(both)} steps, "
        f"{int((both['furrow'] == both['furrow_rerun']).sum())} same class, "
        f"{int((both['status'] == both['status_rerun']).sum())} same status, "
        f"|depth difference| median {depth.median():.2g} um, max {depth.max():.2g}"
    )


def _print_band_widths(l36: pd.DataFrame) -> None:
    """The γ = 20 steps per map and reading (C_ref from the data), ordered by active area:
    how many fold with their checks passed, how many fail a check, how deep they go."""
    data = l36[l36["reference_curvature"] == "data"]
    points = data.groupby(["activity", "reading"])["point"].nunique()
    steps = data[data["gamma"] == 20.0]
    print(
        "| map | active area | reading | points | furrow | ✗ | median depth (µm) "
        "| deepest passing (µm) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    groups = sorted(
        steps.groupby(["activity", "reading"]),
        key=lambda item: (item[1]["active_fraction"].iloc[0], item[0][1]),
    )
    for (activity, reading), rows in groups:
        passing = rows[rows["status"] == "ok"]
        print(
            f"| {activity} | {100 * rows['active_fraction'].iloc[0]:.1f} % | {reading} | "
            f"{len(rows)} of {points[(activity, reading)]} | {int(passing['furrow'].sum())} | "
            f"{int((rows['status'] != 'ok').sum())} | {rows['furrow_depth'].median():.1f} | "
            f"{passing['furrow_depth'].max():.1f} |"
        )


if __name__ == "__main__":
    main()
