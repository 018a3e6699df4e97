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

Torsion (``torsion="saint-venant"``, the default). The linear section field carries no warping, so its
transverse shears are exactly linear in the section coordinates p = (y, z) (REMEDIES.md section 2):
gamma = (gamma_xy, gamma_xz) = gamma_c + H p with the shear gradient H = d gamma / d p (2 x 2), whose
entries for a straight reference are the dot products b_y = r_y'.r_y, c_y = r_z'.r_y, b_z = r_y'.r_z,
c_z = r_z'.r_z. The section integral of k G gamma^2 / 2 holds ``1/2 k G tr(H P H^T)``, P = int p p^T dA,
which in uniform torsion (H = tau [[0, -1], [1, 0]]) is k G I_p tau^2 / 2: the torsional stiffness of a
warping-free section, 26 G J for a 10:1 rectangle. Split H = S + W into its symmetric part S (the section's
stretch rates b_y, c_z and the rate sigma = (b_z + c_y) / 2 = (r_y.r_z)' / 2 of its in-plane shear) and its
skew part W, tau = (b_z - c_y) / 2 the twist rate. St. Venant's warping relieves exactly the twist part:
free warping turns G I_p tau^2 into G J tau^2 (Timoshenko & Goodier, Theory of Elasticity, sec. 101-104;
J <= I_p by the minimum property of the warping function), while a section-distortion rate S has no warping
to relieve it. The energy therefore takes, per unit length,

    1/2 G [tr(S P S^T) + J tau^2]   in place of   1/2 k G tr(H P H^T)                             (T1)

(k stays on the mean shears gamma_c only, where it belongs: Cowper's factor corrects the parabolic shear
distribution of a transverse force, not a linear shear field). For a rectangle tr(S P S^T) = I_z b_y^2 +
I_y c_z^2 + I_p sigma^2, i.e. REMEDIES' "J tau^2 + I_p sigma^2"; the tau-sigma coupling 2 (I_z - I_y) tau
sigma of the section field is dropped with the I_p tau^2 part (keeping it with J would make the form
indefinite for flat sections). (T1) is a positive definite quadratic form in the four entries of H.

H is measured objectively and for any reference: it is the derivative at the centre line of the Green
strain's shears, d/dp (C_xy, C_xz) with C = F^T F, F = J J0^-1 R0, which is exactly zero in the stress-free
reference (F = R0 for all p), built from dot products of the field's vectors only (rigid motions leave it
unchanged) and linear in the element's Gram matrix, so the correction folds into the kernel's reference
tensor X (``kernel.build_gradient_set``). The correction is applied at the axial points with the centre-
line weight det J0 dx and subtracts the section-field term 1/2 k G tr(H P_r H^T) with P_r the second moments
of the section rule that integrates it: for a straight reference the subtraction is exact, for a curved one
the point rule's twist energy differs from it by O((h / R)^2) (the odd terms of det J0 in p cancel on a
symmetric section). ``torsion="section-field"`` keeps the plain continuum energy above (Chrono's
ChElementBeamANCF_3243 physics).
"""
from __future__ import annotations

import numpy as np
from skfem import BilinearForm, LinearForm, Functional

from .field import gradient, inverse3, reference_map

VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))
#: torsion models of the continuum energy: eq. (T1) of the module docstring, or the bare section field
TORSION_MODELS = ("saint-venant", "section-field")


def check_torsion(torsion: str) -> str:
    if torsion not in TORSION_MODELS:
        raise ValueError(f"torsion must be one of {TORSION_MODELS}, got {torsion!r}")
    return torsion


def torsion_coefficients(material, section, shear_correction: bool = True, section_degree: int = 4) -> np.ndarray:
    """The matrix A (4, 4) of the torsion correction density 1/2 h^T A h, h = (H_yy, H_yz, H_zy, H_zz) the shear
    gradient H[i, j] = d gamma_i / d p_j (i: gamma_xy, gamma_xz; j: y, z): (T1) minus the section field's
    1/2 k G tr(H P_r H^T). P uses the section's exact second moments, P_r the section rule's own (equal when the
    rule is exact to degree 2)."""
    G = material.G
    k = section.shear_factor(material.nu) if shear_correction else 1.0
    P = np.array([[section.moment(2, 0), section.moment(1, 1)], [section.moment(1, 1), section.moment(0, 2)]])
    y, z, w = (np.asarray(a, float) for a in section.rule(section_degree))
    Pr = np.array([[w @ (y * y), w @ (y * z)], [w @ (y * z), w @ (z * z)]])
    J = section.torsion_constant

    def density(h):
        H = h.reshape(2, 2)
        S = 0.5 * (H + H.T)
        tau = 0.5 * (H[1, 0] - H[0, 1])
        return 0.5 * G * (np.trace(S @ P @ S.T) + J * tau * tau - k * np.trace(H @ Pr @ H.T))

    E = np.eye(4)
    A = np.empty((4, 4))
    for i in range(4):               # exact polarization of a quadratic form
        for j in range(4):
            A[i, j] = density(E[i] + E[j]) - density(E[i]) - density(E[j]) if i != j else 2.0 * density(E[i])
    return A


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
def section_points(kind: str, section, degree: int = 4) -> list[tuple[float, float, float]]:
    """The points (y, z, weight) of an integration set: the section rule exact to ``degree`` for a 'section'
    set, the centre line carrying the area for an 'axial' one (``elasticity_sets``)."""
    if kind == "section":
        return [(float(y), float(z), float(w)) for y, z, w in zip(*section.rule(degree))]
    return [(0.0, 0.0, float(section.area))]


def _strain_and_variation(J, dJ, T):
    F = np.einsum("ik...,kj...->ij...", J, T)
    dF = np.einsum("ik...,kj...->ij...", dJ, T)
    Fm, dFm = np.moveaxis(F, (0, 1), (-2, -1)), np.moveaxis(dF, (0, 1), (-2, -1))
    dC = np.einsum("...kK,...kL->...KL", dFm, Fm)
    dC = dC + np.swapaxes(dC, -1, -2)
    deps = np.stack([dC[..., i, j] for i, j in VOIGT], axis=-1)
    deps[..., :3] *= 0.5
    return Fm, dFm, deps


def _mul(A, B):
    return np.einsum("ik...,kj...->ij...", A, B)


def shear_gradient_frames(q0):
    """T = J0^-1 R0 at the centre line, its derivatives dT/dy, dT/dz (each (3, 3, ...)) and det J0 there."""
    T, det = reference_map(q0, 0.0, 0.0)
    J00 = gradient(q0, 0.0, 0.0)
    J0inv, _ = inverse3(J00)
    dT = [-_mul(J0inv, _mul(gradient(q0, 1.0, 0.0) - J00, T)), -_mul(J0inv, _mul(gradient(q0, 0.0, 1.0) - J00, T))]
    return T, dT, det


def shear_gradient_field(u, T, dT):
    """F = J T at the centre line and its derivatives (dF/dy, dF/dz) for a field or basis function u."""
    J = gradient(u, 0.0, 0.0)
    return _mul(J, T), [_mul(gradient(u, 1.0, 0.0) - J, T) + _mul(J, dT[0]),
                        _mul(gradient(u, 0.0, 1.0) - J, T) + _mul(J, dT[1])]


def shear_gradient_bilinear(F1, dF1, F2, dF2) -> np.ndarray:
    """b(1, 2) (4, ...), symmetric, with h = b(F, F) / 2 the shear gradient d/dp_j (C_0K), K = 1, 2 (order
    (K, j) = (1, y), (1, z), (2, y), (2, z)): its first variation is b(F, dF), its second b(dF_u, dF_v)."""
    out = []
    for K in (1, 2):
        for j in (0, 1):
            out.append(np.sum(dF1[j][:, 0] * F2[:, K] + F1[:, 0] * dF2[j][:, K]
                              + dF2[j][:, 0] * F1[:, K] + F2[:, 0] * dF1[j][:, K], axis=0))
    return np.stack(out)


def continuum_forms(material, section, poisson_remedy: bool = True, shear_correction: bool = True,
                    section_degree: int = 4, torsion: str = "saint-venant"):
    """scikit-fem forms of the continuum energy: (energy Functional, residual LinearForm dU/de,
    tangent BilinearForm d2U/de2). Assemble with ``q`` (current) and ``q0`` (reference) interpolated
    fields, e.g. ``asm(residual, basis, q=basis.interpolate(q), q0=basis.interpolate(q0))``.
    ``torsion``: "saint-venant" adds the correction (T1) of the module docstring at the axial points."""
    sets = elasticity_sets(material, section, poisson_remedy, shear_correction)
    A = (torsion_coefficients(material, section, shear_correction, section_degree)
         if check_torsion(torsion) == "saint-venant" else None)

    def twist(w, *tests):
        """det J0, h and the pieces b needs for the fields q and the given test functions."""
        T, dT, det = shear_gradient_frames(w["q0"])
        F, dF = shear_gradient_field(w["q"], T, dT)
        return det, F, dF, [shear_gradient_field(t, T, dT) for t in tests]

    def points():
        for kind, D in sets:
            for y, z, wa in section_points(kind, section, section_degree):
                yield D, float(y), float(z), float(wa)

    @Functional
    def energy(w):
        out = 0.0
        for D, y, z, wa in points():
            T, det = reference_map(w["q0"], y, z)
            F = np.moveaxis(np.einsum("ik...,kj...->ij...", gradient(w["q"], y, z), T), (0, 1), (-2, -1))
            eps = strain_voigt(F)
            out = out + 0.5 * wa * det * np.einsum("...a,ab,...b->...", eps, D, eps)
        if A is not None:
            det, F, dF, _ = twist(w)
            h = 0.5 * shear_gradient_bilinear(F, dF, F, dF)
            out = out + 0.5 * det * np.einsum("a...,ab,b...->...", h, A, h)
        return out

    @LinearForm
    def residual(v, w):
        out = 0.0
        for D, y, z, wa in points():
            T, det = reference_map(w["q0"], y, z)
            F, _, deps = _strain_and_variation(gradient(w["q"], y, z), gradient(v, y, z), T)
            sig = strain_voigt(F) @ D
            out = out + wa * det * np.sum(sig * deps, axis=-1)
        if A is not None:
            det, F, dF, [(Fv, dFv)] = twist(w, v)
            h = 0.5 * shear_gradient_bilinear(F, dF, F, dF)
            out = out + det * np.einsum("a...,ab,b...->...", shear_gradient_bilinear(F, dF, Fv, dFv), A, h)
        return out

    @BilinearForm
    def tangent(u, v, w):
        out = 0.0
        for D, y, z, wa in points():
            T, det = reference_map(w["q0"], y, z)
            J = gradient(w["q"], y, z)
            F, dFu, du = _strain_and_variation(J, gradient(u, y, z), T)
            _, dFv, dv = _strain_and_variation(J, gradient(v, y, z), T)
            S = stress_tensor(strain_voigt(F) @ D)
            geo = np.einsum("...kK,...KL,...kL->...", dFu, S, dFv)
            out = out + wa * det * (np.einsum("...a,ab,...b->...", du, D, dv) + geo)
        if A is not None:
            det, F, dF, [(Fu, dFu), (Fv, dFv)] = twist(w, u, v)
            h = 0.5 * shear_gradient_bilinear(F, dF, F, dF)
            hu, hv = shear_gradient_bilinear(F, dF, Fu, dFu), shear_gradient_bilinear(F, dF, Fv, dFv)
            out = out + det * (np.einsum("a...,ab,b...->...", hu, A, hv)
                               + np.einsum("a...,ab,b...->...", shear_gradient_bilinear(Fu, dFu, Fv, dFv), A, h))
        return out

    return energy, residual, tangent
