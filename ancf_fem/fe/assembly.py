"""One assembler for every analysis: the sparsity pattern of a model's element blocks and its scatter map (built
once per model), the condensation q = base + T z applied to that pattern (built once per T), and the linear
solver of the reduced matrix (banded LAPACK for chains of beams, sparse LU otherwise), chosen by bandwidth.

Data flow of one Newton iteration: element blocks (nel, nd, nd) -> ``Pattern.data`` (one ``np.bincount`` into
the CSR data of the full pattern, exact zeros kept so the pattern never changes) -> ``Reduction.data`` (T^T A T
as one sparse mat-vec on that data) -> ``LinearSolver.factor`` (the reduced data written into band storage or a
CSC matrix whose structure was fixed at set-up). No COO to CSR conversion, no sparse matrix product per
iteration."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack


def _ranges(starts: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Concatenation of arange(s, s + c) for each (s, c), vectorized."""
    counts = np.asarray(counts, dtype=np.int64)
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, dtype=np.int64)
    offsets = np.repeat(np.cumsum(counts) - counts, counts)
    return np.repeat(np.asarray(starts, dtype=np.int64), counts) + (np.arange(total) - offsets)


def _flat(blocks) -> np.ndarray:
    """Element blocks or vectors (an array, or a list of arrays, one per beam) as one flat array."""
    if isinstance(blocks, (list, tuple)):
        if len(blocks) == 1:
            blocks = blocks[0]
        else:
            return np.concatenate([np.ravel(b) for b in blocks])
    # the method where it is an array: np.ravel's dispatch costs more than the ravel of a few element blocks
    return blocks.ravel() if isinstance(blocks, np.ndarray) else np.ravel(blocks)


