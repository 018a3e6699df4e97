"""The predictor of a load step: where Newton starts the next step of a static path (``solve_static``).

Without a predictor each load step starts at the last converged state z_n under the new load factor, and Newton's
first correction is the tangent (Euler) predictor K(z_n)^-1 (dlam Q_ext), on a fresh tangent and factorization.
Here the path is extrapolated instead, from what the last steps left behind:

- its tangent from the factorization the last step ended with (the tangent at an iterate inside the last,
  converged correction of z_n, so to that order the tangent of the path there: dz/dlam = K^-1 Q_ext; Allgower &
  Georg 1990, "Numerical Continuation Methods", section 2.2), as a back-substitution instead of a new tangent and
  factorization: dz_E = -F^-1 r(z_n, lam_n+1) = D dz/dlam, D = lam_n+1 - lam_n (r(z_n, lam_n+1) also carries a
  prescribed ramp and a moment's change with the load factor);
- its curvature from the converged state before, z_n-1 at lam_n-1 = lam_n - h: the quadratic z(lam) = z_n +
  t (lam - lam_n) + c (lam - lam_n)^2 through z_n-1 with the slope t at z_n (Hermite data) gives

      z_pred = z_n + (1 + D / h) dz_E + (D / h)^2 (z_n-1 - z_n),

  a predictor of order 2: its error is O(D^3) against the Euler predictor's O(D^2) (Deuflhard 2004, "Newton
  Methods for Nonlinear Problems", section 5.1: a predictor of order p leaves O(D^(p+1)) to the corrector).

The mixed-integration-point tangent at z_pred (``Model.mixed_data``) takes the stresses of the *linearized* strain
of dz_E at z_n, the stress extrapolation of the mixed method (Magisano, Leonetti & Garcea 2017, CMAME 313:986): not
the stresses of z_pred's own strain, nor of the linearized strain of z_pred - z_n. The secant part of z_pred - z_n
rotates slope vectors along chords, and the linearized strain of a chord of a rotation by a is minus its spurious
stretch ((R - I) e . e = cos a - 1): that axial stress, EA a^2 / 2, is what makes displacement iterations zig-zag.
Measured (16 elements, 10 load steps, elastica PL^2/EI = 3 / roll-up M = 2 pi EI/L, mean iterations per step
with the mixed tangent; continuum, structural, cable): the secant of the last two states as the start (its stresses
those of its own linearized strain), 4.9 / 7.2, 4.9 / 7.9, 4.0 / 5.1; the Euler predictor alone, 3.1 / 5.1, 3.3 / 5.2,
3.2 / 4.2; this quadratic one, 3.1 / 4.2, 3.1 / 4.3, 3.1 / 4.2 (benchmarks/newton_loop.py has the last).

A prediction that Newton's step went against (``Prediction.missed``: the step reached has no positive part along
the predicted one) was no prediction: the state reached need not continue the path (measured: past the bifurcation
of an imperfect column the quadratic start overshoots and Newton lands on the complementary branch), so
``solve_static`` then solves the step again from the converged state. The first step, and the first after a branch switch, start at the converged state."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Prediction:
    """A predicted start: the state ``z``; the converged state ``base`` and the increment ``stress_increment`` whose
    linearized strain gives the mixed tangent's stresses at z; the residual norm at the converged state under the
    new load (the force scale of the step, as if Newton had started there)."""

    z: np.ndarray
    base: np.ndarray
    stress_increment: np.ndarray
    start_norm: float

    def missed(self, z_new: np.ndarray, z_old: np.ndarray) -> bool:
        """Whether the state Newton reached from the prediction went against it: the step z_new - z_old has no
        positive part along the predicted one z - z_old, (z_new - z_old) . (z - z_old) <= 0. A continuation keeps
        the orientation of the path (Allgower & Georg 1990, "Numerical Continuation Methods", section 2.1: the
        tangents of consecutive points have a positive inner product); a step that reverses the predicted
        direction has jumped to another branch or back along the path, and the state reached need not continue
        it. Not the distance to the prediction: over a long step the quadratic prediction overshoots, and the
        state on the path may lie farther from it than from z_old (measured: the cable roll-up from a half to a
        full circle, solved right from the prediction and refused by that rule, a.p / |p|^2 > 0). Every refusal of
        the distance rule in the test suite has a.p < 0 (a / |p|^2 from -0.005 to -3.0; the imperfect column
        past its bifurcation lands on the complementary branch, its lateral deflection reversed)."""
        p = self.z - z_old
        if not np.any(p):
            return False                 # no predicted motion: nothing to go against
        return float((z_new - z_old) @ p) <= 0.0


class PathPredictor:
    """The predictor of a load-controlled path (module docstring). ``record`` each converged state with the
    factorization Newton ended on (None where there is none, e.g. after a branch switch: the next step then starts
    at the converged state, and the curvature term waits for a second state on the new branch)."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = bool(enabled)
        self._last = None               # (z, lam, factorization) of the last converged state
        self._older = None              # (z, lam) of the one before, on the same branch

    def record(self, z: np.ndarray, lam: float, factorization) -> None:
        F = factorization if hasattr(factorization, "solve") else None
        self._older = (self._last[0], self._last[1]) if self._last is not None and F is not None else None
        self._last = (z, float(lam), F)

    def predict(self, eq, z: np.ndarray, lam: float, target: float) -> Prediction | None:
        """The start of the step from (z, lam) to ``target`` (``eq``: the solve's Equilibrium), or None without a
        factorization of the converged state (Newton then starts at z: its first correction is the tangent
        predictor on a fresh factorization)."""
        last = self._last
        if not self.enabled or last is None or last[2] is None or last[1] != lam or last[0] is not z:
            return None
        r = eq.residual(z, target, False)[1]
        try:
            dz = last[2].solve(-r)
        except (ArithmeticError, RuntimeError, ValueError, np.linalg.LinAlgError):
            return None
        if not np.all(np.isfinite(dz)):
            return None
        step = dz
        if self._older is not None:
            zo, lo = self._older
            h, D = lam - lo, target - lam
            if h > 0.0:
                s = D / h
                step = (1.0 + s) * dz + s * s * (zo - z)
        return Prediction(z + step, z, dz, float(np.linalg.norm(r)))
