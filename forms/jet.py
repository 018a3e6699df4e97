"""Vectorized forward-mode automatic differentiation to second order ("jets").

A Jet holds, for n independent points at once, a scalar value v (n,), its gradient g (n, m) and its
Hessian h (n, m, m) with respect to m seed variables. The arithmetic below is the exact chain rule
(product rule, quotient rule, f'(x) dx and f''(x) dx dx for the unary functions), so derivatives are
exact to round-off: no step size, no truncation. ``order`` 0 carries values only, 1 values and
gradients, 2 all three; a Hessian that is identically zero is kept as None and costs nothing.

It serves the structural measures (forms/structural.py), which are short rational expressions in a
handful of rotation invariants: m is 6 or 10 there, so a full Hessian per point is cheap.
"""
from __future__ import annotations

import numpy as np


def _add(a, b):
    if a is None:
        return b
    if b is None:
        return a
    return a + b


def _scale(a, s):
    """a (n, ...) times s (n,) over the first axis, None stays None."""
    if a is None:
        return None
    return a * s.reshape((-1,) + (1,) * (a.ndim - 1))


class Jet:
    """Value, gradient and Hessian of a scalar per point (see the module docstring)."""

    __slots__ = ("v", "g", "h", "order")

    def __init__(self, v, g=None, h=None, order: int = 2):
        self.v, self.g, self.h, self.order = v, g, h, order

    @staticmethod
    def seeds(values: np.ndarray, order: int = 2) -> list["Jet"]:
        """One jet per column of values (n, m): the independent variables (unit gradients)."""
        n, m = values.shape
        eye = np.eye(m)
        return [Jet(values[:, k], np.broadcast_to(eye[k], (n, m)) if order >= 1 else None, None, order)
                for k in range(m)]

    # ---- arithmetic -------------------------------------------------------------------------
    def _lift(self, other):
        if isinstance(other, Jet):
            return other
        return Jet(np.broadcast_to(np.asarray(other, dtype=float), self.v.shape), None, None, self.order)

    def __add__(self, other):
        o = self._lift(other)
        return Jet(self.v + o.v, _add(self.g, o.g) if self.order >= 1 else None,
                   _add(self.h, o.h) if self.order >= 2 else None, self.order)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.v, None if self.g is None else -self.g, None if self.h is None else -self.h, self.order)

    def __sub__(self, other):
        return self + (-self._lift(other))

    def __rsub__(self, other):
        return self._lift(other) + (-self)

    def __mul__(self, other):
        if not isinstance(other, Jet):
            s = np.broadcast_to(np.asarray(other, dtype=float), self.v.shape)
            return Jet(self.v * s, _scale(self.g, s), _scale(self.h, s), self.order)
        a, b = self, other
        g = h = None
        if self.order >= 1:
            g = _add(_scale(a.g, b.v), _scale(b.g, a.v))
        if self.order >= 2:
            h = _add(_scale(a.h, b.v), _scale(b.h, a.v))
            if a.g is not None and b.g is not None:
                ab = a.g[:, :, None] * b.g[:, None, :]
                h = _add(h, ab + ab.transpose(0, 2, 1))
        return Jet(a.v * b.v, g, h, self.order)

    __rmul__ = __mul__

    def _unary(self, f, df, ddf):
        g = h = None
        if self.order >= 1 and self.g is not None:
            g = _scale(self.g, df)
        if self.order >= 2 and self.g is not None:
            h = _add(_scale(self.h, df), _scale(self.g[:, :, None] * self.g[:, None, :], ddf))
        return Jet(f, g, h, self.order)

    def reciprocal(self):
        r = 1.0 / self.v
        return self._unary(r, -r * r, 2.0 * r * r * r)

    def __truediv__(self, other):
        if not isinstance(other, Jet):
            return self * (1.0 / np.asarray(other, dtype=float))
        return self * other.reciprocal()

    def __rtruediv__(self, other):
        return self.reciprocal() * other

    def sqrt(self):
        s = np.sqrt(self.v)
        return self._unary(s, 0.5 / s, -0.25 / (s * self.v))

    def square(self):
        return self * self

    # ---- export -----------------------------------------------------------------------------
    def gradient(self, m: int) -> np.ndarray:
        return np.zeros(self.v.shape + (m,)) if self.g is None else np.broadcast_to(self.g, self.v.shape + (m,))

    def hessian(self, m: int) -> np.ndarray:
        return np.zeros(self.v.shape + (m, m)) if self.h is None else self.h
