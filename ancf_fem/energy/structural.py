"""Element evaluator of the structural energy (paper eq. 27) with Timoshenko shear by assumed nodal shear
and linked curvature; the pointwise measures (polar section frame, curvatures) are forms/structural.py.

Energy per element, x the reference coordinate, ' = d/dx, δ = value minus its reference value:

    U = ∫ ½ [EA δΓ1² + GJ δK1² + EIy δK2² + EIz δK3²] dx              (the model's Gauss points)
      + ∫ ½ [GAy δγ2,h² + GAz δγ3,h²] dx                                 (exact for the linear γ_h: 2 points)
      + Σ_nodes (L/2) W_sec(a, b, c)                                     (section 4: the section keeps its shape)

Shear (Timoshenko, both planes). The shear is taken at the two nodes only, from the nodal vectors,
Γ_i = A_iᵀ r_x,i with A_i the polar section frame of the nodal r_y, r_z, and interpolated linearly,
γ_h(x) = (1 - ξ) Γ_A + ξ Γ_B. Bending is measured on the cubic centre line, κ = r_x × r_xx / |r_x|²
projected on the section frame (K2cl = κ·e_y, K3cl = κ·e_z), and corrected by the shear gradient:

    K2 = K2cl + γ3,h',   K3 = K3cl - γ2,h'

(signs: a section rotation θ about -y with deflection w along z gives Γ3 = w' - θ and K2cl = -w'',
the section curvature -θ' = K2cl + Γ3'; likewise K3 = ψ' = K3cl - Γ2' in the x-y plane). This is the
interdependent ("linked") interpolation of Timoshenko elements (Tessler & Dong 1981; Reddy 1997,
CMAME 149:113; Jelenić & Papa 2011, Arch. Appl. Mech. 81:171), here in objective large-rotation
measures. Linearized on a straight beam it is a Timoshenko element with cubic deflection w and the
quadratic rotation θ* = w' - γ_h, whose nodal values are the nodal section rotations: the energy is the
exact Timoshenko energy of the pair (w, θ*), so the element is a conforming Ritz approximation, and the
tip-loaded cantilever's exact solution (w cubic, γ constant, θ quadratic) lies in its space: the tip
deflection PL³/3EI + PL/(kGA) is reproduced for every mesh and slenderness, and for thin beams
(γ_h -> 0) bending is the exact Euler-Bernoulli cubic on the centre line, with no locking (measuring
curvature from linear section vectors instead gives the tip error -1/(4 n²) of constant-curvature
elements; tying shear at Gauss points pins r_x's quadratic part to the linear section field). No share
or factor is tuned on cases.

Axial strain at the Gauss points, consistent with the assumed shear: |r_x|² = Γ1² + Γ2² + Γ3² in the
section frame, so Γ1 = √(r_x·r_x - γ2,h² - γ3,h²). Torsion K1 = e_z·e_y' from the polar frame of the
interpolated r_y, r_z (forms/structural.py). The section-deformation law W_sec is the isotropic plane law
of the metric change (e11 = Δa/2, e22 = Δb/2, g = Δc): ½ (2μ+λ)(e11² + e22²) + λ e11 e22 + ½ μ g² with
2μ+λ = EA_sec, μ = GA_sec, so that it, too, does not depend on the roll of the pair; it sits at the nodes,
where r_y, r_z are the nodal vectors (between nodes linearly interpolated rotated vectors shrink, and a
stiff term there would resist rotation within an element).

Euler-Bernoulli variant (StructuralTerms(shear=False), a scene's ``shear = false``): no linked correction
(K2 = K2cl, K3 = K3cl) and Γ1 = |r_x| - |r_x0|: the centre line is an exact Euler-Bernoulli cubic. The
nodal shear energy stays as the tie that keeps each nodal section normal to the tangent (it does not
move the centre line, so it adds no shear deflection); the clamp then holds the direction of r_x too.

Quintic element (order 5): not supported (ancf_fem.model refuses it). Its cubic section vectors carry nodal
tilt rates r_yx·e_x, r_zx·e_x that this construction leaves without stiffness (4 zero-energy modes per
element, measured); the analogue would interpolate the shear by cubic Hermite functions from the nodal
shear and its x-derivative, which is not derived here.

Every strain is a function of a few basic measures (the interior set at the Gauss points, the nodal set
at the two nodes) whose exact gradients and Hessians come from forms.structural; the element tangent is
Σ ω ∇ε ∇εᵀ + Σ σ ∇²ε (σ = ω δ), assembled for all elements and points in one vectorized pass (one point set at
the Gauss points, one at the nodes). When numba imports, the whole evaluation (energy, gradient, Hessian,
initial-stress matrix) runs as one compiled pass over all points of all elements
(ancf_fem.energy.structural_kernel, the same chain rule written out); this numpy path, forward jets over the
invariants, is the reference it is tested against (``ANCF_NO_NUMBA=1`` selects it; ``ev.compiled = False`` too).
"""
from __future__ import annotations

