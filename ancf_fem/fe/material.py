"""Isotropic linear-elastic material of a beam: E, nu (or G) and rho."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validate import finite_positive  # noqa: F401  (also re-exported: ancf_fem.fe.material.finite_positive)


@dataclass(frozen=True)
class Material:
    """Isotropic material. Give ``E`` and one of ``nu`` or ``G``; ``rho`` is the mass density.

    ``nu`` must lie in (-1, 0.5); ``G`` defaults to E / (2 (1 + nu)).
    """

    E: float
    nu: float | None = None
    rho: float = 1.0
    G: float | None = None

    def __post_init__(self) -> None:
        E = finite_positive("E", self.E)
        rho = finite_positive("rho", self.rho)
        nu, G = self.nu, self.G
        if nu is None and G is None:
            nu = 0.0
        if G is not None:
            G = finite_positive("G", G)
            if nu is None:
                nu = E / (2.0 * G) - 1.0
        try:
            nu_f = float(nu)
        except (TypeError, ValueError):
            raise ValueError(f"nu must be a number in (-1, 0.5), got {nu!r}") from None
        if not math.isfinite(nu_f) or not (-1.0 < nu_f < 0.5):
            raise ValueError(f"nu must lie in (-1, 0.5), got {nu!r}")
        if G is None:
            G = E / (2.0 * (1.0 + nu_f))
        elif self.nu is not None and abs(G - E / (2.0 * (1.0 + nu_f))) > 1e-9 * G:
            raise ValueError(f"G = {G!r} contradicts E and nu (isotropy needs G = E / (2 (1 + nu)) = "
                             f"{E / (2.0 * (1.0 + nu_f))!r}); give nu or G, not both")
        object.__setattr__(self, "E", E)
        object.__setattr__(self, "rho", rho)
        object.__setattr__(self, "nu", nu_f)
        object.__setattr__(self, "G", G)

    @property
    def lame(self) -> tuple[float, float]:
        """Lame constants (lambda, mu)."""
        lam = self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))
        return lam, self.E / (2.0 * (1.0 + self.nu))

    def elasticity(self) -> np.ndarray:
        """Full isotropic elasticity matrix (6, 6) in Voigt order xx, yy, zz, yz, xz, xy
        (engineering shear strains)."""
        lam, mu = self.lame
        D = np.zeros((6, 6))
        D[:3, :3] = lam
        D[[0, 1, 2], [0, 1, 2]] += 2.0 * mu
        D[[3, 4, 5], [3, 4, 5]] = mu
        return D
