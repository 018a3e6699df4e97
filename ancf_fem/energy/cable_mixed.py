"""Compiled (numba) change of the cable's tangent by the mixed-integration-point method (``CableEnergy.mixed``;
Magisano, Leonetti & Garcea 2017, CMAME 313:986): per point, the initial-stress matrix G(X; ds) of the stress change
ds = D (e(X_p) + B(X_p) dX - e(X)) (the stresses of the linearized strain at the previous iterate X_p = X - dX
against those of the strain reached; X_p another state for a predicted start), mapped to the element coordinates, K_e += w (S x I3)^T G (S x I3).

The formulas are those of ``ancf_fem.energy.cable`` (strain measures e = (eps, kappa), eps = |a| - 1,
kappa = a x b / A, A = a . a; their linearization B dX = (a . da / |a|, (da x b + a x db) / A - 2 kappa (a . da) / A);
G(N, m) with P = -[m]x, c = a x b:

    G = [N (I - a a^T / A) / |a| - 2 (m.c) I / A^2 + 8 (m.c) a a^T / A^3,  P / A;  P^T / A, 0] - (h g^T + g h^T) / A^2,
    g = (P b, P^T a),  h = (2 a, 0)),

written out per point; the numpy path (``CableEnergy.mixed`` with ``compiled = False``) is the reference
(tests/test_newton.py compares the two)."""
from __future__ import annotations

import numpy as np

from .compiled import AVAILABLE, numba

if AVAILABLE:
    from .cable_kernel import evaluate_into as _evaluate

    @numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
    def _change(qe, qp, dq, S1, S2, w, EA, EI, K):                    # pragma: no cover (compiled)
        nel, nq = S1.shape[0], S1.shape[1]
        a = np.empty(3)
        b = np.empty(3)
        ap = np.empty(3)
        bp = np.empty(3)
        da = np.empty(3)
        db = np.empty(3)
        G = np.empty((6, 6))
        g = np.empty(6)
        h = np.empty(6)
        T = np.empty((4, 3, 6))
        P = np.empty((3, 3))
        for e in range(nel):
            for p in range(nq):
                for c in range(3):
                    a[c] = b[c] = ap[c] = bp[c] = da[c] = db[c] = 0.0
                    for s in range(4):
                        d1, d2 = S1[e, p, s], S2[e, p, s]
                        x, y, z = qe[e, 3 * s + c], qp[e, 3 * s + c], dq[e, 3 * s + c]
                        a[c] += d1 * x
                        b[c] += d2 * x
                        ap[c] += d1 * y
                        bp[c] += d2 * y
                        da[c] += d1 * z
                        db[c] += d2 * z
                A = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
                Ap = ap[0] * ap[0] + ap[1] * ap[1] + ap[2] * ap[2]
                la, lap = np.sqrt(A), np.sqrt(Ap)
                ada = ap[0] * da[0] + ap[1] * da[1] + ap[2] * da[2]
                # the strains at X and the linearized strains at X_p
                cx = a[1] * b[2] - a[2] * b[1]
                cy = a[2] * b[0] - a[0] * b[2]
                cz = a[0] * b[1] - a[1] * b[0]
                kpx = (ap[1] * bp[2] - ap[2] * bp[1]) / Ap
                kpy = (ap[2] * bp[0] - ap[0] * bp[2]) / Ap
                kpz = (ap[0] * bp[1] - ap[1] * bp[0]) / Ap
                lx = kpx + ((da[1] * bp[2] - da[2] * bp[1]) + (ap[1] * db[2] - ap[2] * db[1])) / Ap - 2.0 * kpx * ada / Ap
                ly = kpy + ((da[2] * bp[0] - da[0] * bp[2]) + (ap[2] * db[0] - ap[0] * db[2])) / Ap - 2.0 * kpy * ada / Ap
                lz = kpz + ((da[0] * bp[1] - da[1] * bp[0]) + (ap[0] * db[1] - ap[1] * db[0])) / Ap - 2.0 * kpz * ada / Ap
                wp = w[e, p]
                N = wp * EA * ((lap - 1.0 + ada / lap) - (la - 1.0))
                mx = wp * EI * (lx - cx / A)
                my = wp * EI * (ly - cy / A)
                mz = wp * EI * (lz - cz / A)
                mc = mx * cx + my * cy + mz * cz
                # G(N, m): P = -[m]x, P[i, j] x_j = -(m x x)_i
                for i in range(6):
                    for j in range(6):
                        G[i, j] = 0.0
                for i in range(3):
                    for j in range(3):
                        aa = a[i] * a[j]
                        G[i, j] = N / la * ((1.0 if i == j else 0.0) - aa / A) + 8.0 * mc * aa / A ** 3
                    G[i, i] -= 2.0 * mc / A ** 2
                P[0, 0], P[0, 1], P[0, 2] = 0.0, mz, -my
                P[1, 0], P[1, 1], P[1, 2] = -mz, 0.0, mx
                P[2, 0], P[2, 1], P[2, 2] = my, -mx, 0.0
                for i in range(3):
                    for j in range(3):
                        G[i, 3 + j] = P[i, j] / A
                        G[3 + j, i] = P[i, j] / A
                for i in range(3):
                    g[i] = P[i, 0] * b[0] + P[i, 1] * b[1] + P[i, 2] * b[2]
                    g[3 + i] = P[0, i] * a[0] + P[1, i] * a[1] + P[2, i] * a[2]
                    h[i] = 2.0 * a[i]
                    h[3 + i] = 0.0
                for i in range(6):
                    for j in range(6):
                        G[i, j] -= (h[i] * g[j] + g[i] * h[j]) / A ** 2
                # K_e += (S x I3)^T G (S x I3): rows k = 0 (slope, S1) and 1 (curvature, S2)
                for s in range(4):
                    d1, d2 = S1[e, p, s], S2[e, p, s]
                    for c in range(3):
                        for j in range(6):
                            T[s, c, j] = d1 * G[c, j] + d2 * G[3 + c, j]
                for s in range(4):
                    for c in range(3):
                        for t in range(4):
                            d1, d2 = S1[e, p, t], S2[e, p, t]
                            for d in range(3):
                                K[e, 3 * s + c, 3 * t + d] += T[s, c, d] * d1 + T[s, c, 3 + d] * d2

    @numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
    def _mixed(qe, qp, dq, S1, S2, w, EA, EI, U, R, K):                 # pragma: no cover (compiled)
        # the plain energy, gradient and tangent, then the change added into the same K: one compiled call
        # order as an int64, not the literal 2: a literal is another type, a second compile of the kernel
        _evaluate(qe, S1, S2, w, EA, EI, np.int64(2), U, R, K)
        _change(qe, qp, dq, S1, S2, w, EA, EI, K)