import numpy as np
import skfem

from forms.structural import (INTERIOR, NODAL, StructuralStiffness, StructuralTerms, interior_measures,
                              nodal_measures, section_frame)

from . import kernel, structural_kernel
from .kernel import scalar_basis_arrays
from ..fe.quadrature import gauss_legendre

_R8 = 1.0 / (2.0 * np.sqrt(2.0))


def stiffness_of(beam, shear_correction: bool = True) -> StructuralStiffness:
    """Section stiffnesses of eq. 27 from a beam's material and section (J: St. Venant constant)."""
    mat, sec = beam.material, beam.section
    k = sec.shear_factor(mat.nu) if shear_correction else 1.0
    return StructuralStiffness(EA=mat.E * sec.area, GAy=k * mat.G * sec.area, GAz=k * mat.G * sec.area,
                               GJ=mat.G * sec.torsion_constant, EIy=mat.E * sec.Iy, EIz=mat.E * sec.Iz,
                               EA_sec=mat.E * sec.area, GA_sec=mat.G * sec.area)


def centreline_operators(basis) -> np.ndarray:
    """A (nel, nq, 6, ns): the six vectors X_k = sum_s A_ks q_s at each axial point, from scikit-fem's
    basis arrays (r_x = r0', r_y, r_z, r_y', r_z', r_xx = r0'')."""
    phi, dphi = scalar_basis_arrays(basis)                      # (ns, 3, nel, nq)
    ddphi = np.stack([basis.basis[3 * s][0].hess[0, 0, 0, 0] for s in range(phi.shape[0])])
    A = np.stack([dphi[:, 0], phi[:, 1], phi[:, 2], dphi[:, 1], dphi[:, 2], ddphi])   # (6, ns, nel, nq)
    return np.ascontiguousarray(A.transpose(2, 3, 0, 1))


def _operators_at(basis, xi) -> np.ndarray:
    xi = np.asarray(xi, dtype=float)
    b = skfem.CellBasis(basis.mesh, basis.elem, quadrature=(xi[None, :], np.ones_like(xi)), disable_doflocs=True)
    return centreline_operators(b)


def _to_element(H: np.ndarray, A: np.ndarray) -> np.ndarray:
    """Σ_p (A_p ⊗ I3)ᵀ H_p (A_p ⊗ I3): H (nel, np, nv, 3, nv, 3), A (nel, np, nv, ns) -> (nel, 3 ns, 3 ns)."""
    nel, npt, nv = H.shape[:3]
    ns = A.shape[-1]
    N = nel * npt
    Af = A.reshape(N, nv, ns)
    T1 = np.matmul(Af.transpose(0, 2, 1), H.reshape(N, nv, 9 * nv))               # (N, s, (c, l, d))
    T1 = T1.reshape(N, ns, 3, nv, 3).transpose(0, 1, 2, 4, 3).reshape(N, ns * 9, nv)
    T2 = np.matmul(T1, Af).reshape(nel, npt, ns, 3, 3, ns)                          # (s, c, d, t)
    return T2.sum(axis=1).transpose(0, 1, 2, 4, 3).reshape(nel, 3 * ns, 3 * ns)


def _grad_to_element(dX: np.ndarray, A: np.ndarray) -> np.ndarray:
    """∂m/∂X (nel, np, nm, nv, 3) -> ∂m/∂q (nel, np, nm, 3 ns)."""
    G = np.einsum("epmkc,epks->epmsc", dX, A)
    return G.reshape(G.shape[:3] + (-1,))


