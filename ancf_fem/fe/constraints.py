"""Supports and linear constraints eliminated by condensation: q = q_p + T z with z the free coordinates."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass
class Condensation:
    """q = base + T z (+ the ramp of prescribed values with the load factor)."""

    T: sp.csr_matrix          # (n, nz)
    base: np.ndarray          # (n,) values at load factor 0 (reference values of fixed coordinates)
    target: np.ndarray        # (n,) values at load factor 1 (prescribed values)
    free: np.ndarray          # indices of q that are independent coordinates (nz,)

    def starting_from(self, q: np.ndarray) -> "Condensation":
        """The same condensation with the prescribed coordinates ramping from their values in q."""
        fixed = np.flatnonzero(np.asarray(self.T.getnnz(axis=1)) == 0)   # rows with no free coordinate
        base = self.base.copy()
        base[fixed] = q[fixed]
        return Condensation(self.T, base, self.target, self.free)

    def __post_init__(self) -> None:
        # supports only (no linear constraint with masters): T is the free columns of the identity, and
        # expand scatters z instead of a sparse product (it runs in every residual evaluation)
        self._selection = bool(self.T.nnz == self.free.size == self.T.shape[1])
        self._ramp = self.target - self.base
        self._ramps = bool(np.any(self._ramp))

    def expand(self, z: np.ndarray, lam: float = 1.0) -> np.ndarray:
        q = self.base + lam * self._ramp if self._ramps else self.base.copy()
        if self._selection and np.ndim(z) == 1:
            q[self.free] += z
            return q
        return q + self.T @ z

    def reduce(self, q: np.ndarray) -> np.ndarray:
        return q[self.free]


def condense(n: int, fixed: dict[int, tuple[float, float]], linear: list[tuple[np.ndarray, np.ndarray, float]],
             tol: float = 1e-12) -> Condensation:
    """Build the condensation for fixed coordinates {index: (reference value, prescribed value)} and
    linear constraints sum_k c_k q_{i_k} = d (master-slave elimination by reduced row echelon form)."""
    base = np.zeros(n)
    target = np.zeros(n)
    is_fixed = np.zeros(n, bool)
    for i, (v0, v1) in fixed.items():
        is_fixed[i] = True
        base[i], target[i] = v0, v1
    slaves: dict[int, tuple[np.ndarray, np.ndarray, float]] = {}
    if linear:
        cols = np.unique(np.concatenate([idx for idx, _, _ in linear]))
        cols = cols[~is_fixed[cols]]
        pos = {c: k for k, c in enumerate(cols)}
        A = np.zeros((len(linear), cols.size))
        b = np.zeros((len(linear), 2))             # right-hand sides at load factor 0 and 1
        for r, (idx, coef, d) in enumerate(linear):
            b[r] = d
            for i, c in zip(idx, coef):
                if is_fixed[i]:
                    b[r] -= c * np.array([base[i], target[i]])   # fixed values enter the right-hand side
                else:
                    A[r, pos[i]] += c
        # reduced row echelon form with partial pivoting: pivot columns become slaves
        row = 0
        pivots = []
        scale = np.max(np.abs(A)) if A.size else 1.0
        for col in range(cols.size):
            if row == A.shape[0]:
                break
            p = row + int(np.argmax(np.abs(A[row:, col])))
            if abs(A[p, col]) <= tol * scale:
                continue
            A[[row, p]], b[[row, p]] = A[[p, row]], b[[p, row]]
            b[row] /= A[row, col]
            A[row] /= A[row, col]
            for r in range(A.shape[0]):
                if r != row and A[r, col] != 0.0:
                    b[r] -= A[r, col] * b[row]
                    A[r] -= A[r, col] * A[row]
            pivots.append(col)
            row += 1
        if np.any(np.abs(b[row:]) > 1e-9 * (1.0 + np.max(np.abs(b)))):
            raise ValueError("constraints are inconsistent: after elimination a row reads 0 = "
                             f"{b[row:][np.argmax(np.abs(b[row:]))]:.6g}")
        for r, col in enumerate(pivots):
            others = np.array([k for k in range(cols.size) if k not in pivots and A[r, k] != 0.0], dtype=int)
            slaves[int(cols[col])] = (cols[others], -A[r, others], b[r].copy())
    is_dep = is_fixed.copy()
    for i in slaves:
        is_dep[i] = True
    free = np.flatnonzero(~is_dep)
    col_of = -np.ones(n, dtype=int)
    col_of[free] = np.arange(free.size)
    rows, cols_, vals = [free], [np.arange(free.size)], [np.ones(free.size)]
    for i, (masters, coef, d) in slaves.items():
        base[i], target[i] = d
        rows.append(np.full(len(masters), i, dtype=np.int64))
        cols_.append(col_of[np.asarray(masters, dtype=np.int64)])
        vals.append(np.asarray(coef, dtype=float))
    rows, cols_, vals = np.concatenate(rows), np.concatenate(cols_), np.concatenate(vals)
    # CSR directly (rows in order, one column list per row): no COO conversion
    order = np.lexsort((cols_, rows))
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))])
    T = sp.csr_matrix((vals[order], cols_[order], indptr), shape=(n, free.size))
    return Condensation(T, base, target, free)
