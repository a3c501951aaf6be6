"""Symmetry study (Fig. 4): how the outline's symmetries bias the flow the furrow drives.

Base outlines (all in the canonical frame and parameterisation, degree ``lmax``):
``sphere`` and the 1–4-coefficient reductions (:func:`~spharm_mech.surface.align.reduced_outline`;
only ``4-coef`` breaks a-p symmetry), the ``full`` outline, and the
``posterior-mirrored`` / ``anterior-mirrored`` a-p symmetric outlines built from it
(:func:`~spharm_mech.surface.align.mirror_anterior_posterior`).

Each replicate adds a small seeded random perturbation (``perturbation`` µm,
Gaussian, to the coefficients of degrees 2…``perturb_lmax`` that respect the
sagittal mirror, so a mirrored simulation keeps them) to break exact symmetry,
then runs the γ-stepped simulation. The activity map is computed once on the
full outline and used at the same parameter-grid nodes on every outline (the
canonical parameterisations agree). With ``symmetric_activity`` (default) it is
first made a-p symmetric (average with θ → π − θ), so that only the outline can
pick a pole; set it False to keep the map's own a-p asymmetry.

Per replicate (:func:`~spharm_mech.analysis.indicators.flow_indicators`): the
posterior-cap flow direction (dorsal if mean v_z > 0), the anterior one,
the lateral flow towards the furrow, and the mean flow-angle deviation (plain and
speed-weighted) from an
observation — the embryo-frame flow angles ψ compared at the same material
points (the observation is projected onto the full outline for its (θ, φ)) — or,
without an observation, from the unperturbed full-outline simulation.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

from spharm_mech.activity import ActivityEvent, activity_map, ventral_furrow_event
from spharm_mech.analysis.config import DEFAULT_DT
from spharm_mech.analysis.flow import flow_at
from spharm_mech.analysis.indicators import flow_indicators
from spharm_mech.analysis.observations import ObservedFlow
from spharm_mech.analysis.regions import (
    DEFAULT_REGIONS,
    embryo_coordinates,
    flow_angles,
    region_masks,
    tangent_frame,
)
from spharm_mech.mechanics.simulate import ConstraintViolation, SimulationConfig, simulate
from spharm_mech.mechanics.solve import SolverSettings
from spharm_mech.sh.basis import degree_order
from spharm_mech.surface.align import (
    mirror_anterior_posterior,
    mirror_mask,
    reduced_outline,
    symmetrize,
)
from spharm_mech.surface.shape import SHShape

OUTLINES = (
    "sphere",
    "1-coef",
    "2-coef",
    "3-coef",
    "4-coef",
    "full",
    "posterior-mirrored",
    "anterior-mirrored",
)
#: Outlines with exact a-p mirror symmetry (before perturbation).
AP_SYMMETRIC = {"sphere", "1-coef", "2-coef", "3-coef", "posterior-mirrored", "anterior-mirrored"}


def base_outlines(shape: SHShape, lmax: int) -> dict[str, SHShape]:
    """The base outlines of the study at degree ``lmax`` (canonical ``shape`` in)."""
    full = symmetrize(shape.truncate(lmax))
    out = {
        f"{n}-coef" if n else "sphere": reduced_outline(full, n).truncate(lmax) for n in range(5)
    }
    out["full"] = SHShape(full.coeffs, {}, dict(full.metadata))
    for keep in ("posterior", "anterior"):
        mirrored = mirror_anterior_posterior(SHShape(full.coeffs), keep)
        out[f"{keep}-mirrored"] = symmetrize(mirrored)
    return {name: out[name] for name in OUTLINES}


def perturb(
    shape: SHShape, amplitude: float, rng: np.random.Generator, perturb_lmax: int = 4
) -> SHShape:
    """Add Gaussian noise of ``amplitude`` µm to sagittally symmetric coefficients of L = 2…."""
    degree, _ = degree_order(shape.lmax)
    mask = mirror_mask(shape.lmax) & ((degree >= 2) & (degree <= perturb_lmax))[:, None]
    noise = amplitude * rng.standard_normal(shape.coeffs.shape) * mask
    return shape.copy(coeffs=shape.coeffs + noise)


def ap_symmetrize_grid(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Average grid values with their a-p mirror θ → π − θ (Gauss nodes are symmetric)."""
    return 0.5 * (values + values[::-1])


