"""Cholesky coordinates (paper section 1, refs. 19 and 24): the constant condensed mass matrix factorized once,
M_c = T^T M T = P^T L L^T P, and the coordinates p = L^T P z in which the mass matrix is the identity; an explicit
central-difference run in p.

z are the free coordinates of the model's condensation (q = base + T z), P the fill-reducing permutation
(P z = z[perm]) and L the sparse lower-triangular Cholesky factor of the permuted matrix. In p the kinetic energy is
(1/2) p_dot^T p_dot, generalized forces transform as f_p = L^-1 P f_z and states as z = P^T L^-T p: moving between
the coordinates is one triangular solve, and no linear system with the mass matrix is ever solved again.

Backends, in the order "auto" tries them: "cholmod" (scikit-sparse's CHOLMOD, fill-reducing ordering chosen by
CHOLMOD, native triangular solves), "superlu" (scipy's SuperLU with a symmetric minimum-degree ordering and no
pivoting, so that P M_c P^T = L_u D L_u^T and L = L_u D^(1/2); its triangular solves go through a second SuperLU of
L in natural order, which does not fill), and "dense" (scipy.linalg.cholesky, for small models).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

BACKENDS = ("auto", "cholmod", "superlu", "dense")


def cholmod_available() -> bool:
    """True if scikit-sparse's CHOLMOD can be imported (the 'auto' backend then prefers it)."""
    try:
        import sksparse.cholmod  # noqa: F401
    except ImportError:
        return False
    return True


class _Cholmod:
    def __init__(self, Mc: sp.csc_matrix) -> None:
        from sksparse.cholmod import CholmodNotPositiveDefiniteError, cholesky
        try:
            self.factor = cholesky(Mc)
        except CholmodNotPositiveDefiniteError as exc:
            raise ValueError(f"the condensed mass matrix is not positive definite ({exc})") from None
        self.perm = np.asarray(self.factor.P(), dtype=np.int64)
        self.L = self.factor.L().tocsc()

    def solve_L(self, b):
        return self.factor.solve_L(b, use_LDLt_decomposition=False)

    def solve_Lt(self, b):
        return self.factor.solve_Lt(b, use_LDLt_decomposition=False)


