"""Material parameters of the shell (Methods, "Model parameters")."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Isotropic shell material.

    Parameters
    ----------
    young_modulus : float
        E (Pa). Paper: 100.
    poisson_ratio : float
        ν. Paper: 0.45.
    thickness : float
        h (µm). Paper: 0.5.
    """

    young_modulus: float = 100.0
    poisson_ratio: float = 0.45
    thickness: float = 0.5

    def __post_init__(self) -> None:
        if self.young_modulus <= 0 or self.thickness <= 0:
            raise ValueError("young_modulus and thickness must be > 0")
        if not -1.0 < self.poisson_ratio < 0.5:
            raise ValueError(f"poisson_ratio must be in (-1, 0.5), got {self.poisson_ratio}")

    @property
    def shear_modulus(self) -> float:
        """μ = E / (2(1 + ν)) (Pa)."""
        return self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def bulk_modulus(self) -> float:
        """K = E / (3(1 − 2ν)) (Pa)."""
        return self.young_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))

    @property
    def bending_modulus(self) -> float:
        """k_b = E h³ / (12(1 − ν²)) (Pa·µm³)."""
        e, nu, h = self.young_modulus, self.poisson_ratio, self.thickness
        return e * h**3 / (12.0 * (1.0 - nu * nu))
