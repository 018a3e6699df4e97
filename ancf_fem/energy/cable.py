"""Vectorized hot path of the cable element (``forms.cable``, eqs. K and W there): energy, residual, exact tangent,
initial-stress matrix and section forces of all elements at once, and the display frame of the tubes.

At an axial point the field gives X = (a, b) = (r_x, r_xx) = (S x I3) Q, S (2, 4) the slope and curvature rows of
the four Hermite functions, Q (4, 3) the element coordinates. With the strains e = (eps, kappa) (4,) and their
derivatives B = de/dX (4, 6),

    U = sum_p w_p (EA eps^2 + EI kappa.kappa) / 2,       dU/dX = B^T D e,       D = diag(EA, EI, EI, EI),
    d2U/dX2 = B^T D B + G(D e),                           G(s) = s_0 d2eps/dX2 + s_1..3 . d2kappa/dX2,

and the initial-stress matrix of the stress that the linearized strain of an increment u carries is G(D B u)
(the classical matrix of linear buckling, REMEDIES.md section 3). In the notation of ``forms.cable`` (c = a x b,
A = a . a, P x . y = m . (x x y), i.e. P = -[m]x):

    B_eps   = [a / |a|, 0],      B_kappa = [-[b]x / A - 2 kappa a^T / A,  [a]x / A],
    G(N, m) = N [(I - a a^T / A) / |a|, 0; 0, 0] + [P_aa, P / A; P^T / A, 0] - (h g^T + g h^T) / A^2,
    P_aa    = -2 (m.c) I / A^2 + 8 (m.c) a a^T / A^3,   g = (P b, P^T a),  h = (2 a, 0).

Everything is batched over elements and points (no loop over elements); element matrices are two batched matrix
products per point. Integration: the model's axial Gauss rule (5 points by default: exact to degree 9, which covers
the degree-8 polynomial (r_x . r_x)^2 of the Green-strain part of eps^2 and the degree-6 numerator |r_x x r_xx|^2
of kappa^2; a cubic Hermite element needs no reduced rule for rank: the free element's tangent has exactly the
five zero eigenvalues of its rigid motions, see tests/test_cable.py).
"""
from __future__ import annotations

from functools import cached_property

import numpy as np

from . import cable_kernel, cable_mixed

from ..fe.geometry import perpendicular
from ..fe.rotations import skew


