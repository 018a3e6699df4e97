"""The element evaluator of the continuum energy (``forms.continuum``, hot path in ``ancf_fem.energy.kernel``):
energy, gradient and Hessian through the kernel, the initial-stress matrix, and the section forces as
section integrals of the stress that the energy carries.

Section forces (the BRIEF's evaluator interface ``ev.section_forces(qe, xi)``). With the strain of
``forms.continuum`` measured in the reference section frame R0, F = J J0^-1 R0 = J T and the second
Piola-Kirchhoff stress S = D eps, the first Piola-Kirchhoff stress is P = F S (rows global, columns R0).
The reference cross-section x = const is spanned by r_y0, r_z0 (the field is linear in y, z), so by
Nanson's formula its oriented area element is N0 dA0 = det(J0) J0^-T e_x dy dz, whose R0 components are
det(J0) T^T e_x = |r_y0 x r_z0| e1 (the unit normal is t_s0). The force and moment that the part at larger
s exerts on the part at smaller s (positive face, tension positive) are then

    f(x) = sum_sets sum_p w_p det(J0) P T^T e_x,          m(x) = sum_sets sum_p w_p (y r_y + z r_z) x (P T^T e_x),

the moment taken about the current centre-line point r(x); the sums run over the same integration sets as
the energy (``kernel.build_point_sets``): the section rule with D0 and, with the Poisson remedy, the
centre-line set with the Poisson block Dv and weight A (a force without an arm). Their components on the
current section triad A = [t_s, n_s, b_s] (eqs. 5-7) are (N, Q2, Q3) and (T, M2, M3).

The stress is pointwise stress recovery from the displacement field: it satisfies equilibrium only weakly,
to the discretization error (tests/test_section_forces.py measures it)."""
from __future__ import annotations

import numpy as np

from forms.continuum import section_points, strain_voigt, stress_tensor
from forms.field import section_frame

from . import kernel


def field_vectors(beam, qe: np.ndarray, xi: np.ndarray) -> dict[str, np.ndarray]:
    """r, r_x, r_y, r_z, r_yx, r_zx (each (nel, m, 3)) of element coordinates qe (nel, nd) at local points
    xi (m,) in [0, 1]; x is the reference arc length."""
    fam = beam.family
    nel = qe.shape[0]
    l = np.diff(beam.s_nodes)
    if l.size != nel:
        raise ValueError(f"beam {beam.name!r}: qe must hold all {l.size} elements, got {nel}")
    Q = np.asarray(qe, dtype=float).reshape(nel, fam.ns, 3)
    cols = fam.scalar_columns()
    N0 = fam.scalar_shape(xi[None, :], l[:, None], 0)            # (ns, nel, m)
    N1 = fam.scalar_shape(xi[None, :], l[:, None], 1)

    def interp(N, c):
        mask = cols == c
        return np.einsum("sem,esk->emk", N[mask], Q[:, mask])

    return {"r": interp(N0, 0), "r_x": interp(N1, 0), "r_y": interp(N0, 1), "r_z": interp(N0, 2),
            "r_yx": interp(N1, 1), "r_zx": interp(N1, 2)}


