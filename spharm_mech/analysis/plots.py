"""Figures of the analysis (PNG): flow maps, regions, speed and rose histograms, anisotropy.

Views are orthographic projections of the canonical frame (x a-p, anterior
left; z d-v, dorsal up): the *lateral* view shows the right flank (y ≥ 0),
the *ventral* view the underside (z ≤ 0) with y vertical. Synthetic inputs
put "SYNTHETIC" in every title.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from spharm_mech.analysis.regions import Region, embryo_coordinates, region_masks  # noqa: E402

PathLike = str | os.PathLike
REGION_COLOURS = ("tab:orange", "tab:green", "tab:purple", "tab:red", "tab:brown")


def _tag(synthetic: bool) -> str:
    return "SYNTHETIC observations — " if synthetic else ""


def _save(fig, path: PathLike, *, tight: bool = False) -> None:
    """Save ``fig`` as PNG (130 dpi) and close it; ``tight``: after a tight layout.

    ``tight_layout`` leaves a placeholder layout engine on the figure, which makes
    ``savefig`` draw the whole figure once more before the real draw; it is removed
    (the layout is done), which leaves the picture as it is.
    """
    if tight:
        fig.tight_layout()
        fig.set_layout_engine(None)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _subsample(n: int, m: int, seed: int = 0) -> NDArray[np.int64]:
    if n <= m:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, m, replace=False))


def _in_view(positions: NDArray, vectors: NDArray, view: str) -> tuple[NDArray, int, int]:
    """Points seen in ``view`` (with finite vectors) and the two coordinates drawn."""
    if view == "lateral":
        keep, i, j = positions[:, 1] >= 0, 0, 2
    else:
        keep, i, j = positions[:, 2] <= 0, 0, 1
    return keep & np.isfinite(vectors).all(axis=1), i, j


def plot_flow_map(
    ax,
    positions: NDArray,
    vectors: NDArray,
    *,
    view: str = "lateral",
    max_arrows: int = 1500,
    scale: float | None = None,
    title: str = "",
    vmax: float | None = None,
):
    """Quiver of tangential velocities on one view of the embryo, coloured by speed (Fig. 3a).

    At most ``max_arrows`` arrows: a seeded uniform subsample of the points in the view.
    """
    keep, i, j = _in_view(positions, vectors, view)
    p, v = positions[keep], vectors[keep]
    sel = _subsample(len(p), max_arrows)
    p, v = p[sel], v[sel]
    speed = np.linalg.norm(v, axis=1)
    q = ax.quiver(
        p[:, i],
        p[:, j],
        v[:, i],
        v[:, j],
        speed,
        cmap="viridis",
        angles="xy",
        scale_units="xy",
        scale=scale,
        width=0.002,
        clim=(0, vmax or (speed.max() or 1)),
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (a-p, um; anterior left)")
    ax.set_ylabel("z (d-v, um; dorsal up)" if view == "lateral" else "y (l-r, um)")
    ax.set_title(title, fontsize=9)
    return q


def figure_flow(
    path: PathLike,
    positions: NDArray,
    fields: Sequence[tuple[str, NDArray]],
    *,
    synthetic: bool = False,
    views: Sequence[str] = ("lateral", "ventral"),
    max_arrows: int = 1500,
) -> None:
    """Rows of flow maps (one per field) in each view, shared arrow scale and colour range.

    Each panel draws at most ``max_arrows`` arrows (a seeded uniform subsample of the
    points in its view); when that leaves points out, a footnote says how many.
    """
    speeds = [np.nanmax(np.linalg.norm(v, axis=1)) for _, v in fields]
    vmax = float(np.nanmax(speeds)) or 1.0
    # a single point (one usable track) has no extent: fall back to its distance from the
    # centre, the embryo's half-length scale in the canonical frame
    extent = float(np.ptp(positions[:, 0])) or float(np.abs(positions).max()) or 1.0
    scale = vmax / (0.04 * extent)  # the fastest arrow is 4 % of the embryo length
    fig, axes = plt.subplots(
        len(fields), len(views), figsize=(6 * len(views), 2.8 * len(fields)), squeeze=False
    )
    q = None
    in_view = []
    for r, (name, vec) in enumerate(fields):
        for c, view in enumerate(views):
            q = plot_flow_map(
                axes[r, c],
                positions,
                vec,
                view=view,
                max_arrows=max_arrows,
                scale=scale,
                vmax=vmax,
                title=f"{_tag(synthetic and 'obs' in name.lower())}{name} ({view} view)",
            )
            in_view.append(int(_in_view(positions, vec, view)[0].sum()))
    fig.colorbar(q, ax=axes, label="tangential speed (um/min)", shrink=0.8)
    if max(in_view) > max_arrows:
        lo, hi = min(in_view), max(in_view)
        fig.text(
            0.01,
            0.01,
            f"arrows: a seeded uniform subsample, at most {max_arrows} per panel, of the "
            f"{lo if lo == hi else f'{lo}-{hi}'} points in its view",
            fontsize=7,
            color="0.35",
        )
    _save(fig, path)


def figure_regions(path: PathLike, verts: NDArray, regions: Sequence[Region]) -> None:
    """The comparison regions on lateral and ventral views and on the (s, α) map (Fig. 3b)."""
    x_extent = (float(verts[:, 0].min()), float(verts[:, 0].max()))
    coords = embryo_coordinates(verts, x_extent)
    masks = region_masks(coords, regions)
    fig, axes = plt.subplots(1, 3, figsize=(16, 3.8))
    for ax, (keep, i, j, lab) in zip(
        axes[:2],
        ((verts[:, 1] >= 0, 0, 2, "z (dorsal up)"), (verts[:, 2] <= 0, 0, 1, "y")),
        strict=True,
    ):
        ax.scatter(verts[keep, i], verts[keep, j], s=1, c="0.85")
        for k, region in enumerate(regions):
            m = masks[region.name] & keep
            ax.scatter(verts[m, i], verts[m, j], s=2, c=REGION_COLOURS[k % 5], label=region.name)
        ax.set_aspect("equal")
        ax.set_xlabel("x (a-p, anterior left)")
        ax.set_ylabel(lab)
    axes[0].set_title("lateral view (right flank)")
    axes[1].set_title("ventral view")
    axes[0].legend(fontsize=7, markerscale=4, loc="lower right")
    ax = axes[2]
    for k, region in enumerate(regions):
        (s0, s1), (a0, a1) = region.ap_range, region.dv_range
        ax.add_patch(
            plt.Rectangle((s0, a0), s1 - s0, a1 - a0, alpha=0.4, color=REGION_COLOURS[k % 5])
        )
        ax.text(0.5 * (s0 + s1), 0.5 * (a0 + a1), region.name, ha="center", fontsize=7)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 180)
    ax.set_xlabel("a-p fraction s (0 anterior)")
    ax.set_ylabel("d-v angle from ventral midline (deg)")
    ax.set_title("regions in canonical coordinates")
    _save(fig, path, tight=True)


def figure_speed_histograms(
    path: PathLike, points: pd.DataFrame, regions: Sequence[Region], *, synthetic: bool = False
) -> None:
    """Speed histograms, simulation vs observation, overall and per region (Fig. 3c)."""
    names = ["all", *[r.name for r in regions]]
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 3.0))
    ok = points["near_surface"].to_numpy(bool)
    for ax, name in zip(axes, names, strict=True):
        m = ok if name == "all" else ok & points[f"in_{name}"].to_numpy(bool)
        s, o = points["sim_speed"][m], points["obs_speed"][m]
        hi = float(max(s.max() if len(s) else 0, o.max() if len(o) else 0)) or 1.0
        bins = np.linspace(0, hi, 25)
        ax.hist(s, bins, alpha=0.6, label="simulation", density=True)
        ax.hist(
            o,
            bins,
            alpha=0.6,
            label=f"{'synthetic ' if synthetic else ''}observation",
            density=True,
        )
        ax.set_title(f"{name} (n={int(m.sum())})", fontsize=9)
        ax.set_xlabel("speed (um/min)")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{_tag(synthetic)}speed histograms", fontsize=10)
    _save(fig, path, tight=True)


def figure_rose(
    path: PathLike,
    points: pd.DataFrame,
    regions: Sequence[Region],
    *,
    synthetic: bool = False,
    n_bins: int = 24,
) -> None:
    """Flow-direction rose plots per region, simulation (top) and observation (bottom), Fig. 3d.

    Angle 0° = posterior-ward, 90° = dorsal-ward, −90° = ventral-ward (towards the
    furrow); the arrow is the circular mean with length = mean resultant length.
    """
    from spharm_mech.analysis.compare import circular_mean

    names = [r.name for r in regions]
    fig, axes = plt.subplots(
        2,
        len(names),
        figsize=(3.4 * len(names), 6.6),
        subplot_kw={"projection": "polar"},
        squeeze=False,
    )
    ok = points["near_surface"].to_numpy(bool)
    edges = np.linspace(-np.pi, np.pi, n_bins + 1)
    for c, name in enumerate(names):
        m = ok & points[f"in_{name}"].to_numpy(bool)
        for r, (tag, label) in enumerate((("sim", "simulation"), ("obs", "observation"))):
            ax = axes[r, c]
            ang = points[f"{tag}_angle"].to_numpy()[m & (points[f"{tag}_speed"] > 1e-9)]
            h, _ = np.histogram(np.radians(ang), edges)
            frac = h / max(h.sum(), 1)
            ax.bar(
                edges[:-1],
                frac,
                width=np.diff(edges),
                align="edge",
                alpha=0.7,
                color="tab:blue" if r == 0 else "tab:red",
            )
            mean, rlen = circular_mean(ang)
            if np.isfinite(mean):
                ax.annotate(
                    "",
                    xy=(np.radians(mean), rlen * frac.max()),
                    xytext=(0, 0),
                    arrowprops={"arrowstyle": "->", "lw": 2},
                )
            ax.set_xticks(np.radians([0, 90, 180, 270]), ["post.", "dors.", "ant.", "vent."])
            ax.set_yticklabels([])
            lab = f"{'synthetic ' if synthetic and r else ''}{label}"
            ax.set_title(f"{name}\n{lab} (n={len(ang)}, mean {mean:.0f} deg)", fontsize=8)
    _save(fig, path, tight=True)


def figure_anisotropy(path: PathLike, cells: pd.DataFrame, *, synthetic: bool = False) -> None:
    """a-p elongation: sim vs cells scatter, histograms, and ventral-view maps (Fig. 5f/g)."""
    ok = (
        cells["near_surface"].to_numpy(bool)
        & np.isfinite(cells["ap_elongation"])
        & np.isfinite(cells["sim_ap_elongation"])
    )
    c = cells[ok]
    fig, axes = plt.subplots(1, 4, figsize=(19, 3.8))
    ax = axes[0]
    ax.scatter(c["sim_ap_elongation"], c["ap_elongation"], s=3, alpha=0.5)
    lo = float(min(c["sim_ap_elongation"].min(), c["ap_elongation"].min()))
    hi = float(max(c["sim_ap_elongation"].max(), c["ap_elongation"].max()))
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("simulated a-p elongation w_ap/w_perp")
    ax.set_ylabel(f"{'synthetic ' if synthetic else ''}cell a-p elongation")
    ax = axes[1]
    bins = np.geomspace(lo, hi, 30) if lo > 0 else 30
    ax.hist(c["sim_ap_elongation"], bins, alpha=0.6, label="simulation", density=True)
    ax.hist(c["ap_elongation"], bins, alpha=0.6, label="cells", density=True)
    ax.set_xscale("log")
    ax.legend(fontsize=7)
    ax.set_xlabel("a-p elongation")
    lim = float(np.nanpercentile(np.abs(np.log(c[["sim_ap_elongation", "ap_elongation"]])), 98))
    for ax, col, name in (
        (axes[2], "sim_ap_elongation", "simulation"),
        (axes[3], "ap_elongation", "cells"),
    ):
        v = c[c["z"] <= 0]
        sc = ax.scatter(
            v["x"],
            v["y"],
            c=np.log(v[col]),
            s=4,
            cmap="coolwarm",
            vmin=-lim or -1e-3,
            vmax=lim or 1e-3,
        )
        ax.set_aspect("equal")
        ax.set_title(f"{name}: log a-p elongation, ventral view", fontsize=9)
        ax.set_xlabel("x (anterior left)")
        fig.colorbar(sc, ax=ax, shrink=0.8)
    fig.suptitle(f"{_tag(synthetic)}a-p anisotropy of cells (>0: elongated along a-p)", fontsize=10)
    _save(fig, path, tight=True)


def figure_anisotropy_map(
    path: PathLike, positions: NDArray, elongation: NDArray, title: str = ""
) -> None:
    """Simulated log a-p elongation on ventral and lateral views (Fig. 5g)."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.4))
    e = np.log(elongation)
    lim = float(np.nanpercentile(np.abs(e), 99)) or 1e-3
    for ax, (keep, j, lab) in zip(
        axes,
        (
            (positions[:, 2] <= 0, 1, "y (ventral view)"),
            (positions[:, 1] >= 0, 2, "z (lateral view)"),
        ),
        strict=True,
    ):
        sc = ax.scatter(
            positions[keep, 0],
            positions[keep, j],
            c=e[keep],
            s=2,
            cmap="coolwarm",
            vmin=-lim,
            vmax=lim,
        )
        ax.set_aspect("equal")
        ax.set_xlabel("x (anterior left)")
        ax.set_ylabel(lab)
    fig.colorbar(sc, ax=axes, label="log(w_ap / w_perp)", shrink=0.8)
    fig.suptitle(title, fontsize=10)
    _save(fig, path)


def figure_symmetry(path: PathLike, summary: pd.DataFrame) -> None:
    """Fig. 4d: mean flow-angle deviation per outline (bars, ±sd) and dorsal-posterior counts."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 3.8))
    x = np.arange(len(summary))
    ax = axes[0]
    ax.bar(x, summary["mean_deviation"], yerr=summary["sd_deviation"], capsize=3, color="0.6")
    ax.set_xticks(x, summary["outline"], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("mean flow-angle deviation (deg)")
    ax.set_title(f"deviation from {summary['deviation_reference'].iloc[0]}", fontsize=9)
    ax = axes[1]
    n = summary["n_replicates"]
    ax.bar(x - 0.2, summary["posterior_dorsal"], 0.4, label="posterior dorsal")
    ax.bar(x + 0.2, summary["lateral_ventral"], 0.4, label="lateral flows ventrally")
    ax.plot(x, n, "k_", ms=20, label="replicates")
    ax.set_xticks(x, summary["outline"], rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("replicates")
    ax.legend(fontsize=7)
    _save(fig, path, tight=True)
