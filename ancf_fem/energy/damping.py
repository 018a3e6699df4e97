"""Damping for dynamics: Rayleigh (alpha M + beta K0, K0 the tangent at the reference state) and Kelvin-Voigt
strain-rate damping (viscous stress eta D E_dot, objective); each returns its force and exact Jacobians."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..validate import nonnegative as _nonnegative


@dataclass
class Rayleigh:
    """f = (alpha M + beta K0) q_dot with K0 = d2U/dq2 at the reference state (constant, so the force is linear
    and its Jacobian is the damping matrix). Not objective: a rigid rotation of a stressed or rotated beam is
    damped (alpha always damps rigid motion; beta K0 damps finite rotations away from the reference). The modal
    damping ratio at the reference is alpha / (2 omega) + beta omega / 2."""

    alpha: float = 0.0
    beta: float = 0.0
    constant = True                       # the damping matrix does not depend on the state

    def __post_init__(self) -> None:
        self.alpha = _nonnegative("alpha", self.alpha)
        self.beta = _nonnegative("beta", self.beta)
        self._C = None

    def prepare(self, model, gram) -> None:
        C = sp.csr_matrix((model.n, model.n))
        if self.alpha:
            C = C + self.alpha * model.mass_matrix()
        if self.beta:
            C = C + self.beta * model.internal(model.reference_state(), 2)[2]
        self._C = C.tocsr()

    def force(self, q: np.ndarray, v: np.ndarray, jacobian: bool = True):
        """(f, df/dq or None, df/dv)."""
        return self._C @ v, None, (self._C if jacobian else None)


@dataclass
class KelvinVoigt:
    """Viscous stress S_v = eta D E_dot with D the elasticity of the continuum energy (each integration set), E the
    Green-Lagrange strain: f = int (dE/dq)^T eta D E_dot dV = eta K_m(q) q_dot, K_m the material part of the tangent
    (the geometric part S : d2E/dq2 is not a damping term and is left out, which is what makes it objective:
    E_dot = 0 under any rigid motion, so a rigid spin dissipates nothing). ``eta`` is a retardation time [s]; at
    small amplitude it equals Rayleigh beta = eta (modal damping ratio eta omega / 2). Continuum model only."""

    eta: float
    constant = False

    def __post_init__(self) -> None:
        self.eta = _nonnegative("eta", self.eta)
        self._gram = None

    def prepare(self, model, gram) -> None:
        if gram is None:
            raise ValueError(f"KelvinVoigt damping needs the continuum energy, got elastic={model.elastic!r}")
        self._gram = gram

    def force(self, q: np.ndarray, v: np.ndarray, jacobian: bool = True):
        return self._gram.strain_rate_force(q, v, self.eta, jacobian)


def as_damping_list(damping) -> list:
    """None, one damping object or a sequence of them -> list (checked)."""
    if damping is None:
        return []
    items = list(damping) if isinstance(damping, (list, tuple)) else [damping]
    for d in items:
        if not isinstance(d, (Rayleigh, KelvinVoigt)):
            raise ValueError(f"damping must be Rayleigh, KelvinVoigt or a list of them, got {d!r}")
    # a zero coefficient costs nothing: it is dropped here
    return [d for d in items if (isinstance(d, Rayleigh) and (d.alpha or d.beta))
            or (isinstance(d, KelvinVoigt) and d.eta)]