class StructuralEnergy:
    """Evaluator of one beam's structural energy: ``ev(qe, order)``, ``section_forces``, ``stress_matrix``
    (the element-evaluator interface of ancf_fem.model)."""

    def __init__(self, basis, q0_beam: np.ndarray, beam, stiffness: StructuralStiffness | None = None,
                 terms: StructuralTerms | None = None, shear_correction: bool = True):
        self.terms = terms or StructuralTerms()
        self.compiled = structural_kernel.AVAILABLE         # set False for the numpy reference path
        self.stiffness = stiffness or stiffness_of(beam, shear_correction)
        self.timoshenko = bool(self.terms.shear)
        self.ns = basis.Nbfun // 3
        self.nd = 3 * self.ns
        self.basis = basis
        nel = basis.mesh.t.shape[1]
        self.nel = nel
        self.xg = np.asarray(basis.X[0], dtype=float)                       # the model's Gauss points
        self.Ag = centreline_operators(basis)                               # (nel, nq, 6, ns)
        self.An = np.ascontiguousarray(_operators_at(basis, [0.0, 1.0])[:, :, :3])
        self.DF = basis.mapping.DF(basis.X)[0, 0][:, 0]                     # dx/dξ (signed)
        Le = np.abs(self.DF)
        self.wq = Le[:, None] * np.asarray(basis.W)[None, :]                # (nel, nq)
        self.xs, ws = gauss_legendre(2)
        self.ws = Le[:, None] * ws[None, :]
        if not beam.family.structural:
            raise ValueError(f"the structural model is derived for the paper's element (8 scalar shape functions), "
                             f"got the {beam.family.name} element ({self.ns})")
        self.wl = Le[:, None] * np.array([0.5, 0.5])[None, :]             # the section term at the two nodes
        st = self.stiffness
        per = lambda v: np.broadcast_to(np.asarray(v, dtype=float), (nel,))[:, None]   # noqa: E731
        # (block, weight ω (nel, npts)) of every active strain
        t = self.terms
        blocks = []
        if t.axial:
            blocks.append(("axial", per(st.EA) * self.wq))
        if t.torsion:
            blocks.append(("torsion", per(st.GJ) * self.wq))
        if t.bending:
            blocks += [("bend2", per(st.EIy) * self.wq), ("bend3", per(st.EIz) * self.wq)]
        blocks += [("shear2", per(st.GAy) * self.ws), ("shear3", per(st.GAz) * self.ws)]
        if t.section:
            ea, ga = per(st.EA_sec), per(st.GA_sec)
            blocks += [("sec_s", 2.0 * (ea - ga) * self.wl), ("sec_d", 2.0 * ga * self.wl), ("sec_g", ga * self.wl)]
        self.blocks = [name for name, _ in blocks]
        self.omega = np.concatenate([w for _, w in blocks], axis=1)          # (nel, nε)
        self.q0e = np.asarray(q0_beam, dtype=float)[basis.element_dofs.T]
        self.green = self.terms.axial_strain == "green"
        self.u0 = 1.0
        ref = self._strains(self.q0e, 0)
        if self.green and "u" in ref:
            self.u0 = ref["u"]                                              # Γ1,0² at the Gauss points
            ref = self._strains(self.q0e, 0)
        self.eps0 = ref["eps"]
        # the compiled kernel's view of the same data (structural_kernel.evaluate)
        starts = dict(zip(self.blocks, np.cumsum([0] + ref["sizes"][:-1])))
        self.offsets = np.array([starts.get(b, -1) for b in structural_kernel.BLOCKS], dtype=np.int64)
        self.spec_i, self.spec_n = structural_kernel.spec_array(INTERIOR), structural_kernel.spec_array(NODAL)
        self.supports = structural_kernel.supports(self.Ag) + structural_kernel.supports(self.An)
        # a writable copy always: a read-only view (broadcast_to of an array of the right shape) is another numba
        # type, and the kernel would be compiled twice (some 25 s each from a cold cache)
        self.u0_c = np.array(np.broadcast_to(self.u0, self.wq.shape), dtype=float, order="C")
        self.omega = np.ascontiguousarray(self.omega)
        self.xs = np.ascontiguousarray(self.xs, dtype=float)
        self.DF = np.ascontiguousarray(self.DF, dtype=float)
        self.eps0_c = np.ascontiguousarray(self.eps0, dtype=float)
        # elements with equal operators and weights (a uniform mesh) share one copy of them in the kernel
        # (kernel.element_kinds: the operators are functions of the parameter length dx/dxi, the weights of it
        # and of the stiffnesses, omega / |dx/dxi|; each bound KEY_ULPS eps of its inputs' magnitude)
        stiff = self.omega / Le[:, None]
        tol = kernel.key_tol(np.r_[np.max(np.abs(basis.mesh.p)), np.max(np.abs(stiff), axis=0)])
        self.kind, first = kernel.element_kinds(np.concatenate([self.DF[:, None], stiff], axis=1), tol)
        self.Ag_k, self.An_k = np.ascontiguousarray(self.Ag[first]), np.ascontiguousarray(self.An[first])
        self.DF_k, self.omega_k = np.ascontiguousarray(self.DF[first]), np.ascontiguousarray(self.omega[first])
        if structural_kernel.AVAILABLE:
            # the reference strains as the kernel rounds them, so that the reference is stress-free to the bit
            self.eps0_c = self._compiled(self.q0e, 0)[3]

    # ---- strains --------------------------------------------------------------------------
    def _strains(self, qe: np.ndarray, order: int) -> dict:
        """All active strains of the elements (nel, nε) and, for order >= 1, their gradients (nel, nε, nd),
        with what the Hessian contraction needs."""
        Ag, xg = self.Ag, self.xg
        nel, nq = Ag.shape[:2]
        Q = qe.reshape(nel, self.ns, 3)
        Xg = np.einsum("eqks,esc->eqkc", Ag, Q).reshape(nel * nq, 6, 3)
        Xn = np.einsum("eqks,esc->eqkc", self.An, Q).reshape(nel * 2, 3, 3)
        Pg, Pn = interior_measures(Xg, order), nodal_measures(Xn, order)
        mg, mn = Pg.values.reshape(nel, nq, 4), Pn.values.reshape(nel, 2, 6)
        out = {"Pg": Pg, "Pn": Pn, "Ag": Ag, "xg": xg}
        if order >= 1:
            Gg = _grad_to_element(Pg.gradient().reshape(nel, nq, 4, 6, 3), Ag)          # (nel, nq, 4, nd)
            Gn = _grad_to_element(Pn.gradient().reshape(nel, 2, 6, 3, 3), self.An)      # (nel, 2, 6, nd)
        ml, Gl = mn, (Gn if order >= 1 else None)                        # section term at the nodes
        lin = lambda x, A, B: (1.0 - x)[None, :] * A[:, None] + x[None, :] * B[:, None]   # noqa: E731
        eps, grads = [], []
        DF = self.DF[:, None]
        (g1h, g2h, g3h), u_lin, K2, K3 = _linked(mg, mn, xg, self.DF, self.timoshenko)
        if order >= 1:
            lin_g = lambda x, GA, GB: ((1.0 - x)[None, :, None] * GA[:, None] + x[None, :, None] * GB[:, None])  # noqa: E731
            dg2h, dg3h = lin_g(xg, Gn[:, 0, 1], Gn[:, 1, 1]), lin_g(xg, Gn[:, 0, 2], Gn[:, 1, 2])
            out.update(Gg=Gg, Gn=Gn, Gl=Gl, dg2h=dg2h, dg3h=dg3h)
        for name in self.blocks:
            if name == "axial":
                # u <= 0: a section sheared by 90 degrees or more against the slope, reachable only through
                # a failed iterate: its energy is not defined, so it comes out NaN (solvers reject the step)
                u = np.where(u_lin > 0.0, u_lin, np.nan)
                # the sign of Γ1 (an element turned inside out, reachable only through u = 0) from the
                # nodal Γ1; piecewise constant, so it does not enter the derivatives
                if self.green:
                    ax = 0.5 * u / self.u0                   # d eps / du = 1 / (2 u0), d2 eps / du2 = 0
                    du_coef = 0.5 / self.u0
                else:
                    ax = np.where(g1h < 0.0, -1.0, 1.0) * np.sqrt(u)
                    du_coef = 0.5 / ax
                out.update(ax=ax, u=u, du_coef=du_coef, g2h=g2h, g3h=g3h)
                eps.append(ax)
                if order >= 1:
                    du = Gg[:, :, 3] - ((2 * g2h[..., None] * dg2h + 2 * g3h[..., None] * dg3h) if self.timoshenko else 0.0)
                    grads.append(du * du_coef[..., None])
            elif name == "torsion":
                eps.append(mg[..., 0])
                if order >= 1:
                    grads.append(Gg[:, :, 0])
            elif name in ("bend2", "bend3"):
                j, node, sign = (1, 2, 1.0) if name == "bend2" else (2, 1, -1.0)
                eps.append(K2 if name == "bend2" else K3)
                if order >= 1:
                    g = Gg[:, :, j]
                    if self.timoshenko:
                        g = g + sign * ((Gn[:, 1, node] - Gn[:, 0, node]) / DF)[:, None]
                    grads.append(g)
            elif name in ("shear2", "shear3"):
                node = 1 if name == "shear2" else 2
                eps.append(lin(self.xs, mn[:, 0, node], mn[:, 1, node]))
                if order >= 1:
                    grads.append(lin_g(self.xs, Gn[:, 0, node], Gn[:, 1, node]))
            elif name == "sec_s":
                eps.append(_R8 * (ml[..., 3] + ml[..., 4]))
                if order >= 1:
                    grads.append(_R8 * (Gl[:, :, 3] + Gl[:, :, 4]))
            elif name == "sec_d":
                eps.append(_R8 * (ml[..., 3] - ml[..., 4]))
                if order >= 1:
                    grads.append(_R8 * (Gl[:, :, 3] - Gl[:, :, 4]))
            elif name == "sec_g":
                eps.append(ml[..., 5])
                if order >= 1:
                    grads.append(Gl[:, :, 5])
        out["eps"] = np.concatenate(eps, axis=1)
        out["sizes"] = [e.shape[1] for e in eps]
        if order >= 1:
            out["V"] = np.concatenate(grads, axis=1)
        return out

    def _curvature(self, S: dict, sigma: np.ndarray) -> np.ndarray:
        """Σ_k σ_k ∂²ε_k/∂q² (nel, nd, nd) for strain weights σ (nel, nε)."""
        nel, nq = S["Ag"].shape[:2]
        cg = np.zeros((nel, nq, 4))
        cn = np.zeros((nel, 2, 6))
        cl = cn
        rows, coefs = [], []
        xg, xs, DF = S["xg"], self.xs, self.DF
        parts = np.split(sigma, np.cumsum(S["sizes"])[:-1], axis=1)
        for name, s in zip(self.blocks, parts):
            if name == "axial":
                # eps = f(u), u = xx - g2h² - g3h²: σ ∇²eps = σ f' ∇²u + σ f'' ∇u ∇uᵀ
                a = s * S["du_coef"]
                cg[..., 3] += a
                if not self.green:                   # f = √u: σ f'' ∇u ∇uᵀ = -(σ / eps) ∇eps ∇epsᵀ
                    rows.append(S["V"][:, :nq])      # the axial strain's own gradient comes first
                    coefs.append(-s / S["ax"])
                r = -2.0 * a
                if self.timoshenko:
                    for node, gh, dgh in ((1, S["g2h"], S["dg2h"]), (2, S["g3h"], S["dg3h"])):
                        c = r * gh
                        cn[:, 0, node] += np.sum(c * (1.0 - xg), axis=1)
                        cn[:, 1, node] += np.sum(c * xg, axis=1)
                        rows.append(dgh)
                        coefs.append(r)
            elif name == "torsion":
                cg[..., 0] += s
            elif name in ("bend2", "bend3"):
                j, node, sign = (1, 2, 1.0) if name == "bend2" else (2, 1, -1.0)
                cg[..., j] += s
                if self.timoshenko:
                    tot = sign * np.sum(s, axis=1) / DF
                    cn[:, 1, node] += tot
                    cn[:, 0, node] -= tot
            elif name in ("shear2", "shear3"):
                node = 1 if name == "shear2" else 2
                cn[:, 0, node] += s @ (1.0 - xs)
                cn[:, 1, node] += s @ xs
            elif name == "sec_s":
                cl[..., 3] += _R8 * s
                cl[..., 4] += _R8 * s
            elif name == "sec_d":
                cl[..., 3] += _R8 * s
                cl[..., 4] -= _R8 * s
            elif name == "sec_g":
                cl[..., 5] += s
        K = self._block(S["Pg"], cg.reshape(nel * nq, 4), S["Ag"])
        K += self._block(S["Pn"], cn.reshape(nel * 2, 6), self.An)
        if rows:
            Vr = np.concatenate(rows, axis=1)
            K += np.matmul(Vr.transpose(0, 2, 1) * np.concatenate(coefs, axis=1)[:, None, :], Vr)
        return K

    def _block(self, P, c: np.ndarray, A: np.ndarray) -> np.ndarray:
        """Σ_points (A ⊗ I3)ᵀ [Σ_m c_m ∂²m/∂X²] (A ⊗ I3) (the numpy reference)."""
        nel, npt, nv = A.shape[:3]
        return _to_element(P.hessian(c).reshape(nel, npt, nv, 3, nv, 3), A)

    # ---- the evaluator interface ------------------------------------------------------------
    def __call__(self, qe: np.ndarray, order: int = 2):
        """(U (nel,), dU/dqe (nel, nd), d2U/dqe2 (nel, nd, nd)); None for the orders not asked for."""
        if self.compiled:
            return self._compiled(qe, order)[:3]
        S = self._strains(np.asarray(qe, dtype=float), order)
        delta = S["eps"] - self.eps0
        sig = self.omega * delta
        U = 0.5 * np.einsum("ek,ek->e", sig, delta)
        if order == 0:
            return U, None, None
        V = S["V"]
        R = np.einsum("ek,ekd->ed", sig, V)
        if order == 1:
            return U, R, None
        K = np.matmul(V.transpose(0, 2, 1) * self.omega[:, None, :], V) + self._curvature(S, sig)
        K = 0.5 * (K + K.transpose(0, 2, 1))
        return U, R, K

    def stress_matrix(self, qe: np.ndarray, ue: np.ndarray) -> np.ndarray:
        """Initial-stress matrix Σ_k ω_k (∇ε_k·ue) ∂²ε_k/∂q² at qe (nel, nd, nd): the stresses of the
        linearized strain of the increment ue, frozen, times the curvature of the strains (the classical
        geometric matrix of linear buckling, REMEDIES.md section 3)."""
        if self.compiled:
            return self._compiled(qe, 2, ue)[2]
        S = self._strains(np.asarray(qe, dtype=float), 2)
        sig = self.omega * np.einsum("ekd,ed->ek", S["V"], np.asarray(ue, dtype=float))
        K = self._curvature(S, sig)
        return 0.5 * (K + K.transpose(0, 2, 1))

    def _compiled(self, qe: np.ndarray, order: int, ue: np.ndarray | None = None, linearized=None):
        qe = np.asarray(qe, dtype=float)
        out = structural_kernel.evaluate(self, qe, order, ue, linearized)
        if out[4] != structural_kernel.OK:
            self._strains(qe, 0)              # raises the numpy path's message naming the point
            raise ValueError("degenerate section or centre line")
        return out

    def mixed(self, qe: np.ndarray, dqe: np.ndarray, base: np.ndarray | None = None):
        """(U, dU/dqe, mixed tangent) at qe after the Newton increment dqe: the mixed-integration-point tangent
        (Magisano, Leonetti & Garcea 2017, CMAME 313:986, sections 3-4), derived exactly for this energy.

        With the stress resultants σ_k at the strain points as independent unknowns, Π(q, σ) = Σ_k [σ_k δε_k(q)
        - σ_k² / (2 ω_k)] - W_ext. Newton on (q, σ) with σ condensed point by point has the displacement method's
        right-hand side and the iteration matrix Σ ω ∇ε ∇εᵀ + Σ σ_k ∇²ε_k, where σ is the stress of the last mixed
        iterate: the stress of the *linearized* strain at the previous iterate q_p = qe - dqe,
        σ_k = ω_k (δε_k(q_p) + ∇ε_k(q_p)·dqe), not ω_k δε_k(qe). A rotation increment, whose linearized axial and
        shear strain is zero while its exact strain is the spurious stretch of a straight chord, then carries no
        axial force into the next tangent: the zig-zag of the displacement iterations through axial residuals
        goes. ``base``: the state q_p whose linearized strain the stresses extrapolate by dqe (default qe - dqe; a
        predictor's start differs). One first-order strain evaluation at q_p more than ``__call__`` (compiled:
        ``_compiled_mixed``)."""
        qe, dqe = np.asarray(qe, dtype=float), np.asarray(dqe, dtype=float)
        if self.compiled:
            return self._compiled_mixed(qe, dqe, qe - dqe if base is None else np.asarray(base, dtype=float))
        P = self._strains(qe - dqe if base is None else np.asarray(base, dtype=float), 1)
        sig_lin = self.omega * (P["eps"] - self.eps0 + np.einsum("ekd,ed->ek", P["V"], dqe))
        S = self._strains(qe, 2)
        delta = S["eps"] - self.eps0
        sig = self.omega * delta
        V = S["V"]
        U = 0.5 * np.einsum("ek,ek->e", sig, delta)
        R = np.einsum("ek,ekd->ed", sig, V)
        K = np.matmul(V.transpose(0, 2, 1) * self.omega[:, None, :], V) + self._curvature(S, sig_lin)
        return U, R, 0.5 * (K + K.transpose(0, 2, 1))

    def _compiled_mixed(self, qe: np.ndarray, dqe: np.ndarray, qp: np.ndarray):
        """``mixed`` through the compiled kernel:

        - the strains at q_p and their linearization along dqe, ∇ε(q_p)·dqe, from one first-order pass of the
          kernel in its stress mode (which forms ∇ε·ue for the initial-stress matrix anyway);
        - the tangent with the stresses σ_lin is the kernel's plain tangent with the reference strains shifted to
          ε(q) - σ_lin / ω (its stresses are ω (ε - ε0)): Σ ω ∇ε ∇εᵀ + Σ σ_lin ∇²ε, exactly; U and R come from the
          kernel with the true reference strains."""
        U, R, _, eps_q, _ = self._compiled(qe, 1)
        lin = np.empty_like(eps_q)
        eps_p = self._compiled(np.ascontiguousarray(qp), 1, np.ascontiguousarray(dqe), lin)[3]
        sig_lin = self.omega * (eps_p - self.eps0 + lin)
        safe = np.where(self.omega != 0.0, self.omega, 1.0)
        eps0 = np.where(self.omega != 0.0, eps_q - sig_lin / safe, eps_q)
        out = structural_kernel.evaluate(_Shifted(self, eps0), np.ascontiguousarray(qe), 2)
        if out[4] != structural_kernel.OK:
            self._strains(qe, 0)                   # raises the numpy path's message naming the point
            raise ValueError("degenerate section or centre line")
        return U, R, out[2]

    def section_forces(self, qe: np.ndarray, xi) -> tuple[np.ndarray, np.ndarray]:
        """Section forces F (nel, m, 6) = (N, Q2, Q3, T, M2, M3) at local points xi (m,) in [0, 1], in the
        polar section frame, and that frame A (nel, m, 3, 3) with columns (e_x, e_y, e_z) in global axes.
        N = EA δΓ1 (EA times the Green strain with StructuralTerms(axial_strain="green")), Q = GA δγ_h (the interpolated nodal shear; in the Euler-Bernoulli variant the tie
        that keeps the section on the tangent, not an equilibrium shear), T = GJ δK1, M2 = EIy δK2,
        M3 = EIz δK3: the derivatives of the energy density with respect to its strain measures."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        if xi.ndim != 1 or np.any(xi < 0.0) or np.any(xi > 1.0):
            raise ValueError(f"xi must be local points in [0, 1], got {xi.tolist()}")
        qe = np.asarray(qe, dtype=float)
        Ax = _operators_at(self.basis, xi)
        st = self.stiffness
        out = [self._strains_at(q, Ax, xi) for q in (qe, self.q0e)]
        if self.green:                       # Green axial strain ½ (u - u0) / u0 instead of the stretch
            for o in out:
                o["ax"] = 0.5 * o["u"] / out[1]["u"]
        out[0].pop("u"), out[1].pop("u")
        d = {k: out[0][k] - out[1][k] for k in out[0] if k != "frame"}
        per = lambda v: np.broadcast_to(np.asarray(v, dtype=float), (self.nel,))[:, None]   # noqa: E731
        F = np.stack([per(st.EA) * d["ax"], per(st.GAy) * d["g2"], per(st.GAz) * d["g3"], per(st.GJ) * d["K1"],
                      per(st.EIy) * d["K2"], per(st.EIz) * d["K3"]], axis=-1)
        return F, out[0]["frame"]

    def _strains_at(self, qe, Ax, xi) -> dict:
        nel, m = Ax.shape[:2]
        Q = qe.reshape(nel, self.ns, 3)
        X = np.einsum("eqks,esc->eqkc", Ax, Q)
        mg = interior_measures(X.reshape(nel * m, 6, 3), 0).values.reshape(nel, m, 4)
        Xn = np.einsum("eqks,esc->eqkc", self.An, Q).reshape(nel * 2, 3, 3)
        mn = nodal_measures(Xn, 0).values.reshape(nel, 2, 6)
        (g1, g2, g3), u, K2, K3 = _linked(mg, mn, xi, self.DF, self.timoshenko)
        ax = np.where(g1 < 0.0, -1.0, 1.0) * np.sqrt(np.where(u > 0.0, u, np.nan))   # as the energy: NaN past 90°
        return {"ax": ax, "u": u, "g2": g2, "g3": g3, "K1": mg[..., 0], "K2": K2, "K3": K3,
                "frame": section_frame(X[:, :, 1], X[:, :, 2])}



class _Shifted:
    """The evaluator ``ev`` seen by the compiled kernel with other reference strains ``eps0_c``."""

    def __init__(self, ev: StructuralEnergy, eps0: np.ndarray) -> None:
        self._ev, self.eps0_c = ev, np.ascontiguousarray(eps0, dtype=float)

    def __getattr__(self, name):
        return getattr(self._ev, name)


def _along(x: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Linear interpolation (nel, m, ...) between the node-0 values a (nel, ...) and node-1 values b at local x (m,)."""
    x = x.reshape((1, -1) + (1,) * (a.ndim - 1))
    return (1.0 - x) * a[:, None] + x * b[:, None]


