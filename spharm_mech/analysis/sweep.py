"""A sweep's gathered table, its figures and its one-line verdicts (issue 13).

The table (:func:`gather`) has one row per point and γ step (columns of
:mod:`spharm_mech.stages.sweep`). The figures:

* :func:`plot_heatmaps`: furrow depth over two axes, the furrow / no-furrow class marked
  in each cell, one panel per value combination of the other varying axes (and per
  planned γ step: rows; the bisection steps are in the table only);
* :func:`plot_depth_vs_width`: furrow depth against the active area (the width of the
  band: ``active_fraction``), one panel per stiffness reading;
* :func:`verdicts`: per reading, how many points form a furrow at the last γ step and
  whether the paper's contrast holds — a dorsal band folds while the mesoderm map stays
  unfolded at the highest γ, for the same other parameters.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from spharm_mech.errors import InputError
from spharm_mech.io.figures import save_figure

PathLike = str | os.PathLike

#: Columns that describe the activity map (not "the other parameters" of a contrast).
ACTIVITY_COLUMNS = (
    "activity",
    "activity_kind",
    "band_cells",
    "target_fraction",
    "active_fraction",
    "active_width_um",
)


#: Columns the sweep's read-outs (figures, verdicts) need in every point table.
POINT_TABLE_COLUMNS = ("point", "reading", "step", "gamma", "furrow_depth", "furrow", "status")


def gather(tables: Sequence[PathLike]) -> pd.DataFrame:
    """Concatenate the points' tables in the given order (point order, then γ steps).

    Raises
    ------
    ValueError
        No table.
    InputError
        A table without the columns of :data:`POINT_TABLE_COLUMNS` (the
        message names the file), before anything is written.
    """
    frames = [pd.read_csv(t) for t in tables]
    if not frames:
        raise ValueError("a sweep needs at least one point table")
    for path, frame in zip(tables, frames, strict=True):
        missing = [c for c in POINT_TABLE_COLUMNS if c not in frame]
        if missing:
            raise InputError(f"{path}: not a sweep point table (no column {', '.join(missing)})")
    return pd.concat(frames, ignore_index=True)


def add_lmax_change(table: pd.DataFrame, axes: Sequence[str]) -> pd.DataFrame:
    """Each row's furrow read-outs against the same point at the highest resolution.

    Points that differ only in the resolution axis (``lmax_fit``) are matched by all
    other axis columns and the γ step; adds ``furrow_depth_change_with_lmax`` (µm, this
    row minus the highest-L row: the indicator's resolution uncertainty) and
    ``furrow_class_changes_with_lmax`` (the furrow class differs). NaN / empty without a
    resolution axis.
    """
    out = table.copy()
    out["furrow_depth_change_with_lmax"] = np.nan
    out["furrow_class_changes_with_lmax"] = ""
    if "lmax_fit" not in axes or "lmax" not in table:
        return out
    keys = [a for a in axes if a != "lmax_fit" and a in table] + ["step"]
    for _, group in out.groupby(keys, sort=False, dropna=False):
        best = group.loc[group["lmax"].astype(float).idxmax()]
        out.loc[group.index, "furrow_depth_change_with_lmax"] = group["furrow_depth"].astype(
            float
        ) - float(best["furrow_depth"])
        out.loc[group.index, "furrow_class_changes_with_lmax"] = (
            _furrow(group["furrow"]) != _furrow(pd.Series([best["furrow"]])).iloc[0]
        ).astype(str)
    return out


def last_steps(table: pd.DataFrame) -> pd.DataFrame:
    """The row of each point's last computed γ step."""
    return table.groupby("point", sort=False).tail(1)


def varying(table: pd.DataFrame, axes: Sequence[str]) -> list[str]:
    """The axis columns that take more than one value in ``table``."""
    return [a for a in axes if a in table and table[a].astype(str).nunique() > 1]


def _furrow(series: pd.Series) -> pd.Series:
    return series.astype(str).str.lower() == "true"


def planned_steps(table: pd.DataFrame) -> pd.Series:
    """Which rows are a step of their point's planned γ path (``gamma_steps``, "2-20-100").

    The others are the bisection steps after a failed step: in the table, not in the
    figures, whose panels would otherwise multiply by every bisected γ. Without a
    ``gamma_steps`` column every row counts as planned. Returns a boolean Series.
    """
    if "gamma_steps" not in table:
        return pd.Series(True, index=table.index)
    planned = table["gamma_steps"].astype(str).str.split("-")
    gamma = table["gamma"].astype(float)
    return pd.Series(
        [
            any(np.isclose(float(v), g) for v in steps)
            for steps, g in zip(planned, gamma, strict=True)
        ],
        index=table.index,
    )


def axis_values(series: pd.Series) -> list[str]:
    """An axis' distinct values as labels, in numeric order when all are numbers (1, 5,
    20, 50 rather than the order the points came in), else in order of appearance."""
    labels = list(dict.fromkeys(series.astype(str)))
    try:
        return sorted(labels, key=float)
    except ValueError:
        return labels


def plot_heatmaps(
    table: pd.DataFrame, axes: Sequence[str], path: PathLike, *, x=None, y=None
) -> Path:
    """Furrow depth over two axes (default: the first two varying ones), others faceted.

    Each cell shows the depth (µm) at that γ step; "F" marks a furrow, "×" a point whose
    checks failed (not converged, membrane, volume, self-intersection), blank: not run
    (or its path ended at a failed step). One row of panels per planned γ step
    (:func:`planned_steps`); axis values in numeric order (:func:`axis_values`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = table[planned_steps(table)]
    var = varying(table, axes)
    x = x or (var[0] if var else axes[0])
    y = y or (var[1] if len(var) > 1 else None)
    facets = [a for a in var if a not in (x, y)]
    groups = list(table.groupby(facets, sort=False)) if facets else [((), table)]
    gammas = sorted(table["gamma"].dropna().unique())
    nrow, ncol = max(len(gammas), 1), len(groups)
    fig, axs = plt.subplots(nrow, ncol, figsize=(3.6 * ncol + 1, 3.0 * nrow + 0.6), squeeze=False)
    fig.subplots_adjust(hspace=0.6, wspace=0.3)  # two-line titles clear the ticks above
    vmax = max(float(np.nanmax(table["furrow_depth"].to_numpy(dtype=float), initial=0)), 10.0)
    xs = axis_values(table[x])
    ys = axis_values(table[y]) if y else [""]
    image = None
    for j, (key, group) in enumerate(groups):
        key = key if isinstance(key, tuple) else (key,)
        title = ", ".join(f"{a}={v}" for a, v in zip(facets, key, strict=True))
        for i, gamma in enumerate(gammas):
            ax = axs[i][j]
            depth = np.full((len(ys), len(xs)), np.nan)
            rows = group[group["gamma"] == gamma]
            for _, r in rows.iterrows():
                xi = xs.index(str(r[x]))
                yi = ys.index(str(r[y])) if y else 0
                depth[yi, xi] = r["furrow_depth"]
                mark = "F" if _furrow(pd.Series([r["furrow"]])).iloc[0] else ""
                if str(r.get("status")) != "ok":
                    mark += "×"
                dark = float(r["furrow_depth"]) < 0.6 * vmax  # viridis: dark below ~60 %
                ax.text(
                    xi,
                    yi,
                    f"{r['furrow_depth']:.1f}\n{mark}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="w" if dark else "k",
                )
            image = ax.imshow(
                depth, origin="lower", cmap="viridis", vmin=0, vmax=vmax, aspect="auto"
            )
            ax.set_xticks(range(len(xs)), xs, fontsize=7, rotation=30)
            ax.set_yticks(range(len(ys)), ys, fontsize=7)
            ax.set_xlabel(x, fontsize=8)
            if y:
                ax.set_ylabel(y, fontsize=8)
            ax.set_title(f"γ = {gamma:g}" + (f"\n{title}" if title else ""), fontsize=8)
    if image is not None:
        fig.colorbar(image, ax=axs, shrink=0.8, label="furrow depth (µm); F = furrow")
    return save_figure(fig, path, dpi=100, bbox_inches="tight")


def plot_depth_vs_width(table: pd.DataFrame, axes: Sequence[str], path: PathLike) -> Path:
    """Furrow depth against the active area fraction, one panel per reading.

    One line per planned γ step (:func:`planned_steps`) and combination of the other
    varying axes (activity axes excluded); filled markers are furrows; the dashed line is
    the 10 µm threshold.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spharm_mech.analysis.indicators import FURROW_DEPTH

    table = table[planned_steps(table)]

    readings = list(dict.fromkeys(table["reading"].astype(str)))
    fig, axs = plt.subplots(1, len(readings), figsize=(5 * len(readings), 4), squeeze=False)
    others = [
        a
        for a in varying(table, axes)
        if a not in ACTIVITY_COLUMNS and not a.startswith("events") and a != "legacy_stiffness"
    ]
    for ax, reading in zip(axs[0], readings, strict=True):
        sub = table[table["reading"].astype(str) == reading]
        keys = [*others, "gamma"]
        for key, group in sub.groupby(keys, sort=False):
            key = key if isinstance(key, tuple) else (key,)
            group = group.sort_values("active_fraction")
            label = ", ".join(
                f"{a}={v:g}" if isinstance(v, float) else f"{a}={v}"
                for a, v in zip(keys, key, strict=True)
            )
            fx = 100 * group["active_fraction"].to_numpy(dtype=float)
            fy = group["furrow_depth"].to_numpy(dtype=float)
            (line,) = ax.plot(fx, fy, "-", lw=1, label=label)
            furrow = _furrow(group["furrow"]).to_numpy()
            ax.plot(fx[furrow], fy[furrow], "o", color=line.get_color())
            ax.plot(fx[~furrow], fy[~furrow], "o", mfc="none", color=line.get_color())
        ax.axhline(FURROW_DEPTH, ls="--", color="0.5", lw=1)
        ax.set_xlabel("active area (% of the surface)")
        ax.set_ylabel("furrow depth (µm)")
        ax.set_title(f"{reading} stiffness")
        if sub.groupby(keys, sort=False).ngroups <= 16:  # beyond that a legend hides the data
            ax.legend(fontsize=6)
    return save_figure(fig, path, tight_layout=True, dpi=100)


def verdicts(table: pd.DataFrame, axes: Sequence[str]) -> list[str]:
    """One line per stiffness reading (see the module docstring).

    The contrast of a set of the other parameters (all varying axes but the activity map
    and the reading) holds when a dorsal band forms a furrow at some γ step (the paper:
    γ = 20) while the mesoderm map has none at its last step (the paper: γ = 100) and that
    step passed its checks. With a ``band_cells`` column the 8-cell band is counted too.
    """
    last = last_steps(table)
    others = [
        a
        for a in varying(table, axes)
        if a not in ACTIVITY_COLUMNS and not a.startswith("events") and a != "legacy_stiffness"
    ]
    lines = []
    for reading, sub in last.groupby("reading", sort=False):
        furrow = _furrow(sub["furrow"])
        ok = sub["status"].astype(str) == "ok"
        line = (
            f"{reading}: {int(furrow.sum())} of {len(sub)} points form a furrow at their last "
            f"gamma step ({int((~ok).sum())} with failed checks); deepest "
            f"{sub['furrow_depth'].max():.1f} um"
        )
        every = table[table["reading"].astype(str) == str(reading)]
        if {"dorsal_band", "mesoderm"} <= set(sub["activity_kind"].astype(str)):
            line += "; " + _contrast(every, sub, others)
        lines.append(line)
    return lines


def _contrast(every: pd.DataFrame, last: pd.DataFrame, others: list[str]) -> str:
    """The contrast clause of a verdict (``every``: all steps, ``last``: last steps)."""

    def sets(frame):
        return dict(list(frame.groupby(others, sort=False))) if others else {(): frame}

    all_sets, last_sets = sets(every), sets(last)
    counts = {"any": [0, []], "8-cell": [0, []]}
    n = 0
    for key, group in all_sets.items():
        band = group[group["activity_kind"] == "dorsal_band"]
        meso = last_sets[key][last_sets[key]["activity_kind"] == "mesoderm"]
        if not len(band) or not len(meso):
            continue
        n += 1
        frustrated = not _furrow(meso["furrow"]).any() and (meso["status"] == "ok").all()
        eight = band[band["band_cells"].astype(float) == 8.0] if "band_cells" in band else band[:0]
        key = key if isinstance(key, tuple) else (key,)
        for name, folding in (("any", band), ("8-cell", eight)):
            if frustrated and _furrow(folding["furrow"]).any():
                counts[name][0] += 1
                counts[name][1].append(key)

    def where(keys):
        text = "; ".join(
            ", ".join(f"{a}={v}" for a, v in zip(others, k, strict=True)) or "all" for k in keys[:4]
        )
        return f" ({text}{'; ...' if len(keys) > 4 else ''})" if keys else ""

    k, keys = counts["any"]
    out = (
        "the paper's contrast (a dorsal band folds at some gamma, the mesoderm not at its "
        f"last) holds in {k} of {n} parameter sets{where(keys)}"
    )
    if "band_cells" in every and (every["band_cells"].astype(float) == 8.0).any():
        k8, keys8 = counts["8-cell"]
        out += f"; with the 8-cell band in {k8} of {n}{where(keys8)}"
    return out
