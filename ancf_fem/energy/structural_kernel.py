"""Compiled (numba) structural energy (paper eq. 27, ancf_fem.energy.structural): energy, gradient and exact
Hessian of all elements in one pass over all their points, without numpy temporaries. The numpy evaluation
(forward jets, forms.jet, over the invariants of forms.structural) stays the reference: tests/test_structural_kernel.py
compares the two. Used when numba imports; ``ANCF_NO_NUMBA=1`` selects the numpy path.

The chain rule, written out. Every measure of forms.structural is linear in a few invariants λ with coefficients
that are functions of the section Gram entries (a, b, c) only (polar frame, s = √(ab - c²), t = √(a + b + 2s),
f = 1/(st), α = a + s, β = b + s); expanding ``forms.structural._interior``:

    K1 = [α zyx - β yzx + c (zzx - yyx)] / (s t²)                (the bracket of _interior collapses: its
                                                                 coefficients are -cs, sα, -sβ, cs times f²)
    K2cl = (fβ ky - fc kz) / xx,   K3cl = (fα kz - fc ky) / xx,
    Γ1 = xyz / s,   Γ2 = fβ xy - fc xz,   Γ3 = fα xz - fc xy      (nodal; and a, b, c themselves).

The coefficient functions carry value, gradient and Hessian over (a, b, c) only (3-variable jets, a few dozen
operations per point); the measure Hessians over the invariants are then block-sparse: no second derivative
between two λ. With measure weights c_m (the strain stresses times ∂ε/∂m) and invariant gradients ∇I over the
element coordinates, the element Hessian of Σ c_m m is

    Σ_I w_I ∇²I + Σ_L (∇L Z_Lᵀ + Z_L ∇Lᵀ),   w_I = Σ_m c_m ∂m/∂I,   Z_L = ½ Σ_L' M_LL' ∇L' + Σ_λ M_Lλ ∇λ,

L over (a, b, c[, xx]), M = Σ_m c_m ∂²m/∂I²; the invariants' own Hessians are constant (dot products:
(A_i A_jᵀ + A_j A_iᵀ) ⊗ I3) or linear (triple products: ε blocks) in the coordinates. The strains' Gauss-Newton
part Σ ω ∇ε ∇εᵀ and the rank-one terms of the linked interpolation (ancf_fem.energy.structural._curvature) are
added as weighted outer products. All of it is accumulated as one half-matrix Kh per element, K = Kh + Khᵀ.
Rows of zeros (an invariant that does not see a coordinate) are skipped, which is where the sparsity of the
ANCF interpolation pays."""
from __future__ import annotations

import numpy as np

from .compiled import AVAILABLE, numba

#: strain blocks of ancf_fem.energy.structural in their order; ``offsets`` gives each block's first column
#: in the strain vector, -1 when the block is off
BLOCKS = ("axial", "torsion", "bend2", "bend3", "shear2", "shear3", "sec_s", "sec_d", "sec_g")
_R8 = 1.0 / (2.0 * np.sqrt(2.0))

# status codes of the kernel (the caller re-raises with the numpy path's message)
OK, BAD_SECTION, BAD_SLOPE = 0, 1, 2