class ContinuumEvaluator:
    """Evaluator of one beam's continuum energy: ``ev(qe, order)`` -> (U, dU/dqe, d2U/dqe2) (``kernel.evaluate``),
    ``ev.stress_matrix(qe, ue)`` (``kernel.stress_matrix``) and ``ev.section_forces(qe, xi)`` (module docstring)."""

    def __init__(self, ref: kernel.ReferenceTensors, beam, sets, section_degree: int,
                 torsion_coefficients: np.ndarray | None = None) -> None:
        self.ref = ref
        self.beam = beam
        self.sets = [(kind, np.asarray(D, dtype=float)) for kind, D in sets]
        self.section_degree = int(section_degree)
        # A (4, 4) of the St. Venant torsion correction (T1) of forms.continuum, None when it is off
        self.torsion_coefficients = None if torsion_coefficients is None else np.asarray(torsion_coefficients, float)
        fam = beam.family
        e = np.arange(beam.elements)
        self._q0e = beam.reference_state()[fam.per_node * e[:, None] + np.arange(fam.element_dofs)[None, :]]

    def __call__(self, qe: np.ndarray, order: int = 2):
        return kernel.evaluate(qe, self.ref, order)

    def stress_matrix(self, qe: np.ndarray, ue: np.ndarray) -> np.ndarray:
        return kernel.stress_matrix(qe, ue, self.ref)

    def _points(self):
        for kind, D in self.sets:
            for y, z, w in section_points(kind, self.beam.section, self.section_degree):
                yield D, y, z, w

    def section_forces(self, qe: np.ndarray, xi) -> tuple[np.ndarray, np.ndarray]:
        """(F (nel, m, 6) = (N, Q2, Q3, T, M2, M3), A (nel, m, 3, 3) columns t_s, n_s, b_s) at local points xi."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        cur, ref = field_vectors(self.beam, qe, xi), field_vectors(self.beam, self._q0e, xi)
        R0 = section_frame(ref["r_y"], ref["r_z"])
        force = np.zeros(cur["r"].shape)
        moment = np.zeros(cur["r"].shape)
        for D, y, z, w in self._points():
            J = np.stack([cur["r_x"] + y * cur["r_yx"] + z * cur["r_zx"], cur["r_y"], cur["r_z"]], axis=-1)
            J0 = np.stack([ref["r_x"] + y * ref["r_yx"] + z * ref["r_zx"], ref["r_y"], ref["r_z"]], axis=-1)
            T = np.linalg.solve(J0, R0)
            F = J @ T
            S = stress_tensor(strain_voigt(F) @ D)
            # Nanson: N0 dA0 in R0 components is det(J0) T^T e_x dy dz
            normal = np.linalg.det(J0)[..., None] * T[..., 0, :]
            traction = w * np.einsum("...iK,...KL,...L->...i", F, S, normal)
            force += traction
            moment += np.cross(y * cur["r_y"] + z * cur["r_z"], traction)
        if self.torsion_coefficients is not None:
            f_c, m_c = self._torsion_flux(cur, ref, R0)
            force += f_c
            moment += m_c
        A = section_frame(cur["r_y"], cur["r_z"])
        F6 = np.concatenate([np.einsum("...ki,...k->...i", A, force), np.einsum("...ki,...k->...i", A, moment)],
                            axis=-1)
        return F6, A

    def _torsion_flux(self, cur: dict, ref: dict, R0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force and moment through the cut of the torsion correction (T1) of ``forms.continuum``, a density
        per unit length w = 1/2 det J0 h^T A h of the centre-line shear gradient h_(K, j) = d/dp_j C_0K
        (K = 1, 2; p = y, z; order (1, y), (1, z), (2, y), (2, z)), with C = F^T F and, at the centre line,
        F = J T, dF/dp_j = (dJ/dp_j) T + J dT_j, dJ/dp_j = [r_px, 0, 0] (r_px = r_yx, r_zx) and
        dT_j = -J0^-1 (dJ0/dp_j) T. It is not a section integral, so its share of the resultants is its flux:
        integrating dw by parts along x leaves at the cut dw/dr_x . dr + dw/dr_yx . dr_y + dw/dr_zx . dr_z,
        i.e. the force dw/dr_x and, by the work of a rigid rotation, the moment r_y x dw/dr_yx + r_z x dw/dr_zx
        about r. (The same flux of the section integral is the traction integral above.) With eta = dw/dh,
            dh_Kj/dr_x  = dT_j[0, 0] F_K + T[0, K] dF_j,0 + T[0, 0] dF_j,K + dT_j[0, K] F_0,
            dh_Kj/dr_px = delta_jp (T[0, 0] F_K + T[0, K] F_0)."""
        J = np.stack([cur["r_x"], cur["r_y"], cur["r_z"]], axis=-1)
        J0 = np.stack([ref["r_x"], ref["r_y"], ref["r_z"]], axis=-1)
        T = np.linalg.solve(J0, R0)
        F = J @ T
        zero = np.zeros_like(cur["r_x"])
        dF, dT = [], []
        for rate, rate0 in (("r_yx", "r_yx"), ("r_zx", "r_zx")):
            dJ0 = np.stack([ref[rate0], zero, zero], axis=-1)
            dTj = -np.linalg.solve(J0, dJ0 @ T)
            dF.append(np.stack([cur[rate], zero, zero], axis=-1) @ T + J @ dTj)
            dT.append(dTj)
        h = np.stack([np.einsum("...i,...i->...", dF[j][..., 0], F[..., K]) +
                      np.einsum("...i,...i->...", F[..., 0], dF[j][..., K]) for K in (1, 2) for j in (0, 1)], axis=-1)
        eta = np.linalg.det(J0)[..., None] * (h @ self.torsion_coefficients)       # A symmetric
        force = np.zeros_like(zero)
        rates = [np.zeros_like(zero), np.zeros_like(zero)]
        for a, (K, j) in enumerate(((1, 0), (1, 1), (2, 0), (2, 1))):
            e = eta[..., a, None]
            T0K, T00 = T[..., 0, K, None], T[..., 0, 0, None]
            force += e * (dT[j][..., 0, 0, None] * F[..., K] + T0K * dF[j][..., 0] + T00 * dF[j][..., K]
                          + dT[j][..., 0, K, None] * F[..., 0])
            rates[j] += e * (T00 * F[..., K] + T0K * F[..., 0])
        moment = np.cross(cur["r_y"], rates[0]) + np.cross(cur["r_z"], rates[1])
        return force, moment
