"""Reference solutions the demo and the scene summaries compare against: the planar Euler elastica of a cantilever."""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import newton


def elastica_tip(alpha: float, beta: float = 0.0, steps: int = 20) -> tuple[float, float, float]:
    """Tip of an inextensible, unshearable cantilever (clamped at s = 0) under a dead tip force
    perpendicular to the undeformed axis, alpha = P L^2 / EI, and a dead tip moment turning the tip
    the same way as the force, beta = M L / EI: returns (u/L, w/L, theta_L), the axial shortening, the
    deflection along the force and the tip rotation.

    With theta the slope angle and S = s/L: theta'' = -alpha cos(theta), theta(0) = 0,
    theta'(1) = beta, x' = cos(theta), w' = sin(theta); solved by shooting on theta'(0). The shooting
    function has several roots under large loads (other equilibrium branches), so the loads are
    ramped from zero in ``steps`` steps and each root is found from the previous one: the natural
    branch, the one a load-stepping solver follows."""
    a, b = float(alpha), float(beta)
    if not (math.isfinite(a) and math.isfinite(b) and a >= 0.0):
        raise ValueError(f"alpha must be finite and >= 0 and beta finite, got alpha={alpha!r}, beta={beta!r}")
    if a == 0.0:
        # pure moment: an arc of constant curvature beta
        if b == 0.0:
            return 0.0, 0.0, 0.0
        return 1.0 - math.sin(b) / b, (1.0 - math.cos(b)) / b, b

    def integrate(at: float, k0: float) -> np.ndarray:
        sol = solve_ivp(lambda s, y: (y[1], -at * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])),
                        (0.0, 1.0), (0.0, k0, 0.0, 0.0), rtol=1e-12, atol=1e-14, method="DOP853")
        return sol.y[:, -1]

    roots = [0.0]
    for t in np.linspace(0.0, 1.0, int(steps) + 1)[1:]:
        # first step: the linear solution theta'(0) = alpha + beta; then extrapolate the last two roots
        guess = t * (a + b) if len(roots) < 2 else 2.0 * roots[-1] - roots[-2]
        roots.append(float(newton(lambda k: integrate(t * a, k)[1] - t * b, guess, tol=1e-14, maxiter=100)))
    k0 = roots[-1]
    theta, _, x, w = integrate(a, k0)
    return 1.0 - float(x), float(w), float(theta)