def change(qe: np.ndarray, qp: np.ndarray, dq: np.ndarray, S1: np.ndarray, S2: np.ndarray, w: np.ndarray,
           EA: float, EI: float) -> np.ndarray:
    """The mixed tangent's change (nel, 12, 12) at qe, with the stresses of the linearized strain at qp along dq
    (qp = qe - dq after a correction; module docstring); S1, S2 (nel, nq, 4) the slope and curvature rows, w
    (nel, nq) the weights (as ``cable_kernel.evaluate``)."""
    K = np.zeros((qe.shape[0], 12, 12))
    _change(np.ascontiguousarray(qe, dtype=float), np.ascontiguousarray(qp, dtype=float),
            np.ascontiguousarray(dq, dtype=float), S1, S2, w, float(EA), float(EI), K)
    return K


def mixed(qe: np.ndarray, qp: np.ndarray, dq: np.ndarray, S1: np.ndarray, S2: np.ndarray, w: np.ndarray,
          EA: float, EI: float):
    """(U (nel,), dU/dqe (nel, 12), the mixed tangent (nel, 12, 12)) in one compiled call: ``cable_kernel.evaluate``
    at qe with the change of ``change`` summed into its tangent (the same arithmetic; the change's terms are added
    point by point to the plain tangent instead of to zero, so the two agree to round-off)."""
    nel = qe.shape[0]
    U, R, K = np.zeros(nel), np.zeros((nel, 12)), np.zeros((nel, 12, 12))
    _mixed(np.ascontiguousarray(qe, dtype=float), np.ascontiguousarray(qp, dtype=float),
           np.ascontiguousarray(dq, dtype=float), S1, S2, w, float(EA), float(EI), U, R, K)
    return U, R, K
