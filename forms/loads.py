"""External loads as forms: gravity (a body force), distributed line loads, and the generalized
forces of point forces and point moments at material points (a moment on the section frame, on the tangent, or on
the spin of the whole gradient; docs/elastic_models.md, "Point moments")."""
from __future__ import annotations

import numpy as np
from skfem import LinearForm

from .field import gradient, inverse3, position


def gravity(section, rho: float, g) -> LinearForm:
    """Body force rho g: Q = int rho S^T g dV. Assemble with the reference field ``q0``."""
    g = tuple(float(c) for c in g)
    rule = [tuple(map(float, p)) for p in zip(*section.rule(4))]

    @LinearForm
    def form(v, w):
        out = 0.0
        for y, z, wa in rule:
            _, det = inverse3(gradient(w["q0"], y, z))
            rv = position(v, y, z)
            out = out + rho * wa * det * (g[0] * rv[0] + g[1] * rv[1] + g[2] * rv[2])
        return out

    return form


def line_load(q) -> LinearForm:
    """Dead load q (force per unit reference length) on the centre line: Q = int S(x, 0, 0)^T q dx."""
    q = tuple(float(c) for c in q)

    @LinearForm
    def form(v, w):
        return q[0] * v[0, 0] + q[1] * v[1, 0] + q[2] * v[2, 0]

    return form


def point_force_weights(N: np.ndarray, columns: np.ndarray, y: float, z: float) -> np.ndarray:
    """Weights (m, ns) of the ns scalar shape functions in r(x, y, z) = S e at a material point: the
    generalized force of a force F there is w_s F on the 3 coordinates of shape function s."""
    return N * np.array([1.0, y, z])[columns][None, :]