if AVAILABLE:
    _jit = numba.njit(cache=True, fastmath=False, nogil=True)

    # ---- 3-variable jets over (a, b, c): W[k] = value, gradient (3), Hessian (3 x 3 row-major) -------------
    @_jit
    def _jmul(W, i, j, k):
        vi, vj = W[i, 0], W[j, 0]
        for p in range(3):
            for q in range(3):
                W[k, 4 + 3 * p + q] = (W[i, 4 + 3 * p + q] * vj + vi * W[j, 4 + 3 * p + q]
                                       + W[i, 1 + p] * W[j, 1 + q] + W[j, 1 + p] * W[i, 1 + q])
        for p in range(3):
            W[k, 1 + p] = W[i, 1 + p] * vj + vi * W[j, 1 + p]
        W[k, 0] = vi * vj

    @_jit
    def _junary(W, i, k, f, d1, d2):
        for p in range(3):
            for q in range(3):
                W[k, 4 + 3 * p + q] = W[i, 4 + 3 * p + q] * d1 + W[i, 1 + p] * W[i, 1 + q] * d2
        for p in range(3):
            W[k, 1 + p] = W[i, 1 + p] * d1
        W[k, 0] = f

    @_jit
    def _jsqrt(W, i, k):
        v = W[i, 0]
        s = np.sqrt(v)
        _junary(W, i, k, s, 0.5 / s, -0.25 / (s * v))

    @_jit
    def _jrecip(W, i, k):
        r = 1.0 / W[i, 0]
        _junary(W, i, k, r, -r * r, 2.0 * r * r * r)

    # slots: 0 a, 1 b, 2 c, 3 ab, 4 cc, 5 D, 6 s, 7 T, 8 t, 9 st, 10 f, 11 sT, 12 h = 1/(sT), 13 1/s,
    # 14 α, 15 β, 16 fα, 17 fβ, 18 fc, 19 hα, 20 hβ, 21 hc
    NSLOT = 22

    @_jit
    def _frame(W, a, b, c):
        """The polar frame's coefficient functions of the Gram entries (a, b, c), as 3-jets (forms.structural
        frame_scalars): fα, fβ, fc (slots 16-18), hα, hβ, hc with h = 1/(s t²) (19-21), 1/s (13)."""
        W[:, :] = 0.0
        W[0, 0], W[0, 1] = a, 1.0
        W[1, 0], W[1, 2] = b, 1.0
        W[2, 0], W[2, 3] = c, 1.0
        _jmul(W, 0, 1, 3)
        _jmul(W, 2, 2, 4)
        W[5, :] = W[3, :] - W[4, :]
        _jsqrt(W, 5, 6)
        W[7, :] = W[0, :] + W[1, :] + 2.0 * W[6, :]
        _jsqrt(W, 7, 8)
        _jmul(W, 6, 8, 9)
        _jrecip(W, 9, 10)
        _jmul(W, 6, 7, 11)
        _jrecip(W, 11, 12)
        _jrecip(W, 6, 13)
        W[14, :] = W[0, :] + W[6, :]
        W[15, :] = W[1, :] + W[6, :]
        _jmul(W, 10, 14, 16)
        _jmul(W, 10, 15, 17)
        _jmul(W, 10, 2, 18)
        _jmul(W, 12, 14, 19)
        _jmul(W, 12, 15, 20)
        _jmul(W, 12, 2, 21)

    # ---- invariants: ("dot", i, j) X_i.X_j, ("det", i, j, k) (X_i x X_j).X_k (forms.structural INTERIOR, NODAL) --
    @_jit
    def _invariants(X, A, spec, vals, G):
        """Values (nI,) and gradients over the element coordinates G (nI, 3 ns) of the invariants of the
        point's vectors X (nv, 3) = A (nv, ns) Q."""
        ns = A.shape[1]
        for k in range(spec.shape[0]):
            i, j, l = spec[k, 1], spec[k, 2], spec[k, 3]
            for r in range(3 * ns):
                G[k, r] = 0.0
            if spec[k, 0] == 0:
                vals[k] = X[i, 0] * X[j, 0] + X[i, 1] * X[j, 1] + X[i, 2] * X[j, 2]
                for s in range(ns):
                    ai, aj = A[i, s], A[j, s]
                    for c in range(3):
                        G[k, 3 * s + c] = ai * X[j, c] + aj * X[i, c]
            else:
                cij0 = X[i, 1] * X[j, 2] - X[i, 2] * X[j, 1]
                cij1 = X[i, 2] * X[j, 0] - X[i, 0] * X[j, 2]
                cij2 = X[i, 0] * X[j, 1] - X[i, 1] * X[j, 0]
                cjl0 = X[j, 1] * X[l, 2] - X[j, 2] * X[l, 1]
                cjl1 = X[j, 2] * X[l, 0] - X[j, 0] * X[l, 2]
                cjl2 = X[j, 0] * X[l, 1] - X[j, 1] * X[l, 0]
                cli0 = X[l, 1] * X[i, 2] - X[l, 2] * X[i, 1]
                cli1 = X[l, 2] * X[i, 0] - X[l, 0] * X[i, 2]
                cli2 = X[l, 0] * X[i, 1] - X[l, 1] * X[i, 0]
                vals[k] = cij0 * X[l, 0] + cij1 * X[l, 1] + cij2 * X[l, 2]
                for s in range(ns):
                    ai, aj, al = A[i, s], A[j, s], A[l, s]
                    G[k, 3 * s] = ai * cjl0 + aj * cli0 + al * cij0
                    G[k, 3 * s + 1] = ai * cjl1 + aj * cli1 + al * cij1
                    G[k, 3 * s + 2] = ai * cjl2 + aj * cli2 + al * cij2

    @_jit
    def _invariant_curvature(X, A, spec, w, S8, C):
        """Half of Σ_k w_k ∂²I_k/∂q²: dot products into S8 (ns, ns) (⊗ I3), triple products into C (3, ns, ns)
        (the ε blocks, C_r[s, t] ε_cdr)."""
        ns = A.shape[1]
        for k in range(spec.shape[0]):
            wk = w[k]
            if wk == 0.0:
                continue
            i, j, l = spec[k, 1], spec[k, 2], spec[k, 3]
            if spec[k, 0] == 0:
                for s in range(ns):
                    ai = wk * A[i, s]
                    if ai != 0.0:
                        for t in range(ns):
                            S8[s, t] += ai * A[j, t]
            else:
                for s in range(ns):
                    ai, aj = wk * A[i, s], wk * A[j, s]
                    if ai == 0.0 and aj == 0.0:
                        continue
                    for t in range(ns):
                        bj, bl = A[j, t], A[l, t]
                        for r in range(3):
                            C[r, s, t] += ai * bj * X[l, r] + aj * bl * X[i, r] - ai * bl * X[j, r]

    @_jit
    def _outer(Kh, coef, u, v):
        """Kh += coef u vᵀ, skipping the zero entries of u."""
        n = u.shape[0]
        for r in range(n):
            ur = coef * u[r]
            if ur != 0.0:
                for t in range(n):
                    Kh[r, t] += ur * v[t]

    @_jit
    def _combine(G, coef, nI, out):
        """out = Σ_k coef_k G[k] (the gradient of a measure from the invariants' gradients)."""
        n = out.shape[0]
        for r in range(n):
            out[r] = 0.0
        for k in range(nI):
            ck = coef[k]
            if ck != 0.0:
                for r in range(n):
                    out[r] += ck * G[k, r]

    # invariant order of forms.structural: interior a, b, c, xx, ky, kz, yyx, zyx, yzx, zzx; nodal a, b, c, xy, xz, xyz
    @_jit
    def _interior_derivs(W, I, dm):
        """Values (K1, K2cl, K3cl, xx) and their derivatives dm (4, 10) over the interior invariants I."""
        xx, ky, kz, yyx, zyx, yzx, zzx = I[3], I[4], I[5], I[6], I[7], I[8], I[9]
        ix = 1.0 / xx
        dm[:, :] = 0.0
        zz = zzx - yyx
        K1 = W[19, 0] * zyx - W[20, 0] * yzx + W[21, 0] * zz
        P2 = W[17, 0] * ky - W[18, 0] * kz
        P3 = W[16, 0] * kz - W[18, 0] * ky
        for p in range(3):
            dm[0, p] = zyx * W[19, 1 + p] - yzx * W[20, 1 + p] + zz * W[21, 1 + p]
            dm[1, p] = ix * (ky * W[17, 1 + p] - kz * W[18, 1 + p])
            dm[2, p] = ix * (kz * W[16, 1 + p] - ky * W[18, 1 + p])
        dm[0, 6], dm[0, 7], dm[0, 8], dm[0, 9] = -W[21, 0], W[19, 0], -W[20, 0], W[21, 0]
        dm[1, 3], dm[1, 4], dm[1, 5] = -ix * ix * P2, ix * W[17, 0], -ix * W[18, 0]
        dm[2, 3], dm[2, 4], dm[2, 5] = -ix * ix * P3, -ix * W[18, 0], ix * W[16, 0]
        dm[3, 3] = 1.0
        return K1, ix * P2, ix * P3, xx

    @_jit
    def _nodal_derivs(W, I, dm):
        """Values (Γ1, Γ2, Γ3, a, b, c) and their derivatives dm (6, 6) over the nodal invariants I."""
        xy, xz, xyz = I[3], I[4], I[5]
        dm[:, :] = 0.0
        for p in range(3):
            dm[0, p] = xyz * W[13, 1 + p]
            dm[1, p] = xy * W[17, 1 + p] - xz * W[18, 1 + p]
            dm[2, p] = xz * W[16, 1 + p] - xy * W[18, 1 + p]
            dm[3 + p, p] = 1.0
        dm[0, 5] = W[13, 0]
        dm[1, 3], dm[1, 4] = W[17, 0], -W[18, 0]
        dm[2, 3], dm[2, 4] = -W[18, 0], W[16, 0]
        return W[13, 0] * xyz, W[17, 0] * xy - W[18, 0] * xz, W[16, 0] * xz - W[18, 0] * xy

    @_jit
    def _interior_hessian(W, I, c, G, Z, M, Kh):
        """Σ_m c_m Σ_IJ ∂²m/∂I∂J ∇I ∇Jᵀ (half, into Kh) at an interior point, for measure weights
        c = (c_K1, c_K2, c_K3, c_xx); G (10, nd) the invariants' gradients, Z (4, nd) work."""
        xx, ky, kz, yyx, zyx, yzx, zzx = I[3], I[4], I[5], I[6], I[7], I[8], I[9]
        c1, c2, c3 = c[0], c[1], c[2]
        ix = 1.0 / xx
        zz = zzx - yyx
        K2 = ix * (W[17, 0] * ky - W[18, 0] * kz)
        K3 = ix * (W[16, 0] * kz - W[18, 0] * ky)
        # M over L = (a, b, c, xx) x all: the (abc, abc) block, (abc, xx), (xx, xx), (L, λ)
        M[:, :] = 0.0
        for p in range(3):
            for q in range(3):
                h = 3 * p + q
                M[p, q] = (c1 * (zyx * W[19, 4 + h] - yzx * W[20, 4 + h] + zz * W[21, 4 + h])
                           + c2 * ix * (ky * W[17, 4 + h] - kz * W[18, 4 + h])
                           + c3 * ix * (kz * W[16, 4 + h] - ky * W[18, 4 + h]))
            g2 = ix * (ky * W[17, 1 + p] - kz * W[18, 1 + p])
            g3 = ix * (kz * W[16, 1 + p] - ky * W[18, 1 + p])
            M[p, 3] = -ix * (c2 * g2 + c3 * g3)
            M[3, p] = M[p, 3]
            M[p, 4] = ix * (c2 * W[17, 1 + p] - c3 * W[18, 1 + p])
            M[p, 5] = ix * (c3 * W[16, 1 + p] - c2 * W[18, 1 + p])
            M[p, 6] = -c1 * W[21, 1 + p]
            M[p, 7] = c1 * W[19, 1 + p]
            M[p, 8] = -c1 * W[20, 1 + p]
            M[p, 9] = c1 * W[21, 1 + p]
        M[3, 3] = 2.0 * ix * ix * (c2 * K2 + c3 * K3)
        M[3, 4] = -ix * ix * (c2 * W[17, 0] - c3 * W[18, 0])
        M[3, 5] = -ix * ix * (c3 * W[16, 0] - c2 * W[18, 0])
        nd = G.shape[1]
        for L in range(4):
            for r in range(nd):
                Z[L, r] = 0.0
            for k in range(10):
                m = M[L, k] * (0.5 if k < 4 else 1.0)
                if m != 0.0:
                    for r in range(nd):
                        Z[L, r] += m * G[k, r]
        for L in range(4):
            for r in range(nd):
                g = G[L, r]
                if g != 0.0:
                    for t in range(nd):
                        Kh[r, t] += g * Z[L, t]

    @_jit
    def _nodal_hessian(W, I, c, G, Z, M, Kh):
        """As _interior_hessian at a node, c = (c_Γ1, c_Γ2, c_Γ3, c_a, c_b, c_c) (a, b, c are invariants)."""
        xy, xz, xyz = I[3], I[4], I[5]
        c0, c1, c2 = c[0], c[1], c[2]
        M[:, :] = 0.0
        for p in range(3):
            for q in range(3):
                h = 3 * p + q
                M[p, q] = (c0 * xyz * W[13, 4 + h] + c1 * (xy * W[17, 4 + h] - xz * W[18, 4 + h])
                           + c2 * (xz * W[16, 4 + h] - xy * W[18, 4 + h]))
            M[p, 3] = c1 * W[17, 1 + p] - c2 * W[18, 1 + p]
            M[p, 4] = c2 * W[16, 1 + p] - c1 * W[18, 1 + p]
            M[p, 5] = c0 * W[13, 1 + p]
        nd = G.shape[1]
        for L in range(3):
            for r in range(nd):
                Z[L, r] = 0.0
            for k in range(6):
                m = M[L, k] * (0.5 if k < 3 else 1.0)
                if m != 0.0:
                    for r in range(nd):
                        Z[L, r] += m * G[k, r]
        for L in range(3):
            for r in range(nd):
                g = G[L, r]
                if g != 0.0:
                    for t in range(nd):
                        Kh[r, t] += g * Z[L, t]

    @_jit
    def _check(a, b, c):
        return a * b - c * c > 1e-12 * a * b

    @_jit
    def _evaluate(qe, Ag, An, xg, xs, DF, omega, eps0, u0, offs, spec_i, spec_n, timoshenko, green, order,
                  stress, ue, U, R, K, eps_out):
        """Energy U (nel,), gradient R (nel, nd), Hessian K (nel, nd, nd) (order 0, 1, 2) of the structural energy;
        with ``stress`` the initial-stress matrix of the strain stresses ω ∇ε·ue into K instead. The strains
        go to eps_out (nel, nε). Returns (status, element) of the first degenerate point (status 0: none)."""
        nel, nq, nvi, ns = Ag.shape
        nd = 3 * ns
        neps = omega.shape[1]
        o_ax, o_to, o_b2, o_b3, o_s2, o_s3, o_ss, o_sd, o_sg = (offs[0], offs[1], offs[2], offs[3], offs[4],
                                                                offs[5], offs[6], offs[7], offs[8])
        Wn = np.zeros((2, NSLOT, 13))
        Wg = np.zeros((nq, NSLOT, 13))
        Xn = np.zeros((2, 3, 3))
        Xg = np.zeros((nq, nvi, 3))
        In = np.zeros((2, 6))
        Ig = np.zeros((nq, 10))
        Gin = np.zeros((2, 6, nd))
        Gig = np.zeros((nq, 10, nd))
        dmn = np.zeros((6, 6))
        dmg = np.zeros((4, 10))
        mn = np.zeros((2, 6))
        mg = np.zeros((nq, 4))
        Gn = np.zeros((2, 6, nd))
        Gg = np.zeros((nq, 4, nd))
        V = np.zeros((neps, nd))
        eps = np.zeros(neps)
        sig = np.zeros(neps)
        coefv = np.zeros(neps)
        ax = np.zeros(nq)
        duc = np.zeros(nq)
        g2h = np.zeros(nq)
        g3h = np.zeros(nq)
        dg = np.zeros((2, nd))
        cg = np.zeros((nq, 4))
        cn = np.zeros((2, 6))
        wI = np.zeros(10)
        Z = np.zeros((4, nd))
        Mg = np.zeros((4, 10))
        Mn = np.zeros((3, 6))
        Kh = np.zeros((nd, nd))
        S8 = np.zeros((ns, ns))
        C = np.zeros((3, ns, ns))
        for e in range(nel):
            Q = qe[e]
            # ---- nodal measures (Γ1, Γ2, Γ3, a, b, c) at the two nodes
            for n in range(2):
                for v in range(3):
                    for cc in range(3):
                        acc = 0.0
                        for s in range(ns):
                            acc += An[e, n, v, s] * Q[3 * s + cc]
                        Xn[n, v, cc] = acc
                _invariants(Xn[n], An[e, n], spec_n, In[n], Gin[n])
                if not _check(In[n, 0], In[n, 1], In[n, 2]):
                    return BAD_SECTION, e
                _frame(Wn[n], In[n, 0], In[n, 1], In[n, 2])
                g1, g2, g3 = _nodal_derivs(Wn[n], In[n], dmn)
                mn[n, 0], mn[n, 1], mn[n, 2] = g1, g2, g3
                mn[n, 3], mn[n, 4], mn[n, 5] = In[n, 0], In[n, 1], In[n, 2]
                if order >= 1:
                    for m in range(6):
                        _combine(Gin[n], dmn[m], 6, Gn[n, m])
            # ---- interior measures (K1, K2cl, K3cl, xx) at the Gauss points
            for p in range(nq):
                for v in range(nvi):
                    for cc in range(3):
                        acc = 0.0
                        for s in range(ns):
                            acc += Ag[e, p, v, s] * Q[3 * s + cc]
                        Xg[p, v, cc] = acc
                _invariants(Xg[p], Ag[e, p], spec_i, Ig[p], Gig[p])
                if not _check(Ig[p, 0], Ig[p, 1], Ig[p, 2]):
                    return BAD_SECTION, e
                if not Ig[p, 3] > 1e-24 * (Ig[p, 0] + 1e-300):
                    return BAD_SLOPE, e
                _frame(Wg[p], Ig[p, 0], Ig[p, 1], Ig[p, 2])
                k1, k2, k3, xx = _interior_derivs(Wg[p], Ig[p], dmg)
                mg[p, 0], mg[p, 1], mg[p, 2], mg[p, 3] = k1, k2, k3, xx
                if order >= 1:
                    for m in range(4):
                        _combine(Gig[p], dmg[m], 10, Gg[p, m])
            # ---- strains (ancf_fem.energy.structural._strains) and their gradients
            dfe = DF[e]
            if timoshenko:
                dK2 = (mn[1, 2] - mn[0, 2]) / dfe
                dK3 = -(mn[1, 1] - mn[0, 1]) / dfe
            else:
                dK2 = 0.0
                dK3 = 0.0
            for p in range(nq):
                x = xg[p]
                g1 = (1.0 - x) * mn[0, 0] + x * mn[1, 0]
                g2h[p] = (1.0 - x) * mn[0, 1] + x * mn[1, 1]
                g3h[p] = (1.0 - x) * mn[0, 2] + x * mn[1, 2]
                if timoshenko:
                    u = mg[p, 3] - (g2h[p] * g2h[p] + g3h[p] * g3h[p])
                else:
                    u = mg[p, 3]
                if o_ax >= 0:
                    if not u > 0.0:
                        u = np.nan
                    if green:
                        ax[p] = 0.5 * u / u0[e, p]
                        duc[p] = 0.5 / u0[e, p]
                    else:
                        ax[p] = (-1.0 if g1 < 0.0 else 1.0) * np.sqrt(u)
                        duc[p] = 0.5 / ax[p]
                    eps[o_ax + p] = ax[p]
                    if order >= 1:
                        for r in range(nd):
                            du = Gg[p, 3, r]
                            if timoshenko:
                                du -= 2.0 * g2h[p] * ((1.0 - x) * Gn[0, 1, r] + x * Gn[1, 1, r])
                                du -= 2.0 * g3h[p] * ((1.0 - x) * Gn[0, 2, r] + x * Gn[1, 2, r])
                            V[o_ax + p, r] = du * duc[p]
                if o_to >= 0:
                    eps[o_to + p] = mg[p, 0]
                    if order >= 1:
                        for r in range(nd):
                            V[o_to + p, r] = Gg[p, 0, r]
                if o_b2 >= 0:
                    eps[o_b2 + p] = mg[p, 1] + dK2
                    eps[o_b3 + p] = mg[p, 2] + dK3
                    if order >= 1:
                        for r in range(nd):
                            V[o_b2 + p, r] = Gg[p, 1, r]
                            V[o_b3 + p, r] = Gg[p, 2, r]
                            if timoshenko:
                                V[o_b2 + p, r] += (Gn[1, 2, r] - Gn[0, 2, r]) / dfe
                                V[o_b3 + p, r] -= (Gn[1, 1, r] - Gn[0, 1, r]) / dfe
            for i in range(2):
                x = xs[i]
                eps[o_s2 + i] = (1.0 - x) * mn[0, 1] + x * mn[1, 1]
                eps[o_s3 + i] = (1.0 - x) * mn[0, 2] + x * mn[1, 2]
                if order >= 1:
                    for r in range(nd):
                        V[o_s2 + i, r] = (1.0 - x) * Gn[0, 1, r] + x * Gn[1, 1, r]
                        V[o_s3 + i, r] = (1.0 - x) * Gn[0, 2, r] + x * Gn[1, 2, r]
            if o_ss >= 0:
                for n in range(2):
                    eps[o_ss + n] = _R8 * (mn[n, 3] + mn[n, 4])
                    eps[o_sd + n] = _R8 * (mn[n, 3] - mn[n, 4])
                    eps[o_sg + n] = mn[n, 5]
                    if order >= 1:
                        for r in range(nd):
                            V[o_ss + n, r] = _R8 * (Gn[n, 3, r] + Gn[n, 4, r])
                            V[o_sd + n, r] = _R8 * (Gn[n, 3, r] - Gn[n, 4, r])
                            V[o_sg + n, r] = Gn[n, 5, r]
            # ---- energy and gradient
            Ue = 0.0
            for k in range(neps):
                eps_out[e, k] = eps[k]
                d = eps[k] - eps0[e, k]
                sig[k] = omega[e, k] * d
                Ue += 0.5 * sig[k] * d
            U[e] = Ue
            if order < 1:
                continue
            if stress:
                for k in range(neps):
                    acc = 0.0
                    for r in range(nd):
                        acc += V[k, r] * ue[e, r]
                    sig[k] = omega[e, k] * acc
            else:
                for r in range(nd):
                    acc = 0.0
                    for k in range(neps):
                        acc += sig[k] * V[k, r]
                    R[e, r] = acc
            if order < 2:
                continue
            # ---- curvature (ancf_fem.energy.structural._curvature): measure weights and rank-one rows
            Kh[:, :] = 0.0
            S8[:, :] = 0.0
            C[:, :, :] = 0.0
            cg[:, :] = 0.0
            cn[:, :] = 0.0
            for k in range(neps):
                coefv[k] = 0.0 if stress else omega[e, k]
            dg[:, :] = 0.0
            for p in range(nq):
                x = xg[p]
                if o_ax >= 0:
                    s_ = sig[o_ax + p]
                    a_ = s_ * duc[p]
                    cg[p, 3] += a_
                    if not green:
                        coefv[o_ax + p] -= s_ / ax[p]
                    if timoshenko:
                        rr = -2.0 * a_
                        cn[0, 1] += rr * g2h[p] * (1.0 - x)
                        cn[1, 1] += rr * g2h[p] * x
                        cn[0, 2] += rr * g3h[p] * (1.0 - x)
                        cn[1, 2] += rr * g3h[p] * x
                        for j in range(2):
                            node = 1 + j
                            for r in range(nd):
                                dg[j, r] = (1.0 - x) * Gn[0, node, r] + x * Gn[1, node, r]
                            _outer(Kh, 0.5 * rr, dg[j], dg[j])
                if o_to >= 0:
                    cg[p, 0] += sig[o_to + p]
                if o_b2 >= 0:
                    s2, s3 = sig[o_b2 + p], sig[o_b3 + p]
                    cg[p, 1] += s2
                    cg[p, 2] += s3
                    if timoshenko:
                        cn[1, 2] += s2 / dfe
                        cn[0, 2] -= s2 / dfe
                        cn[1, 1] -= s3 / dfe
                        cn[0, 1] += s3 / dfe
            for i in range(2):
                x = xs[i]
                cn[0, 1] += sig[o_s2 + i] * (1.0 - x)
                cn[1, 1] += sig[o_s2 + i] * x
                cn[0, 2] += sig[o_s3 + i] * (1.0 - x)
                cn[1, 2] += sig[o_s3 + i] * x
            if o_ss >= 0:
                for n in range(2):
                    ss, sd, sg = sig[o_ss + n], sig[o_sd + n], sig[o_sg + n]
                    cn[n, 3] += _R8 * (ss + sd)
                    cn[n, 4] += _R8 * (ss - sd)
                    cn[n, 5] += sg
            for k in range(neps):
                if coefv[k] != 0.0:
                    _outer(Kh, 0.5 * coefv[k], V[k], V[k])
            # measure curvatures at the nodes and the Gauss points
            for n in range(2):
                # w_I = Σ_m c_m ∂m/∂I (the derivatives recomputed: dmn holds the last node's)
                _nodal_derivs(Wn[n], In[n], dmn)
                for I_ in range(6):
                    acc = 0.0
                    for m in range(6):
                        acc += cn[n, m] * dmn[m, I_]
                    wI[I_] = acc
                _invariant_curvature(Xn[n], An[e, n], spec_n, wI, S8, C)
                _nodal_hessian(Wn[n], In[n], cn[n], Gin[n], Z, Mn, Kh)
            for p in range(nq):
                _interior_derivs(Wg[p], Ig[p], dmg)
                for I_ in range(10):
                    acc = 0.0
                    for m in range(4):
                        acc += cg[p, m] * dmg[m, I_]
                    wI[I_] = acc
                _invariant_curvature(Xg[p], Ag[e, p], spec_i, wI, S8, C)
                _interior_hessian(Wg[p], Ig[p], cg[p], Gig[p], Z, Mg, Kh)
            # the invariants' own curvature: S8 ⊗ I3 and the ε blocks C_r[s, t] ε_cdr
            for s in range(ns):
                for t in range(ns):
                    v = S8[s, t]
                    c0, c1, c2 = C[0, s, t], C[1, s, t], C[2, s, t]
                    b = 3 * s
                    d = 3 * t
                    Kh[b, d] += v
                    Kh[b + 1, d + 1] += v
                    Kh[b + 2, d + 2] += v
                    Kh[b, d + 1] += c2
                    Kh[b + 1, d] -= c2
                    Kh[b + 1, d + 2] += c0
                    Kh[b + 2, d + 1] -= c0
                    Kh[b + 2, d] += c1
                    Kh[b, d + 2] -= c1
            for r in range(nd):
                for t in range(nd):
                    K[e, r, t] = Kh[r, t] + Kh[t, r]
        return OK, 0