class Pattern:
    """Scatter element blocks (nel, m, m) and vectors (nel, m) into a global CSR pattern / dense vector (n,). Beams
    may differ in m (element order); their blocks then come concatenated flat in the same beam order."""

    def __init__(self, element_dofs: list[np.ndarray], n: int) -> None:
        self.n = int(n)
        self.flat = np.concatenate([d.reshape(-1) for d in element_dofs]).astype(np.int64)
        # key row * n + column of every entry of every element block (row-major within a block)
        keys = np.concatenate([(d.astype(np.int64)[:, :, None] * self.n + d[:, None, :]).ravel()
                               for d in element_dofs])
        # the distinct keys, sorted, and where each entry goes (np.unique(keys, return_inverse=True), spelled
        # out: a stable sort and the first of each run)
        order = np.argsort(keys, kind="stable")
        ks = keys[order]
        first = np.empty(ks.size, dtype=bool)
        first[:1] = True
        np.not_equal(ks[1:], ks[:-1], out=first[1:])
        uniq = ks[first]
        self.inverse = np.empty(ks.size, dtype=np.int64)
        self.inverse[order] = np.cumsum(first) - 1
        self.rows, self.cols = np.divmod(uniq, self.n)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(self.rows, minlength=self.n))]).astype(np.int32)
        self.indices = self.cols.astype(np.int32)
        self.keys = uniq                     # row * n + column of every stored entry, sorted

    @property
    def nnz(self) -> int:
        return int(self.indices.size)

    def rows_cols(self) -> tuple[np.ndarray, np.ndarray]:
        """Row and column of every stored entry, in CSR order."""
        return self.rows, self.cols

    def data(self, blocks) -> np.ndarray:
        """CSR data (nnz,) of the sum of element blocks (flat, concatenated over beams, or a list of arrays)."""
        return np.bincount(self.inverse, weights=_flat(blocks), minlength=self.nnz)

    def csr(self, data: np.ndarray) -> sp.csr_matrix:
        """The (n, n) CSR matrix with this pattern and ``data``."""
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n))

    def matrix(self, blocks) -> sp.csr_matrix:
        return self.csr(self.data(blocks))

    def vector(self, local) -> np.ndarray:
        """The (n,) sum of element vectors (nel, m) (flat, concatenated over beams, or a list)."""
        return np.bincount(self.flat, weights=_flat(local), minlength=self.n)

    def positions(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Positions in the CSR data of the entries (rows, cols); ValueError if one is outside the pattern."""
        key = np.asarray(rows, dtype=np.int64) * self.n + np.asarray(cols, dtype=np.int64)
        pos = np.minimum(np.searchsorted(self.keys, key), max(self.keys.size - 1, 0))
        if self.keys.size == 0 or np.any(self.keys[pos] != key):
            raise ValueError("entries outside the element coupling pattern")
        return pos

    def embedding(self, sub: "Pattern") -> np.ndarray:
        """Positions in this pattern's data of the entries of ``sub`` (a sub-pattern on the same n)."""
        pos = np.searchsorted(self.keys, sub.keys)
        if sub.n != self.n or np.any(pos >= self.keys.size) or np.any(self.keys[np.minimum(pos, self.keys.size - 1)] != sub.keys):
            raise ValueError("not a sub-pattern")
        return pos

    def data_of(self, A) -> np.ndarray | None:
        """The entries of A in this pattern's CSR order, or None when A has entries outside the pattern."""
        if A is None:
            return None
        A = sp.csr_matrix(A)
        if A.shape != (self.n, self.n):
            return None
        if A.nnz == self.nnz and np.array_equal(A.indptr, self.indptr) and np.array_equal(A.indices, self.indices):
            return A.data                       # same pattern (assembled here)
        C = A.tocoo()
        key = C.row.astype(np.int64) * self.n + C.col
        if self.keys.size == 0:
            return None
        pos = np.minimum(np.searchsorted(self.keys, key), self.keys.size - 1)
        if np.any(self.keys[pos] != key):
            return None
        return np.bincount(pos, weights=C.data, minlength=self.nnz)


class Reduction:
    """The condensation applied to a pattern: the pattern of T^T A T (CSR, nz x nz) and the sparse map P with
    data(T^T A T) = P @ data(A), built once. Vectors reduce as T^T f (a slice when T selects columns)."""

    def __init__(self, pattern: Pattern, T: sp.spmatrix | None, free: np.ndarray | None = None) -> None:
        """``T`` None: the selection of the columns ``free`` of the identity (supports only: no matrix needed)."""
        self._TT = None
        if T is None:
            if free is None:
                raise ValueError("Reduction: T None needs the free columns")
            self.n, self.nz = pattern.n, int(free.size)
            self._T = None
            self.selection = True
        else:
            T = T if sp.issparse(T) and T.format == "csr" and T.has_canonical_format else sp.csr_matrix(T)
            T.sum_duplicates()
            self.n, self.nz = T.shape
            self._T = T
            self.selection = bool(free is not None and T.nnz == self.nz and free.size == self.nz)
        self.free = free
        self.pattern = pattern
        rows, cols = pattern.rows_cols()
        self._take = None
        if self.selection:
            # T selects the free columns of the identity (supports only): T^T A T keeps the entries of the free
            # rows and columns, in the same (row, column) order since free is ascending; data() is a gather
            col_of = np.full(self.n, -1, dtype=np.int64)
            col_of[free] = np.arange(self.nz)
            ra, rb = col_of[rows], col_of[cols]
            keep = (ra >= 0) & (rb >= 0)
            self._take = np.flatnonzero(keep)
            self.rows, self.cols = ra[keep], rb[keep]
            self.indptr = np.concatenate([[0], np.cumsum(np.bincount(self.rows, minlength=self.nz))]).astype(np.int32)
            self.indices = self.cols.astype(np.int32)
            self.P = None                        # the gather replaces the sparse map
            return
        # every pattern entry (i, j) contributes T_ia T_jb to the reduced entry (a, b)
        cnt = np.diff(T.indptr).astype(np.int64)
        k1 = np.repeat(np.arange(pattern.nnz), cnt[rows])
        p1 = _ranges(T.indptr[rows], cnt[rows])                   # positions in T of the row-i entries
        k2 = np.repeat(np.arange(k1.size), cnt[cols[k1]])
        p2 = _ranges(T.indptr[cols[k1]], cnt[cols[k1]])
        k = k1[k2]
        a, b = T.indices[p1[k2]].astype(np.int64), T.indices[p2].astype(np.int64)
        w = T.data[p1[k2]] * T.data[p2]
        uniq, red = np.unique(a * self.nz + b, return_inverse=True)
        ra, rb = np.divmod(uniq, self.nz)
        self.rows, self.cols = ra, rb
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(ra, minlength=self.nz))]).astype(np.int32)
        self.indices = rb.astype(np.int32)
        self.P = sp.csr_matrix((w, (red.reshape(-1), k)), shape=(uniq.size, pattern.nnz))

    @property
    def T(self) -> sp.csr_matrix:
        """The condensation matrix (n, nz) (CSR; for a selection built on first use)."""
        if self._T is None:
            self._T = sp.csr_matrix((np.ones(self.nz), np.arange(self.nz), np.searchsorted(
                self.free, np.arange(self.n + 1))), shape=(self.n, self.nz))
        return self._T

    @property
    def nnz(self) -> int:
        return int(self.indices.size)

    @property
    def TT(self) -> sp.csr_matrix:
        """T^T (CSR), built on first use (a selection reduces by slicing and never needs it)."""
        if self._TT is None:
            self._TT = self.T.T.tocsr()
        return self._TT

    def data(self, full_data: np.ndarray) -> np.ndarray:
        """Data of T^T A T (reduced CSR order) for A given by its pattern data."""
        return full_data[self._take] if self._take is not None else self.P @ full_data

    def csr(self, data: np.ndarray) -> sp.csr_matrix:
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.nz, self.nz))

    def vector(self, f: np.ndarray) -> np.ndarray:
        """T^T f."""
        return f[self.free] if self.selection else self.TT @ f

    def matrix(self, A) -> sp.csr_matrix:
        """T^T A T of any sparse (n, n) matrix (for terms off the element pattern)."""
        A = sp.csr_matrix(A)
        if self.selection:
            return A[self.free][:, self.free].tocsr()
        return (self.TT @ A @ self.T).tocsr()

    def reduce(self, A) -> sp.csr_matrix:
        """T^T A T of a sparse (n, n) matrix: through the data map when A lies on the pattern, else by products."""
        d = self.pattern.data_of(A)
        return self.csr(self.data(d)) if d is not None else self.matrix(A)

    def data_with(self, full_data: np.ndarray, extra=None) -> np.ndarray:
        """Reduced data of A (pattern data) + extra (sparse, on or off the pattern: off-pattern raises)."""
        data = self.data(full_data)
        if extra is None:
            return data
        d = self.pattern.data_of(extra)
        if d is not None:
            return data + self.data(d)
        E = self.matrix(extra).tocoo()
        key = E.row.astype(np.int64) * self.nz + E.col
        rkey = self.rows * self.nz + self.cols
        pos = np.minimum(np.searchsorted(rkey, key), rkey.size - 1)
        if rkey.size == 0 or np.any(rkey[pos] != key):
            raise ValueError("a matrix term has entries outside the element coupling pattern")
        return data + np.bincount(pos, weights=E.data, minlength=self.nnz)


