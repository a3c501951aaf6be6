"""Mechanics benchmark: energy+gradient cost, the full VFI run, and SubPlex on the same problem.

Runs on the original's ``vfi_result.shp3`` (the BDTNP embryo) in the canonical
pose with mirror symmetry, L = 36, the paper's dorsal-band map and γ steps
2, 20. The original's figures are quoted, not re-run here: its objective
(coefficient update + shell energy on its 60 × 60 grid, no gradient, no
volume constraint) was timed on this machine (g++ 12, Eigen 3.4, -O2 and
-O3 -march=native) at 52–96 ms per call at L = 36 and 37–65 ms at L = 32; its
volume constraint adds 16–48 ms per call; an unconverged run took 3 h. Our
energy *with* its analytic gradient is compared against that range.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from spharm_mech.bench.timing import median_time

#: The original's gradient-free objective per call at L = 36, s (fastest, slowest build).
ORIGINAL_OBJECTIVE_S = (0.052, 0.096)
#: The same at L = 32, s.
ORIGINAL_OBJECTIVE_L32_S = (0.037, 0.065)
#: What the original's volume constraint adds per call, s.
ORIGINAL_VOLUME_CONSTRAINT_S = (0.016, 0.048)


def vfi_problem(data_dir: Path, lmax: int = 36):
    """Canonical, symmetrised BDTNP embryo and its dorsal-band activity on the default grid."""
    from spharm_mech.activity import activity_map, ventral_furrow_event
    from spharm_mech.io.shp3 import read_shp3
    from spharm_mech.surface.align import canonical_alignment, symmetrize

    shape = read_shp3(Path(data_dir) / "spharm_mech_original" / "vfi_result.shp3")
    shape, _ = canonical_alignment(shape, ventral_field="sna__6", anterior_field="Dfd__6")
    shape = symmetrize(shape.truncate(lmax))  # as the simulate stage builds its maps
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
    from spharm_mech.mechanics.energy import ShellEnergy
    from spharm_mech.mechanics.material import Material
    from spharm_mech.mechanics.simulate import SimulationConfig, simulate
    from spharm_mech.mechanics.solve import SolverSettings
    from spharm_mech.mechanics.step_fields import mirror_grid_values
    from spharm_mech.surface.align import mirror_mask

    shape, activity = vfi_problem(data_dir, lmax)
    # what the default solver evaluates (mirror: true): a mirror-symmetric shell, its map
    # mirror-averaged as the simulate stage does, on half the φ grid; the same shell on the
    # full grid in the same process for the ratio
    scales = {"bending_scale": 1.0 + 19.0 * mirror_grid_values(activity)}
    energy = ShellEnergy(shape.coeffs, Material(), mirror=True, **scales)
    full_grid = ShellEnergy(shape.coeffs, Material(), **scales)
    rng = np.random.default_rng(0)
    noise = rng.normal(scale=0.05, size=shape.coeffs.shape)
    perturbed = np.where(mirror_mask(lmax), shape.coeffs + noise, 0.0)
    per_eval = median_time(lambda: energy(perturbed), repeats=21)
    per_eval_full = median_time(lambda: full_grid(perturbed), repeats=21)
    target = energy(shape.coeffs, gradient=False).volume
    per_eval_volume = median_time(lambda: energy.at_volume(perturbed, target), repeats=21)
    per_eval_volume_full = median_time(lambda: full_grid.at_volume(perturbed, target), repeats=21)
    lo, hi = ORIGINAL_OBJECTIVE_S
    vlo, vhi = (
        a + b for a, b in zip(ORIGINAL_OBJECTIVE_S, ORIGINAL_VOLUME_CONSTRAINT_S, strict=True)
    )
    out = {
        "lmax": lmax,
        "grid": [energy.grid.n_theta, energy.grid.n_phi],
        "energy_gradient_s": per_eval,
        "energy_gradient_at_volume_s": per_eval_volume,
        "energy_gradient_full_grid_s": per_eval_full,
        "energy_gradient_at_volume_full_grid_s": per_eval_volume_full,
        "half_grid_ratio": per_eval_volume / per_eval_volume_full,
        "original_objective_s": list(ORIGINAL_OBJECTIVE_S),
        "original_objective_volume_s": [vlo, vhi],
        # ratios to the original's fastest build (the conservative figure) and slowest
        "speedup_vs_original_objective": [lo / per_eval, hi / per_eval],
        "speedup_at_volume_vs_original_objective_volume": [
            vlo / per_eval_volume,
            vhi / per_eval_volume,
        ],
    }
    s_lo, s_hi = out["speedup_vs_original_objective"]
    v_lo, v_hi = out["speedup_at_volume_vs_original_objective_volume"]
    print_line(
        f"mechanics L={lmax} grid {energy.grid.n_theta}x{energy.grid.n_phi}: energy+gradient "
        f"{per_eval * 1e3:.2f} ms (median of 21) vs the original's gradient-free objective "
        f"{lo * 1e3:.0f}-{hi * 1e3:.0f} ms (L=36, measured here) -> {s_lo:.1f}-{s_hi:.1f}x; "
        f"at exact volume (what the solver calls) {per_eval_volume * 1e3:.2f} ms vs "
        f"{vlo * 1e3:.0f}-{vhi * 1e3:.0f} ms with the original's volume constraint -> "
        f"{v_lo:.1f}-{v_hi:.1f}x"
    )
    print_line(
        f"  (a mirror-symmetric shell on half the phi grid, as the default solver calls it; "
        f"the same shell on the full grid: {per_eval_full * 1e3:.2f} ms, at exact volume "
        f"{per_eval_volume_full * 1e3:.2f} ms -> half grid {out['half_grid_ratio']:.2f}x)"
    )
    if not full_run:
        return out
    out["contact"] = bench_contact(shape, activity, print_line=print_line)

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


def bench_contact(shape, activity, *, print_line: Callable[[str], None] = print) -> dict:
    """Cost of a membrane-active evaluation against a free one, on a real contact state.

    Runs the legacy-stiffness dorsal band γ 2 → 20 (the original's stiffness handling: the
    band forms a ~30 µm furrow and pushes the rest of the shell onto the membrane), then
    times, on its γ = 20 solution and in the same process, the objective the solver calls
    (energy + gradient at exact volume) without and with the contact terms.
    """
    from spharm_mech.mechanics.constraints import VitellineMembrane
    from spharm_mech.mechanics.contact import ContactPenalty
    from spharm_mech.mechanics.energy import ShellEnergy
    from spharm_mech.mechanics.simulate import (
        SimulationConfig,
        make_self_contact,
        simulate,
    )
    from spharm_mech.mechanics.solve import MEMBRANE_MARGIN, SolverSettings, membrane_weights
    from spharm_mech.surface.align import symmetrize

    config = SimulationConfig(
        legacy_stiffness=True, gamma_steps=(2.0, 20.0), solver=SolverSettings(progress_interval=0)
    )
    start = time.perf_counter()
    try:
        reports = simulate(shape, activity, config, log=lambda line: None)
        status = "ok"
    except Exception as exc:  # a violated constraint still reports its steps
        reports, status = getattr(exc, "reports", []), f"failed: {exc}"
    wall = time.perf_counter() - start
    out = {
        "legacy_band_run_s": wall,
        "legacy_band_status": status,
        "legacy_band_steps": [r.summary() for r in reports],
    }
    print_line(
        f"legacy dorsal band gamma 2 -> 20 (membrane active): {wall:.1f} s, {status}, "
        f"evaluations {[r.evaluations for r in reports]} (was ~172 s with exact "
        "closest-point queries)"
    )
    if not reports:
        return out
    reference = symmetrize(shape)
    state = reports[-1].coeffs
    energy = ShellEnergy(reference.coeffs, config.material, mirror=True)  # as the solver's
    grid = energy.grid
    membrane = VitellineMembrane(reference, config.membrane_gap, level=config.membrane_level)
    positions = grid.synthesize_stack(reference.coeffs, ("value",))[0]
    weights = membrane_weights(grid, True)
    target = energy(reference.coeffs, gradient=False).volume
    free_s = median_time(lambda: energy.at_volume(state, target), repeats=21)
    timings = {"free_s": free_s}
    for name, with_self in (("membrane", False), ("membrane_self_contact", True)):
        penalty = ContactPenalty(
            membrane.distance,
            positions,
            weights,
            energy.reference.area,
            2.0 * MEMBRANE_MARGIN,
            self_contact=make_self_contact(energy, config) if with_self else None,
            mirror=True,
        )
        penalty.membrane_weight = 1.0
        timings[f"{name}_s"] = median_time(
            lambda penalty=penalty: energy.at_volume(state, target, contact=penalty), repeats=21
        )
    # how much of the shell touches: grid area within 0.2 µm of the membrane
    pos = grid.synthesize_stack(state, ("value",))[0]
    distance = membrane.distance(pos.reshape(3, -1).T)[0].reshape(pos.shape[1:])
    area = energy.reference.area_weights
    touching = float(area[distance > -0.2].sum() / area.sum())
    out.update(timings)
    out["touching_area_fraction"] = touching
    out["membrane_ratio"] = timings["membrane_s"] / free_s
    out["membrane_self_contact_ratio"] = timings["membrane_self_contact_s"] / free_s
    print_line(
        f"membrane-active evaluation on the legacy band's gamma=20 solution ({touching:.0%} of "
        f"the area within 0.2 um of the membrane): free {free_s * 1e3:.2f} ms, with the "
        f"membrane {timings['membrane_s'] * 1e3:.2f} ms = {out['membrane_ratio']:.2f}x free, "
        f"with membrane + self-contact {timings['membrane_self_contact_s'] * 1e3:.2f} ms = "
        f"{out['membrane_self_contact_ratio']:.2f}x (target <= 2x; medians of 21, same process)"
    )
    return out