def spec_array(spec) -> np.ndarray:
    """Invariant specification as integers (nI, 4): kind (0 dot, 1 triple product), i, j, k."""
    return np.array([(0 if s[0] == "dot" else 1, s[1], s[2], s[3] if len(s) > 3 else -1) for s in spec],
                    dtype=np.int64)


def evaluate(ev, qe: np.ndarray, order: int, ue: np.ndarray | None = None):
    """(U, R, K, eps, status) of the compiled kernel for the StructuralEnergy ev (its operators, weights and
    reference strains); ``ue`` given: K is the initial-stress matrix of the increment ue (R is not computed)."""
    nel = qe.shape[0]
    nd = ev.nd
    U = np.empty(nel)
    R = np.empty((nel, nd)) if order >= 1 else np.empty((0, nd))
    K = np.empty((nel, nd, nd)) if order >= 2 else np.empty((0, nd, nd))
    eps = np.empty((nel, ev.omega.shape[1]))
    stress = ue is not None
    status, elem = _evaluate(np.ascontiguousarray(qe, dtype=float), ev.Ag, ev.An, ev.xg, ev.xs, ev.DF, ev.omega,
                             ev.eps0_c, ev.u0_c, ev.offsets, ev.spec_i, ev.spec_n, ev.timoshenko, ev.green, order,
                             stress, np.ascontiguousarray(ue, dtype=float) if stress else qe[:0], U, R, K, eps)
    return U, (R if order >= 1 else None), (K if order >= 2 else None), eps, status
