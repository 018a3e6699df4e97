"""Compiled (numba) form of the structural model's heaviest step: per point, the Hessian over the point's vectors,
H = Jᵀ M J + Σ_k w_k ∂²I_k/∂X² (invariants I, their Jacobian J, forms/structural.py), mapped to the element
coordinates, K_e += (A ⊗ I3)ᵀ H (A ⊗ I3), in one loop without temporaries. The numpy path
(forms.structural.PointMeasures.hessian and ancf_fem.energy.structural._to_element) stays the reference:
tests/test_structural_timoshenko.py compares the two. Used when numba imports; ``ANCF_NO_NUMBA=1`` turns it off."""
from __future__ import annotations

import functools
import os

import numpy as np

try:
    if os.environ.get("ANCF_NO_NUMBA"):
        raise ImportError("disabled by ANCF_NO_NUMBA")
    import numba
except ImportError:          # the numpy reference path runs instead
    numba = None

AVAILABLE = numba is not None


@functools.lru_cache(maxsize=None)
def spec_array(spec) -> np.ndarray:
    """Invariant specification as integers (nI, 4): kind (0 dot, 1 triple product), i, j, k (cached: the specs
    are the module constants of forms.structural, asked for on every tangent; read-only)."""
    out = np.array([(0 if s[0] == "dot" else 1, s[1], s[2], s[3] if len(s) > 3 else -1) for s in spec],
                   dtype=np.int64)
    out.setflags(write=False)
    return out


if AVAILABLE:
    @numba.njit(cache=True)
    def _eps_block(H, p, q, v, sign):
        # H[3p + a, 3q + b] += sign ε_abr v_r, and its transpose
        e = np.zeros((3, 3))
        e[0, 1] = v[2]
        e[1, 2] = v[0]
        e[2, 0] = v[1]
        e[1, 0] = -v[2]
        e[2, 1] = -v[0]
        e[0, 2] = -v[1]
        for a in range(3):
            for b in range(3):
                H[3 * p + a, 3 * q + b] += sign * e[a, b]
                H[3 * q + b, 3 * p + a] += sign * e[a, b]

    @numba.njit(cache=True)
    def _element_hessians(J, M, w, X, spec, A, nel, npt):
        """J (N, nI, nX), M (N, nI, nI), w (N, nI), X (N, nv, 3), A (N, nv, ns); points p = e * npt + i."""
        N, nI, nX = J.shape
        nv, ns = A.shape[1], A.shape[2]
        K = np.zeros((nel, 3 * ns, 3 * ns))
        H = np.zeros((nX, nX))
        MJ = np.zeros((nI, nX))
        T = np.zeros((ns, 3, nv, 3))
        for pt in range(N):
            e = pt // npt
            # Jᵀ M J
            for a in range(nI):
                for x in range(nX):
                    acc = 0.0
                    for b in range(nI):
                        acc += M[pt, a, b] * J[pt, b, x]
                    MJ[a, x] = acc
            for x in range(nX):
                for y in range(nX):
                    acc = 0.0
                    for a in range(nI):
                        acc += J[pt, a, x] * MJ[a, y]
                    H[x, y] = acc
            # curvature of the invariants
            for k in range(nI):
                wk = w[pt, k]
                if wk == 0.0:
                    continue
                i, j, z = spec[k, 1], spec[k, 2], spec[k, 3]
                if spec[k, 0] == 0:
                    for c in range(3):
                        H[3 * i + c, 3 * j + c] += wk
                        H[3 * j + c, 3 * i + c] += wk
                else:
                    _eps_block(H, i, j, wk * X[pt, z], 1.0)
                    _eps_block(H, j, z, wk * X[pt, i], 1.0)
                    _eps_block(H, i, z, wk * X[pt, j], -1.0)
            # (A ⊗ I3)ᵀ H (A ⊗ I3)
            for s in range(ns):
                for c in range(3):
                    for l in range(nv):
                        for d in range(3):
                            acc = 0.0
                            for k in range(nv):
                                acc += A[pt, k, s] * H[3 * k + c, 3 * l + d]
                            T[s, c, l, d] = acc
            for s in range(ns):
                for c in range(3):
                    for t in range(ns):
                        for d in range(3):
                            acc = 0.0
                            for l in range(nv):
                                acc += T[s, c, l, d] * A[pt, l, t]
                            K[e, 3 * s + c, 3 * t + d] += acc
        return K


def element_hessians(P, c: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Σ_points (A ⊗ I3)ᵀ [Σ_m c_m ∂²m/∂X²] (A ⊗ I3) (nel, 3 ns, 3 ns) for PointMeasures P of points (nel, npt)
    and weights c (nel * npt, nm); A (nel, npt, nv, ns)."""
    nel, npt, nv, ns = A.shape
    M, w = P.hessian_parts(c)
    n, nI = P.J.shape[:2]
    return _element_hessians(np.ascontiguousarray(P.J.reshape(n, nI, -1)), M, w, np.ascontiguousarray(P.X),
                             spec_array(P.spec), np.ascontiguousarray(A.reshape(n, nv, ns)), nel, npt)
