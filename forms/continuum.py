"""Continuum-mechanics elastic energy: Green-Lagrange strain, St. Venant-Kirchhoff material in beam
axes, with the Poisson-locking remedy of "enhanced continuum mechanics" and Timoshenko shear factors.

The strain is measured in the reference section frame R0 = [t_s, n_s, b_s] of the axial point
(eqs. 5-7 at the reference state), so the shear factors act on the transverse shears:

    F = J J0^-1 R0,   E = (F^T F - I) / 2,   W = 1/2 eps^T D eps   (Voigt xx, yy, zz, yz, xz, xy,
                                                                  engineering shears),
    U = sum over integration sets  int  W dV,   dV = det(J0) dx dy dz.

The elasticity matrix is split (Nachbagauer, Gruber & Gerstmayr 2013): D0 = diag(E, E, E, G, kG, kG)
integrated over the section and the Poisson block Dv = D - diag(E, E, E, G, G, G) on the centre line
only, which removes Poisson locking of the linear section field.  Without the remedy the full
isotropic D (with k on the transverse shears) is integrated over the section.
"""
from __future__ import annotations

import numpy as np
from skfem import BilinearForm, LinearForm, Functional

from .field import gradient, inverse3, section_triad

VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def elasticity_sets(material, section, poisson_remedy: bool = True,
                    shear_correction: bool = True) -> list[tuple[str, np.ndarray]]:
    """The integration sets of the continuum energy: a list of ("section" | "centreline", D (6, 6))."""
    E, G = material.E, material.G
    k = section.shear_factor(material.nu) if shear_correction else 1.0
    if poisson_remedy:
        D0 = np.diag([E, E, E, G, k * G, k * G])
        Dv = material.elasticity()
        Dv[:3, :3] -= np.diag([E, E, E])
        Dv[3:, 3:] = 0.0
        sets = [("section", D0)]
        if np.any(Dv != 0.0):
            sets.append(("centreline", Dv))
        return sets
    D = material.elasticity()
    D[4, 4] *= k
    D[5, 5] *= k
    return [("section", D)]


def strain_voigt(F: np.ndarray) -> np.ndarray:
    """Green-Lagrange strain in Voigt form (engineering shears) from F (..., 3, 3); shape (..., 6)."""
    C = np.einsum("...kK,...kL->...KL", F, F)
    eps = np.stack([C[..., i, j] for i, j in VOIGT], axis=-1)
    eps[..., :3] -= 1.0
    eps[..., :3] *= 0.5
    return eps


def stress_tensor(sig: np.ndarray) -> np.ndarray:
    """Second Piola-Kirchhoff stress (..., 3, 3) from its Voigt form (..., 6)."""
    S = np.empty(sig.shape[:-1] + (3, 3))
    for v, (i, j) in enumerate(VOIGT):
        S[..., i, j] = sig[..., v]
        S[..., j, i] = sig[..., v]
    return S


# ---- readable definition with scikit-fem forms (the test oracle) -----------------------------------
def _points(kind: str, section, degree: int = 4):
    if kind == "section":
        return zip(*section.rule(degree))
    return [(0.0, 0.0, section.area)]


def _frames(q0, y, z):
    """T = J0^-1 R0 (3, 3, ...) and det J0 at a section point of the reference field q0."""
    J0 = gradient(q0, y, z)
    R0 = section_triad(q0[:, 1], q0[:, 2])
    J0inv, det = inverse3(J0)
    return np.einsum("ik...,kj...->ij...", J0inv, R0), det


def _strain_and_variation(J, dJ, T):
    F = np.einsum("ik...,kj...->ij...", J, T)
    dF = np.einsum("ik...,kj...->ij...", dJ, T)
    Fm, dFm = np.moveaxis(F, (0, 1), (-2, -1)), np.moveaxis(dF, (0, 1), (-2, -1))
    dC = np.einsum("...kK,...kL->...KL", dFm, Fm)
    dC = dC + np.swapaxes(dC, -1, -2)
    deps = np.stack([dC[..., i, j] for i, j in VOIGT], axis=-1)
    deps[..., :3] *= 0.5
    return Fm, dFm, deps


def continuum_forms(material, section, poisson_remedy: bool = True, shear_correction: bool = True,
                    section_degree: int = 4):
    """scikit-fem forms of the continuum energy: (energy Functional, residual LinearForm dU/de,
    tangent BilinearForm d2U/de2). Assemble with ``q`` (current) and ``q0`` (reference) interpolated
    fields, e.g. ``asm(residual, basis, q=basis.interpolate(q), q0=basis.interpolate(q0))``."""
    sets = elasticity_sets(material, section, poisson_remedy, shear_correction)

    def points():
        for kind, D in sets:
            for y, z, wa in _points(kind, section, section_degree):
                yield D, float(y), float(z), float(wa)

    @Functional
    def energy(w):
        out = 0.0
        for D, y, z, wa in points():
            T, det = _frames(w["q0"], y, z)
            F = np.moveaxis(np.einsum("ik...,kj...->ij...", gradient(w["q"], y, z), T), (0, 1), (-2, -1))
            eps = strain_voigt(F)
            out = out + 0.5 * wa * det * np.einsum("...a,ab,...b->...", eps, D, eps)
        return out

    @LinearForm
    def residual(v, w):
        out = 0.0
        for D, y, z, wa in points():
            T, det = _frames(w["q0"], y, z)
            F, _, deps = _strain_and_variation(gradient(w["q"], y, z), gradient(v, y, z), T)
            sig = strain_voigt(F) @ D
            out = out + wa * det * np.sum(sig * deps, axis=-1)
        return out

    @BilinearForm
    def tangent(u, v, w):
        out = 0.0
        for D, y, z, wa in points():
            T, det = _frames(w["q0"], y, z)
            J = gradient(w["q"], y, z)
            F, dFu, du = _strain_and_variation(J, gradient(u, y, z), T)
            _, dFv, dv = _strain_and_variation(J, gradient(v, y, z), T)
            S = stress_tensor(strain_voigt(F) @ D)
            geo = np.einsum("...kK,...KL,...kL->...", dFu, S, dFv)
            out = out + wa * det * (np.einsum("...a,ab,...b->...", du, D, dv) + geo)
        return out

    return energy, residual, tangent
