"""Supports and linear constraints eliminated by condensation: q = q_p + T z with z the free coordinates."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


class Condensation:
    """q = base + T z (+ the ramp of prescribed values with the load factor).

    ``T`` (n, nz) is a sparse CSR matrix, or its CSR arrays (data, indices, indptr), made into the matrix on first
    use: with supports only T selects the free columns of the identity, and the solvers never need it as a matrix
    (``expand`` and ``lift`` scatter, ``Reduction`` gathers), so a solve of a new model does not build it."""

    def __init__(self, T, base: np.ndarray, target: np.ndarray, free: np.ndarray) -> None:
        self.base, self.target, self.free = base, target, free
        self._T = T if sp.issparse(T) else None
        self._csr = None if sp.issparse(T) else T
        nnz = T.nnz if sp.issparse(T) else T[0].size
        nz = T.shape[1] if sp.issparse(T) else free.size
        # supports only (no linear constraint with masters): T is the free columns of the identity, and
        # expand scatters z instead of a sparse product (it runs in every residual evaluation)
        self._selection = bool(nnz == free.size == nz)
        self._ramp = target - base
        self._ramps = bool(self._ramp.any())

    @property
    def T(self) -> sp.csr_matrix:
        """(n, nz) CSR: q = base + T z."""
        if self._T is None:
            self._T = sp.csr_matrix(self._csr, shape=(self.base.size, self.free.size))
        return self._T

    @property
    def ramps(self) -> bool:
        """Whether a prescribed coordinate ramps with the load factor (target differs from base)."""
        return self._ramps

    @property
    def selection(self) -> bool:
        """Whether T selects the free columns of the identity (supports only, no constraint with masters)."""
        return self._selection

    def starting_from(self, q: np.ndarray) -> "Condensation":
        """The same condensation with the prescribed coordinates ramping from their values in q."""
        fixed = np.flatnonzero(np.asarray(self.T.getnnz(axis=1)) == 0)   # rows with no free coordinate
        base = self.base.copy()
        base[fixed] = q[fixed]
        return Condensation(self.T, base, self.target, self.free)

    def expand(self, z: np.ndarray, lam: float = 1.0) -> np.ndarray:
        q = self.base + lam * self._ramp if self._ramps else self.base.copy()
        if self._selection and np.ndim(z) == 1:
            q[self.free] += z
            return q
        return q + self.T @ z

    def lift(self, dz: np.ndarray) -> np.ndarray:
        """T dz ((n,) or (n, k) for columns dz (nz, k)): the change of q of a change dz of the free coordinates (a
        scatter for a selection: T is then never built)."""
        if self._selection:
            dq = np.zeros((self.base.size,) + np.shape(dz)[1:])
            dq[self.free] = dz
            return dq
        return np.asarray(self.T @ dz)

    def reduce(self, q: np.ndarray) -> np.ndarray:
        return q[self.free]


#: systems up to this many coefficients are eliminated on Python floats (``rref``): a few constraints (a clamped
#: cable's tangent, a joint) take fewer operations than array calls would cost
SMALL_SYSTEM = 64


def rref(A: np.ndarray, b: np.ndarray, tol: float = 1e-12) -> tuple[np.ndarray, np.ndarray, list[int]]:
    """Reduced row echelon form of A (m, c) with partial pivoting (the first largest |entry| of the column at or
    below the current row; a column whose largest entry is at most tol max |A| is skipped), the same row operations
    applied to b (m, k): (A, b, the pivot columns). The same operations in the same order on arrays or, for at most
    SMALL_SYSTEM coefficients, on Python floats (IEEE arithmetic either way: the results are identical)."""
    m, c = A.shape
    scale = np.abs(A).max() if A.size else 1.0
    if A.size > SMALL_SYSTEM:
        A, b = A.copy(), b.copy()
        row = 0
        pivots = []
        for col in range(c):
            if row == m:
                break
            p = row + int(np.argmax(np.abs(A[row:, col])))
            if abs(A[p, col]) <= tol * scale:
                continue
            if p != row:
                A[[row, p]], b[[row, p]] = A[[p, row]], b[[p, row]]
            piv = A[row, col]
            b[row] /= piv
            A[row] /= piv
            f = A[:, col].copy()
            f[row] = 0.0                 # every other row loses its multiple of the pivot row (rows with f = 0 keep)
            b -= f[:, None] * b[row]
            A -= f[:, None] * A[row]
            pivots.append(col)
            row += 1
        return A, b, pivots
    Al, bl, lim = A.tolist(), b.tolist(), tol * float(scale)
    row = 0
    pivots = []
    for col in range(c):
        if row == m:
            break
        p = max(range(row, m), key=lambda r: abs(Al[r][col]))        # the first largest, as np.argmax
        if abs(Al[p][col]) <= lim:
            continue
        Al[row], Al[p], bl[row], bl[p] = Al[p], Al[row], bl[p], bl[row]
        piv = Al[row][col]
        bl[row] = [x / piv for x in bl[row]]
        Al[row] = [x / piv for x in Al[row]]
        for r in range(m):
            f = Al[r][col]
            if r != row and f != 0.0:
                bl[r] = [x - f * y for x, y in zip(bl[r], bl[row])]
                Al[r] = [x - f * y for x, y in zip(Al[r], Al[row])]
        pivots.append(col)
        row += 1
    return np.array(Al, dtype=float).reshape(m, c), np.array(bl, dtype=float).reshape(b.shape), pivots


def _linear_system(linear, is_fixed: np.ndarray, base: np.ndarray, target: np.ndarray):
    """The linear constraints on the coordinates that are not fixed: (their columns, ascending; A (m, columns);
    b (m, 2), the right-hand sides at load factor 0 and 1, fixed values moved into them in the order the terms
    were given). Term by term on Python floats for a few terms (the same sums in the same order), else by arrays."""
    m = len(linear)
    sizes = [idx.size for idx, _, _ in linear]
    if sum(sizes) <= SMALL_SYSTEM:
        terms = [(r, int(i), float(c)) for r, (idx, coef, _) in enumerate(linear) for i, c in zip(idx, coef)]
        cols = sorted({i for _, i, _ in terms if not is_fixed[i]})
        pos = {c: k for k, c in enumerate(cols)}
        Al = [[0.0] * len(cols) for _ in range(m)]
        bl = [[float(d), float(d)] for _, _, d in linear]
        for r, i, c in terms:
            if is_fixed[i]:
                bl[r] = [bl[r][0] - c * float(base[i]), bl[r][1] - c * float(target[i])]
            else:
                Al[r][pos[i]] += c
        return np.array(cols, dtype=np.int64), np.array(Al, dtype=float).reshape(m, len(cols)), np.array(bl)
    idx_all = np.concatenate([idx for idx, _, _ in linear]).astype(np.int64)
    coef_all = np.concatenate([coef for _, coef, _ in linear]).astype(float)
    row_all = np.repeat(np.arange(m), sizes)
    fx = is_fixed[idx_all]
    b = np.repeat(np.array([d for _, _, d in linear], dtype=float)[:, None], 2, axis=1)
    if fx.any():
        i = idx_all[fx]
        np.subtract.at(b, row_all[fx], coef_all[fx, None] * np.stack([base[i], target[i]], axis=1))
    cols = np.unique(idx_all[~fx])
    A = np.zeros((m, cols.size))
    np.add.at(A, (row_all[~fx], np.searchsorted(cols, idx_all[~fx])), coef_all[~fx])
    return cols, A, b


def condense(n: int, fixed: dict[int, tuple[float, float]], linear: list[tuple[np.ndarray, np.ndarray, float]],
             tol: float = 1e-12) -> Condensation:
    """Build the condensation for fixed coordinates {index: (reference value, prescribed value)} and
    linear constraints sum_k c_k q_{i_k} = d (master-slave elimination by reduced row echelon form).

    Set-up work of every solve of a new model, so written with a fixed number of array operations per pivot
    (the elimination of a pivot column in all rows at once) and none per coordinate; a few constraints (up to
    SMALL_SYSTEM terms: a clamped cable's tangent, a joint) are assembled and eliminated on Python floats, the same
    operations in the same order (``_linear_system``, ``rref``)."""
    base = np.zeros(n)
    target = np.zeros(n)
    is_fixed = np.zeros(n, bool)
    if fixed:
        idx = np.fromiter(fixed.keys(), dtype=np.int64, count=len(fixed))
        vals = np.array(list(fixed.values()), dtype=float).reshape(-1, 2)
        is_fixed[idx] = True
        base[idx], target[idx] = vals[:, 0], vals[:, 1]
    is_dep = is_fixed.copy()
    s_rows = s_cols = s_vals = np.zeros(0)
    if linear:
        m = len(linear)
        cols, A, b = _linear_system(linear, is_fixed, base, target)
        # reduced row echelon form with partial pivoting: pivot columns become slaves
        A, b, pivots = rref(A, b, tol)
        row = len(pivots)
        if row < m and np.any(np.abs(b[row:]) > 1e-9 * (1.0 + np.max(np.abs(b)))):
            raise ValueError("constraints are inconsistent: after elimination a row reads 0 = "
                             f"{b[row:].ravel()[np.argmax(np.abs(b[row:]))]:.6g}")
        piv = np.asarray(pivots, dtype=np.int64)
        slaves = cols[piv]
        base[slaves], target[slaves] = b[:piv.size, 0], b[:piv.size, 1]
        is_dep[slaves] = True
        # slave = b - sum over the non-pivot columns of its row: the masters
        masters = np.ones(cols.size, bool)
        masters[piv] = False
        r, k = np.nonzero((A[:piv.size] != 0.0) & masters[None, :])
        s_rows, s_cols, s_vals = slaves[r], cols[k], -A[r, k]
    free = np.flatnonzero(~is_dep)
    if not s_rows.size:
        # T selects the free columns of the identity: row i holds one entry where i is free
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(~is_dep, out=indptr[1:])
        return Condensation((np.ones(free.size), np.arange(free.size), indptr), base, target, free)
    col_of = np.full(n, -1, dtype=np.int64)
    col_of[free] = np.arange(free.size)
    # CSR directly (one column list per row, columns ascending): no COO conversion
    rows = np.concatenate([free, s_rows]).astype(np.int64)
    cols_ = np.concatenate([np.arange(free.size), col_of[s_cols.astype(np.int64)]])
    vals = np.concatenate([np.ones(free.size), s_vals])
    order = np.lexsort((cols_, rows))
    rows, cols_, vals = rows[order], cols_[order], vals[order]
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))])
    return Condensation((vals, cols_, indptr), base, target, free)
