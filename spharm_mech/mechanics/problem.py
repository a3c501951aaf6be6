"""What the solver really minimises: reference shape, grid, activity and C0 per γ step.

:func:`build_problem` turns (shape, activity on the shape's default grid, config) into a
:class:`MechanicsProblem` with the function :func:`spharm_mech.mechanics.simulate.simulate`
uses before it starts solving (:func:`~spharm_mech.mechanics.step_fields.solver_inputs`):
the reference is the sagittal mirror projection of the
shape when ``config.mirror`` (:func:`~spharm_mech.surface.align.symmetrize`), the
activity is clipped to [0, 1] and mirror-averaged on the grid, ``C_ref`` is taken from the
reference's mean curvature over the active region, and C0 with the curvature spread t per
γ step follow :func:`~spharm_mech.mechanics.step_fields.step_bending_target`.

:meth:`MechanicsProblem.save` writes those arrays with their grid definition to a
``solver_grid.npz`` (keys in :data:`SOLVER_GRID_KEYS`); together with the reference
``.shp3`` it is enough to rebuild every step's :class:`ShellEnergy` without the run's
inputs (:func:`load_problem`). The SH ``activity`` field of a run's ``activity.shp3`` is
for viewing only: a binary map projected on SH rings (about [−0.15, 1.18]); used in
place of the grid map it changes the bending energy by percents (BDTNP dorsal band:
+12 % at γ = 2, +3.6 % at γ = 20).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from spharm_mech.errors import InputError
from spharm_mech.mechanics.energy import ShellEnergy
from spharm_mech.mechanics.material import Material
from spharm_mech.mechanics.settings import SimulationConfig
from spharm_mech.mechanics.step_fields import (
    StepFields,
    solver_inputs,
    step_bending_target,
    step_energy,
)
from spharm_mech.sh.transform import SHGrid
from spharm_mech.surface.shape import SHShape

#: Format tag stored in ``solver_grid.npz`` (bump when keys change meaning).
SOLVER_GRID_FORMAT = "spharm-mech solver_grid v2"

#: Keys of ``solver_grid.npz`` and what they hold (also written into the file as ``keys``).
SOLVER_GRID_KEYS = {
    "format": "format tag, " + SOLVER_GRID_FORMAT,
    "theta": "(n_theta,) polar angles of the Gauss-Legendre nodes, radians, increasing",
    "phi": "(n_phi,) azimuths 2*pi*k/n_phi, radians",
    "weights": "(n_theta,) Gauss-Legendre weights in cos(theta) (sum 2)",
    "n_theta": "number of theta nodes",
    "n_phi": "number of phi nodes",
    "lmax": "SH degree of the grid's transforms (= the reference's Lmax)",
    "oversampling": "nodes per (Lmax+1) in theta the grid was sized with",
    "activity": "(n_theta, n_phi) activity a in [0, 1] the solver used (union of the events)",
    "layers": "(n_events, n_theta, n_phi) each event's map as used (clipped, mirrored)",
    "reference_mean_curvature": "(n_theta, n_phi) H of the reference on the grid, 1/um",
    "c_ref": "reference curvature C_ref, 1/um (before the events' gamma shares)",
    "c_ref_grid": "(n_theta, n_phi) C_ref per node (C_ref times the events' gamma shares)",
    "gammas": "(n_steps,) gamma of each step folder, in order (bisection steps included)",
    "preferred_curvature": "(n_steps, n_theta, n_phi) C0 of each step on the grid, 1/um",
    "curvature_spread": "(n_steps, n_theta, n_phi) t of each step, 1/um^2: bending density "
    "k_b*bending_scale/4*((H - C0)^2 + t)",
    "activity_edge": "'mixture' or 'linear' (how edge nodes combine the tissue they cover)",
    "bending_scale": "(n_theta, n_phi) multiplier of k_b",
    "stretch_scale": "(n_theta, n_phi) multiplier of mu and K",
    "young_modulus": "E, Pa",
    "poisson_ratio": "nu",
    "thickness": "h, um",
    "target_volume": "enclosed volume of the reference held fixed, um^3",
    "curvature_mode": "'paper' or 'additive' (C0 formula)",
    "mirror": "the reference is the sagittal mirror projection of the input",
    "legacy_stiffness": "the original code's stiffness handling was used",
    "stiffness_ratio": "lambda (bending stiffness ratio in the active region)",
    "stretch_ratio": "lambda_s (in-plane stiffness ratio in the active region)",
    "event_gamma_share": "(n_events,) gamma_e / gamma_last of each event (1: the step's gamma)",
    "event_stiffness_ratio": "(n_events,) lambda_e of each event",
    "keys": "(n_keys, 2) this table: key, description",
}

#: Names of the :class:`StepFields` attributes (keys of the same name in the file).
_STEP_FIELDS = tuple(f.name for f in dataclasses.fields(StepFields))


@dataclass(frozen=True)
class MechanicsProblem(StepFields):
    """The exact inputs of the γ-step minimisations (arrays on ``grid``).

    The per-node fields are those of :class:`~spharm_mech.mechanics.step_fields.StepFields`
    (activity, layers, C_ref and its grid, H0, stiffness scales, the events' γ shares and
    λ_e); besides them:

    Attributes
    ----------
    reference : SHShape
        Undeformed shape the steps deform (mirror projection when ``mirror``), µm.
    grid : SHGrid
        The solver's quadrature grid.
    gammas : (n_steps,) float
        γ of each step (the config's steps; after a run, of each step folder).
    preferred_curvatures, curvature_spreads : (n_steps, nθ, nφ) float
        C0 (1/µm) and the curvature spread t (1/µm²) per step; :meth:`bending_target_at`
        gives both at any γ.
    material : Material
    target_volume : float
        Volume of the reference (µm³), held fixed by the solver.
    curvature_mode : str
    mirror, legacy_stiffness : bool
    stiffness_ratio, stretch_ratio : float
        The config's λ and λ_s.
    """

    reference: SHShape
    grid: SHGrid
    gammas: NDArray[np.float64]
    preferred_curvatures: NDArray[np.float64]
    curvature_spreads: NDArray[np.float64]
    material: Material
    target_volume: float
    curvature_mode: str
    mirror: bool
    legacy_stiffness: bool
    stiffness_ratio: float
    stretch_ratio: float

    @property
    def n_steps(self) -> int:
        """Number of γ steps."""
        return int(self.gammas.size)

    def bending_target_at(self, gamma: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """C0 (1/µm) and the curvature spread t (1/µm²), each ``(nθ, nφ)``, at any γ
        (e.g. a bisection step's)."""
        return step_bending_target(self, gamma, self.curvature_mode)

    def for_steps(self, gammas) -> MechanicsProblem:
        """The same problem with C0 and t for the steps ``gammas`` ``(n,)`` (e.g. those run)."""
        gammas = np.asarray(gammas, dtype=float).reshape(-1)
        c0 = np.empty((gammas.size, *self.activity.shape))
        spread = np.empty_like(c0)
        for i, g in enumerate(gammas):
            c0[i], spread[i] = self.bending_target_at(g)
        return dataclasses.replace(
            self, gammas=gammas, preferred_curvatures=c0, curvature_spreads=spread
        )

    def energy(self, step: int) -> ShellEnergy:
        """The shell energy minimised at step ``step`` (index into :attr:`gammas`)."""
        return self.energy_with((self.preferred_curvatures[step], self.curvature_spreads[step]))

    def energy_at(self, gamma: float) -> ShellEnergy:
        """The shell energy minimised at γ = ``gamma``."""
        return self.energy_with(self.bending_target_at(gamma))

    def energy_with(self, target: tuple[NDArray[np.float64], NDArray[np.float64]]) -> ShellEnergy:
        """The shell energy with bending target ``(c0, spread)``, each ``(nθ, nφ)``."""
        return step_energy(
            self, self.reference.coeffs, self.material, self.grid, target, mirror=self.mirror
        )

    def save(self, path: str | os.PathLike) -> Path:
        """Write the arrays and the grid definition to ``path`` (``.npz``, atomically)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        grid = self.grid
        data = {
            "format": np.array(SOLVER_GRID_FORMAT),
            "theta": grid.theta,
            "phi": grid.phi,
            "weights": grid.weights,
            "n_theta": np.array(grid.n_theta),
            "n_phi": np.array(grid.n_phi),
            "lmax": np.array(grid.lmax),
            "oversampling": np.array(float(grid.oversampling)),
            "activity": self.activity,
            "layers": self.layers,
            "reference_mean_curvature": self.reference_mean_curvature,
            "c_ref": np.array(self.c_ref),
            "c_ref_grid": self.c_ref_grid,
            "gammas": self.gammas,
            "preferred_curvature": self.preferred_curvatures,
            "curvature_spread": self.curvature_spreads,
            "activity_edge": np.array(self.activity_edge),
            "bending_scale": self.bending_scale,
            "stretch_scale": self.stretch_scale,
            "young_modulus": np.array(self.material.young_modulus),
            "poisson_ratio": np.array(self.material.poisson_ratio),
            "thickness": np.array(self.material.thickness),
            "target_volume": np.array(self.target_volume),
            "curvature_mode": np.array(self.curvature_mode),
            "mirror": np.array(self.mirror),
            "legacy_stiffness": np.array(self.legacy_stiffness),
            "stiffness_ratio": np.array(self.stiffness_ratio),
            "stretch_ratio": np.array(self.stretch_ratio),
            "event_gamma_share": self.event_gamma_share,
            "event_stiffness_ratio": self.event_stiffness_ratio,
            "keys": np.array(list(SOLVER_GRID_KEYS.items())),
        }
        tmp = path.with_name(f".{path.name}.tmp{os.getpid()}.npz")
        np.savez(tmp, **data)  # uncompressed: exact float64, no pickles
        os.replace(tmp, path)
        return path


def build_problem(
    shape: SHShape,
    activity: NDArray[np.float64],
    config: SimulationConfig | None = None,
    events: Sequence | None = None,
) -> MechanicsProblem:
    """The solver's inputs from a canonical shape, its activity map(s) and a config.

    Parameters
    ----------
    shape : SHShape
        Undeformed shape in the canonical frame (µm); fields are kept (and mirror-projected
        with the coordinates when ``config.mirror``).
    activity : (nθ, nφ) or (E, nθ, nφ) float
        Activity on the shape's default grid (``shape.grid()``), one map or one per event;
        any real values (clipped to [0, 1]).
    config : SimulationConfig, optional
    events : sequence, optional
        One object per activity layer with ``gamma`` and ``stiffness_ratio`` attributes
        (None: the step's γ and ``config.stiffness_ratio``), as for
        :func:`~spharm_mech.mechanics.simulate.simulate`.

    Returns
    -------
    MechanicsProblem
    """
    config = config or SimulationConfig()
    # the same function simulate() uses, so the file holds exactly what the solver used
    inputs = solver_inputs(shape.copy(), activity, config, events)
    fields = inputs.fields
    return MechanicsProblem(
        **{name: getattr(fields, name) for name in _STEP_FIELDS},
        reference=inputs.reference,
        grid=inputs.grid,
        gammas=np.zeros(0),
        preferred_curvatures=np.zeros((0, *fields.activity.shape)),
        curvature_spreads=np.zeros((0, *fields.activity.shape)),
        material=config.material,
        target_volume=float(inputs.target_volume),
        curvature_mode=config.curvature_mode,
        mirror=bool(config.mirror),
        legacy_stiffness=bool(config.legacy_stiffness),
        stiffness_ratio=float(config.stiffness_ratio),
        stretch_ratio=float(config.stretch_ratio),
    ).for_steps(config.gamma_steps)


def load_problem(
    reference_path: str | os.PathLike, grid_path: str | os.PathLike
) -> MechanicsProblem:
    """A :class:`MechanicsProblem` from a run's ``reference.shp3`` and ``solver_grid.npz``.

    The grid is rebuilt from (lmax, n_theta, n_phi) and checked against the stored nodes
    and weights, so a file from a build with other quadrature rules is an error, not a
    silently different energy.

    Raises
    ------
    InputError
        Missing keys, another format, or a grid that does not match the stored nodes.
    """
    from spharm_mech.io.shp3 import read_shp3

    grid_path = Path(grid_path)
    reference = read_shp3(reference_path)
    try:
        with np.load(grid_path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except (OSError, ValueError) as exc:
        raise InputError(f"{grid_path}: not a readable .npz ({exc})") from None
    missing = sorted(set(SOLVER_GRID_KEYS) - set(data))
    if missing:
        raise InputError(f"{grid_path}: missing keys {missing}")
    if str(data["format"]) != SOLVER_GRID_FORMAT:
        raise InputError(
            f"{grid_path}: format {str(data['format'])!r}, expected {SOLVER_GRID_FORMAT!r}"
        )
    lmax, n_theta, n_phi = (int(data[k]) for k in ("lmax", "n_theta", "n_phi"))
    if lmax != reference.lmax:
        raise InputError(f"{grid_path}: lmax {lmax} but {reference_path} has L={reference.lmax}")
    grid = SHGrid(lmax, n_theta, n_phi, float(data["oversampling"]))
    for key, have in (("theta", grid.theta), ("phi", grid.phi), ("weights", grid.weights)):
        if data[key].shape != have.shape or not np.allclose(data[key], have, rtol=0, atol=1e-13):
            raise InputError(f"{grid_path}: {key} differs from the {n_theta}x{n_phi} GL grid")
    material = Material(
        young_modulus=float(data["young_modulus"]),
        poisson_ratio=float(data["poisson_ratio"]),
        thickness=float(data["thickness"]),
    )
    fields = {name: data[name] for name in _STEP_FIELDS}  # stored under their own names
    fields["c_ref"] = float(data["c_ref"])
    fields["activity_edge"] = str(data["activity_edge"])
    return MechanicsProblem(
        **fields,
        reference=reference,
        grid=grid,
        gammas=data["gammas"],
        preferred_curvatures=data["preferred_curvature"],
        curvature_spreads=data["curvature_spread"],
        material=material,
        target_volume=float(data["target_volume"]),
        curvature_mode=str(data["curvature_mode"]),
        mirror=bool(data["mirror"]),
        legacy_stiffness=bool(data["legacy_stiffness"]),
        stiffness_ratio=float(data["stiffness_ratio"]),
        stretch_ratio=float(data["stretch_ratio"]),
    )
