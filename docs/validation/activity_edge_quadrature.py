"""How the energy of a run's solutions depends on the grid: the activity map's edge.

Re-evaluates each γ step's solution of a ``spharm-mech simulate`` run folder on grids of
increasing oversampling, with the activity map rebuilt on each grid (the solver grid's
threshold), and prints per grid: the energy as the solver defines it (``linear``: k and
C0 linear in the node's active fraction a), the energy with each node charged the mixture
of both phases' densities (``mixture``: Σ_p a_p k_p (H − C0_p)², a prototype, not the
model), the energy without activity, and the area of the fractional nodes. With
``--symmetric-map`` the map is built on the mirror-symmetric reference instead of the
input shape. Used for docs/validation/README.md, "Quadrature". Usage::

    .venv/bin/spharm-mech simulate SHAPE.shp3 -o RUN
    .venv/bin/python docs/validation/activity_edge_quadrature.py SHAPE.shp3 RUN [--symmetric-map]

(the corrected VFI scenario, the default config, on the canonical ``vfi_result.shp3``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from spharm_mech.activity import activity_map
from spharm_mech.io.shp3 import read_shp3
from spharm_mech.mechanics.config import load_simulation_config
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.step_fields import step_fields, step_preferred_curvature
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.align import symmetrize
from spharm_mech.surface.geometry import surface_geometry
from spharm_mech.threads import limit_threads

OVERSAMPLING = (3.0, 3.0 * 2**0.5, 6.0, 6.0 * 2**0.5)


def mixture_energy(fields, c0, reference, material, grid, coeffs) -> float:
    """Energy with boundary nodes charged both phases' densities (passive: k_b, C0 = H0)."""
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
    parser.add_argument("--symmetric-map", action="store_true")
    args = parser.parse_args()
    limit_threads(1)
    config, events = load_simulation_config(None)
    if config.legacy_stiffness or config.curvature_mode != "paper":
        raise SystemExit("the mixture prototype assumes the default (corrected, paper) model")
    shape = read_shp3(args.shape)
    reference = symmetrize(shape) if config.mirror else shape
    map_shape = symmetrize(shape) if args.symmetric_map else shape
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
        for gamma, coeffs in steps:
            c0 = step_preferred_curvature(fields, gamma, config.curvature_mode)
            linear = ShellEnergy(
                reference.coeffs,
                config.material,
                preferred_curvature=c0,
                bending_scale=fields.bending_scale,
                stretch_scale=fields.stretch_scale,
                grid=grid,
            )(coeffs, gradient=False).total
            mixture = mixture_energy(fields, c0, reference, config.material, grid, coeffs)
            plain = ShellEnergy(reference.coeffs, config.material, grid=grid)(
                coeffs, gradient=False
            ).total
            rows.append(
                f"gamma={gamma:g}: linear {linear:.6f} mixture {mixture:.6f} "
                f"no activity {plain:.6f}"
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
