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
(A_i A_jᵀ + A_j A_iᵀ) ⊗ I3) or linear (triple products: ε blocks) in the coordinates, accumulated on the few
shape functions each point vector depends on (``supports``: the ANCF interpolation is sparse). The strains'
outer products Σ ω ∇ε ∇εᵀ, the rank-one terms of the linked interpolation
(ancf_fem.energy.structural._curvature) and the Σ_L ∇L Z_Lᵀ terms are collected as rows of two factors and
summed by one matrix product per element (BLAS), Kh = Lᵀ R, the half-matrix of K = Kh + Khᵀ.

Reference data. Elements whose operators and weights agree to the round-off of the mesh construction (a uniform mesh:
one kind, though its element lengths, differences of rounded node positions, differ by ulps) read one shared copy
(``ancf_fem.energy.kernel.element_kinds``, the continuum's rule too); the reference strains stay per element (as
this kernel rounds them from the shared operators), so the reference is stress-free to the bit either way.

Cost (thread CPU time on the loaded 2-core machine, 1,000 uniform elements): residual and tangent 8 us per element
(10.6 us before the shared data, the inlined helpers and the value-only frame of an energy evaluation), the energy
alone 0.6 us (1.5 us), against the continuum kernel's 5-6 us; about 17 us per call of fixed cost. What is left is
spread over the pass (a flat profile): the final product Lmᵀ Rm (BLAS) is about a sixth. Inlining the helpers
doubles the first compilation (about 30-40 s instead of 20 s on the loaded machine, then cached). The numpy path
takes 200-250 us per element and 1-3 ms per call."""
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
    # fused multiply-adds, reassociated sums (they vectorize), reciprocals: round-off only; NaN and inf keep their
    # IEEE meaning (the energy of a section sheared past 90 degrees stays NaN)
    _jit = numba.njit(cache=True, fastmath={"contract", "reassoc", "nsz", "arcp"}, nogil=True)
    # the helpers are inlined into the element loop at numba's IR level: a helper called with array views
    # (An[k, n], Gn[n, m], ...) otherwise costs an atomic reference-count increment and decrement per view, some
    # 200 views per element, measured 11 % of the kernel's time (perf: NRT_incref / NRT_decref)
    _helper = numba.njit(cache=True, fastmath={"contract", "reassoc", "nsz", "arcp"}, nogil=True, inline="always")

    # ---- 3-variable jets over (a, b, c): value, gradient g (3) and symmetric Hessian H (6: 00 01 02 11 12 22) --------
    @_helper
    def _put(W, k, v, g, H):
        """Store a jet in slot k of W: value, gradient, Hessian (3 x 3 row-major)."""
        W[k, 0] = v
        W[k, 1], W[k, 2], W[k, 3] = g[0], g[1], g[2]
        W[k, 4], W[k, 5], W[k, 6] = H[0], H[1], H[2]
        W[k, 7], W[k, 8], W[k, 9] = H[1], H[3], H[4]
        W[k, 10], W[k, 11], W[k, 12] = H[2], H[4], H[5]

    @_helper
    def _from_log(v, l, L):
        """Gradient and Hessian of v from those of log v (l, L): g = v l, H = v (L + l lᵀ)."""
        return ((v * l[0], v * l[1], v * l[2]),
                (v * (L[0] + l[0] * l[0]), v * (L[1] + l[0] * l[1]), v * (L[2] + l[0] * l[2]),
                 v * (L[3] + l[1] * l[1]), v * (L[4] + l[1] * l[2]), v * (L[5] + l[2] * l[2])))

    @_helper
    def _prod(W, k, v, g, H, pv, pg, pH):
        """Slot k = the product of the jets (v, g, H) and (pv, pg, pH)."""
        _put(W, k, v * pv, (g[0] * pv + v * pg[0], g[1] * pv + v * pg[1], g[2] * pv + v * pg[2]),
             (H[0] * pv + v * pH[0] + 2.0 * g[0] * pg[0], H[1] * pv + v * pH[1] + g[0] * pg[1] + pg[0] * g[1],
              H[2] * pv + v * pH[2] + g[0] * pg[2] + pg[0] * g[2], H[3] * pv + v * pH[3] + 2.0 * g[1] * pg[1],
              H[4] * pv + v * pH[4] + g[1] * pg[2] + pg[1] * g[2], H[5] * pv + v * pH[5] + 2.0 * g[2] * pg[2]))

    # slots: 13 1/s, 16 fα, 17 fβ, 18 fc, 19 hα, 20 hβ, 21 hc (the others unused)
    NSLOT = 22

    @_helper
    def _frame(W, a, b, c, order):
        """The polar frame's coefficient functions of the Gram entries (a, b, c) as 3-jets (forms.structural
        frame_scalars: s = √(ab - c²), t = √(a + b + 2s), f = 1/(st)): fα, fβ, fc (slots 16-18), hα, hβ, hc with
        h = 1/(s t²) (19-21) and 1/s (13), α = a + s, β = b + s. Derivatives through the logarithms of s and t; order 0: the values alone."""
        s = np.sqrt(a * b - c * c)
        i_s = 1.0 / s
        if order < 1:                                # an energy evaluation (line search): no jets
            f = i_s / np.sqrt(a + b + 2.0 * s)
            h = f * f * s
            W[13, 0] = i_s
            W[16, 0], W[17, 0], W[18, 0] = f * (a + s), f * (b + s), f * c
            W[19, 0], W[20, 0], W[21, 0] = h * (a + s), h * (b + s), h * c
            return
        g0, g1, g2 = 0.5 * b * i_s, 0.5 * a * i_s, -c * i_s                       # ∇s = (b, a, -2c) / 2s
        Hs = (-g0 * g0 * i_s, (0.5 - g0 * g1) * i_s, -g0 * g2 * i_s, -g1 * g1 * i_s, -g1 * g2 * i_s,
              -(1.0 + g2 * g2) * i_s)                                              # ∇²(ab - c²)/2s - ∇s ∇sᵀ/s
        u0, u1, u2 = g0 * i_s, g1 * i_s, g2 * i_s                                  # ∇ log s
        Ls = (Hs[0] * i_s - u0 * u0, Hs[1] * i_s - u0 * u1, Hs[2] * i_s - u0 * u2, Hs[3] * i_s - u1 * u1,
              Hs[4] * i_s - u1 * u2, Hs[5] * i_s - u2 * u2)
        T = a + b + 2.0 * s
        i_T = 1.0 / T
        q0, q1, q2 = (1.0 + 2.0 * g0) * i_T, (1.0 + 2.0 * g1) * i_T, 2.0 * g2 * i_T     # ∇ log T
        Lt = ((Hs[0] * i_T - 0.5 * q0 * q0), (Hs[1] * i_T - 0.5 * q0 * q1), (Hs[2] * i_T - 0.5 * q0 * q2),
              (Hs[3] * i_T - 0.5 * q1 * q1), (Hs[4] * i_T - 0.5 * q1 * q2), (Hs[5] * i_T - 0.5 * q2 * q2))
        t0, t1, t2 = 0.5 * q0, 0.5 * q1, 0.5 * q2                                  # ∇ log t, ∇² log t = Lt
        f = i_s / np.sqrt(T)
        h = f * f * s
        fg, fH = _from_log(f, (-u0 - t0, -u1 - t1, -u2 - t2),
                           (-Ls[0] - Lt[0], -Ls[1] - Lt[1], -Ls[2] - Lt[2], -Ls[3] - Lt[3], -Ls[4] - Lt[4],
                            -Ls[5] - Lt[5]))
        hg, hH = _from_log(h, (-u0 - 2.0 * t0, -u1 - 2.0 * t1, -u2 - 2.0 * t2),
                           (-Ls[0] - 2.0 * Lt[0], -Ls[1] - 2.0 * Lt[1], -Ls[2] - 2.0 * Lt[2], -Ls[3] - 2.0 * Lt[3],
                            -Ls[4] - 2.0 * Lt[4], -Ls[5] - 2.0 * Lt[5]))
        ig, iH = _from_log(i_s, (-u0, -u1, -u2), (-Ls[0], -Ls[1], -Ls[2], -Ls[3], -Ls[4], -Ls[5]))
        _put(W, 13, i_s, ig, iH)
        ga, gb, gc = (1.0 + g0, g1, g2), (g0, 1.0 + g1, g2), (0.0, 0.0, 1.0)
        zero = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        _prod(W, 16, f, fg, fH, a + s, ga, Hs)
        _prod(W, 17, f, fg, fH, b + s, gb, Hs)
        _prod(W, 18, f, fg, fH, c, gc, zero)
        _prod(W, 19, h, hg, hH, a + s, ga, Hs)
        _prod(W, 20, h, hg, hH, b + s, gb, Hs)
        _prod(W, 21, h, hg, hH, c, gc, zero)

    # ---- invariants: ("dot", i, j) X_i.X_j, ("det", i, j, k) (X_i x X_j).X_k (forms.structural INTERIOR, NODAL) --
    @_helper
    def _invariants(X, A, spec, vals, G, order):
        """Values (nI,) and, for order >= 1, gradients over the element coordinates G (nI, 3 ns) of the
        invariants of the point's vectors X (nv, 3) = A (nv, ns) Q."""
        ns = A.shape[1]
        for k in range(spec.shape[0]):
            i, j, l = spec[k, 1], spec[k, 2], spec[k, 3]
            if spec[k, 0] == 0:
                vals[k] = X[i, 0] * X[j, 0] + X[i, 1] * X[j, 1] + X[i, 2] * X[j, 2]
                if order < 1:
                    continue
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
                if order < 1:
                    continue
                for s in range(ns):
                    ai, aj, al = A[i, s], A[j, s], A[l, s]
                    G[k, 3 * s] = ai * cjl0 + aj * cli0 + al * cij0
                    G[k, 3 * s + 1] = ai * cjl1 + aj * cli1 + al * cij1
                    G[k, 3 * s + 2] = ai * cjl2 + aj * cli2 + al * cij2

    @_helper
    def _invariant_curvature(X, A, sup, nsup, spec, w, S8, C):
        """Half of Σ_k w_k ∂²I_k/∂q²: dot products into S8 (ns, ns) (⊗ I3), triple products into C (3, ns, ns)
        (the ε blocks, C_r[s, t] ε_cdr); rows s over sup[v, :nsup[v]], the shape functions vector v depends on,
        columns dense (they vectorize)."""
        ns = A.shape[1]
        for k in range(spec.shape[0]):
            wk = w[k]
            if wk == 0.0:
                continue
            i, j, l = spec[k, 1], spec[k, 2], spec[k, 3]
            if spec[k, 0] == 0:                      # w A_i A_jᵀ
                for m in range(nsup[i]):
                    s = sup[i, m]
                    ai = wk * A[i, s]
                    for t in range(ns):
                        S8[s, t] += ai * A[j, t]
                continue
            # w (X_l A_i A_jᵀ + X_i A_j A_lᵀ - X_j A_i A_lᵀ), componentwise
            for r in range(3):
                xl, xi, xj = wk * X[l, r], wk * X[i, r], wk * X[j, r]
                for m in range(nsup[i]):
                    s = sup[i, m]
                    ai = A[i, s]
                    for t in range(ns):
                        C[r, s, t] += ai * (xl * A[j, t] - xj * A[l, t])
                for m in range(nsup[j]):
                    s = sup[j, m]
                    aj = xi * A[j, s]
                    for t in range(ns):
                        C[r, s, t] += aj * A[l, t]

    @_helper
    def _pair(Lm, Rm, row, coef, G, i, j, k, l):
        """The half-matrix term coef G[i, j] G[k, l]ᵀ as rows of the factors (Kh = Lmᵀ Rm); returns the next free
        row (indices, not views: a view costs a reference-count pair)."""
        for r in range(G.shape[2]):
            Lm[row, r] = coef * G[i, j, r]
            Rm[row, r] = G[k, l, r]
        return row + 1

    @_helper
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
    @_helper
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

    @_helper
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

    @_helper
    def _measure_weights(c, dm, nm, nI, wI):
        """w_I = Σ_m c_m ∂m/∂I for nm measure weights c and nI invariants (dm (nm, nI) the derivatives)."""
        for I_ in range(nI):
            acc = 0.0
            for m in range(nm):
                acc += c[m] * dm[m, I_]
            wI[I_] = acc

    @_helper
    def _point_vectors(A, qe, e, nv, sup, nsup, X):
        """X[v] = Σ_s A[v, s] q_s for nv vectors at a point from the coordinates qe[e] (3 ns,) of element e, s over the
        nsup[v] shape functions sup[v] the vector depends on (the interpolation is sparse)."""
        for v in range(nv):
            for cc in range(3):
                acc = 0.0
                for m in range(nsup[v]):
                    s = sup[v, m]
                    acc += A[v, s] * qe[e, 3 * s + cc]
                X[v, cc] = acc

    @_helper
    def _factor_rows(M, G, Lm, Rm, row, nL, nk):
        """Rows row .. row + nL of the two factors of Σ_L ∇L Z_Lᵀ: Lm = ∇L, Rm = Z_L = Σ_k M'_Lk ∇k over the nk
        gradients G, with the (L, L) block of M halved (Kh + Khᵀ counts it once); returns the next free row."""
        nd = G.shape[1]
        for L in range(nL):
            for r in range(nd):
                Rm[row + L, r] = 0.0
                Lm[row + L, r] = G[L, r]
            for k in range(nk):
                m = M[L, k] * (0.5 if k < nL else 1.0)
                if m != 0.0:
                    for r in range(nd):
                        Rm[row + L, r] += m * G[k, r]
        return row + nL

    @_helper
    def _interior_hessian(W, I, c, G, M, Lm, Rm, row):
        """Σ_m c_m Σ_IJ ∂²m/∂I∂J ∇I ∇Jᵀ at an interior point as half-matrix rows ∇L (into Lm) and Z_L (into Rm)
        from ``row`` on, for measure weights c = (c_K1, c_K2, c_K3, c_xx); G (10, nd) the invariants' gradients.
        Returns the next free row."""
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
        return _factor_rows(M, G, Lm, Rm, row, 4, 10)

    @_helper
    def _nodal_hessian(W, I, c, G, M, Lm, Rm, row):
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
        return _factor_rows(M, G, Lm, Rm, row, 3, 6)

    @_helper
    def _check(a, b, c):
        return a * b - c * c > 1e-12 * a * b

    @_jit
    def _evaluate(qe, kind, Ag, An, xg, xs, DF, omega, eps0, u0, offs, spec_i, spec_n, sup_i, nsup_i, sup_n, nsup_n, timoshenko, green, order,
                  stress, ue, U, R, K, eps_out, lin_out):
        """Energy U (nel,), gradient R (nel, nd), Hessian K (nel, nd, nd) (order 0, 1, 2) of the structural energy;
        element e reads the operators Ag, An, DF and weights omega of its kind, kind[e] (elements with equal
        reference data share one copy: ``kernel.element_kinds``), and its own reference strains eps0 and u0;
        with ``stress`` the initial-stress matrix of the strain stresses ω ∇ε·ue into K instead, and the
        linearized strains ∇ε·ue into lin_out (nel, nε) where it has rows. The strains go to eps_out (nel, nε).
        Returns (status, element) of the first degenerate point (status 0: none)."""
        nel = qe.shape[0]
        nq, nvi, ns = Ag.shape[1:]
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
        dmn = np.zeros((2, 6, 6))
        dmg = np.zeros((nq, 4, 10))
        mn = np.zeros((2, 6))
        mg = np.zeros((nq, 4))
        Gn = np.zeros((2, 6, nd))
        Gg = np.zeros((nq, 4, nd))
        Lm = np.zeros((neps + 4 * nq + 12, nd))
        Rm = np.zeros((neps + 4 * nq + 12, nd))
        V = Rm[:neps]                 # the strain gradients are the first rows of the right factor
        eps = np.zeros(neps)
        sig = np.zeros(neps)
        coefv = np.zeros(neps)
        ax = np.zeros(nq)
        duc = np.zeros(nq)
        g2h = np.zeros(nq)
        g3h = np.zeros(nq)
        W2 = np.zeros((2, 2, 2))
        cg = np.zeros((nq, 4))
        cn = np.zeros((2, 6))
        wI = np.zeros(10)
        Mg = np.zeros((4, 10))
        Mn = np.zeros((3, 6))
        Kh = np.zeros((nd, nd))
        S8 = np.zeros((ns, ns))
        C = np.zeros((3, ns, ns))
        for e in range(nel):
            ke = kind[e]
            # ---- nodal measures (Γ1, Γ2, Γ3, a, b, c) at the two nodes
            for n in range(2):
                _point_vectors(An[ke, n], qe, e, 3, sup_n, nsup_n, Xn[n])
                _invariants(Xn[n], An[ke, n], spec_n, In[n], Gin[n], order)
                if not _check(In[n, 0], In[n, 1], In[n, 2]):
                    return BAD_SECTION, e
                _frame(Wn[n], In[n, 0], In[n, 1], In[n, 2], order)
                g1, g2, g3 = _nodal_derivs(Wn[n], In[n], dmn[n])
                mn[n, 0], mn[n, 1], mn[n, 2] = g1, g2, g3
                mn[n, 3], mn[n, 4], mn[n, 5] = In[n, 0], In[n, 1], In[n, 2]
                if order >= 1:
                    for m in range(6):
                        _combine(Gin[n], dmn[n, m], 6, Gn[n, m])
            # ---- interior measures (K1, K2cl, K3cl, xx) at the Gauss points
            for p in range(nq):
                _point_vectors(Ag[ke, p], qe, e, nvi, sup_i, nsup_i, Xg[p])
                _invariants(Xg[p], Ag[ke, p], spec_i, Ig[p], Gig[p], order)
                if not _check(Ig[p, 0], Ig[p, 1], Ig[p, 2]):
                    return BAD_SECTION, e
                if not Ig[p, 3] > 1e-24 * (Ig[p, 0] + 1e-300):
                    return BAD_SLOPE, e
                _frame(Wg[p], Ig[p, 0], Ig[p, 1], Ig[p, 2], order)
                k1, k2, k3, xx = _interior_derivs(Wg[p], Ig[p], dmg[p])
                mg[p, 0], mg[p, 1], mg[p, 2], mg[p, 3] = k1, k2, k3, xx
                if order >= 1:
                    for m in range(4):
                        _combine(Gig[p], dmg[p, m], 10, Gg[p, m])
            # ---- strains (ancf_fem.energy.structural._strains) and their gradients
            dfe = DF[ke]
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
                sig[k] = omega[ke, k] * d
                Ue += 0.5 * sig[k] * d
            U[e] = Ue
            if order < 1:
                continue
            if stress:
                for k in range(neps):
                    acc = 0.0
                    for r in range(nd):
                        acc += V[k, r] * ue[e, r]
                    sig[k] = omega[ke, k] * acc
                    if lin_out.shape[0] > 0:
                        lin_out[e, k] = acc
            else:
                for r in range(nd):
                    acc = 0.0
                    for k in range(neps):
                        acc += sig[k] * V[k, r]
                    R[e, r] = acc
            if order < 2:
                continue
            # ---- curvature (ancf_fem.energy.structural._curvature): measure weights and rank-one rows
            S8[:, :] = 0.0
            C[:, :, :] = 0.0
            cg[:, :] = 0.0
            cn[:, :] = 0.0
            row = neps
            for k in range(neps):
                coefv[k] = 0.0 if stress else omega[ke, k]
            # the nodal shears' 2 x 2 forms Σ W_ij ∇Γ_i ∇Γ_jᵀ (i, j the two nodes): shear strains and linked rows
            W2[:, :, :] = 0.0
            if not stress:
                for i in range(2):
                    x = xs[i]
                    for j, o in ((0, o_s2), (1, o_s3)):
                        w = omega[ke, o + i]
                        W2[j, 0, 0] += w * (1.0 - x) * (1.0 - x)
                        W2[j, 0, 1] += w * (1.0 - x) * x
                        W2[j, 1, 1] += w * x * x
                    coefv[o_s2 + i] = 0.0
                    coefv[o_s3 + i] = 0.0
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
                            W2[j, 0, 0] += rr * (1.0 - x) * (1.0 - x)
                            W2[j, 0, 1] += rr * (1.0 - x) * x
                            W2[j, 1, 1] += rr * x * x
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
                ck = 0.5 * coefv[k]
                for r in range(nd):
                    Lm[k, r] = ck * V[k, r]
            for j in range(2):
                row = _pair(Lm, Rm, row, 0.5 * W2[j, 0, 0], Gn, 0, 1 + j, 0, 1 + j)
                row = _pair(Lm, Rm, row, 0.5 * W2[j, 1, 1], Gn, 1, 1 + j, 1, 1 + j)
                row = _pair(Lm, Rm, row, W2[j, 0, 1], Gn, 0, 1 + j, 1, 1 + j)
            # measure curvatures at the nodes and the Gauss points
            for n in range(2):
                # w_I = Σ_m c_m ∂m/∂I (the derivatives recomputed: dmn holds the last node's)
                _measure_weights(cn[n], dmn[n], 6, 6, wI)
                _invariant_curvature(Xn[n], An[ke, n], sup_n, nsup_n, spec_n, wI, S8, C)
                row = _nodal_hessian(Wn[n], In[n], cn[n], Gin[n], Mn, Lm, Rm, row)
            for p in range(nq):
                _measure_weights(cg[p], dmg[p], 4, 10, wI)
                _invariant_curvature(Xg[p], Ag[ke, p], sup_i, nsup_i, spec_i, wI, S8, C)
                row = _interior_hessian(Wg[p], Ig[p], cg[p], Gig[p], Mg, Lm, Rm, row)
            np.dot(Lm[:row].T, Rm[:row], Kh)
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
            # K = Kh + Khᵀ written row by row (contiguous stores: writing the two triangles at once, half of them
            # strided, cost a tenth of the kernel), exactly symmetric
            for r in range(nd):
                for t in range(nd):
                    K[e, r, t] = Kh[r, t] + Kh[t, r]
        return OK, 0


