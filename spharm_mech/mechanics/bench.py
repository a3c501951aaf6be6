"""Mechanics benchmark: energy+gradient cost, the full VFI run, and SubPlex on the same problem.

Runs on the original's ``vfi_result.shp3`` (the BDTNP embryo) in the canonical
pose with mirror symmetry, L = 36, the paper's dorsal-band map and γ steps
2, 20. The original needed ~0.15 s per gradient-free evaluation at L = 32 and
3 h for an unconverged run (DESIGN §8); those are quoted, not re-run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ORIGINAL_SECONDS_PER_EVALUATION = 0.15  # DESIGN §8, L = 32, no gradient


def vfi_problem(data_dir: Path, lmax: int = 36):
    """Canonical, symmetrised BDTNP embryo and its dorsal-band activity on the default grid."""
    from spharm_mech.activity import activity_map, ventral_furrow_event
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.surface.align import canonical_alignment

    shape = read_shp3(Path(data_dir) / "spharm_mech_original" / "vfi_result.shp3")
    shape, _ = canonical_alignment(shape, ventral_field="sna__6", anterior_field="Dfd__6")
    shape = shape.truncate(lmax)
    activity = activity_map(shape, ventral_furrow_event(), grid=shape.grid()).values_grid
    return shape, activity


def bench_mechanics(
    data_dir: Path,
    *,
    lmax: int = 36,
    full_run: bool = True,
    sbplx_factor: float = 10.0,
    alternatives: tuple[str, ...] = ("LD_MMA", "LD_CCSAQ"),
    print_line: Callable[[str], None] = print,
) -> dict:
    """Time energy+gradient, the two-step gradient-based run, and LN_SBPLX with a time budget.

    Parameters
    ----------
    data_dir : Path
        The shared data folder (with ``spharm_mech_original/vfi_result.shp3``).
    full_run : bool
        Also run the full two-step simulation (minutes).
    sbplx_factor : float
        LN_SBPLX gets this multiple of the gradient run's wall time (0 = skip).
    alternatives : tuple of str
        Other NLopt gradient methods run on the first γ step with twice L-BFGS's time for
        it (the justification of the default).
    """
    from spharm_mech.bench import median_time
    from spharm_mech.mechanics.energy import ShellEnergy
    from spharm_mech.mechanics.material import Material
    from spharm_mech.mechanics.simulate import SimulationConfig, simulate
    from spharm_mech.mechanics.solve import SolverSettings

    shape, activity = vfi_problem(data_dir, lmax)
    energy = ShellEnergy(shape.coeffs, Material(), bending_scale=1.0 + 19.0 * activity)
    rng = np.random.default_rng(0)
    perturbed = shape.coeffs + rng.normal(scale=0.05, size=shape.coeffs.shape)
    per_eval = median_time(lambda: energy(perturbed), repeats=21)
    target = energy(shape.coeffs, gradient=False).volume
    per_eval_volume = median_time(lambda: energy.at_volume(perturbed, target), repeats=21)
    out = {
        "lmax": lmax,
        "grid": [energy.grid.n_theta, energy.grid.n_phi],
        "energy_gradient_s": per_eval,
        "energy_gradient_at_volume_s": per_eval_volume,
        "speedup_vs_original_eval": ORIGINAL_SECONDS_PER_EVALUATION / per_eval,
    }
    print_line(
        f"mechanics L={lmax} grid {energy.grid.n_theta}x{energy.grid.n_phi}: energy+gradient "
        f"{per_eval * 1e3:.2f} ms (median of 21) vs original ~150 ms per gradient-free "
        f"evaluation -> {out['speedup_vs_original_eval']:.0f}x; at exact volume (what the "
        f"solver calls) {per_eval_volume * 1e3:.2f} ms"
    )
    if not full_run:
        return out

    def run(settings: SolverSettings, gamma_steps=(2.0, 20.0)):
        config = SimulationConfig(solver=settings, gamma_steps=gamma_steps)
        start = time.perf_counter()
        try:
            reports = simulate(
                shape, activity, config, log=lambda line: None, stop_on_violation=False
            )
            status = "ok"
        except Exception as exc:  # a violated constraint still reports its energy
            reports, status = getattr(exc, "reports", []), f"failed: {exc}"
        return reports, time.perf_counter() - start, status

    reports, wall, status = run(SolverSettings(progress_interval=0))
    out["gradient_run"] = {
        "wall_s": wall,
        "status": status,
        "steps": [{k: v for k, v in r.summary().items()} for r in reports],
    }
    final = reports[-1].energy["total"] if reports else float("nan")
    print_line(
        f"VFI two-step run (LD_LBFGS, gamma 2 -> 20): {wall:.1f} s, {status}, final energy "
        f"{final:.6e}, evaluations {[r.evaluations for r in reports]}, "
        f"terminations {[r.termination for r in reports]}"
    )
    out["alternatives"] = {}
    step_time = reports[0].wall_time if reports else 0.0
    for algorithm in alternatives if reports else ():
        # the other gradient methods NLopt offers, on the first step with twice L-BFGS's time
        settings = SolverSettings(algorithm=algorithm, progress_interval=0, max_time=2 * step_time)
        alt, alt_wall, alt_status = run(settings, gamma_steps=(reports[0].gamma,))
        out["alternatives"][algorithm] = {
            "wall_s": alt_wall,
            "status": alt_status,
            "steps": [r.summary() for r in alt],
        }
        if alt:
            print_line(
                f"gamma={reports[0].gamma:g} with {algorithm} ({2 * step_time:.0f} s, twice "
                f"L-BFGS's): energy {alt[0].energy['total']:.6e} after {alt[0].evaluations} "
                f"evaluations ({alt[0].termination}) vs LD_LBFGS "
                f"{reports[0].energy['total']:.6e} after {reports[0].evaluations} "
                f"({reports[0].termination}, {step_time:.0f} s)"
            )
    if sbplx_factor > 0:
        budget = sbplx_factor * wall
        settings = SolverSettings(
            algorithm="LN_SBPLX", progress_interval=0, max_time=budget / 2, max_evaluations=10**9
        )
        sb_reports, sb_wall, sb_status = run(settings)
        out["sbplx_run"] = {
            "wall_s": sb_wall,
            "budget_s": budget,
            "status": sb_status,
            "steps": [r.summary() for r in sb_reports],
        }
        # compare step by step: SubPlex may stop (unconverged) before the last γ step
        for grad_step, sb_step in zip(reports, sb_reports, strict=False):
            g, sb = grad_step.energy["total"], sb_step.energy["total"]
            print_line(
                f"gamma={grad_step.gamma:g}: LN_SBPLX (SubPlex, the original's; {budget / 2:.0f} s "
                f"per step) energy {sb:.6e} after {sb_step.evaluations} evaluations "
                f"({sb_step.termination}) vs LD_LBFGS {g:.6e} after "
                f"{grad_step.evaluations} ({grad_step.termination}): gradient method "
                f"{'lower' if g < sb else 'NOT lower'} by {sb - g:.4e}"
            )
        print_line(f"LN_SBPLX run: {sb_wall:.0f} s of a {budget:.0f} s budget, {sb_status}")
    return out
