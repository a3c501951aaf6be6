"""Reproduce the BDTNP VFI scenarios of issue 4 (corrected model and legacy stiffness).

Usage (from the repository root, with ../shared/data present)::

    .venv/bin/python docs/validation/vfi_scenarios.py vf new 2,20 OUT
    .venv/bin/python docs/validation/vfi_scenarios.py meso new 2,20,100 OUT
    .venv/bin/python docs/validation/vfi_scenarios.py vf legacy 2,20 OUT

Writes OUT/<scenario>_<model>/stepNN_gammaG/{shape.shp3,summary.json}, prints the
ventral-midline depth per step and draws OUT/<scenario>_<model>_sections.png.
"""

from __future__ import annotations

import sys
from pathlib import Path

from spharm_mech.activity import activity_map, mesoderm_event, ventral_furrow_event
from spharm_mech.analysis.flow import DEFAULT_DT
from spharm_mech.analysis.indicators import flow_indicators
from spharm_mech.io.shp3 import read_shp3
from spharm_mech.mechanics.report import plot_cross_sections, ventral_midline_depth
from spharm_mech.mechanics.simulate import SimulationConfig, simulate, write_step
from spharm_mech.mechanics.solve import SolverSettings
from spharm_mech.surface.align import canonical_alignment, symmetrize
from spharm_mech.surface.shape import SHShape

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"


def main(scenario: str, model: str, gammas: str, out: str, lmax: int = 36) -> None:
    shape = read_shp3(DATA / "spharm_mech_original" / "vfi_result.shp3")
    shape, _ = canonical_alignment(shape, ventral_field="sna__6", anterior_field="Dfd__6")
    # mirror symmetry on: the maps are built on the shell the solver deforms (the stage's way)
    shape = symmetrize(shape.truncate(lmax))
    event = ventral_furrow_event() if scenario == "vf" else mesoderm_event()
    activity = activity_map(shape, event, grid=shape.grid())
    print(f"{scenario}: active area fraction {activity.area_fraction:.4f}")
    config = SimulationConfig(
        gamma_steps=tuple(float(g) for g in gammas.split(",")),
        legacy_stiffness=(model == "legacy"),
        solver=SolverSettings(progress_interval=10),
    )
    folder = Path(out) / f"{scenario}_{model}"
    steps: list = []
    try:
        simulate(
            shape,
            activity.values_grid,
            config,
            on_step=lambda r: steps.append((r, write_step(r, shape, folder, len(steps)))),
        )
    except Exception as exc:  # report what was computed, then the violation
        print(f"stopped: {exc}")
    reference = symmetrize(shape).copy(fields={})
    deformed = {}
    for report, step_dir in steps:
        depth = ventral_midline_depth(reference, report.coeffs)
        flow = flow_indicators(reference, SHShape(report.coeffs), DEFAULT_DT)
        print(
            f"{step_dir.name}: {report.summary()['termination']}, ventral midline max inward "
            f"{depth['max_inward']:.2f} um, median normal {depth['median_normal']:.2f} um; "
            f"posterior cap {flow['posterior_direction']} ({flow['posterior_vz']:+.3f} um/min, "
            f"{flow['posterior_dorsal_fraction']:.0%} dorsal), lateral->furrow "
            f"{flow['lateral_ventral_flow']:+.3f} um/min ({flow['lateral_ventral_fraction']:.0%}), "
            f"ventral a-p elongation {flow['ventral_ap_elongation']:.3f} "
            f"(max/min {flow['ventral_ap_ratio']:.3f}, {flow['ventral_elongated_fraction']:.0%} "
            f"elongated along a-p)"
        )
        deformed[f"gamma {report.gamma:g}"] = report.coeffs
    if deformed:
        plot_cross_sections(reference, deformed, Path(out) / f"{scenario}_{model}_sections.png")


if __name__ == "__main__":
    main(*sys.argv[1:5])