class CableEnergy:
    """Element evaluator of the cable energy of one beam (the evaluator interface of the element family):
    ``ev(qe, order)``, ``ev.section_forces(qe, xi)``, ``ev.stress_matrix(qe, ue)``; qe (nel, 12).

    The hot path (``__call__``) writes W of eq. W in the three invariants A = a.a, B = b.b, C = a.b,

        W = EA/2 (sqrt(A) - 1)^2 + EI/2 (B/A - C^2/A^2)          (|a x b|^2 = A B - C^2),

    so that dW/dX = sum_i W_i dI_i and d2W/dX2 = V^T [W_ij] V + 2 W_A I_aa + 2 W_B I_bb + W_C (I_ab + I_ba), V the
    rows dA = (2a, 0), dB = (0, 2b), dC = (b, a): one 3x3 matrix per point instead of B and G (the strain-measure
    form above, used by ``stress_matrix`` and ``section_forces``, and by the tests as a second derivation).

    The Hermite rows factor as S[e, p, k, s] = Shat[p, k, s] l_e^(d_s - k - 1) (d_s = 0 for position, 1 for slope
    functions; k = 0 slope, 1 curvature row), so every element shares Shat and the element sums are three plain
    matrix products over all elements at once."""

    def __init__(self, beam, points: np.ndarray, weights: np.ndarray) -> None:
        fam = beam.family
        self.beam = beam
        self.EA = beam.material.E * beam.section.area
        self.EI = beam.material.E * beam.section.Iy          # isotropic: Iy == Iz (checked by Beam)
        self.D = np.array([self.EA, self.EI, self.EI, self.EI])
        s = beam.s_nodes
        l = s[1:] - s[:-1]
        self.l = l
        self.ns = fam.ns
        xi, wq = np.asarray(points, float), np.asarray(weights, float)
        self.w = np.abs(l)[:, None] * wq[None, :]                                # (nel, nq)
        nq = xi.size
        self.nq = nq
        d1, d2 = fam.scalar_shape(xi, 1.0, 1), fam.scalar_shape(xi, 1.0, 2)    # (4, nq) on l = 1
        self.Shat = np.array([d1.T, d2.T]).transpose(1, 0, 2).reshape(nq * 2, 4)    # rows (p, k)
        dv = np.array(fam.derivatives * 2, dtype=float)                          # d_s per scalar function
        self.ls = l[:, None] ** dv[None, :]                                       # (nel, 4)
        self.lk = l[:, None] ** -np.array([1.0, 2.0])[None, :]                    # (nel, 2): l^-(k+1)
        # the rows of every element from the shared ones (the factoring above): (nel, nq, 2, 4)
        self.S = self.Shat.reshape(1, nq, 2, 4) * self.ls[:, None, None, :] * self.lk[:, None, :, None]
        # the compiled kernel's view of the same rows (cable_kernel.evaluate); False: the numpy reference path
        self.compiled = cable_kernel.AVAILABLE
        self._S1 = np.ascontiguousarray(self.S[:, :, 0, :])
        self._S2 = np.ascontiguousarray(self.S[:, :, 1, :])
        self._wc = np.ascontiguousarray(self.w)

    @cached_property
    def Z(self) -> np.ndarray:
        """The products of the shared rows, (nq 4, 16): the numpy path's element sum (built on its first use)."""
        nq = self.nq
        return (self.Shat.reshape(nq, 2, 1, 4, 1) * self.Shat.reshape(nq, 1, 2, 1, 4)).reshape(nq * 4, 16)

    @cached_property
    def lst(self) -> np.ndarray:
        """l^(d_s + d_t) per element, (nel, 4, 4): the numpy path's length factors (built on its first use)."""
        return self.ls[:, :, None] * self.ls[:, None, :]

    def _rows(self, xi: np.ndarray) -> np.ndarray:
        fam = self.beam.family
        d1 = fam.scalar_shape(xi[None, :], self.l[:, None], 1)                   # (4, nel, m)
        d2 = fam.scalar_shape(xi[None, :], self.l[:, None], 2)
        return np.ascontiguousarray(np.stack([d1, d2], axis=0).transpose(2, 3, 0, 1))   # (nel, m, 2, 4)

    def __call__(self, qe: np.ndarray, order: int = 2):
        """Energy (nel,), dU/dqe (nel, 12) and d2U/dqe2 (nel, 12, 12) (``order`` 0, 1, 2: what is computed).
        Arrays run point-major (p, e, ...), the layout the shared-row matrix products give and take. With numba the
        compiled kernel (``cable_kernel``: the same chain rule per point) runs instead; this numpy path is its
        reference (``compiled = False``)."""
        if self.compiled:
            return cable_kernel.evaluate(qe, self._S1, self._S2, self._wc, self.EA, self.EI, order)
        nel, nq = qe.shape[0], self.nq
        Ql = qe.reshape(nel, 4, 3) * self.ls[:, :, None]
        # Xu[p, k, e, c] = sum_s Shat[p, k, s] Ql[e, s, c]: (a l, b l^2), the slopes on unit element length
        Xu = (self.Shat @ Ql.transpose(1, 0, 2).reshape(4, nel * 3)).reshape(nq, 2, nel, 3)
        il = self.lk.T                                                           # (2, nel): l^-1, l^-2
        a, b = Xu[:, 0] * il[0][None, :, None], Xu[:, 1] * il[1][None, :, None]  # (nq, nel, 3)
        A = np.einsum("pei,pei->pe", a, a)
        Bb = np.einsum("pei,pei->pe", b, b)
        C = np.einsum("pei,pei->pe", a, b)
        la = np.sqrt(A)
        EA, EI, w = self.EA, self.EI, self.w.T                                  # w (nq, nel)
        cr = np.cross(a, b)
        U = 0.5 * np.einsum("pe,pe->e", w, EA * (la - 1.0)**2 + EI * np.einsum("pei,pei->pe", cr, cr) / A**2)
        if order < 1:
            return U, None, None
        iA = 1.0 / A
        Wv = np.empty((nq, nel, 3))
        Wv[..., 0] = w * (0.5 * EA * (1.0 - 1.0 / la) + 0.5 * EI * (-Bb * iA**2 + 2.0 * C**2 * iA**3))
        Wv[..., 1] = w * 0.5 * EI * iA
        Wv[..., 2] = -w * EI * C * iA**2
        # dU/dXu per point, (k, e, c) for the matrix product: sum_i W_i u_i on unit element length
        g = np.empty((nq, 2, nel, 3))
        g[:, 0] = (2.0 * Wv[..., 0:1] * a + Wv[..., 2:3] * b) * il[0][None, :, None]
        g[:, 1] = (2.0 * Wv[..., 1:2] * b + Wv[..., 2:3] * a) * il[1][None, :, None]
        R = (self.Shat.T @ g.reshape(nq * 2, nel * 3)).reshape(4, nel, 3)
        R = (R.transpose(1, 0, 2) * self.ls[:, :, None]).reshape(nel, 12)
        if order < 2:
            return U, R, None
        # rows of dI/dX on unit element length (folds l^-(k+1)): u_A = (2a, 0), u_B = (0, 2b), u_C = (b, a)
        Us = np.zeros((nq, nel, 3, 2, 3))
        Us[:, :, 0, 0] = 2.0 * a * il[0][None, :, None]
        Us[:, :, 1, 1] = 2.0 * b * il[1][None, :, None]
        Us[:, :, 2, 0] = b * il[0][None, :, None]
        Us[:, :, 2, 1] = a * il[1][None, :, None]
        Us = Us.reshape(nq, nel, 3, 6)
        Wm = np.empty((nq, nel, 3, 3))
        Wm[..., 0, 0] = w * (0.25 * EA * iA / la + 0.5 * EI * (2.0 * Bb * iA**3 - 6.0 * C**2 * iA**4))
        Wm[..., 0, 1] = Wm[..., 1, 0] = -w * 0.5 * EI * iA**2
        Wm[..., 0, 2] = Wm[..., 2, 0] = w * 2.0 * EI * C * iA**3
        Wm[..., 1, 1] = 0.0
        Wm[..., 1, 2] = Wm[..., 2, 1] = 0.0
        Wm[..., 2, 2] = -w * EI * iA**2
        H = np.matmul(Us.transpose(0, 1, 3, 2), np.matmul(Wm, Us)).reshape(nq, nel, 2, 3, 2, 3)
        # + sum_i W_i d2I_i: 2 W_A I (aa), 2 W_B I (bb), W_C I (ab, ba), on unit element length
        l2 = il * il                                                             # l^-2, l^-4
        d = np.arange(3)
        H[:, :, 0, d, 0, d] += (2.0 * Wv[..., 0] * l2[0])[..., None]
        H[:, :, 1, d, 1, d] += (2.0 * Wv[..., 1] * l2[1])[..., None]
        wc = (Wv[..., 2] * il[0] * il[1])[..., None]
        H[:, :, 0, d, 1, d] += wc
        H[:, :, 1, d, 0, d] += wc
        # K[e, s, c, t, d] = l^(d_s + d_t) sum_(p,k,l) Z[(p,k,l), (s,t)] H[p, e, k, c, l, d]
        Hm = H.transpose(0, 2, 4, 1, 3, 5).reshape(nq * 4, nel * 9)
        K = (self.Z.T @ Hm).reshape(4, 4, nel, 3, 3) * self.lst.transpose(1, 2, 0)[:, :, :, None, None]
        return U, R, K.transpose(2, 0, 3, 1, 4).reshape(nel, 12, 12)

    # ---- pointwise --------------------------------------------------------------------------------------------
    @staticmethod
    def strains(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """eps (P,) and kappa (P, 3) from X = (a, b) (P, 2, 3)."""
        a, b = X[:, 0], X[:, 1]
        A = np.einsum("pi,pi->p", a, a)
        return np.sqrt(A) - 1.0, np.cross(a, b) / A[:, None]

    @staticmethod
    def _B(X, eps, kappa) -> np.ndarray:
        """de/dX (P, 4, 6)."""
        a, b = X[:, 0], X[:, 1]
        A = np.einsum("pi,pi->p", a, a)
        B = np.zeros((X.shape[0], 4, 6))
        B[:, 0, 0:3] = a / (eps + 1.0)[:, None]
        B[:, 1:, 0:3] = -skew(b) / A[:, None, None] - 2.0 * kappa[:, :, None] * a[:, None, :] / A[:, None, None]
        B[:, 1:, 3:6] = skew(a) / A[:, None, None]
        return B

    @staticmethod
    def _G(X, N, m) -> np.ndarray:
        """N d2eps/dX2 + m . d2kappa/dX2 (P, 6, 6)."""
        a, b = X[:, 0], X[:, 1]
        A = np.einsum("pi,pi->p", a, a)
        la = np.sqrt(A)
        c = np.cross(a, b)
        mc = np.einsum("pi,pi->p", m, c)
        I3 = np.eye(3)
        aa = a[:, :, None] * a[:, None, :]
        P = -skew(m)
        G = np.zeros((X.shape[0], 6, 6))
        G[:, :3, :3] = (N / la)[:, None, None] * (I3 - aa / A[:, None, None]) \
            + (-2.0 * mc / A**2)[:, None, None] * I3 + (8.0 * mc / A**3)[:, None, None] * aa
        G[:, :3, 3:] = P / A[:, None, None]
        G[:, 3:, :3] = np.swapaxes(P, 1, 2) / A[:, None, None]
        g = np.concatenate([np.einsum("pij,pj->pi", P, b), np.einsum("pji,pj->pi", P, a)], axis=1)
        h = np.concatenate([2.0 * a, np.zeros_like(a)], axis=1)
        G -= (h[:, :, None] * g[:, None, :] + g[:, :, None] * h[:, None, :]) / (A**2)[:, None, None]
        return G

    # ---- element level ----------------------------------------------------------------------------------------
    def _points(self, qe: np.ndarray, S: np.ndarray) -> np.ndarray:
        """X (nel * m, 2, 3) at the points of S (nel, m, 2, 4)."""
        Q = qe.reshape(qe.shape[0], self.ns, 3)
        return np.matmul(S, Q[:, None]).reshape(-1, 2, 3)

    def _assemble(self, H: np.ndarray, nel: int) -> np.ndarray:
        """sum_p w_p (S_p x I3)^T H_p (S_p x I3): (nel, 12, 12) from H (nel * nq, 6, 6) (weights folded in)."""
        S = self.S.reshape(-1, 2, 4)
        P = S.shape[0]
        H4 = H.reshape(P, 2, 3, 2, 3)
        # T1[p, s, c, l, d] = sum_k S[p, k, s] H[p, k, c, l, d]
        T1 = np.matmul(S.transpose(0, 2, 1), H4.reshape(P, 2, 18)).reshape(P, 4, 3, 2, 3)
        # K[p, s, c, d, t] = sum_l T1[p, s, c, l, d] S[p, l, t]
        K = np.matmul(T1.transpose(0, 1, 2, 4, 3).reshape(P, 36, 2), S).reshape(P, 4, 3, 3, 4)
        K = K.reshape(nel, -1, 4, 3, 3, 4).sum(axis=1).transpose(0, 1, 2, 4, 3)
        return K.reshape(nel, 12, 12)

    def stress_matrix(self, qe: np.ndarray, ue: np.ndarray) -> np.ndarray:
        """Initial-stress matrix (nel, 12, 12) at qe of the stress D B u carried by the linearized strain of ue."""
        nel = qe.shape[0]
        X = self._points(qe, self.S)
        eps, kappa = self.strains(X)
        B = self._B(X, eps, kappa)
        de = np.einsum("pkx,px->pk", B, self._points(ue, self.S).reshape(-1, 6))
        s = de * self.D[None, :] * self.w.reshape(-1)[:, None]
        return self._assemble(self._G(X, s[:, 0], s[:, 1:]), nel)

    def mixed(self, qe: np.ndarray, dqe: np.ndarray, base: np.ndarray | None = None):
        """(U, dU/dqe, mixed tangent) at qe after the Newton increment dqe: the mixed-integration-point tangent
        (Magisano, Leonetti & Garcea 2017, CMAME 313:986), exact for this energy of strain measures e = (eps,
        kappa): the iteration matrix B^T D B + G(s_lin) with the stresses s_lin = D (e(X_p) + B(X_p) dX) of the
        linearized strain at the previous iterate X_p = X - dX instead of D e(X), i.e. the plain tangent plus
        G(s_lin - D e(X)) (see ``StructuralEnergy.mixed`` for the argument; ``base``: X_p's coordinates, default
        qe - dqe). Compiled: the same change per point in ``ancf_fem.energy.cable_mixed``."""
        qe, dqe = np.asarray(qe, dtype=float), np.asarray(dqe, dtype=float)
        if self.compiled:   # the kernel and the same change per point, in one compiled call (energy.cable_mixed)
            qp = qe - dqe if base is None else np.asarray(base, dtype=float)
            return cable_mixed.mixed(qe, qp, dqe, self._S1, self._S2, self._wc, self.EA, self.EI)
        U, R, K = self(qe, 2)
        X, dX = self._points(qe, self.S), self._points(dqe, self.S).reshape(-1, 6)
        Xp = X - dX.reshape(X.shape) if base is None else self._points(np.asarray(base, dtype=float), self.S)
        ep, kp = self.strains(Xp)
        lin = np.concatenate([ep[:, None], kp], axis=1) + np.einsum("pkx,px->pk", self._B(Xp, ep, kp), dX)
        e, k = self.strains(X)
        s = (lin - np.concatenate([e[:, None], k], axis=1)) * self.D[None, :] * self.w.reshape(-1)[:, None]
        return U, R, K + self._assemble(self._G(X, s[:, 0], s[:, 1:]), qe.shape[0])

    def section_forces(self, qe: np.ndarray, xi) -> tuple[np.ndarray, np.ndarray]:
        """(F, A): F (nel, m, 6) = (N, Q2, Q3, T, M2, M3) at local points xi (m,) in [0, 1], A (nel, m, 3, 3) the
        display frame (t, n, b) there. N = EA eps and the bending moment m = EI kappa resolved on n and b (M2, M3);
        Q2 = Q3 = T = 0: the cable's energy has no shear strain and no torsion (equilibrium shear forces
        -t x dm/ds are not part of its constitutive law). The frame is rotation-minimizing (``transport_frame``),
        for display and for naming the two bending components only: the cable has no material section frame.
        qe holds all elements of the beam in their order (each row of its own length; the frame runs along the
        chain), as ``Model`` passes them."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        if xi.ndim != 1 or np.any(xi < 0.0) or np.any(xi > 1.0):
            raise ValueError(f"xi must be local points in [0, 1], got {xi.tolist()}")
        qe = np.asarray(qe, dtype=float)
        nel, m = self.beam.elements, xi.size
        if qe.shape != (nel, 3 * self.ns):
            # every element in its chain: the rows take each element's own length and the display frame is
            # transported along the whole beam
            raise ValueError(f"qe must hold the coordinates of all {nel} elements of beam {self.beam.name!r}, "
                             f"shape ({nel}, {3 * self.ns}), got {qe.shape}")
        X = self._points(qe, self._rows(xi)).reshape(nel, m, 2, 3)
        eps, kappa = self.strains(X.reshape(-1, 2, 3))
        r = self._positions(qe, xi)
        order = np.argsort(xi, kind="stable")
        A = frames_along(self.beam, r[:, order].reshape(-1, 3), X[:, order, 0].reshape(-1, 3))
        A = A.reshape(nel, m, 3, 3)[:, np.argsort(order)]
        mvec = self.EI * kappa.reshape(nel, m, 3)
        F = np.zeros((nel, m, 6))
        F[..., 0] = self.EA * eps.reshape(nel, m)
        F[..., 4] = np.einsum("emi,emi->em", mvec, A[..., 1])
        F[..., 5] = np.einsum("emi,emi->em", mvec, A[..., 2])
        return F, A

    def _positions(self, qe: np.ndarray, xi: np.ndarray) -> np.ndarray:
        fam = self.beam.family
        N = fam.scalar_shape(xi[None, :], self.l[:, None], 0)                     # (4, nel, m)
        return np.einsum("sem,esc->emc", N, qe.reshape(qe.shape[0], 4, 3))


# ---- the display frame ---------------------------------------------------------------------------------------------
#: the permutation symbol: (a x b)_i = eps_ijk a_j b_k (one contraction: np.cross costs a dozen calls in axis handling)
_LEVI_CIVITA = np.zeros((3, 3, 3))
_LEVI_CIVITA[[0, 1, 2], [1, 2, 0], [2, 0, 1]] = 1.0
_LEVI_CIVITA[[0, 1, 2], [2, 0, 1], [1, 2, 0]] = -1.0


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (broadcast), the same sums of two products as np.cross."""
    return np.einsum("ijk,...j,...k->...i", _LEVI_CIVITA, a, b)


def transport_frame(r: np.ndarray, t: np.ndarray, n0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation-minimizing frame along stations r (m, 3) with unit tangents t (m, 3), starting from the normal n0
    (3,) (perpendicular to t[0]): the double-reflection method of Wang, Juettler, Zheng & Liu (2008, ACM Trans.
    Graph. 27(1):2), a fourth-order approximation of parallel transport (the Bishop frame). Returns n, b (m, 3)
    with b = t x n. For display only: the cable has no material section frame to rotate."""
    m = r.shape[0]
    if m > 1 and np.all(t == t[0]):
        # a straight run (the reference, a modal analysis about it): every reflection maps n0 to itself when
        # the chords lie along the common tangent, so the frame is n0 throughout (no loop over the stations)
        chords = np.diff(r, axis=0)
        if np.all(np.abs(_cross(chords, t[0])) <= 1e-14 * np.abs(chords).max(initial=1e-300)):
            n = np.broadcast_to(n0, (m, 3)).copy()
            return n, _cross(t, n)
    n = np.empty((m, 3))
    n[0] = n0
    for i in range(m - 1):
        v1 = r[i + 1] - r[i]
        c1 = v1 @ v1
        if c1 > 0.0:
            rl = n[i] - (2.0 / c1) * (v1 @ n[i]) * v1
            tl = t[i] - (2.0 / c1) * (v1 @ t[i]) * v1
        else:
            rl, tl = n[i], t[i]
        v2 = t[i + 1] - tl
        c2 = v2 @ v2
        ni = rl - (2.0 / c2) * (v2 @ rl) * v2 if c2 > 0.0 else rl
        ni = ni - (ni @ t[i + 1]) * t[i + 1]          # keep it exactly normal (round-off)
        n[i + 1] = ni / np.linalg.norm(ni)
    return n, np.cross(t, n)


def _minimal_rotation(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The rotation by the smallest angle that takes unit u to unit v (3, 3) (a half-turn about a normal of u if
    v = -u)."""
    if np.array_equal(u, v):            # the reference tangent itself (a modal analysis about the reference)
        return np.eye(3)
    w = np.cross(u, v)
    c = float(u @ v)
    if c < -1.0 + 1e-12:
        p = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
        p /= np.linalg.norm(p)
        return 2.0 * np.outer(p, p) - np.eye(3)
    K = skew(w)
    return np.eye(3) + K + K @ K / (1.0 + c)


def frames_along(beam, r: np.ndarray, r_x: np.ndarray) -> np.ndarray:
    """Display frames (m, 3, 3), columns (t, n, b), at stations r (m, 3) ordered along a cable with slopes r_x:
    the reference section y axis (``beam.meta['y_axis']``), turned with the first station's tangent by the minimal
    rotation, then transported (``transport_frame``)."""
    t = r_x / np.linalg.norm(r_x, axis=1, keepdims=True)
    t0 = beam.reference[0, 3:6] / np.linalg.norm(beam.reference[0, 3:6])
    y0 = beam.meta.get("y_axis")
    y0 = perpendicular(t0) if y0 is None else np.asarray(y0, dtype=float)
    n0 = _minimal_rotation(t0, t[0]) @ y0
    n0 = n0 - (n0 @ t[0]) * t[0]
    n, b = transport_frame(r, t, n0 / np.linalg.norm(n0))
    return np.stack([t, n, b], axis=-1)

