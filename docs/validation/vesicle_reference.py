"""Bending-only vesicle minima from an axisymmetric shape solver independent of the SH code.

The reference values of docs/architecture.md ("Reference values") and of
tests/test_mechanics.py::test_vesicle_prolate_minimum: the minimum of
``(κ/2)∮(2H)² dA / 8πκ = ∮H² dA / 4π`` over closed up-down-symmetric axisymmetric shapes
at a given reduced volume ``v = 6√π V / A^(3/2)``. The meridian is parameterised by its
tangent angle against arc length (s ∈ [0, 1], pole to pole),
``ψ(s) = π s + Σ_k a_k sin(2π k s)``, which closes by symmetry; principal curvatures
``ψ'`` and ``sin ψ / r``. Minimised with SciPy's SLSQP under the equality ``v(a) = v``;
a positive first coefficient starts on the prolate branch, a negative one on the oblate.
Usage::

    .venv/bin/python docs/validation/vesicle_reference.py 0.95 0.9 0.8 0.7

Measured 2026-12-15 (10 modes, 20,001 nodes; 8 and 14 modes agree to 1e-7): prolate
v = 0.95 → 1.0955649, 0.9 → 1.1896440, 0.8 → 1.3874404, 0.7 → 1.6432704; oblate
v = 0.9 → 1.2178603.
"""

from __future__ import annotations

import sys

import numpy as np
from scipy.integrate import cumulative_trapezoid, trapezoid
from scipy.optimize import minimize

NODES = np.linspace(0.0, 1.0, 20001)


def willmore_and_reduced_volume(a: np.ndarray) -> tuple[float, float]:
    """``∮H² dA / 4π`` and ``v`` of the shape with meridian modes ``a`` (K,)."""
    s = NODES
    k = np.arange(1, len(a) + 1)
    psi = np.pi * s + np.sin(2 * np.pi * np.outer(s, k)) @ a
    dpsi = np.pi + (2 * np.pi * k * np.cos(2 * np.pi * np.outer(s, k))) @ a
    r = cumulative_trapezoid(np.cos(psi), s, initial=0.0)
    c2 = np.empty_like(r)
    c2[1:-1] = np.sin(psi[1:-1]) / r[1:-1]
    c2[0], c2[-1] = dpsi[0], dpsi[-1]  # sin ψ / r → ψ' at the poles
    area = 2 * np.pi * trapezoid(r, s)
    vol = np.pi * trapezoid(r**2 * np.sin(psi), s)
    willmore = 2 * np.pi * trapezoid(((dpsi + c2) / 2) ** 2 * r, s) / (4 * np.pi)
    return float(willmore), float(6 * np.sqrt(np.pi) * vol / abs(area) ** 1.5)


def minimum(reduced_volume: float, branch: str = "prolate", modes: int = 10) -> float:
    """The minimal ``∮H² dA / 4π`` at ``reduced_volume`` on one branch."""
    start = np.zeros(modes)
    start[0] = 0.1 if branch == "prolate" else -0.1
    result = minimize(
        lambda a: willmore_and_reduced_volume(a)[0],
        start,
        method="SLSQP",
        constraints=[
            {"type": "eq", "fun": lambda a: willmore_and_reduced_volume(a)[1] - reduced_volume}
        ],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    if not result.success:
        raise RuntimeError(f"v = {reduced_volume}: {result.message}")
    return willmore_and_reduced_volume(result.x)[0]


if __name__ == "__main__":
    for v in map(float, sys.argv[1:] or ["0.9", "0.8"]):
        print(f"v = {v}: prolate {minimum(v):.7f}, oblate {minimum(v, 'oblate'):.7f}")