def _angles(shape: SHShape, deformed: SHShape, theta, phi, dt, x_extent):
    flow = flow_at(shape, deformed, theta, phi, dt)
    e_ap, e_dv = tangent_frame(flow.position, flow.normal)
    return flow_angles(flow.tangential_velocity, e_ap, e_dv), flow


def symmetry_study(
    shape: SHShape,
    event: ActivityEvent | None = None,
    config: SimulationConfig | None = None,
    n_replicates: int = 6,
    lmax: int = 8,
    out_dir: str | Path | None = None,
    *,
    observation: ObservedFlow | None = None,
    outlines: tuple[str, ...] = OUTLINES,
    perturbation: float = 0.5,
    perturb_lmax: int = 4,
    symmetric_activity: bool = True,
    dt: float = DEFAULT_DT,
    seed: int = 0,
    log: Callable[[str], None] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Run the Fig. 4 study; returns (per-replicate table, per-outline summary).

    Parameters
    ----------
    shape : SHShape
        Canonical embryo outline with the gene fields the ``event`` needs.
    event : ActivityEvent, optional
        Default :func:`~spharm_mech.activity.ventral_furrow_event`.
    config : SimulationConfig, optional
        Default: the paper's parameters with coarse constraint meshes
        (``membrane_level = intersection_level = 4``) and a quiet solver.
    n_replicates : int
        Perturbed replicates per outline (paper: 6).
    lmax : int
        Degree of every outline (low, e.g. 8–10: ~5–10 s per simulation).
    out_dir : path, optional
        Writes ``replicates.csv``, ``summary.csv``, ``summary.json``, ``symmetry.png``.
    observation : ObservedFlow, optional
        Attached (:func:`~.observations.attach_to_surface`) to the full outline at
        degree ``lmax``; its material points (θ, φ) are used on every outline.
    perturbation : float
        Perturbation amplitude (µm).
    symmetric_activity : bool
        Make the activity map a-p symmetric (see the module docstring).
    dt : float
        Minutes per simulated step.
    seed : int
        Base seed; replicate r of outline k uses ``seed + 1000 k + r``.
    """
    log = log or (lambda line: None)
    event = event or ventral_furrow_event()
    if config is None:
        config = SimulationConfig(
            membrane_level=4, intersection_level=4, solver=SolverSettings(progress_interval=0)
        )
    full = symmetrize(shape.truncate(lmax))
    grid = full.grid()
    act = activity_map(full, event, grid=grid).values_grid
    if symmetric_activity:
        act = ap_symmetrize_grid(act)
    bases = base_outlines(shape, lmax)

    def run(outline: SHShape) -> SHShape | None:
        try:
            reports = simulate(outline, act, config, log=lambda line: None)
            return SHShape(reports[-1].coeffs)
        except ConstraintViolation as exc:
            log(f"symmetry: constraint violated ({exc})")
            return None

    # the reference directions: the observation, or the unperturbed full-outline simulation
    if observation is not None:
        assert observation.projection is not None, "attach the observation to the outline first"
        theta, phi = observation.projection.theta, observation.projection.phi
        mask_near = observation.near_surface
        theta, phi = theta[mask_near], phi[mask_near]
        ref_flow = flow_at(bases["full"], bases["full"], theta, phi, dt)
        e_ap, e_dv = tangent_frame(ref_flow.position, ref_flow.normal)
        vel = observation.velocity[mask_near]
        vel = vel - np.einsum("nk,nk->n", vel, ref_flow.normal)[:, None] * ref_flow.normal
        ref_angles = flow_angles(vel, e_ap, e_dv)
        ref_speed = np.linalg.norm(vel, axis=1)
        reference_name = "synthetic observation" if observation.synthetic else "observation"
    else:
        t0 = time.perf_counter()
        ref_def = run(bases["full"])
        if ref_def is None:
            raise RuntimeError("symmetry: the full-outline reference simulation failed")
        mesh = SHShape(bases["full"].coeffs).triangulate(3)
        theta, phi = mesh.theta, mesh.phi
        ref_angles, ref_flow = _angles(bases["full"], ref_def, theta, phi, dt, None)
        ref_speed = ref_flow.speed
        reference_name = "full-outline simulation (unperturbed)"
        log(f"symmetry: reference simulation {time.perf_counter() - t0:.1f}s")
    verts = bases["full"].triangulate(3).verts
    x_ext = (float(verts[:, 0].min()), float(verts[:, 0].max()))
    masks = region_masks(embryo_coordinates(ref_flow.position, x_ext), DEFAULT_REGIONS)
    rows = []
    for k, name in enumerate(OUTLINES):
        if name not in outlines:
            continue
        for r in range(n_replicates):
            rng = np.random.default_rng(seed + 1000 * k + r)
            outline = perturb(bases[name], perturbation, rng, perturb_lmax)
            t0 = time.perf_counter()
            deformed = run(outline)
            row = {"outline": name, "replicate": r, "ap_symmetric_base": name in AP_SYMMETRIC}
            row["seed"] = seed + 1000 * k + r
            row["wall_time"] = time.perf_counter() - t0
            row["failed"] = deformed is None
            if deformed is not None:
                ind = flow_indicators(outline, deformed, dt)
                row.update({key: v for key, v in ind.items() if not key.startswith("region_")})
                ang, _ = _angles(outline, deformed, theta, phi, dt, x_ext)
                dev = np.abs((ang - ref_angles + 180.0) % 360.0 - 180.0)
                row["mean_deviation"] = float(np.nanmean(dev))
                row["speed_weighted_deviation"] = float(np.sum(dev * ref_speed) / ref_speed.sum())
                for region, m in masks.items():
                    if region != "all":
                        row[f"deviation_{region}"] = (
                            float(np.nanmean(dev[m])) if m.any() else np.nan
                        )
            rows.append(row)
            log(
                f"symmetry: {name} #{r}: "
                + (
                    "FAILED"
                    if deformed is None
                    else f"posterior {row['posterior_direction']} ({row['posterior_vz']:+.4f}), "
                    f"anterior {row['anterior_direction']}, lateral->furrow "
                    f"{row['lateral_ventral_flow']:+.4f} um/min, "
                    f"dev {row['mean_deviation']:.1f} deg"
                )
                + f" [{row['wall_time']:.1f}s]"
            )
    table = pd.DataFrame(rows)
    summary = summarise(table, reference_name)
    if out_dir is not None:
        from spharm_mech.analysis.plots import figure_symmetry

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        table.to_csv(out / "replicates.csv", index=False)
        summary.to_csv(out / "summary.csv", index=False)
        meta = {
            "lmax": lmax,
            "n_replicates": n_replicates,
            "perturbation_um": perturbation,
            "perturb_lmax": perturb_lmax,
            "symmetric_activity": symmetric_activity,
            "event": event.to_dict(),
            "deviation_reference": reference_name,
            "gamma_steps": list(config.gamma_steps),
            "seed": seed,
        }
        (out / "summary.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
        figure_symmetry(out / "symmetry.png", summary)
    return table, summary


def summarise(table: pd.DataFrame, reference_name: str = "") -> pd.DataFrame:
    """Per-outline counts and means of the replicate table (the Fig. 4 read-outs)."""
    rows = []
    for name, g in table.groupby("outline", sort=False):
        ok = g[~g["failed"]]
        rows.append(
            {
                "outline": name,
                "ap_symmetric_base": bool(g["ap_symmetric_base"].iloc[0]),
                "n_replicates": int(len(ok)),
                "n_failed": int(g["failed"].sum()),
                "posterior_dorsal": int((ok.get("posterior_direction") == "dorsal").sum()),
                "anterior_dorsal": int((ok.get("anterior_direction") == "dorsal").sum()),
                "poles_opposite": int(
                    (ok.get("posterior_direction") != ok.get("anterior_direction")).sum()
                ),
                "lateral_ventral": int((ok.get("lateral_ventral_flow", pd.Series()) > 0).sum()),
                "mean_posterior_vz": float(ok["posterior_vz"].mean()) if len(ok) else np.nan,
                "sd_posterior_vz": float(ok["posterior_vz"].std()) if len(ok) > 1 else np.nan,
                "mean_lateral_ventral_flow": float(ok["lateral_ventral_flow"].mean())
                if len(ok)
                else np.nan,
                "mean_deviation": float(ok["mean_deviation"].mean()) if len(ok) else np.nan,
                "sd_deviation": float(ok["mean_deviation"].std()) if len(ok) > 1 else np.nan,
                "mean_speed_weighted_deviation": float(ok["speed_weighted_deviation"].mean())
                if len(ok)
                else np.nan,
                "deviation_reference": reference_name,
            }
        )
    return pd.DataFrame(rows)


__all__ = [
    "AP_SYMMETRIC",
    "OUTLINES",
    "ap_symmetrize_grid",
    "base_outlines",
    "perturb",
    "summarise",
    "symmetry_study",
]
