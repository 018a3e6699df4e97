"""Vectorized forward-mode automatic differentiation to second order ("jets").

A Jet holds, for n independent points at once, a scalar value v (n,), its gradient g (n, k) and its
Hessian h (n, k, k) with respect to the k seed variables it depends on (``idx``, a sorted tuple of seed
numbers: a jet of a sub-expression carries only the variables that reach it, so the products of small
sub-expressions stay small). The arithmetic below is the exact chain rule (product rule, quotient rule,
f'(x) dx and f''(x) dx dx for the unary functions), so derivatives are exact to round-off: no step size,
no truncation. ``order`` 0 carries values only, 1 values and gradients, 2 all three; a Hessian that is
identically zero is kept as None and costs nothing.

It serves the structural measures (forms/structural.py), short rational expressions in a handful of
rotation invariants (6 or 10 seeds).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np


@lru_cache(maxsize=None)
def _union(a: tuple, b: tuple) -> tuple[tuple, np.ndarray, np.ndarray]:
    u = tuple(sorted(set(a) | set(b)))
    pos = {v: i for i, v in enumerate(u)}
    return u, np.array([pos[v] for v in a], dtype=int), np.array([pos[v] for v in b], dtype=int)


def _embed(g, h, pos, k, same: bool):
    """Gradient and Hessian of a jet placed at positions pos among k variables."""
    if same:
        return g, h
    n = g.shape[0] if g is not None else h.shape[0]
    G = np.zeros((n, k))
    if g is not None:
        G[:, pos] = g
    H = None
    if h is not None:
        H = np.zeros((n, k, k))
        H[:, pos[:, None], pos[None, :]] = h
    return G, H


class Jet:
    """Value, gradient and Hessian of a scalar per point (see the module docstring)."""

    __slots__ = ("v", "g", "h", "idx", "order")

    def __init__(self, v, g=None, h=None, order: int = 2, idx: tuple = ()):
        self.v, self.g, self.h, self.order, self.idx = v, g, h, order, idx

    @staticmethod
    def seeds(values: np.ndarray, order: int = 2) -> list["Jet"]:
        """One jet per column of values (n, m): the independent variables (unit gradients)."""
        n = values.shape[0]
        one = np.ones((n, 1))
        return [Jet(values[:, k], one if order >= 1 else None, None, order, (k,)) for k in range(values.shape[1])]

    def _const(self, other) -> "Jet":
        return Jet(np.broadcast_to(np.asarray(other, dtype=float), self.v.shape), None, None, self.order, ())

    def _aligned(self, other: "Jet"):
        """(idx, (g, h) of self, (g, h) of other) on the union of their variables."""
        if self.idx == other.idx:
            return self.idx, (self.g, self.h), (other.g, other.h)
        if not other.idx:
            return self.idx, (self.g, self.h), (None, None)
        if not self.idx:
            return other.idx, (None, None), (other.g, other.h)
        u, pa, pb = _union(self.idx, other.idx)
        k = len(u)
        return (u, _embed(self.g, self.h if self.order >= 2 else None, pa, k, len(pa) == k),
                _embed(other.g, other.h if self.order >= 2 else None, pb, k, len(pb) == k))

    # ---- arithmetic -------------------------------------------------------------------------
    def __add__(self, other):
        if not isinstance(other, Jet):
            return Jet(self.v + other, self.g, self.h, self.order, self.idx)
        idx, (ga, ha), (gb, hb) = self._aligned(other)
        g = h = None
        if self.order >= 1:
            g = ga if gb is None else (gb if ga is None else ga + gb)
        if self.order >= 2:
            h = ha if hb is None else (hb if ha is None else ha + hb)
        return Jet(self.v + other.v, g, h, self.order, idx)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.v, None if self.g is None else -self.g, None if self.h is None else -self.h,
                   self.order, self.idx)

    def __sub__(self, other):
        return self + (-other if isinstance(other, Jet) else -np.asarray(other))

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if not isinstance(other, Jet):
            s = np.asarray(other, dtype=float)
            sg = s[:, None] if s.ndim else s
            return Jet(self.v * s, None if self.g is None else self.g * sg,
                       None if self.h is None else self.h * (s[:, None, None] if s.ndim else s), self.order, self.idx)
        idx, (ga, ha), (gb, hb) = self._aligned(other)
        av, bv = self.v, other.v
        g = h = None
        if self.order >= 1:
            if ga is not None:
                g = ga * bv[:, None]
            if gb is not None:
                g = gb * av[:, None] if g is None else g + gb * av[:, None]
        if self.order >= 2:
            if ha is not None:
                h = ha * bv[:, None, None]
            if hb is not None:
                t = hb * av[:, None, None]
                h = t if h is None else h + t
            if ga is not None and gb is not None:
                ab = ga[:, :, None] * gb[:, None, :]
                ab += ab.transpose(0, 2, 1)
                h = ab if h is None else h + ab
        return Jet(av * bv, g, h, self.order, idx)

    __rmul__ = __mul__

    def _unary(self, f, df, ddf):
        g = h = None
        if self.order >= 1 and self.g is not None:
            g = self.g * df[:, None]
        if self.order >= 2 and self.g is not None:
            h = (self.g[:, :, None] * self.g[:, None, :]) * ddf[:, None, None]
            if self.h is not None:
                h += self.h * df[:, None, None]
        return Jet(f, g, h, self.order, self.idx)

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

    # ---- export -----------------------------------------------------------------------------
    def gradient(self, m: int) -> np.ndarray:
        """Gradient over all m seeds (n, m)."""
        G = np.zeros(self.v.shape + (m,))
        if self.g is not None:
            G[:, list(self.idx)] = self.g
        return G

    def hessian(self, m: int) -> np.ndarray:
        """Hessian over all m seeds (n, m, m)."""
        H = np.zeros(self.v.shape + (m, m))
        if self.h is not None:
            p = np.array(self.idx, dtype=int)
            H[:, p[:, None], p[None, :]] = self.h
        return H
