"""Reference solutions the demo and the scene summaries compare against: the planar Euler elastica of a cantilever."""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


def elastica_tip(alpha: float, beta: float = 0.0) -> tuple[float, float, float]:
    """Tip of an inextensible, unshearable cantilever (clamped at s = 0) under a dead tip force
    perpendicular to the undeformed axis, alpha = P L^2 / EI, and a tip moment in the same sense,
    beta = M L / EI: returns (u/L, w/L, theta_L), the axial shortening, the deflection along the force
    and the tip rotation.

    With theta the slope angle and S = s/L: theta'' = -alpha cos(theta), theta(0) = 0,
    theta'(1) = beta, x' = cos(theta), w' = sin(theta); solved by shooting on theta'(0), which for the
    natural (first) branch lies in [beta, alpha + beta] because the curvature decreases monotonically
    from the root to the tip while theta < pi/2 and stays within that bracket beyond it."""
    a, b = float(alpha), float(beta)
    if not (math.isfinite(a) and math.isfinite(b) and a >= 0.0):
        raise ValueError(f"alpha must be finite and >= 0 and beta finite, got alpha={alpha!r}, beta={beta!r}")

    def integrate(k0: float) -> np.ndarray:
        sol = solve_ivp(lambda s, y: (y[1], -a * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])),
                        (0.0, 1.0), (0.0, k0, 0.0, 0.0), rtol=1e-12, atol=1e-14, method="DOP853")
        return sol.y[:, -1]

    if a == 0.0:
        theta = b  # pure moment: an arc of constant curvature
        if b == 0.0:
            return 0.0, 0.0, 0.0
        return 1.0 - math.sin(b) / b, (1.0 - math.cos(b)) / b, b
    lo, hi = b - 1e-12, a + abs(b) + 1e-12
    k0 = brentq(lambda k: integrate(k)[1] - b, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    theta, _, x, w = integrate(k0)
    return 1.0 - float(x), float(w), float(theta)