def _linked(mg: np.ndarray, mn: np.ndarray, x: np.ndarray, DF: np.ndarray, timoshenko: bool):
    """The assumed-strain measures at local points x from the interior measures mg (nel, m, 4: K1, K2cl, K3cl,
    r_x.r_x) and the nodal ones mn (nel, 2, 6: Γ1, Γ2, Γ3, ...): the interpolated nodal strains Γh (3 arrays
    (nel, m)), u = r_x.r_x - Γ2h^2 - Γ3h^2 (Γ1^2) and the linked curvatures K2 = K2cl + Γ3h', K3 = K3cl - Γ2h'
    (Euler-Bernoulli: u = r_x.r_x, K = Kcl)."""
    gh = [_along(x, mn[:, 0, k], mn[:, 1, k]) for k in range(3)]
    if not timoshenko:
        return gh, mg[..., 3], mg[..., 1], mg[..., 2]
    u = mg[..., 3] - (gh[1] ** 2 + gh[2] ** 2)
    K2 = mg[..., 1] + ((mn[:, 1, 2] - mn[:, 0, 2]) / DF)[:, None]
    K3 = mg[..., 2] - ((mn[:, 1, 1] - mn[:, 0, 1]) / DF)[:, None]
    return gh, u, K2, K3


def structural_evaluator(basis, q0_beam: np.ndarray, beam, stiffness: StructuralStiffness | None = None,
                         terms: StructuralTerms | None = None, shear_correction: bool = True) -> StructuralEnergy:
    """The structural evaluator of one beam (see StructuralEnergy)."""
    return StructuralEnergy(basis, q0_beam, beam, stiffness, terms, shear_correction)
