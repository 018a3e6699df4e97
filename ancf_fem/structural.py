"""Element evaluator of the structural energy (paper eq. 27, ``forms.structural``): the field's five
centre-line vectors r_x, r_y, r_z, r_yx, r_zx at the axial points are linear in the element
coordinates, so the exact residual and tangent follow from the density's gradient and Hessian."""
from __future__ import annotations

import numpy as np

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
    """A (nel, nq, 5, 8): the five vectors X_k = sum_s A_ks q_s at each axial point, from scikit-fem's
    basis arrays (r_x = r0', r_y, r_z, r_y', r_z')."""
    phi, dphi = scalar_basis_arrays(basis)                      # (8, 3, nel, nq)
    A = np.stack([dphi[:, 0], phi[:, 1], phi[:, 2], dphi[:, 1], dphi[:, 2]])   # (5, 8, nel, nq)
    return np.ascontiguousarray(A.transpose(2, 3, 0, 1))


def structural_evaluator(basis, q0_beam: np.ndarray, beam, stiffness: StructuralStiffness | None = None,
                         terms: StructuralTerms | None = None, shear_correction: bool = True):
    """Callable (qe (nel, 24), order) -> (U (nel,), dU/de (nel, 24), d2U/de2 (nel, 24, 24))."""
    A = centreline_operators(basis)
    w = np.abs(basis.mapping.DF(basis.X)[0, 0]) * basis.W[None, :]        # (nel, nq)
    q0e = q0_beam[basis.element_dofs.T].reshape(-1, 8, 3)
    reference = structural_strains(np.einsum("eqks,esc->eqkc", A, q0e))
    stiff = stiffness or stiffness_of(beam, shear_correction)
    terms = terms or StructuralTerms()

    def evaluate(qe: np.ndarray, order: int = 2):
        nel = qe.shape[0]
        Q = qe.reshape(nel, 8, 3)
        X = np.einsum("eqks,esc->eqkc", A, Q)
        out = structural_density(X, reference, stiff, terms, order)
        W = out if order == 0 else out[0]
        U = np.einsum("eq,eq->e", w, W)
        if order == 0:
            return U, None, None
        R = np.einsum("eq,eqks,eqkc->esc", w, A, out[1]).reshape(nel, 24)
        if order == 1:
            return U, R, None
        H = out[2] * w[:, :, None, None, None, None]
        K = np.einsum("eqks,eqkcld,eqlt->esctd", A, H, A, optimize=True).reshape(nel, 24, 24)
        return U, R, K

    return evaluate
