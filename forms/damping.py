"""Kelvin-Voigt strain-rate damping as a scikit-fem form: the viscous stress eta D E_dot of the continuum energy's
integration sets, whose virtual work dE . (eta D E_dot) vanishes under any rigid motion (E_dot = 0 there)."""
from __future__ import annotations

import numpy as np
from skfem import Functional, LinearForm

from .continuum import (VOIGT, check_torsion, elasticity_sets, shear_gradient_bilinear, shear_gradient_field,
                        section_points, shear_gradient_frames, torsion_coefficients)
from .field import gradient, reference_map


def _voigt_rate(F: np.ndarray, dF: np.ndarray) -> np.ndarray:
    """Voigt form (engineering shears) of the first variation of E = (F^T F - I)/2 along dF; F, dF (..., 3, 3)."""
    dC = np.einsum("...kK,...kL->...KL", dF, F)
    dC = dC + np.swapaxes(dC, -1, -2)
    out = np.stack([dC[..., i, j] for i, j in VOIGT], axis=-1)
    out[..., :3] *= 0.5
    return out


def kelvin_voigt(material, section, eta: float, poisson_remedy: bool = True,
                 shear_correction: bool = True, torsion: str = "saint-venant") -> tuple[LinearForm, Functional]:
    """(force LinearForm, dissipation-power Functional) of the viscous law S_v = eta D E_dot, with D the
    elasticity of each integration set of ``forms.continuum`` (so eta is a retardation time in seconds).
    Assemble with fields ``q`` (state), ``qdot`` (rate) and ``q0`` (reference):
    ``asm(force, basis, q=basis.interpolate(q), qdot=basis.interpolate(v), q0=basis.interpolate(q0))``."""
    eta = float(eta)
    sets = elasticity_sets(material, section, poisson_remedy, shear_correction)
    # the torsion correction (T1) of forms.continuum acts on the rate of the shear gradient alike
    A = torsion_coefficients(material, section, shear_correction) if check_torsion(torsion) == "saint-venant" else None

    def twist(w, test=None):
        T, dT, det = shear_gradient_frames(w["q0"])
        F, dF = shear_gradient_field(w["q"], T, dT)
        hdot = shear_gradient_bilinear(F, dF, *shear_gradient_field(w["qdot"], T, dT))
        dh = None if test is None else shear_gradient_bilinear(F, dF, *shear_gradient_field(test, T, dT))
        return det, hdot, dh
    points = [(D, y, z, wa) for kind, D in sets for y, z, wa in section_points(kind, section)]

    def frames(w, y, z):
        T, det = reference_map(w["q0"], y, z)
        F = np.einsum("ik...,kj...->ij...", gradient(w["q"], y, z), T)
        Fdot = np.einsum("ik...,kj...->ij...", gradient(w["qdot"], y, z), T)
        move = lambda a: np.moveaxis(a, (0, 1), (-2, -1))  # noqa: E731
        return T, det, move(F), _voigt_rate(move(F), move(Fdot))

    @LinearForm
    def force(u, w):
        out = 0.0
        for D, y, z, wa in points:
            T, det, F, edot = frames(w, y, z)
            dF = np.moveaxis(np.einsum("ik...,kj...->ij...", gradient(u, y, z), T), (0, 1), (-2, -1))
            out = out + eta * wa * det * np.sum((edot @ D) * _voigt_rate(F, dF), axis=-1)
        if A is not None:
            det, hdot, dh = twist(w, u)
            out = out + eta * det * np.einsum("a...,ab,b...->...", dh, A, hdot)
        return out

    @Functional
    def power(w):
        out = 0.0
        for D, y, z, wa in points:
            _, det, _, edot = frames(w, y, z)
            out = out + eta * wa * det * np.einsum("...a,ab,...b->...", edot, D, edot)
        if A is not None:
            det, hdot, _ = twist(w)
            out = out + eta * det * np.einsum("a...,ab,b...->...", hdot, A, hdot)
        return out

    return force, power
