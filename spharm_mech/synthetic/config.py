"""The ``synthetic`` config block: parameters of the embedded synthetic embryo.

Here, next to :func:`~spharm_mech.synthetic.embryo.synthetic_embryo`, whose keyword
defaults are these (one source); :mod:`spharm_mech.stages.config` names it as the block's
dataclass. Import-light (no numpy): the command-line parser reads it.
"""

from __future__ import annotations

from dataclasses import dataclass

from spharm_mech.errors import InputError


@dataclass(frozen=True)
class SyntheticConfig:
    """The ``synthetic`` block: the embedded synthetic embryo.

    Attributes
    ----------
    lmax : int
        SH degree of the true outline and gene fields.
    n_nuclei : int
        Target number of nuclei (the result has ~97 % of it).
    seed : int
        Random seed: same seed, identical nuclei and outputs.
    noise : float
        SD of the additive noise on nucleus gene values (clipped to [0, 1]).
    point_noise : float
        SD of the gaussian noise added to each nucleus coordinate, µm (seeded by
        ``seed``; 0: the points lie on the true surface).
    """

    lmax: int = 36
    n_nuclei: int = 6000
    seed: int = 0
    noise: float = 0.03
    point_noise: float = 0.0

    def __post_init__(self) -> None:
        if not self.point_noise >= 0:
            raise InputError(f"point_noise (--noise) must be >= 0 um, got {self.point_noise!r}")
