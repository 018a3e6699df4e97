"""Compiled (numba) cable energy (ancf_fem.energy.cable, eq. W there): energy, gradient and exact Hessian of all
elements in one pass over all their points, without numpy temporaries. The numpy evaluation
(``CableEnergy.__call__`` with ``compiled = False``) stays the reference: tests/test_cable_kernel.py compares the
two. Used when numba imports; ``ANCF_NO_NUMBA=1`` selects the numpy path.

The same chain rule as the numpy path, written out per point. With a = r_x, b = r_xx at the point, d1_s, d2_s the
slope and curvature values of the four Hermite functions there (element length folded in) and the invariants
A = a.a, B = b.b, C = a.b,

    W = EA/2 (sqrt(A) - 1)^2 + EI/2 (B/A - C^2/A^2),
    dW/dq_s = W_A u_A,s + W_B u_B,s + W_C u_C,s,      u_A,s = 2 a d1_s, u_B,s = 2 b d2_s, u_C,s = b d1_s + a d2_s,
    d2W/dq_s dq_t = sum_ij W_ij u_i,s u_j,t^T + (2 W_A d1_s d1_t + 2 W_B d2_s d2_t + W_C (d1_s d2_t + d2_s d1_t)) I3,

weighted by the Gauss weight and summed over the element's points. Why compiled: at the element counts where the
cable is chosen (a few to a few dozen elements) the numpy path spends its time in the fixed cost of its ~60 array
operations per call (about 0.2 ms at 11 elements, benchmarks/RESULTS.md profiles), not in arithmetic; a Newton
iteration of the cable then costs a few times the linear solve instead of ten times it."""
from __future__ import annotations

import numpy as np

from .compiled import AVAILABLE, numba

if AVAILABLE:
    # error_model "numpy": a zero slope gives inf / nan like the numpy path (Newton's line search rejects it)
    @numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")
    def _evaluate(qe, S1, S2, w, EA, EI, order, U, R, K):      # pragma: no cover (compiled)
        nel, nq = S1.shape[0], S1.shape[1]
        a = np.empty(3)
        b = np.empty(3)
        u = np.empty((3, 4, 3))         # u[i, s, c]: i = A, B, C
        y = np.empty((3, 4, 3))         # y[i, t, d] = sum_j W_ij u[j, t, d]
        Wm = np.empty((3, 3))
        for e in range(nel):
            for p in range(nq):
                for c in range(3):
                    a[c] = 0.0
                    b[c] = 0.0
                    for s in range(4):
                        a[c] += S1[e, p, s] * qe[e, 3 * s + c]
                        b[c] += S2[e, p, s] * qe[e, 3 * s + c]
                A = a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
                B = b[0] * b[0] + b[1] * b[1] + b[2] * b[2]
                C = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
                la = np.sqrt(A)
                iA = 1.0 / A
                wp = w[e, p]
                U[e] += wp * 0.5 * (EA * (la - 1.0) ** 2 + EI * (B * iA - C * C * iA * iA))
                if order < 1:
                    continue
                WA = wp * (0.5 * EA * (1.0 - 1.0 / la) + 0.5 * EI * (-B * iA * iA + 2.0 * C * C * iA ** 3))
                WB = wp * 0.5 * EI * iA
                WC = -wp * EI * C * iA * iA
                for s in range(4):
                    d1, d2 = S1[e, p, s], S2[e, p, s]
                    for c in range(3):
                        u[0, s, c] = 2.0 * a[c] * d1
                        u[1, s, c] = 2.0 * b[c] * d2
                        u[2, s, c] = b[c] * d1 + a[c] * d2
                        R[e, 3 * s + c] += WA * u[0, s, c] + WB * u[1, s, c] + WC * u[2, s, c]
                if order < 2:
                    continue
                Wm[0, 0] = wp * (0.25 * EA * iA / la + 0.5 * EI * (2.0 * B * iA ** 3 - 6.0 * C * C * iA ** 4))
                Wm[0, 1] = Wm[1, 0] = -wp * 0.5 * EI * iA * iA
                Wm[0, 2] = Wm[2, 0] = wp * 2.0 * EI * C * iA ** 3
                Wm[1, 1] = 0.0
                Wm[1, 2] = Wm[2, 1] = 0.0
                Wm[2, 2] = -wp * EI * iA * iA
                for i in range(3):
                    for t in range(4):
                        for d in range(3):
                            y[i, t, d] = Wm[i, 0] * u[0, t, d] + Wm[i, 1] * u[1, t, d] + Wm[i, 2] * u[2, t, d]
                for s in range(4):
                    d1s, d2s = S1[e, p, s], S2[e, p, s]
                    for t in range(s, 4):
                        d1t, d2t = S1[e, p, t], S2[e, p, t]
                        diag = 2.0 * WA * d1s * d1t + 2.0 * WB * d2s * d2t + WC * (d1s * d2t + d2s * d1t)
                        for c in range(3):
                            for d in range(3):
                                v = u[0, s, c] * y[0, t, d] + u[1, s, c] * y[1, t, d] + u[2, s, c] * y[2, t, d]
                                if c == d:
                                    v += diag
                                K[e, 3 * s + c, 3 * t + d] += v
            if order >= 2:                                        # the lower triangle by symmetry (exactly)
                for i in range(12):
                    for j in range(i + 1, 12):
                        K[e, j, i] = K[e, i, j]

    #: the compiled pass itself, adding into U, R, K (the fused mixed tangent of ``cable_mixed`` calls it)
    evaluate_into = _evaluate


def evaluate(qe: np.ndarray, S1: np.ndarray, S2: np.ndarray, w: np.ndarray, EA: float, EI: float, order: int):
    """(U (nel,), dU/dqe (nel, 12) or None, d2U/dqe2 (nel, 12, 12) or None) of the cable energy: qe (nel, 12),
    S1, S2 (nel, nq, 4) the slope and curvature values of the Hermite functions at the points, w (nel, nq) the
    Gauss weights times the element lengths."""
    nel = qe.shape[0]
    U = np.zeros(nel)
    R = np.zeros((nel, 12)) if order >= 1 else np.zeros((0, 12))
    K = np.zeros((nel, 12, 12)) if order >= 2 else np.zeros((0, 12, 12))
    _evaluate(np.ascontiguousarray(qe, dtype=float), S1, S2, w, float(EA), float(EI), int(order), U, R, K)
    return U, (R if order >= 1 else None), (K if order >= 2 else None)
