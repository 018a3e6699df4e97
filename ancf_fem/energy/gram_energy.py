"""The continuum energy as a quadratic function of each element's Gram matrix g = Q Q^T: geometric matrix,
energy-momentum discrete gradient and strain-rate (Kelvin-Voigt) force, from the kernel's reference tensors."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


from . import kernel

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


def _pair_contraction(P: np.ndarray, R: np.ndarray, X: np.ndarray, shared: bool) -> np.ndarray:
    """B(P, R)[(s, c), (t, d)] = sum_uv P[u, c] X[u, s, v, t] R[v, d] for P, R (n, 8, 3); (n, 24, 24).
    With P = R = Q it is the material part of the tangent (the kernel's Km)."""
    n = P.shape[0]
    Pt = P.transpose(0, 2, 1)                                               # (n, 3, 8): [c, u]
    if shared:
        Y = (Pt.reshape(n * 3, 8) @ X.reshape(8, 512)).reshape(n, 3, 8, 8, 8)
    else:
        Y = np.matmul(Pt, X.reshape(n, 8, 512)).reshape(n, 3, 8, 8, 8)      # [c, s, v, t]
    B = np.matmul(Y.transpose(0, 1, 2, 4, 3).reshape(n, 192, 8), R)        # [c, s, t] x [v] . R[v, d]
    return B.reshape(n, 3, 8, 8, 3).transpose(0, 2, 1, 3, 4).reshape(n, 24, 24)


def _contract(g: np.ndarray, X: np.ndarray, shared: bool) -> np.ndarray:
    """X:g for g (n, 64): (n, 64)."""
    return g @ X if shared else np.matmul(g[:, None, :], X)[:, 0]


def _gram(Q: np.ndarray) -> np.ndarray:
    return np.matmul(Q, Q.transpose(0, 2, 1)).reshape(Q.shape[0], 64)


def _kron_eye3(A: np.ndarray) -> np.ndarray:
    """A (n, 8, 8) -> A x I3 in the local ordering 3 s + c, (n, 24, 24)."""
    n = A.shape[0]
    out = np.zeros((n, 8, 3, 8, 3))
    for c in range(3):
        out[:, :, c, :, c] = A
    return out.reshape(n, 24, 24)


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
        """(beam tensors, element slice, X, L, c0 per element, shared) per chunk of elements of one kind."""
        for bt in self.beams:
            ref = bt.ref
            nel = ref.kind.size
            for a in range(0, nel, 256):
                sl = slice(a, min(a + 256, nel))
                kinds = ref.kind[sl]
                shared = bool(np.all(kinds == kinds[0]))
                X = ref.X[kinds[0]] if shared else ref.X[kinds]
                L = ref.L[kinds[0]] if shared else ref.L[kinds]
                yield bt, sl, X, L, ref.c0[kinds], shared

    def start(self, q0: np.ndarray) -> list:
        """What ``discrete_gradient`` needs of q0 alone (element coordinates and X:g(q0) per group): the same for
        every iterate of a time step, so computed once per step."""
        out = []
        for bt, sl, X, L, c0, shared in self._groups():
            Q0 = q0[bt.element_dofs[sl]].reshape(-1, 8, 3)
            out.append((Q0, _contract(_gram(Q0), X, shared)))
        return out

    def discrete_gradient(self, q0: np.ndarray, q1: np.ndarray, jacobian: bool = True, data: bool = False,
                          start: list | None = None):
        """U(q1), the discrete gradient dU(q0, q1) = Kg(g_mid) Q_mid (n,) and, if asked, d dU / d q1 (CSR,
        not symmetric; ``data``: its data on the model's pattern instead): 1/2 Kg(g_mid) x I + 1/2 B(Q_mid, Q1).
        ``start``: ``self.start(q0)``, when several q1 share the q0."""
        U1 = 0.0
        locals_, blocks = [], []
        start = self.start(q0) if start is None else start
        for (bt, sl, X, L, c0, shared), (Q0, Xg0) in zip(self._groups(), start):
            dofs = bt.element_dofs[sl]
            Q1 = q1[dofs].reshape(-1, 8, 3)
            g1 = _gram(Q1)
            Xg1 = _contract(g1, X, shared)
            U1 += float(np.sum(np.einsum("ea,ea->e", g1, Xg1 - 2.0 * L) + c0)) / 8.0
            Kg = (0.25 * (Xg0 + Xg1) - 0.5 * L).reshape(-1, 8, 8)          # Kg(g_mid), affine in g
            Qm = 0.5 * (Q0 + Q1)
            locals_.append(np.matmul(Kg, Qm).reshape(-1, 24))
            if jacobian:
                blocks.append(0.5 * _kron_eye3(Kg) + 0.5 * _pair_contraction(Qm, Q1, X, shared))
        dU = self.assembler.vector(np.concatenate(locals_))
        if not jacobian:
            return U1, dU, None
        return U1, dU, (self.assembler.data(blocks) if data else self.assembler.matrix(blocks))

    def strain_rate_force(self, q: np.ndarray, v: np.ndarray, eta: float, jacobian: bool = True):
        """Force of the viscous stress eta D E_dot, f = eta (X:g_dot / 2) Q per element (n,), its power
        f . v = eta E_dot D E_dot integrated (>= 0, zero under rigid motion), and if asked df/dq, df/dv (CSR):
        df/dv = eta B(Q, Q) (the material tangent), df/dq = eta (A x I + B(Q, V)), A = X:g_dot / 2."""
        locals_, Jq, Jv = [], [], []
        for bt, sl, X, L, c0, shared in self._groups():
            dofs = bt.element_dofs[sl]
            Q, V = q[dofs].reshape(-1, 8, 3), v[dofs].reshape(-1, 8, 3)
            h = np.matmul(V, Q.transpose(0, 2, 1))
            gdot = (h + h.transpose(0, 2, 1)).reshape(-1, 64)
            A = (0.5 * eta) * _contract(gdot, X, shared).reshape(-1, 8, 8)
            locals_.append(np.matmul(A, Q).reshape(-1, 24))
            if jacobian:
                Jv.append(eta * _pair_contraction(Q, Q, X, shared))
                Jq.append(_kron_eye3(A) + eta * _pair_contraction(Q, V, X, shared))
        f = self.assembler.vector(np.concatenate(locals_))
        if not jacobian:
            return f, None, None
        return f, self.assembler.matrix(np.concatenate(Jq)), self.assembler.matrix(np.concatenate(Jv))
