"""Mass matrix of the element, M = int rho S^T S dV (paper eq. 24), split as in eq. 26 into the
centre-line (translational) part and the rotary-inertia part of the section vectors."""
from __future__ import annotations

import numpy as np
from skfem import BilinearForm

from .field import gradient, inverse3


def section_inertia(q0, section, rho: float) -> np.ndarray:
    """m_ij = rho int phi_i phi_j det J0 dA with phi = (1, y, z), at every quadrature point:
    (3, 3, nel, nq) from the reference field q0 (a scikit-fem field with value [r0 | r_y | r_z]).

    With r = r0 + y r_y + z r_z (eq. 3) the kinetic energy density per unit length is
    1/2 sum_ij m_ij rdot_i . rdot_j: m_00 = rho A is the centre-line term of eq. 26, the rest its
    rotary-inertia term (first moments vanish on a straight centroidal beam, and det J0 = 1 there)."""
    out = 0.0
    for y, z, wa in zip(*section.rule(4)):
        _, det = inverse3(gradient(q0, float(y), float(z)))
        phi = np.array([1.0, y, z])
        out = out + rho * wa * np.outer(phi, phi)[:, :, None, None] * det[None, None]
    return out


def mass(section=None, rho: float | None = None, translational: bool = True, rotary: bool = True) -> BilinearForm:
    """Mass form (eq. 24) reading the section inertia ``m`` (see ``section_inertia``) from the form
    parameters: ``asm(mass(), basis, inertia=section_inertia(q0, section, rho))``.
    ``translational``: the first term of eq. 26; ``rotary``: the rest (rotary inertia)."""

    @BilinearForm
    def form(u, v, w):
        m = w["inertia"]
        out = 0.0
        for i in range(3):
            for j in range(3):
                if (i == 0 and j == 0 and translational) or ((i or j) and rotary):
                    out = out + m[i, j] * np.sum(u[:, i] * v[:, j], axis=0)
        return out

    return form


def mass_blocks(N: np.ndarray, columns: np.ndarray, inertia: np.ndarray, dx: np.ndarray,
                translational: bool = True, rotary: bool = True) -> np.ndarray:
    """The element mass matrices of ``mass`` (eq. 24) on the scalar shape functions, Mhat (nel, ns, ns), with
    M_e = Mhat_e x I3 on the element coordinates ordered (s, component): the same quadrature as the scikit-fem
    form, done as one contraction instead of one kernel call per pair of basis functions.

    A basis function of the element is a scalar shape function N_s in column col_s of [r0 | r_y | r_z] times a unit
    vector, so the form's integrand sum_ij m_ij u[:, i]·v[:, j] is m_(col_s, col_t) N_s N_t δ_cd (eq. 26's terms
    picked by ``translational`` and ``rotary`` as in ``mass``). N: (ns, nel, nq) shape values at the axial points,
    columns: (ns,) ``scalar_columns``, inertia: (3, 3, nel, nq) ``section_inertia``, dx: (nel, nq) the axial
    weights times the element Jacobian."""
    m = np.array(inertia, dtype=float, copy=True)
    if not translational:
        m[0, 0] = 0.0
    if not rotary:
        keep = m[0, 0].copy()
        m[:] = 0.0
        m[0, 0] = keep
    mc = m[columns][:, columns]                           # (ns, ns, nel, nq): m_(col_s, col_t)
    # N_s N_t first and elementwise products only: the blocks come out exactly symmetric, as the form's
    # (the stiff section modes of an eigen solve see an asymmetry of round-off size)
    return np.moveaxis((mc * (N[:, None] * N[None, :]) * dx).sum(axis=-1), -1, 0)