class _SuperLU:
    def __init__(self, Mc: sp.csc_matrix) -> None:
        n = Mc.shape[0]
        lu = spla.splu(Mc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        if not np.array_equal(lu.perm_r, lu.perm_c):
            raise ValueError("SuperLU pivoted off the diagonal: the condensed mass matrix is not symmetric positive "
                             "definite, or needs the 'cholmod' or 'dense' backend")
        d = lu.U.diagonal()
        if not np.all(d > 0.0):
            i = int(np.argmin(d))
            raise ValueError(f"the condensed mass matrix is not positive definite (pivot {i}: {d[i]:.3e})")
        # scipy's convention: A = Pr^T L U Pc^T with Pc[i, perm_c[i]] = 1, so A[order][:, order] = L U
        self.perm = np.argsort(lu.perm_c)
        self.L = (lu.L @ sp.diags(np.sqrt(d))).tocsc()
        self.L.eliminate_zeros()
        # SuperLU of a lower-triangular matrix in natural order without pivoting: L = (L D^-1) D, no fill; its
        # solve and transposed solve are the two triangular solves
        self.tri = spla.splu(self.L, permc_spec="NATURAL", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        if not (np.array_equal(self.tri.perm_r, np.arange(n)) and np.array_equal(self.tri.perm_c, np.arange(n))):
            raise RuntimeError("SuperLU permuted the triangular factor")

    def solve_L(self, b):
        return self.tri.solve(np.asarray(b, dtype=float))

    def solve_Lt(self, b):
        return self.tri.solve(np.asarray(b, dtype=float), trans="T")


class _Dense:
    def __init__(self, Mc: sp.csc_matrix) -> None:
        try:
            self.Ld = sla.cholesky(Mc.toarray(), lower=True)
        except np.linalg.LinAlgError as exc:
            raise ValueError(f"the condensed mass matrix is not positive definite ({exc})") from None
        self.perm = np.arange(Mc.shape[0])
        self.L = sp.csc_matrix(self.Ld)

    def solve_L(self, b):
        return sla.solve_triangular(self.Ld, b, lower=True, check_finite=False)

    def solve_Lt(self, b):
        return sla.solve_triangular(self.Ld, b, lower=True, trans="T", check_finite=False)


class CholeskyCoordinates:
    """Cholesky coordinates of a model: M_c = T^T M T = P^T L L^T P (factorized once), p = L^T P z.

    Attributes: ``backend`` (which factorization ran: "cholmod", "superlu" or "dense"), ``L`` (sparse lower
    triangular, (nz, nz)), ``perm`` (P z = z[perm]), ``nnz_L``, ``Mc`` (the condensed mass matrix, CSC),
    ``condensation`` (the model's, q = base + T z), ``nz``, ``setup_time`` (seconds to reduce and factorize).

    Vectors are (nz,); stacks of them are (k, nz), one state per row (as ``DynamicResult.states``)."""

    def __init__(self, model, backend: str = "auto") -> None:

        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        t0 = time.perf_counter()
        self.model = model
        self.condensation = model.condensation()
        T = self.condensation.T.tocsr()
        Mc = (T.T @ model.mass_matrix() @ T).tocsc()
        self.Mc = (0.5 * (Mc + Mc.T)).tocsc()           # symmetric to the last bit: CHOLMOD reads one triangle
        self.nz = self.Mc.shape[0]
        if self.nz == 0:
            raise ValueError("the model has no free coordinates (everything is supported)")
        if backend == "auto":
            backend = "cholmod" if cholmod_available() else "superlu"
        elif backend == "cholmod" and not cholmod_available():
            raise ValueError("backend='cholmod' needs scikit-sparse (pip install scikit-sparse; it builds against "
                             "SuiteSparse, e.g. Debian's libsuitesparse-dev); use 'superlu' or 'dense'")
        self._impl = {"cholmod": _Cholmod, "superlu": _SuperLU, "dense": _Dense}[backend](self.Mc)
        self.backend = backend
        self.perm = self._impl.perm
        self.inverse_perm = np.argsort(self.perm)
        self.L = self._impl.L
        self.nnz_L = int(self.L.nnz)
        self.setup_time = time.perf_counter() - t0

    # ---- the transformation -----------------------------------------------------------------------------------
    def _columns(self, name: str, v) -> tuple[np.ndarray, bool]:
        v = np.asarray(v, dtype=float)
        if v.ndim not in (1, 2) or v.shape[-1] != self.nz:
            raise ValueError(f"{name} must have shape ({self.nz},) or (k, {self.nz}), got {v.shape}")
        return (v if v.ndim == 1 else v.T), v.ndim == 2

    def to_p(self, z) -> np.ndarray:
        """p = L^T P z (also for rates: p_dot = L^T P z_dot)."""
        v, many = self._columns("z", z)
        p = self.L.T @ v[self.perm]
        return p.T if many else p

    def to_z(self, p) -> np.ndarray:
        """z = P^T L^-T p: one triangular solve."""
        v, many = self._columns("p", p)
        z = self._impl.solve_Lt(v)[self.inverse_perm]
        return z.T if many else z

    def force_to_p(self, f_z) -> np.ndarray:
        """Generalized force in p, L^-1 P f_z (same virtual work: f_z . dz = f_p . dp): one triangular solve."""
        v, many = self._columns("f_z", f_z)
        f = self._impl.solve_L(v[self.perm])
        return f.T if many else f

    def p_of_q(self, q) -> np.ndarray:
        """p of a full model state q (n,) (or its rate)."""
        return self.to_p(np.asarray(q, dtype=float)[..., self.condensation.free])

    def q_of_p(self, p) -> np.ndarray:
        """The full model state q = base + T z(p) (n,)."""
        return self.condensation.expand(self.to_z(p))

    def mass_in_p(self) -> np.ndarray:
        """L^-1 P M_c P^T L^-T, computed by triangular solves (dense (nz, nz); the identity to round-off)."""
        A = self.Mc[self.perm][:, self.perm].toarray()
        X = self._impl.solve_L(A)                                  # L^-1 A
        return self._impl.solve_L(np.ascontiguousarray(X.T)).T     # (L^-1 (L^-1 A)^T)^T = L^-1 A L^-T

    def kinetic(self, p_dot) -> float:
        return 0.5 * float(np.dot(p_dot, p_dot))

    def __repr__(self) -> str:
        return f"CholeskyCoordinates(nz={self.nz}, backend={self.backend!r}, nnz_L={self.nnz_L})"


# ---- explicit central differences in p ---------------------------------------------------------------------------
@dataclass
class CholeskyRun:
    """An explicit run in Cholesky coordinates: ``time`` (N,), ``states`` and ``velocities`` (N, n) in q, ``p`` and
    ``p_dot`` (N, nz), the coordinates used (``chol``) and ``timing`` (set-up, stepping loop, median per step)."""

    time: np.ndarray
    states: np.ndarray
    velocities: np.ndarray
    p: np.ndarray
    p_dot: np.ndarray
    chol: CholeskyCoordinates
    timing: dict = field(default_factory=dict)

    @property
    def steps(self) -> int:
        return int(self.time.size) - 1

    @property
    def backend(self) -> str:
        return self.chol.backend


def solve_explicit_p(model, t_end: float, dt: float, q0=None, v0=None, chol: CholeskyCoordinates | None = None,
                     backend: str = "auto", check_stability: bool = True) -> CholeskyRun:
    """Explicit central differences in Cholesky coordinates (mass matrix = identity):

        p_1 = p_0 + h p_dot_0 + h^2/2 a_0,   p_{n+1} = 2 p_n - p_{n-1} + h^2 a_n,   a_n = L^-1 P T^T (Q_ext - dU/dq)(q(p_n))

    with q(p) = base + T P^T L^-T p: two triangular solves per step (state and force), no factorization after the
    set-up. Rates p_dot_n = (p_n - p_{n-1})/h + h/2 a_n. The same scheme as ``solve_dynamic(..., "explicit")`` (its
    velocity form), so the trajectories agree to round-off. The model's supports are condensed; loads must not
    depend on velocities (no damping, joints or driven nodes here). ``t_end`` is rounded to a whole number of steps
    of ``dt``; ``check_stability`` refuses dt above ``critical_time_step`` like the library."""
    for name, v in (("t_end", t_end), ("dt", dt)):
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0.0):
            raise ValueError(f"{name} must be a finite positive number, got {v!r}")
    steps = max(1, int(round(t_end / dt)))
    if abs(steps * dt - t_end) > 1e-9 * t_end:
        raise ValueError(f"t_end = {t_end!r} is not a whole number of steps dt = {dt!r} (the two-step recurrence "
                         "takes a constant step)")
    if check_stability:
        from .dynamics import critical_time_step
        dt_crit = critical_time_step(model)
        if dt > dt_crit:
            raise ValueError(f"dt = {dt:.6g} s exceeds the explicit scheme's critical step {dt_crit:.6g} s")
    t0 = time.perf_counter()
    c = chol if chol is not None else CholeskyCoordinates(model, backend)
    cond = c.condensation
    q_start = model.reference_state() if q0 is None else np.asarray(q0, dtype=float).reshape(model.n)
    z0 = cond.reduce(q_start)
    if np.abs(cond.expand(z0) - q_start).max() > 1e-8 * max(1.0, float(np.abs(q_start).max())):
        raise ValueError("q0 violates the model's supports")
    T = cond.T.tocsr()
    zd0 = np.zeros(c.nz)
    if v0 is not None:
        v_start = np.asarray(v0, dtype=float).reshape(model.n)
        zd0 = v_start[cond.free]
        if np.abs(T @ zd0 - v_start).max() > 1e-8 * max(float(np.abs(v_start).max()), 1e-300):
            raise ValueError("v0 violates the model's supports (fixed or dependent coordinates move)")
    TT = T.T.tocsr()

    def acceleration(p):
        q = cond.expand(c.to_z(p))
        f = model.external_force(q) - model.internal(q, 1)[1]
        return q, c.force_to_p(TT @ f)

    h = float(dt)
    P = np.empty((steps + 1, c.nz))
    Pd = np.empty((steps + 1, c.nz))
    Q = np.empty((steps + 1, model.n))
    P[0], Pd[0] = c.to_p(z0), c.to_p(zd0)
    Q[0], a = acceleration(P[0])
    setup = time.perf_counter() - t0
    stamps = np.empty(steps + 1)
    stamps[0] = time.perf_counter()
    for k in range(steps):
        if k == 0:
            P[1] = P[0] + h * Pd[0] + 0.5 * h * h * a
        else:
            P[k + 1] = 2.0 * P[k] - P[k - 1] + h * h * a
        Q[k + 1], a = acceleration(P[k + 1])
        Pd[k + 1] = (P[k + 1] - P[k]) / h + 0.5 * h * a
        stamps[k + 1] = time.perf_counter()
    V = np.asarray((T @ c.to_z(Pd).T).T)               # rates of the fixed coordinates are zero
    per_step = np.diff(stamps)
    timing = {"setup": setup, "stepping": float(stamps[-1] - stamps[0]),
              "per_step_median": float(np.median(per_step))}
    return CholeskyRun(np.arange(steps + 1) * h, Q, V, P, Pd, c, timing)