def permutation_parity(p: np.ndarray) -> int:
    """+1 for an even permutation, -1 for an odd one (n minus the number of cycles)."""
    p = np.asarray(p, dtype=np.int64)
    seen = np.zeros(p.size, bool)
    cycles = 0
    for i in range(p.size):
        if not seen[i]:
            cycles += 1
            j = i
            while not seen[j]:
                seen[j] = True
                j = p[j]
    return -1 if (p.size - cycles) % 2 else 1


def jacobi_scale(diagonal: np.ndarray) -> np.ndarray:
    """D = |diag A|^-1/2 of the symmetric Jacobi scaling D A D (1 where a diagonal entry is zero), from the
    diagonal of A: the scaled matrix has a unit diagonal, so the slope and position coordinates of a slender beam,
    whose stiffnesses differ by (L/h)^2, weigh alike in pivoting, eigenvalues and load shares; a congruence, so
    the inertia (the signs of the eigenvalues) is that of A."""
    d = np.abs(np.asarray(diagonal, dtype=float))
    return 1.0 / np.sqrt(np.where(d > 0.0, d, 1.0))


class Factorization:
    """A factorized reduced matrix: ``solve(b)`` solves A x = b (with the Jacobi scaling undone);
    ``det_sign()`` the sign of det A (+1, -1; 0 for a zero pivot): for a symmetric tangent it changes where an
    odd number of eigenvalues crossed zero, the classical test for a passed critical point (Crisfield 1991, 9.4)."""

    def __init__(self, kind: str, solve, scale: np.ndarray | None, det_sign=None) -> None:
        self.kind, self._solve, self.scale = kind, solve, scale
        self._det_sign = det_sign

    def det_sign(self) -> int:
        return int(self._det_sign()) if self._det_sign is not None else 0

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.scale is None:
            return self._solve(b)
        return self.scale * self._solve(self.scale * b)


