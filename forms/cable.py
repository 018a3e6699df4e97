"""The gradient-deficient ANCF cable (Gerstmayr & Shabana 2006, Nonlinear Dyn. 45:109-130; nodal r, r_x) as
scikit-fem forms: its elastic energy with residual and tangent, mass, gravity and line loads, and the generalized
force of a point moment. The readable definition; ``ancf_fem.energy.cable`` is the vectorized hot path, tested equal.

Strain measures, with a = r_x = dr/dx and b = r_xx on the straight reference (x the reference arc length, so that
|r_x| = 1 there) -- the elastic-line measures of Gerstmayr & Shabana, written as those of an extensible
Kirchhoff rod (axial stretch and the bending part of the rod's curvature; Simo 1985 without shear and torsion):

    axial strain  eps   = |a| - 1                                   (Biot/engineering strain, conjugate N = EA eps)
    curvature     kappa = a x b / |a|^2 = t x dt/dx,  t = a / |a|   (eq. K)

kappa is the rotation rate of the tangent per unit reference length: |kappa| = |a x b| / |a|^2, i.e. the Frenet
curvature |a x b| / |a|^3 times the stretch |a|; it is work-conjugate to the bending moment m = EI kappa (a moment
M does virtual work M . (t x delta t) = M . (a x delta a) / |a|^2, see ``point_moment``) and perpendicular to t, so
a rotation about the cable's own axis strains nothing (the cable has no torsion). The energy per reference length

    W = EA/2 eps^2 + EI/2 kappa . kappa                           (eq. W)

is invariant under rigid motions (eps, |kappa| are) and zero on the straight reference; the bending stiffness EI is
one number (isotropic section, EI_y = EI_z: without a section frame the cable cannot tell two bending planes apart).

Derivatives used by the forms (delta: a variation of (a, b); c = a x b, A = a . a):

    d eps      = a . da / |a|
    d2 eps     = (da . ea) / |a| - (a . da)(a . ea) / |a|^3
    d kappa    = (da x b + a x db) / A - 2 kappa (a . da) / A
    d2 kappa   = (da x eb + ea x db) / A - 2 [(ea x b + a x eb)(a . da) + (da x b + a x db)(a . ea)] / A^2
                 - 2 c (da . ea) / A^2 + 8 c (a . da)(a . ea) / A^3
"""
from __future__ import annotations

import numpy as np
from skfem import BilinearForm, Functional, LinearForm


def _cross(u, v):
    return np.cross(u, v, axis=0)


def _dot(u, v):
    return np.sum(u * v, axis=0)


def strains(a, b):
    """(eps, kappa) of eq. K from a = r_x, b = r_xx of shape (3, ...): eps (...), kappa (3, ...)."""
    A = _dot(a, a)
    return np.sqrt(A) - 1.0, _cross(a, b) / A


def _d_eps(a, da):
    return _dot(a, da) / np.sqrt(_dot(a, a))


def _d_kappa(a, b, da, db):
    A = _dot(a, a)
    kappa = _cross(a, b) / A
    return (_cross(da, b) + _cross(a, db)) / A - 2.0 * kappa * _dot(a, da) / A


def _d2_eps(a, da, ea):
    la = np.sqrt(_dot(a, a))
    return _dot(da, ea) / la - _dot(a, da) * _dot(a, ea) / la**3


def _d2_kappa(a, b, da, db, ea, eb):
    A = _dot(a, a)
    c = _cross(a, b)
    ad, ae = _dot(a, da), _dot(a, ea)
    return ((_cross(da, eb) + _cross(ea, db)) / A
            - 2.0 * ((_cross(ea, b) + _cross(a, eb)) * ad + (_cross(da, b) + _cross(a, db)) * ae) / A**2
            - 2.0 * c * _dot(da, ea) / A**2 + 8.0 * c * ad * ae / A**3)


def _slopes(u):
    """(r_x, r_xx) of a cable field or basis function (value r0 (3,), grad (3, 1), hess (3, 1, 1))."""
    return u.grad[:, 0], u.hess[:, 0, 0]


