"""Quadrature rules on the reference interval [0, 1] (the element coordinate xi of every beam element).

One home for the rules the library uses: Gauss-Legendre (n points, exact for polynomials of degree 2n - 1;
Abramowitz & Stegun 25.4.29) and Gauss-Lobatto (n points including both end points, exact for degree 2n - 3;
A&S 25.4.32). Both are mapped from [-1, 1] by x -> (x + 1) / 2, weights halved, so they sum to 1."""
from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=64)
def _legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre rule with n >= 1 points on [0, 1]: (points (n,), weights (n,)); exact to degree 2n - 1."""
    n = int(n)
    if n < 1:
        raise ValueError(f"a Gauss-Legendre rule needs n >= 1 points, got {n!r}")
    x, w = _legendre(n)
    return x.copy(), w.copy()


#: the historical name (Model's axial rule); the same rule
gauss_line = gauss_legendre


@lru_cache(maxsize=64)
def _lobatto(n: int) -> tuple[np.ndarray, np.ndarray]:
    # interior points: roots of P'_{n-1}; weights 2 / (n (n - 1) P_{n-1}(x)^2) on [-1, 1] (A&S 25.4.32)
    P = np.polynomial.legendre.Legendre.basis(n - 1)
    inner = np.sort(P.deriv().roots().real) if n > 2 else np.zeros(0)
    x = np.concatenate([[-1.0], inner, [1.0]])
    w = 2.0 / (n * (n - 1) * P(x) ** 2)
    return 0.5 * (x + 1.0), 0.5 * w


def gauss_lobatto(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Lobatto rule with n >= 2 points on [0, 1] including 0 and 1: exact to degree 2n - 3.
    n = 2 is the trapezoidal rule on the two nodes, n = 3 Simpson's rule, n = 4 the points 1/2 -+ 1/(2 sqrt 5)."""
    n = int(n)
    if n < 2:
        raise ValueError(f"a Gauss-Lobatto rule needs n >= 2 points, got {n!r}")
    x, w = _lobatto(n)
    return x.copy(), w.copy()


def gauss3() -> tuple[np.ndarray, np.ndarray]:
    """The 3-point Gauss-Legendre rule on [0, 1] in closed form (1/2 -+ sqrt(3/20), weights 5/18, 8/18, 5/18):
    exact to degree 5, used for averaged vector fields and constraint Jacobians along a step (cubic in s)."""
    a = np.sqrt(0.15)
    return np.array([0.5 - a, 0.5, 0.5 + a]), np.array([5.0, 8.0, 5.0]) / 18.0