class SingularMatrix(RuntimeError):
    """The reduced matrix has an exactly zero pivot."""


class FailedFactorization:
    """A factorization that failed: solving with it raises SingularMatrix with the reason (Newton then reports a
    singular iteration matrix at the iteration it was needed)."""

    def __init__(self, message: str) -> None:
        self.message = message

    def solve(self, b):
        raise SingularMatrix(self.message)


@dataclass(frozen=True)
class SolverChoice:
    """How the reduced matrix is factorized. ``banded`` when the band storage of LAPACK's general banded LU,
    (2 kl + ku + 1) n, is at most ``band_fill`` times the stored entries: chains of beams numbered node after node
    have kl = ku = 2 x coordinates per node - 1 (23 for the paper's element), and their band storage is about twice
    the entries; a mesh with long-range coupling (beams joined far apart in the numbering) goes to SuperLU."""

    band_fill: float = 16.0
    jacobi: bool = True          # symmetric Jacobi scaling D A D, D = |diag A|^-1/2 (slope and position coordinates of slender beams differ in stiffness by (L/h)^2)


class LinearSolver:
    """Factorizes matrices on one reduced pattern: LAPACK dgbtrf/dgbtrs (banded LU with partial pivoting; the
    tangent may be indefinite or, in dynamics, non-symmetric) or SuperLU, decided once from the bandwidth."""

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, n: int, choice: SolverChoice = SolverChoice()) -> None:
        self.n = int(n)
        self.choice = choice
        rows = np.repeat(np.arange(self.n), np.diff(indptr))
        cols = np.asarray(indices, dtype=np.int64)
        self.rows, self.cols = rows, cols
        nnz = max(int(cols.size), 1)
        off = rows - cols
        self.kl = max(int(off.max()), 0) if cols.size else 0
        self.ku = max(int(-off.min()), 0) if cols.size else 0
        band = (2 * self.kl + self.ku + 1) * self.n
        self.kind = "banded" if self.n > 0 and band <= choice.band_fill * nnz else "sparse"
        self.indptr, self.indices = indptr, indices
        self._spd = None                 # (data bytes, Cholesky factor, scaling) of the last positive definite test
        on = np.flatnonzero(off == 0)
        self._diag = np.full(self.n, -1, dtype=np.int64)
        self._diag[rows[on]] = on
        # every diagonal entry stored (the usual case): the diagonal is one gather
        self._full_diag = bool(on.size == self.n)
        if self.kind == "banded":
            self._ab_shape = (2 * self.kl + self.ku + 1, self.n)
            self._ab_index = (self.kl + self.ku + off) * self.n + cols
            upper = np.flatnonzero(off <= 0)           # the upper band, LAPACK's symmetric band storage
            self._upper = upper
            self._sb_index = (self.ku + off[upper]) * self.n + cols[upper]
            self._up_rows, self._up_cols = rows[upper], cols[upper]

    def diagonal(self, data: np.ndarray) -> np.ndarray:
        if self._full_diag:
            return data[self._diag]
        d = np.zeros(self.n)
        has = self._diag >= 0
        d[has] = data[self._diag[has]]
        return d

    def positive_definite(self, data: np.ndarray) -> bool | None:
        """Whether the symmetric matrix with this pattern and ``data`` (its upper band is read) is positive definite:
        LAPACK's banded Cholesky dpbtrf of the Jacobi-scaled matrix succeeds exactly then (a non-positive pivot
        stops it). None where the solver is not banded (no test as cheap as that). A positive definite tangent has
        no negative eigenvalue: the inertia count of a stable state at the cost of one banded Cholesky, about a
        third of the banded LU's work (Golub & Van Loan, 4.3.5)."""
        if self.kind != "banded" or self.kl != self.ku:
            return None
        if self.n == 0:
            return True
        d = data[self._diag] if self._full_diag else self.diagonal(data)
        if not np.minimum.reduce(d) > 0.0:      # (a NaN on the diagonal fails too)
            return False
        scale = 1.0 / np.sqrt(d)
        up = self._upper
        ab = np.zeros((self.ku + 1, self.n))
        ab.ravel()[self._sb_index] = data[up] * (scale[self._up_rows] * scale[self._up_cols])
        c, info = lapack.dpbtrf(ab, lower=0, overwrite_ab=1)
        if info == 0:
            # the Cholesky factor is a factorization of this very matrix: ``factor`` of the same data (the static
            # solver's first iteration at a state the path monitor just tested) returns it instead of a new LU
            self._spd = (data.tobytes(), c, scale)
        return info == 0

    def _cholesky(self, data: np.ndarray) -> Factorization | None:
        """The factorization of the last matrix ``positive_definite`` found positive definite, if ``data`` is that
        matrix (bit for bit), else None. Its scaling is the Jacobi scaling ``factor`` takes (``jacobi_scale`` of a
        positive diagonal), so the solve is the one ``factor`` would give, to round-off."""
        if self._spd is None or self._spd[0] != data.tobytes():
            return None
        _, c, scale = self._spd

        def solve(b):
            x, inf = lapack.dpbtrs(c, b, lower=0)
            if inf != 0:
                raise SingularMatrix(f"banded Cholesky solve failed (info {inf})")
            return x
        return Factorization("banded", solve, scale, lambda: 1)

    def factor(self, data: np.ndarray, jacobi: bool | None = None, symmetric: bool = False) -> Factorization:
        """Factorize the matrix with this pattern and ``data``; raises SingularMatrix on a zero pivot.
        ``symmetric``: the caller knows the matrix is symmetric (a static tangent under dead loads): a positive
        definite one, the common case, is factorized by the banded Cholesky (``positive_definite``: a third of the
        LU's work, and only the upper band stored), an indefinite one by the LU as any other."""
        jacobi = self.choice.jacobi if jacobi is None else jacobi
        if jacobi and symmetric and self._spd is not None:
            # (only for a matrix the caller knows symmetric: the factor holds the upper band alone)
            F = self._cholesky(data)
            if F is not None:
                return F
        if jacobi and symmetric and self.positive_definite(data):
            return self._cholesky(data)
        scale = None
        if jacobi:
            scale = jacobi_scale(self.diagonal(data))
            data = data * (scale[self.rows] * scale[self.cols])
        if self.kind == "banded":
            ab = np.zeros(self._ab_shape)
            ab.ravel()[self._ab_index] = data
            lu, piv, info = lapack.dgbtrf(ab, self.kl, self.ku, overwrite_ab=True)
            if info != 0:
                raise SingularMatrix(f"banded LU: zero pivot at {info} (singular iteration matrix)")
            kl, ku = self.kl, self.ku

            def solve(b):
                x, inf = lapack.dgbtrs(lu, kl, ku, b, piv)
                if inf != 0:
                    raise SingularMatrix(f"banded solve failed (info {inf})")
                return x

            def det_sign():
                # A = P L U with unit-diagonal L: sign(det) = sign(prod U_ii) x (-1)^(row interchanges)
                swaps = int(np.count_nonzero(piv != np.arange(piv.size)))
                return np.sign(lu[kl + ku]).prod() * (-1) ** swaps
            return Factorization("banded", solve, scale, det_sign)
        A = sp.csc_matrix(sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n, self.n)))
        try:
            lu = spla.splu(A)
        except RuntimeError as exc:              # "Factor is exactly singular"
            raise SingularMatrix(str(exc)) from exc

        def det_sign():
            return np.prod(np.sign(lu.U.diagonal())) * permutation_parity(lu.perm_r) * permutation_parity(lu.perm_c)
        return Factorization("sparse", lu.solve, scale, det_sign)
