"""External loads as forms: gravity (a body force), distributed line loads, and the generalized
forces of point forces and point moments at material points."""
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
    function s (its virtual work is M . delta-theta, delta-theta the spin of the section).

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