def cable_forms(EA: float, EI: float) -> tuple[Functional, LinearForm, BilinearForm]:
    """Energy (eq. W), residual (its first variation) and tangent (its second) for ``asm(..., q=basis.interpolate(q))``."""
    EA, EI = float(EA), float(EI)

    @Functional
    def energy(w):
        eps, kappa = strains(*_slopes(w["q"]))
        return 0.5 * EA * eps**2 + 0.5 * EI * _dot(kappa, kappa)

    @LinearForm
    def residual(v, w):
        a, b = _slopes(w["q"])
        da, db = _slopes(v)
        eps, kappa = strains(a, b)
        return EA * eps * _d_eps(a, da) + EI * _dot(kappa, _d_kappa(a, b, da, db))

    @BilinearForm
    def stiffness(u, v, w):
        a, b = _slopes(w["q"])
        da, db = _slopes(v)
        ea, eb = _slopes(u)
        eps, kappa = strains(a, b)
        return (EA * (_d_eps(a, da) * _d_eps(a, ea) + eps * _d2_eps(a, da, ea))
                + EI * (_dot(_d_kappa(a, b, da, db), _d_kappa(a, b, ea, eb))
                        + _dot(kappa, _d2_kappa(a, b, da, db, ea, eb))))

    return energy, residual, stiffness


def mass(rho_area: float) -> BilinearForm:
    """Mass form rho A int S^T S dx: the centre line's translational inertia only (the cable has no rotary inertia;
    its closed form is ``hermite_mass``)."""
    m = float(rho_area)

    @BilinearForm
    def form(u, v, w):
        return m * _dot(u, v)

    return form


def hermite_mass(length: float) -> np.ndarray:
    """int_0^l h_i h_j dx of the four cubic Hermite functions (value A, slope A, value B, slope B), (4, 4): the
    classical consistent mass of a cubic beam element, l / 420 [[156, 22 l, 54, -13 l], ...]."""
    return hermite_masses([float(length)])[0]


def hermite_masses(lengths) -> np.ndarray:
    """``hermite_mass`` of every length at once (m, 4, 4), entry by entry the same operations (the squares as Python
    floats, as there): one array expression for a mesh instead of one small array per element length."""
    l = np.asarray(lengths, dtype=float)
    l2 = np.array([v**2 for v in l.tolist()])
    c = np.empty((l.size, 4, 4))
    c[:, 0, 0] = c[:, 2, 2] = 156.0
    c[:, 0, 2] = c[:, 2, 0] = 54.0
    c[:, 0, 1] = c[:, 1, 0] = 22 * l
    c[:, 2, 3] = c[:, 3, 2] = -22 * l
    c[:, 0, 3] = c[:, 3, 0] = -13 * l
    c[:, 1, 2] = c[:, 2, 1] = 13 * l
    c[:, 1, 1] = c[:, 3, 3] = 4 * l2
    c[:, 1, 3] = c[:, 3, 1] = -3 * l2
    return (l / 420.0)[:, None, None] * c


def body_load(force_per_length) -> LinearForm:
    """A dead load per reference length on the centre line, int S^T f dx: gravity (f = rho A g) or a line load."""
    f = tuple(float(c) for c in force_per_length)

    @LinearForm
    def form(v, w):
        return f[0] * v[0] + f[1] * v[1] + f[2] * v[2]

    return form


def point_moment(Mvec: np.ndarray, dN: np.ndarray, qe: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalized force (ns, 3) and its Jacobian dQ/de (3 ns, 3 ns) of a dead moment M (global axes) at a point
    with slope functions dN (ns,) (the x-derivatives of the scalar shape functions there), qe (ns, 3).

    The cable has no rotation coordinates; the tangent t = a / |a| (a = r_x) turns by delta-theta = t x delta t
    = a x delta a / |a|^2 (its part along t, a spin about the axis, is not a motion of the cable), so a moment does
    the virtual work M . (a x delta a) / |a|^2 = (M x a) / |a|^2 . delta a, and with a = sum_s dN_s q_s

        Q_s = dN_s f,   f = (M x a) / |a|^2,
        dQ_(s,c) / dq_(t,d) = dN_s dN_t df_c/da_d,   df/da = [M]x / |a|^2 - 2 (M x a) a^T / |a|^4,

    [M]x the cross-product matrix (M x v = [M]x v). The moment component along t does no work (no torsion), and in
    3D a dead moment acting on a direction is not conservative: df/da is not symmetric in general."""
    a = dN @ qe
    A = float(a @ a)
    Mx = np.array([[0.0, -Mvec[2], Mvec[1]], [Mvec[2], 0.0, -Mvec[0]], [-Mvec[1], Mvec[0], 0.0]])
    f = (Mx @ a) / A
    J = Mx / A - (2.0 / A) * np.outer(f, a)
    Q = np.outer(dN, f)
    ns = dN.size           # dQ[s, c, t, d] = dN_s dN_t J_cd, by broadcasting (einsum's set-up costs more here)
    dQ = (np.outer(dN, dN)[:, None, :, None] * J[None, :, None, :]).reshape(3 * ns, 3 * ns)
    return Q, dQ
