"""The element evaluator of the continuum energy (``forms.continuum``, hot path in ``ancf_fem.kernel``):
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

from forms.continuum import strain_voigt, stress_tensor

from . import kernel
from .kinematics import section_triad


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


def frame_matrix(r_y: np.ndarray, r_z: np.ndarray) -> np.ndarray:
    """Section triad (..., 3, 3) with columns t_s, n_s, b_s (eqs. 5-7)."""
    return np.stack(section_triad(r_y, r_z), axis=-1)


class ContinuumEvaluator:
    """Evaluator of one beam's continuum energy: ``ev(qe, order)`` -> (U, dU/dqe, d2U/dqe2) (``kernel.evaluate``),
    ``ev.stress_matrix(qe, ue)`` (``kernel.stress_matrix``) and ``ev.section_forces(qe, xi)`` (module docstring)."""

    def __init__(self, ref: kernel.ReferenceTensors, beam, sets, section_degree: int) -> None:
        self.ref = ref
        self.beam = beam
        self.sets = [(kind, np.asarray(D, dtype=float)) for kind, D in sets]
        self.section_degree = int(section_degree)
        fam = beam.family
        e = np.arange(beam.elements)
        self._q0e = beam.reference_state()[fam.per_node * e[:, None] + np.arange(fam.element_dofs)[None, :]]

    def __call__(self, qe: np.ndarray, order: int = 2):
        return kernel.evaluate(qe, self.ref, order)

    def stress_matrix(self, qe: np.ndarray, ue: np.ndarray) -> np.ndarray:
        return kernel.stress_matrix(qe, ue, self.ref)

    def _points(self):
        sec = self.beam.section
        for kind, D in self.sets:
            pts = zip(*sec.rule(self.section_degree)) if kind == "section" else [(0.0, 0.0, sec.area)]
            for y, z, w in pts:
                yield D, float(y), float(z), float(w)

    def section_forces(self, qe: np.ndarray, xi) -> tuple[np.ndarray, np.ndarray]:
        """(F (nel, m, 6) = (N, Q2, Q3, T, M2, M3), A (nel, m, 3, 3) columns t_s, n_s, b_s) at local points xi."""
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        cur, ref = field_vectors(self.beam, qe, xi), field_vectors(self.beam, self._q0e, xi)
        R0 = frame_matrix(ref["r_y"], ref["r_z"])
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
        A = frame_matrix(cur["r_y"], cur["r_z"])
        F6 = np.concatenate([np.einsum("...ki,...k->...i", A, force), np.einsum("...ki,...k->...i", A, moment)],
                            axis=-1)
        return F6, A
