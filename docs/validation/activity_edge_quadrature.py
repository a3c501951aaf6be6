"""How the energy of a run's solutions depends on the grid: the activity map's edge.

Re-evaluates each γ step's solution of a ``spharm-mech simulate`` run folder on grids of
increasing oversampling, with the activity map rebuilt on each grid (the solver grid's
threshold), and prints per grid the energy under both edge rules of the model
(``simulation.activity_edge``, mechanics.step_fields): ``linear`` (k and C0 linear in the
node's covered fraction a) and ``mixture`` (the default: each node charged the mixture of
the tissue it covers, Σ_p a_p k_p (H − C0_p)²), the mixture once more from an independent
numpy transcription (``check``: per-phase values recovered from the linear fields, the
spread integrated with the area weights, not in the compiled kernel), the energy without
activity, and the area of the fractional nodes. The map is built where the run built it
(on the mirror-symmetric reference when ``mirror``); ``--input-map`` builds it on the input
shape instead, as runs before session 6 did. Used for docs/validation/README.md,
"Quadrature". Usage::

    .venv/bin/spharm-mech simulate SHAPE.shp3 -o RUN
    .venv/bin/python docs/validation/activity_edge_quadrature.py SHAPE.shp3 RUN [--input-map]

(the corrected VFI scenario, the default config, on the canonical ``vfi_result.shp3``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from spharm_mech.activity import activity_map
from spharm_mech.io.shp3 import read_shp3
from spharm_mech.mechanics.config import load_simulation_config
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.step_fields import step_bending_target, step_energy, step_fields
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.align import symmetrize
from spharm_mech.surface.geometry import surface_geometry
from spharm_mech.threads import limit_threads

OVERSAMPLING = (3.0, 3.0 * 2**0.5, 6.0, 6.0 * 2**0.5)


def mixture_energy(fields, c0, reference, material, grid, coeffs) -> float:
    """Energy with boundary nodes charged both phases' densities (passive: k_b, C0 = H0),
    from the linear rule's C0 ``c0`` and stiffness (one event, corrected paper model)."""
    a = fields.activity
    k_p, c0_p = 1.0, fields.reference_mean_curvature  # the corrected model's passive phase
    inside = np.where(a > 0, a, 1.0)
    k_a = np.where(a > 0, k_p + (fields.bending_scale - k_p) / inside, k_p)
    c0_a = np.where(a > 0, c0_p + (c0 - c0_p) / inside, c0_p)
    k_bar = (1 - a) * k_p + a * k_a
    c0_bar = ((1 - a) * k_p * c0_p + a * k_a * c0_a) / k_bar
    spread = (1 - a) * k_p * c0_p**2 + a * k_a * c0_a**2 - k_bar * c0_bar**2
    energy = ShellEnergy(
        reference.coeffs,
        material,
        preferred_curvature=c0_bar,
        bending_scale=k_bar,
        stretch_scale=fields.stretch_scale,
        grid=grid,
    )
    # the kernel's bending density is k/4 (H − C0)² per area: the spread term alike
    area = surface_geometry(coeffs, grid).area_weights
    extra = 0.25 * material.bending_modulus * float(np.sum(spread * area))
    return energy(coeffs, gradient=False).total + extra


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("shape", type=Path, help="the canonical .shp3 the run simulated")
    parser.add_argument("run", type=Path, help="its spharm-mech simulate run folder")
    parser.add_argument("--input-map", action="store_true")
    args = parser.parse_args()
    limit_threads(1)
    config, events = load_simulation_config(None)
    if config.legacy_stiffness or config.curvature_mode != "paper" or len(events) != 1:
        raise SystemExit("the check transcription assumes the default (corrected, paper) model")
    shape = read_shp3(args.shape)
    reference = symmetrize(shape) if config.mirror else shape
    map_shape = shape if args.input_map else reference
    summary = json.loads((args.run / "summary.json").read_text())
    steps = [
        (s["gamma"], read_shp3(args.run / s["folder"] / "shape.shp3").coeffs)
        for s in summary["steps"]
    ]
    solver = SHGrid(shape.lmax, oversampling=OVERSAMPLING[0])
    threshold = {e.name: activity_map(map_shape, e, grid=solver).threshold for e in events}
    c_ref = None
    for over in OVERSAMPLING:
        grid = SHGrid(shape.lmax, oversampling=over)
        probe = ShellEnergy(reference.coeffs, config.material, grid=grid)
        layers = np.stack(
            [
                activity_map(map_shape, e, grid=grid, threshold=threshold[e.name]).values_grid
                for e in events
            ]
        )
        fields = step_fields(probe, layers, events, config, c_ref=c_ref)
        c_ref = fields.c_ref  # the solver grid's, kept on the finer grids
        rows = []
        linear_fields = dataclasses.replace(fields, activity_edge="linear")
        for gamma, coeffs in steps:
            energies = {}
            for name, f in (("linear", linear_fields), ("mixture", fields)):
                target = step_bending_target(f, gamma, config.curvature_mode)
                energy = step_energy(f, reference.coeffs, config.material, grid, target)
                energies[name] = energy(coeffs, gradient=False).total
            c0_linear = step_bending_target(linear_fields, gamma, config.curvature_mode)[0]
            check = mixture_energy(fields, c0_linear, reference, config.material, grid, coeffs)
            plain = ShellEnergy(reference.coeffs, config.material, grid=grid)(
                coeffs, gradient=False
            ).total
            rows.append(
                f"gamma={gamma:g}: linear {energies['linear']:.6f} "
                f"mixture {energies['mixture']:.6f} (check {check:.6f}) no activity {plain:.6f}"
            )
        a = fields.activity
        partial = (a > 1e-9) & (a < 1 - 1e-9)
        area = probe.reference.area_weights
        print(
            f"oversampling {over:.3f} ({grid.n_theta} x {grid.n_phi}): "
            + "; ".join(rows)
            + f"; fractional nodes {int(partial.sum())} covering {np.sum(area * partial):.0f}"
            f" of {np.sum(area * a):.0f} um^2 active",
            flush=True,
        )


if __name__ == "__main__":
    main()
