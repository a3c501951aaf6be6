"""Parameters of the analysis stages: the single source of their defaults.

One frozen dataclass per block of the workflow's configuration (``analysis``,
``observations``, ``compare``, ``symmetry``), as :class:`~spharm_mech.fit.config.ReconstructConfig`
is for ``reconstruct``. The command line builds its options' defaults from these, the
analysis functions take theirs from the module constants below, and
``tests/test_defaults_once.py`` checks that the workflow schema states the same values.

Import-light on purpose (no numpy): the command-line parser reads it.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Minutes from the undeformed shape to the simulated step (velocity = displacement / dt).
DEFAULT_DT = 10.0
#: Bootstrap resamples of the comparisons' confidence intervals.
DEFAULT_N_BOOT = 200


@dataclass(frozen=True)
class PredictConfig:
    """The workflow's ``analysis`` block: predicted fields of a simulated step.

    Attributes
    ----------
    dt : float
        Minutes the simulated step spans (velocity = displacement / dt, µm/min).
    level : int
        Icosphere level of the predicted-fields table and figures (5: 10,242 vertices).
    """

    dt: float = DEFAULT_DT
    level: int = 5


@dataclass(frozen=True)
class ObservationsConfig:
    """The ``observations`` block: synthetic tracks and cells from a known deformed shape.

    Attributes
    ----------
    n_tracks, n_cells : int
        Tracked cells (times 0, 5, 10 min) and segmented cells.
    noise : float
        SD of the position noise, µm.
    cell_noise : float
        Relative noise on the cell semi-axes.
    seed : int
        Random seed (cells use ``seed + 1``).
    """

    n_tracks: int = 300
    n_cells: int = 1000
    noise: float = 0.5
    cell_noise: float = 0.05
    seed: int = 0


@dataclass(frozen=True)
class CompareConfig:
    """The ``compare`` block: predictions vs tracked (and segmented) cells.

    Attributes
    ----------
    t0, t1 : float
        Time points of the tracks compared (minutes, or frames).
    use_frames : bool or None
        True: t0/t1 are frames; None: frames only if the tracks have no times.
    minutes_per_unit : float or None
        Minutes per time unit (or frame) of the tracks (None: as the file says, else 1).
    max_distance : float
        Farthest an observation may be from the surface, µm.
    n_boot : int
        Bootstrap resamples of the confidence intervals.
    seed : int
        Bootstrap seed.
    """

    t0: float = 0.0
    t1: float = 10.0
    use_frames: bool | None = None
    minutes_per_unit: float | None = None
    max_distance: float = 20.0
    n_boot: int = DEFAULT_N_BOOT
    seed: int = 0


#: The keys of :class:`CompareConfig` that the cell comparison uses.
CELL_COMPARE_KEYS = ("max_distance", "n_boot", "seed")


@dataclass(frozen=True)
class SymmetryConfig:
    """The ``symmetry`` block's study parameters (paper Fig. 4).

    The block's ``enabled`` and ``scenario`` keys choose whether and with which
    scenario's mechanics the workflow runs the study; they are not parameters of it.

    Attributes
    ----------
    replicates : int
        Perturbed replicates per outline (paper: 6).
    lmax : int
        SH degree of the study's outlines.
    perturbation : float
        SD of the seeded random coefficient perturbation, µm.
    symmetric_activity : bool
        Mirror the activity map a-p for the a-p symmetric outlines.
    seed : int
        Base seed of the perturbations.
    """

    replicates: int = 6
    lmax: int = 8
    perturbation: float = 0.5
    symmetric_activity: bool = True
    seed: int = 0


#: Keys of the workflow's ``symmetry`` block that select the study, not parameters of it.
SYMMETRY_WORKFLOW_KEYS = {"enabled": True, "scenario": None}

__all__ = [
    "CELL_COMPARE_KEYS",
    "DEFAULT_DT",
    "DEFAULT_N_BOOT",
    "SYMMETRY_WORKFLOW_KEYS",
    "CompareConfig",
    "ObservationsConfig",
    "PredictConfig",
    "SymmetryConfig",
]