def point_moment(Mvec: np.ndarray, N: np.ndarray, dN: np.ndarray, columns: np.ndarray,
                 qe: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalized force (8, 3) and its Jacobian dQ/de (24, 24) of a moment M in global axes at a
    centre-line point: Q_s = 1/2 M x g_s with g_s = J^-T ghat_s the current spatial gradient of shape
    function s (Recuero et al. 2016): its virtual work is M . delta-theta with delta-theta the spin of the whole
    gradient F = [r_x r_y r_z], whose rotation carries about half the shear angle, so part of the couple acts on
    r_x. No model uses it by default any more (``section_moment``, ``tangent_moment``; docs/elastic_models.md).

    N, dN: (ns,) shape values and x-derivatives at the point (ns = 8, or 14 for the quintic element);
    qe: (ns, 3) element coordinates."""
    ns = N.shape[0]
    ghat = np.zeros((ns, 3))
    ghat[:, 0] = np.where(columns == 0, dN, 0.0)          # at y = z = 0 only r0' feeds d/dx
    ghat[columns == 1, 1] = N[columns == 1]
    ghat[columns == 2, 2] = N[columns == 2]
    J = qe.T @ ghat                                       # J[:, k] = sum_s q_s ghat_sk
    g = np.linalg.solve(J.T, ghat.T).T                    # rows g_s = J^-T ghat_s
    Q = 0.5 * np.cross(Mvec[None, :], g)
    # dg_s / dq_td = -g_t g_s[d]  =>  dQ_(s,c)/dq_(t,d) = -1/2 (M x g_t)_c g_s[d]
    Mg = np.cross(Mvec[None, :], g)                       # (t, c)
    dQ = -0.5 * np.einsum("tc,sd->sctd", Mg, g).reshape(3 * ns, 3 * ns)
    return Q, dQ


# ---- a moment on the rotation of the section frame ------------------------------------------------
def _moment_potential(inv):
    """φ = c_x·e_x + c_y·e_y + c_z·e_z of the polar frame (forms.structural) for constant vectors c_i, in the
    invariants (a, b, c, c_y·r_y, c_y·r_z, c_z·r_y, c_z·r_z, [r_y, r_z, c_x])."""
    from .structural import frame_scalars
    a, b, c, p_yy, p_yz, p_zy, p_zz, px = inv
    s, t, f = frame_scalars(a, b, c)
    return [px / s + f * ((b + s) * p_yy - c * p_yz) + f * ((a + s) * p_zz - c * p_zy)]


_POTENTIAL = (("dot", 0, 0), ("dot", 1, 1), ("dot", 0, 1), ("dot", 3, 0), ("dot", 3, 1), ("dot", 4, 0),
              ("dot", 4, 1), ("det", 0, 1, 2))


def section_spin(r_y: np.ndarray, r_z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The polar section frame A = [e_x e_y e_z] (3, 3) of the pair (r_y, r_z) and the exact first variation of
    its rotation, δθ = G [δr_y; δr_z] with G (3, 6), δe_i = δθ × e_i.

    From the variation of the polar factor Q = D S^-1/2 of D = [r_y r_z] (S = DᵀD, U = S^1/2, s = √det S,
    t = tr U = √(tr S + 2 s)): δQ = Q Ω + e_x e_xᵀ δD U^-1 with Ω = ω [[0, -1], [1, 0]] solving
    Ω U + U Ω = QᵀδD - δDᵀQ, which in 2-D gives ω tr U = e_z·δr_y - e_y·δr_z. Reading off δe_y = δθ × e_y,
    δe_z = δθ × e_z in the frame (α = a + s, β = b + s, c = r_y·r_z):

        δθ·e_x = (e_z·δr_y - e_y·δr_z) / t,
        δθ·e_y = e_x·(α δr_z - c δr_y) / (s t),
        δθ·e_z = -e_x·(β δr_y - c δr_z) / (s t).

    For an orthonormal pair (s = 1, t = 2) the twist is the mean of the two vectors' spins about e_x,
    δθ = w - ½ (w·e_x) e_x with w = e_y × δe_y + e_z × δe_z."""
    from .structural import section_frame
    A = section_frame(r_y, r_z)
    e_x, e_y, e_z = A.T
    a, b, c = r_y @ r_y, r_z @ r_z, r_y @ r_z
    s = np.sqrt(a * b - c * c)
    t = np.sqrt(a + b + 2.0 * s)
    G = (np.outer(e_x, np.concatenate([e_z, -e_y])) / t
         + np.outer(e_y, np.concatenate([-c * e_x, (a + s) * e_x])) / (s * t)
         + np.outer(e_z, np.concatenate([-(b + s) * e_x, c * e_x])) / (s * t))
    return A, G


def section_rows(N: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """B (2, ns): the rows that give (r_y, r_z) = B qe at a centre-line point from the shape values N (ns,) there
    (columns: ``scalar_columns`` of the family; the functions of column 1 interpolate r_y, of column 2 r_z)."""
    B = np.zeros((2, N.shape[0]))
    B[0, columns == 1] = N[columns == 1]
    B[1, columns == 2] = N[columns == 2]
    return B


def _section_moment(Mvec: np.ndarray, B: np.ndarray, qe: np.ndarray, jacobian: bool):
    """(Q (ns, 3), J (3 ns, 3 ns) or None, G (3, 6)) of ``section_moment`` on the rows B (``section_rows``), with
    the spin matrix G of the point (``tangent_moment`` adds the turn of its moment through G)."""
    ns = B.shape[1]
    r_y, r_z = B @ qe
    A, G = section_spin(r_y, r_z)
    F = (G.T @ Mvec).reshape(2, 3)                        # forces on r_y and r_z
    Q = B.T @ F
    if not jacobian:
        return Q, None, G
    from .structural import pack_measures
    cvec = 0.5 * np.cross(Mvec[None, :], A.T)             # c_i = ½ M × e_i (rows x, y, z)
    X = np.concatenate([[r_y, r_z], cvec])[None]          # (1, 5, 3): r_y, r_z, c_x, c_y, c_z
    P = pack_measures(X, _POTENTIAL, _moment_potential, 2)
    H = P.hessian(np.ones((1, 1)))[0, :2, :, :2, :].reshape(6, 6)
    Ga = G.T                                              # (6, 3) rows G_a
    H = H + 0.5 * np.einsum("k,abk->ab", Mvec, np.cross(Ga[None, :, :], Ga[:, None, :]))
    # (G_b × G_a) at [a, b]: np.cross(Ga[None, :], Ga[:, None]) [a, b] = G_b × G_a
    J = np.einsum("is,icjd,jt->sctd", B, H.reshape(2, 3, 2, 3), B).reshape(3 * ns, 3 * ns)
    return Q, J, G


def section_moment(Mvec: np.ndarray, N: np.ndarray, columns: np.ndarray,
                   qe: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Generalized force (ns, 3) and its exact Jacobian dQ/de (3 ns, 3 ns) (None for ``jacobian=False``) of a dead
    moment M (global axes) at a centre-line point that works on the rotation of the polar section frame of
    (r_y, r_z) there: δW = M·δθ with δθ = G [δr_y; δr_z] (``section_spin``), so Q_(r_y, r_z) = Gᵀ M, spread on the
    shape functions of r_y and r_z at the point (N: (ns,) values there; columns: scalar_columns of the family).

    Jacobian. With ∂e_i/∂X_a = G_a × e_i (X = (r_y, r_z), G_a the columns of G), Q_a = M·G_a =
    ½ Σ_i (M × e_i)·∂e_i/∂X_a = ∂φ/∂X_a at c_i = ½ M × e_i held fixed, φ = Σ_i c_i·e_i(X); so
    ∂Q_a/∂X_b = ∂²φ/∂X_a∂X_b + ½ Σ_i (M × ∂e_i/∂X_b)·∂e_i/∂X_a = ∂²φ/∂X_a∂X_b + ½ M·(G_b × G_a). The Hessian of φ
    is exact (forms.jet on the frame's rotation invariants); the Jacobian is not symmetric (a dead moment is
    not conservative in 3-D)."""
    Q, J, _ = _section_moment(np.asarray(Mvec, dtype=float), section_rows(N, columns), qe, jacobian)
    return Q, J


def tangent_moment(Mvec: np.ndarray, N: np.ndarray, dN: np.ndarray, columns: np.ndarray,
                   qe: np.ndarray, jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Generalized force (ns, 3) and exact Jacobian (3 ns, 3 ns) (None for ``jacobian=False``) of a dead moment M
    at a centre-line point of a beam whose section is tied to the tangent t = r_x / |r_x| (the Euler-Bernoulli
    variant): bending works on the turn of the tangent, the torque on the section's spin about t,

        δW = M·(t × δt) + (M·t) t·δθ_s,      δθ_s = G [δr_y; δr_z] (``section_spin``).

    In a rigid rotation δθ both parts together give M·(δθ - (δθ·t) t) + (M·t)(δθ·t) = M·δθ exactly, whether
    or not the section normal e_x lies on t. The first part is ``forms.cable.point_moment`` on r_x; the second is
    ``section_moment`` with the moment m = (M·t) t, plus its dependence on r_x through t:
    ∂m/∂r_x = (t Mᵀ + (M·t) I)(I - t tᵀ) / |r_x|."""
    from . import cable
    Mvec = np.asarray(Mvec, dtype=float)
    dNc = np.where(columns == 0, dN, 0.0)                 # at y = z = 0 only r0' feeds r_x
    Q1, J1 = cable.point_moment(Mvec, dNc, qe)
    a = dNc @ qe
    la = np.linalg.norm(a)
    t = a / la
    mt = float(np.dot(Mvec, t))
    B = section_rows(N, columns)
    Q2, J2, G = _section_moment(mt * t, B, qe, jacobian)
    if not jacobian:
        return Q1 + Q2, None
    ns = N.shape[0]
    GB = np.einsum("is,ick->sck", B, G.T.reshape(2, 3, 3))             # ∂Q2_(s,c) / ∂m_k
    Dm = (np.outer(t, Mvec) + mt * np.eye(3)) @ (np.eye(3) - np.outer(t, t)) / la
    J3 = np.einsum("sck,kd,t->sctd", GB, Dm, dNc).reshape(3 * ns, 3 * ns)
    return Q1 + Q2, J1 + J2 + J3
