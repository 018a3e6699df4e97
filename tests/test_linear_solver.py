"""The banded Cholesky route of ``LinearSolver`` (symmetric matrices: the static tangent under dead loads, and the
path monitor's positive-definite test): the same solution as the banded LU to round-off, a determinant sign of +1,
the LU for an indefinite matrix, and the monitor's factor reused for the same matrix only."""
import numpy as np
import scipy.sparse as sp

from ancf_fem.fe.assembly import LinearSolver


def _banded(rng, n, shift):
    B = sp.diags([rng.standard_normal(n - abs(k)) for k in range(-3, 4)], list(range(-3, 4))).toarray()
    A = sp.csr_matrix(B @ B.T * (np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= 3) + shift * np.eye(n))
    A.sort_indices()
    return A


def test_symmetric_positive_definite_matrix_takes_the_cholesky_with_the_lu_solution():
    rng = np.random.default_rng(7)
    n = 30
    A = _banded(rng, n, 5.0)                     # symmetric, diagonally shifted: positive definite
    assert np.linalg.eigvalsh(A.toarray()).min() > 0.0
    solver = LinearSolver(A.indptr, A.indices, n)
    b = rng.standard_normal(n)
    lu, ch = solver.factor(A.data.copy()), solver.factor(A.data.copy(), symmetric=True)
    x_lu, x_ch = lu.solve(b), ch.solve(b)
    np.testing.assert_allclose(A @ x_ch, b, rtol=0, atol=1e-11 * np.abs(b).max())
    np.testing.assert_allclose(x_ch, x_lu, rtol=0, atol=1e-11 * np.abs(x_lu).max())
    assert ch.det_sign() == lu.det_sign() == 1


def test_indefinite_symmetric_matrix_takes_the_lu():
    rng = np.random.default_rng(8)
    n = 30
    A = _banded(rng, n, -2.0)
    ev = np.linalg.eigvalsh(A.toarray())
    assert ev.min() < 0.0 < ev.max()
    solver = LinearSolver(A.indptr, A.indices, n)
    assert solver.positive_definite(A.data.copy()) is False
    F = solver.factor(A.data.copy(), symmetric=True)
    b = rng.standard_normal(n)
    np.testing.assert_allclose(A @ F.solve(b), b, rtol=0, atol=1e-9 * np.abs(b).max())
    assert F.det_sign() == (-1) ** int((ev < 0.0).sum())


def test_the_monitors_cholesky_serves_the_same_matrix_only():
    rng = np.random.default_rng(9)
    n = 20
    A = _banded(rng, n, 5.0)
    solver = LinearSolver(A.indptr, A.indices, n)
    assert solver.positive_definite(A.data.copy())
    b = rng.standard_normal(n)
    same = solver.factor(A.data.copy())                  # the kept Cholesky factor (no new factorization)
    np.testing.assert_allclose(A @ same.solve(b), b, rtol=0, atol=1e-11 * np.abs(b).max())
    other = A.data * 1.5                                 # another matrix on the pattern: its own factorization
    F = solver.factor(other)
    np.testing.assert_allclose((1.5 * A) @ F.solve(b), b, rtol=0, atol=1e-11 * np.abs(b).max())
