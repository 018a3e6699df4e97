"""The continuum energy as a quadratic function of each element's Gram matrix g = Q Q^T: geometric matrix,
energy-momentum discrete gradient and strain-rate (Kelvin-Voigt) force, from the kernel's reference tensors."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


from . import kernel
from ..fe.element import kron_eye3

# Why this module exists: ``kernel.evaluate`` returns U, dU/dq and d2U/dq2 only. With Q (8, 3) the element
# coordinates and g = Q Q^T, the energy is U = (g:X:g - 2 L:g + c0) / 8, so dU/dQ = Kg(g) Q with the geometric
# matrix Kg(g) = (X:g - L) / 2, affine in g. Two consequences used by the dynamics:
#   * Kg(g_mid) Q_mid with g_mid = (g0 + g1) / 2 is an exact discrete gradient, U1 - U0 = Kg(g_mid) Q_mid . (Q1 - Q0),
#     and conserves angular momentum exactly (sum_s Q_mid,s x (Kg Q_mid)_s = 0 since Kg is symmetric);
#   * the rate of Kg, (X:g_dot) / 2 with g_dot = V Q^T + Q V^T, times Q is the force of a viscous stress eta D E_dot.
# Both need Kg and X, which the kernel keeps internal; the tensors are rebuilt here from its public functions.


@dataclass
class _BeamTensors:
    element_dofs: np.ndarray          # (nel, 24) global indices
    ref: kernel.ReferenceTensors


def _pair(P: np.ndarray, R: np.ndarray, X: np.ndarray) -> np.ndarray:
    """kernel.pair_contraction as element blocks (n, 24, 24)."""
    return kernel.pair_contraction(P, R, X).reshape(P.shape[0], 24, 24)


def _gram(Q: np.ndarray) -> np.ndarray:
    return np.matmul(Q, Q.transpose(0, 2, 1)).reshape(Q.shape[0], 64)


class GramEnergy:
    """Element-level contractions of the continuum energy of a model (elastic="continuum" only)."""

    def __init__(self, model) -> None:
        model.require_cubic("GramEnergy")
        if model.elastic != "continuum":
            raise ValueError(f"GramEnergy needs the continuum energy (a quartic in q), got elastic={model.elastic!r}")
        # the model's own reference tensors (its quadrature, built once and shared with the statics)
        self.beams = [_BeamTensors(d.element_dofs, model.reference_tensors(d.beam)) for d in model.discretizations]
        self.assembler = model.pattern()            # the model's one element pattern (ancf_fem.fe.assembly)

    def _groups(self):
        """(beam tensors, the chunk: element slice, X, L, c0 per element; kernel.chunks) per chunk of each beam."""
        for bt in self.beams:
            for c in kernel.chunks(bt.ref):
                yield bt, c

    def start(self, q0: np.ndarray) -> list:
        """What ``discrete_gradient`` needs of q0 alone (element coordinates and X:g(q0) per group): the same for
        every iterate of a time step, so computed once per step."""
        out = []
        for bt, c in self._groups():
            Q0 = q0[bt.element_dofs[c.elements]].reshape(-1, 8, 3)
            out.append((Q0, kernel.contract(_gram(Q0), c.X)))
        return out

    def discrete_gradient(self, q0: np.ndarray, q1: np.ndarray, jacobian: bool = True, data: bool = False,
                          start: list | None = None):
        """U(q1), the discrete gradient dU(q0, q1) = Kg(g_mid) Q_mid (n,) and, if asked, d dU / d q1 (CSR,
        not symmetric; ``data``: its data on the model's pattern instead): 1/2 Kg(g_mid) x I + 1/2 B(Q_mid, Q1).
        ``start``: ``self.start(q0)``, when several q1 share the q0."""
        U1 = 0.0
        locals_, blocks = [], []
        start = self.start(q0) if start is None else start
        for (bt, c), (Q0, Xg0) in zip(self._groups(), start):
            dofs = bt.element_dofs[c.elements]
            Q1 = q1[dofs].reshape(-1, 8, 3)
            g1 = _gram(Q1)
            Xg1 = kernel.contract(g1, c.X)
            U1 += float(np.sum(np.einsum("ea,ea->e", g1, Xg1 - 2.0 * c.L) + c.c0)) / 8.0
            Kg = (0.25 * (Xg0 + Xg1) - 0.5 * c.L).reshape(-1, 8, 8)        # Kg(g_mid), affine in g
            Qm = 0.5 * (Q0 + Q1)
            locals_.append(np.matmul(Kg, Qm).reshape(-1, 24))
            if jacobian:
                blocks.append(0.5 * kron_eye3(Kg) + 0.5 * _pair(Qm, Q1, c.X))
        dU = self.assembler.vector(np.concatenate(locals_))
        if not jacobian:
            return U1, dU, None
        return U1, dU, (self.assembler.data(blocks) if data else self.assembler.matrix(blocks))

    def strain_rate_force(self, q: np.ndarray, v: np.ndarray, eta: float, jacobian: bool = True):
        """Force of the viscous stress eta D E_dot, f = eta (X:g_dot / 2) Q per element (n,), its power
        f . v = eta E_dot D E_dot integrated (>= 0, zero under rigid motion), and if asked df/dq, df/dv (CSR):
        df/dv = eta B(Q, Q) (the material tangent), df/dq = eta (A x I + B(Q, V)), A = X:g_dot / 2."""
        locals_, Jq, Jv = [], [], []
        for bt, c in self._groups():
            dofs = bt.element_dofs[c.elements]
            Q, V = q[dofs].reshape(-1, 8, 3), v[dofs].reshape(-1, 8, 3)
            h = np.matmul(V, Q.transpose(0, 2, 1))
            gdot = (h + h.transpose(0, 2, 1)).reshape(-1, 64)
            A = (0.5 * eta) * kernel.contract(gdot, c.X).reshape(-1, 8, 8)
            locals_.append(np.matmul(A, Q).reshape(-1, 24))
            if jacobian:
                Jv.append(eta * _pair(Q, Q, c.X))
                Jq.append(kron_eye3(A) + eta * _pair(Q, V, c.X))
        f = self.assembler.vector(np.concatenate(locals_))
        if not jacobian:
            return f, None, None
        return f, self.assembler.matrix(np.concatenate(Jq)), self.assembler.matrix(np.concatenate(Jv))
