"""Element evaluator of the structural energy (paper eq. 27, ``forms.structural``): the field's six
centre-line vectors r_x, r_y, r_z, r_yx, r_zx, r_xx at the axial points are linear in the element
coordinates, so the exact residual and tangent follow from the density's gradient and Hessian.

Each term has its own axial rule, chosen so that the linear section vectors do not lock the cubic
centre line (measured on the elastica and the roll-up, see tests/test_structural_model.py):
- axial strain and bending (on the centre line, eq. 27's second x-derivatives): the model's rule
  (5 Gauss points by default);
- shear: the element midpoint, plus ``shear_stabilization`` (0.3) times the 2-point Gauss value.
  Tied at more points, the stiff shear term forces the quadratic tangent to follow the linear section
  rotation and the element locks; the small 2-point share removes the one zero-energy (hourglass)
  mode of midpoint shear, so the eigenvalue test still finds exactly 6 zero eigenvalues;
- torsion: the model's rule (with 2 points, a soft twist of a slender section could run away in a
  large-deformation dynamic run: the soft pendulum with a 9 mm square-equivalent section);
- section deformation (the h ~ 0 penalty of section 4): at the two nodes, where r_y and r_z are
  the nodal vectors themselves: between nodes, linearly interpolated rotated vectors shrink, and a
  stiff penalty there would resist any large rotation within an element.

The 0.3 share of 2-point shear is a compromise measured on three cases: smaller shares make the
elastica and roll-up more accurate but leave the tilt of the section against the tangent so soft
that a soft pendulum (E = 0.7 MPa) runs away under gravity and the tip section of a cantilever
under an end moment over-rotates by 2-3 %.

As eq. 27 is written, bending is carried by the centre line and the clamp holds its tangent, so
this model has no Timoshenko shear deflection: a cantilever's tip load gives PL^3/3EI, without the
PL/(k G A) term (the shear energy measures the section's tilt against the tangent but does not move
the centre line). Use the continuum model where shear deflection matters (stocky beams).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import skfem

from forms.structural import StructuralStiffness, StructuralTerms, structural_density, structural_strains

from .kernel import scalar_basis_arrays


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
    phi, dphi = scalar_basis_arrays(basis)                      # (8, 3, nel, nq)
    ddphi = np.stack([basis.basis[3 * s][0].hess[0, 0, 0, 0] for s in range(phi.shape[0])])
    A = np.stack([dphi[:, 0], phi[:, 1], phi[:, 2], dphi[:, 1], dphi[:, 2], ddphi])   # (6, 8, nel, nq)
    return np.ascontiguousarray(A.transpose(2, 3, 0, 1))


def _rule(kind, n: int):
    if kind == "nodes":
        return np.array([0.0, 1.0]), np.array([0.5, 0.5])
    if kind == "lobatto":      # Gauss-Lobatto with 4 points: the two nodes and two interior points
        a = 0.5 / np.sqrt(5.0)
        return np.array([0.0, 0.5 - a, 0.5 + a, 1.0]), np.array([1.0, 5.0, 5.0, 1.0]) / 12.0
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def structural_evaluator(basis, q0_beam: np.ndarray, beam, stiffness: StructuralStiffness | None = None,
                         terms: StructuralTerms | None = None, shear_correction: bool = True,
                         shear_stabilization: float = 0.3):
    """Callable (qe (nel, 24), order) -> (U (nel,), dU/de (nel, 24), d2U/de2 (nel, 24, 24))."""
    terms = terms or StructuralTerms()
    stiff = stiffness or stiffness_of(beam, shear_correction)
    ns = basis.Nbfun // 3
    nd = 3 * ns
    q0e = q0_beam[basis.element_dofs.T].reshape(-1, ns, 3)
    off = StructuralTerms(False, False, False, False, False)
    nfull = basis.X.shape[1]
    # quintic element (ns = 14): one polynomial degree more in the section vectors than the paper's
    # element, so each reduced rule gets two more points: shear 3 (+ 4-point share) and the
    # section penalty at 4 Gauss-Lobatto points (cubic Hermite section vectors follow a rotation closely)
    quintic = ns == 14
    shear_rules = (("gauss", 3), ("gauss", 4)) if quintic else (("gauss", 1), ("gauss", 2))
    plan = [(replace(off, axial=terms.axial, bending=terms.bending), ("gauss", nfull), 1.0),
            (replace(off, shear=terms.shear), shear_rules[0], 1.0 - shear_stabilization),
            (replace(off, shear=terms.shear), shear_rules[1], shear_stabilization),
            (replace(off, torsion=terms.torsion), ("gauss", nfull), 1.0),
            (replace(off, section=terms.section), ("lobatto", 4) if quintic else ("nodes", 2), 1.0)]
    parts = []
    for active, (kind, n), scale in plan:
        if not any(vars(active).values()) or scale == 0.0:
            continue   # a term that is off costs nothing
        x, w = _rule(kind, n)
        b = basis if (kind, n) == ("gauss", nfull) else skfem.CellBasis(
            basis.mesh, basis.elem, quadrature=(x[None, :], w), disable_doflocs=True)
        A = centreline_operators(b)
        wq = scale * np.abs(b.mapping.DF(b.X)[0, 0]) * b.W[None, :]           # (nel, nq)
        ref = structural_strains(np.einsum("eqks,esc->eqkc", A, q0e))
        parts.append((A, wq, ref, active))

    def evaluate(qe: np.ndarray, order: int = 2):
        nel = qe.shape[0]
        Q = qe.reshape(nel, ns, 3)
        U = np.zeros(nel)
        R = np.zeros((nel, ns, 3)) if order >= 1 else None
        K = np.zeros((nel, ns, 3, ns, 3)) if order >= 2 else None
        for A, wq, ref, active in parts:
            X = np.einsum("eqks,esc->eqkc", A, Q)
            out = structural_density(X, ref, stiff, active, order)
            W = out if order == 0 else out[0]
            U += np.einsum("eq,eq->e", wq, W)
            if order >= 1:
                R += np.einsum("eq,eqks,eqkc->esc", wq, A, out[1])
            if order >= 2:
                # K = sum_q (A_q x I3)^T H_q (A_q x I3), as two batched matrix products
                nq, nk = A.shape[1], A.shape[2]
                H = (out[2] * wq[:, :, None, None, None, None]).reshape(nel * nq, nk, 3 * nk * 3)
                Af = A.reshape(nel * nq, nk, ns)
                T1 = np.matmul(Af.transpose(0, 2, 1), H).reshape(nel * nq, ns * 3, nk, 3)
                T2 = np.matmul(T1.transpose(0, 1, 3, 2).reshape(nel * nq, nd * 3, nk), Af)   # (., (s,c,d), t)
                K += T2.reshape(nel, nq, ns, 3, 3, ns).sum(axis=1).transpose(0, 1, 2, 4, 3)
        return U, (R.reshape(nel, nd) if R is not None else None), (K.reshape(nel, nd, nd) if K is not None else None)

    return evaluate