def supports(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The shape functions each point vector depends on, over all elements and points of A (nel, np, nv, ns):
    sup (nv, ns) with the first nsup[v] entries used (the ANCF interpolation is sparse: r_y only from the nodal
    r_y, r_x and r_xx only from the nodal r and r_x)."""
    used = np.any(A != 0.0, axis=(0, 1))
    nsup = used.sum(axis=1).astype(np.int64)
    sup = np.zeros(used.shape, dtype=np.int64)
    for v in range(used.shape[0]):
        sup[v, :nsup[v]] = np.flatnonzero(used[v])
    return sup, nsup


def spec_array(spec) -> np.ndarray:
    """Invariant specification as integers (nI, 4): kind (0 dot, 1 triple product), i, j, k."""
    return np.array([(0 if s[0] == "dot" else 1, s[1], s[2], s[3] if len(s) > 3 else -1) for s in spec],
                    dtype=np.int64)


def evaluate(ev, qe: np.ndarray, order: int, ue: np.ndarray | None = None, linearized: np.ndarray | None = None):
    """(U, R, K, eps, status) of the compiled kernel for the StructuralEnergy ev (its operators, weights and
    reference strains); ``ue`` given: K is the initial-stress matrix of the increment ue, R is not computed and
    comes back None, and ``linearized`` (nel, nε), if given, receives the linearized strains ∇ε(qe)·ue (order >= 1)."""
    nel = qe.shape[0]
    nd = ev.nd
    stress = ue is not None
    U = np.empty(nel)
    R = np.empty((nel, nd)) if order >= 1 and not stress else np.empty((0, nd))
    K = np.empty((nel, nd, nd)) if order >= 2 else np.empty((0, nd, nd))
    eps = np.empty((nel, ev.omega.shape[1]))
    status, elem = _evaluate(np.ascontiguousarray(qe, dtype=float), ev.kind, ev.Ag_k, ev.An_k, ev.xg, ev.xs, ev.DF_k, ev.omega_k,
                             ev.eps0_c, ev.u0_c, ev.offsets, ev.spec_i, ev.spec_n, *ev.supports, ev.timoshenko, ev.green, order,
                             stress, np.ascontiguousarray(ue, dtype=float) if stress else qe[:0], U, R, K, eps,
                             linearized if linearized is not None else eps[:0])
    return U, (R if order >= 1 and not stress else None), (K if order >= 2 else None), eps, status
