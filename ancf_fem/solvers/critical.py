"""Critical points on the nonlinear equilibrium path: inertia monitoring of the tangent, location of every limit or
bifurcation point crossed, its mode, and the switch onto the buckled branch.

A state on the path z(lambda) is stable while the reduced symmetric tangent K_t = T^T (d2U/dq2 - lambda dQ/dq) T is
positive definite. Between two converged steps the number of its negative eigenvalues (its inertia, Sylvester's law:
the negative pivots of K = L D L^T) can only change where an eigenvalue crosses zero: a critical point (Wriggers,
Wagner & Miehe 1988, CMAME 70:329; Fujii & Ramm 1997, Eng. Struct. 19:385). A perfect symmetric bifurcation, such as
lateral-torsional buckling, does not show in the load-deflection curve: only the inertia reveals it.

Location. The path between the converged points (z0, lambda0) and (z1, lambda1) is parametrized by t in [0, 1]
through the hyperplane (z - z0) . dz = t |dz|^2, dz = z1 - z0 (displacement control along the step, regular also at
a limit point, where load control is not); at each trial t the equilibrium (z, lambda) is re-solved by Newton's
method on the bordered system, and the crossing eigenvalue mu(t) of the Jacobi-scaled tangent D K D (a congruence:
same inertia, same zero) is driven to zero by false position (Illinois variant) until the load factors bracketing
the root agree to ``rtol`` (1e-4) and the bracket in t is below 1e-2 (at a limit point lambda(t) is flat, so the
bracket width bounds the error by 1e-4 of the step's rise). The mode phi is the eigenvector there. The point is a
limit point if the load does work on the mode, |phi . f| > 1e-2 |phi| |f| (Jacobi-scaled coordinates) (at a limit point K_t dz/ds = f dlambda/ds
forces dlambda/ds = 0 exactly when phi . f != 0), else a bifurcation.

Cost. Dead loads: the inertia is counted from a sparse symmetric L D L^T (``negative_count``: one sparse
factorization, like a Newton iteration's; Newton's own banded LU pivots by rows and tells only the determinant's
sign, not the inertia, so it cannot stand in). Moments (a tangent that is not symmetric): the per-step detector is
the determinant's sign of the tangent at the converged state, from the solver's own factorization (the banded LAPACK
LU or SuperLU of ``Model.linear_solver``, the matrix Newton factorizes, assembled into its fixed pattern): one
residual-and-tangent evaluation and one cheap factorization per converged step, no eigensolver. The real
eigenvalues (dense ``scipy.linalg.eig`` up to DENSE_LIMIT, else shift-invert Arnoldi) are computed only after the
sign flipped, to count and locate the crossing, each state's eigenpairs once (kept for the step). The location work
is done only where the count (or the sign) changes; switched off, monitoring costs nothing (no call at all).

What the determinant's sign cannot see (moments): it flips where an odd number of real eigenvalues crosses zero
between two converged steps; an even number within one step (two simultaneous crossings, or one eigenvalue crossing
and crossing back) leaves it unchanged and is not reported. A complex pair passing the imaginary axis (a flutter-
type loss of stability under a non-conservative load) never changes it: a static path monitor does not see it.
Shorter load steps separate crossings that are close in load.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.assembly import jacobi_scale, permutation_parity

#: dense fallbacks (inertia if the sparse L D L^T breaks down, eigenpairs) up to this many free coordinates
DENSE_LIMIT = 1500
#: "auto" monitoring is on up to this many free coordinates
AUTO_LIMIT = 600
#: eigenvalues counted by the sparse route (a step that crosses more is reported as crossing this many)
_SPARSE_K = 6
#: share of a crossing mode in the span of the cables' spins above which it is a cable's spin, not a critical
#: point of the rod (at a spin crossing the eigenvector is the spin itself: measured share 1 - 3e-7 in the roll-up)
SPIN_SHARE = 0.99
#: share of the load's work on the mode above which a critical point is a limit point (solve_buckling flags a
#: linear factor with such a mode too)
LOAD_SHARE_LIMIT = 1e-2


@dataclass
class CriticalPoint:
    """A critical point crossed on the path: load factor, equilibrium state (n,), mode (n,) scaled to a largest
    material-point displacement of 1, kind ("limit" or "bifurcation"), ``load_share`` |phi.f| / (|phi| |f|), the
    number of negative tangent eigenvalues just before it (``index``) and the residual smallest scaled eigenvalue.
    ``located`` is False where the location did not converge (a trial equilibrium failed, or the eigenvalue jumped
    instead of passing zero): the point is then only bracketed by the step, its load factor an estimate.

    Under moments (a tangent that is not symmetric) points are detected by the determinant's sign between converged
    steps: an even number of real eigenvalues crossing zero within one step leaves it unchanged and reports nothing
    (shorter steps separate them); under dead loads the inertia counts every crossing."""

    load_factor: float
    state: np.ndarray
    mode: np.ndarray
    kind: str
    load_share: float
    index: int
    eigenvalue: float
    located: bool = True

    def __repr__(self) -> str:
        extra = "" if self.located else ", not located"
        return f"CriticalPoint({self.kind}, load_factor={self.load_factor:.8g}, index={self.index}{extra})"


def check_option(critical, nz: int) -> bool:
    """Resolve the ``critical`` keyword of the static solvers: True, False or "auto" (on up to AUTO_LIMIT)."""
    if critical == "auto":
        return nz <= AUTO_LIMIT
    if isinstance(critical, bool):
        return critical
    raise ValueError(f"critical must be True, False or 'auto', got {critical!r}")


def _scaled(K: sp.spmatrix) -> tuple[sp.csc_matrix, np.ndarray]:
    """Symmetric part of K, Jacobi-scaled: D K D with D = |diag K|^-1/2 (a congruence), and D."""
    K = sp.csr_matrix(K)
    K = 0.5 * (K + K.T)
    d = jacobi_scale(K.diagonal())
    D = sp.diags(d)
    return (D @ K @ D).tocsc(), d


def negative_count(A: sp.csc_matrix) -> int:
    """Number of negative eigenvalues of the symmetric matrix A: Sylvester's inertia of P A P^T = L D L^T, from a
    sparse LU with diagonal pivoting only and a symmetric fill-reducing ordering (SuperLU, SymmetricMode: then
    U = D L^T and the signs of U's diagonal are those of D). Should diagonal pivoting break down (a zero pivot, or
    SuperLU pivoting off the diagonal), the dense Bunch-Kaufman L D L^T takes over up to DENSE_LIMIT, above it
    the eigenvalues below zero among the few smallest (shift-invert Lanczos), with a warning."""
    n = A.shape[0]
    if not np.all(np.isfinite(A.data)):
        raise ValueError("inertia: the tangent holds non-finite entries")
    try:
        lu = spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
        if np.array_equal(lu.perm_r, lu.perm_c):
            d = lu.U.diagonal()
            if np.all(np.isfinite(d)) and np.all(d != 0.0):
                return int(np.sum(d < 0.0))
    except RuntimeError:
        pass
    if n <= DENSE_LIMIT:
        _, D, _ = sl.ldl(A.toarray(), lower=True)
        count, i = 0, 0
        while i < n:
            if i + 1 < n and D[i + 1, i] != 0.0:          # a 2 x 2 block
                count += int(np.sum(np.linalg.eigvalsh(D[i:i + 2, i:i + 2]) < 0.0))
                i += 2
            else:
                count += int(D[i, i] < 0.0)
                i += 1
        return count
    warnings.warn("inertia: the symmetric factorization broke down; counting negative eigenvalues among the "
                  f"{_SPARSE_K} smallest", RuntimeWarning, stacklevel=3)
    mu = _smallest(A, min(_SPARSE_K, n - 1))[0]
    return int(np.sum(mu < 0.0))


def _smallest(A: sp.csc_matrix, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The k smallest eigenpairs of the symmetric A (ascending)."""
    n = A.shape[0]
    k = max(1, min(k, n))
    if n <= DENSE_LIMIT or k >= n - 1:
        return sl.eigh(A.toarray(), subset_by_index=[0, k - 1])
    shift = -1e-6 * float(abs(A).max())
    mu, V = spla.eigsh(A, k=k, sigma=shift, which="LM")
    order = np.argsort(mu)
    return mu[order], V[:, order]


def det_parity(K: sp.spmatrix) -> int:
    """0 if det K > 0, 1 if det K < 0 (the parity of the number of negative real eigenvalues of a real matrix),
    from one sparse LU: sign det = sign(prod diag U) sign(P_r) sign(P_c)."""
    K = sp.csc_matrix(K)
    if not np.all(np.isfinite(K.data)):
        raise ValueError("inertia: the tangent holds non-finite entries")
    lu = spla.splu(K)
    d = lu.U.diagonal()
    if np.any(d == 0.0):
        raise ValueError("the tangent is singular")
    sign = (-1) ** int(np.sum(d < 0.0)) * permutation_parity(lu.perm_r) * permutation_parity(lu.perm_c)
    return 0 if sign > 0 else 1


def _real_eigenpairs(K: sp.spmatrix, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Real eigenvalues (ascending) and right eigenvectors of the (not symmetric) K: all of them up to DENSE_LIMIT,
    else the k nearest zero (shift-invert Arnoldi)."""
    n = K.shape[0]
    if n <= DENSE_LIMIT:
        w, V = sl.eig(K.toarray())
    else:
        w, V = spla.eigs(sp.csc_matrix(K), k=min(k, n - 2), sigma=0.0)
    scale = max(float(np.max(np.abs(w))), 1e-300)
    real = np.abs(w.imag) <= 1e-9 * scale
    w, V = w.real[real], V[:, real].real
    order = np.argsort(w)
    return w[order], V[:, order]


class PathMonitor:
    """Watches the inertia of the tangent along a static path and locates the critical points crossed.

    ``after_step(z, lam)`` is called by the solver after each converged step; it returns the state to continue from
    (the same z, or with ``branch_switch`` a point on the buckled branch after the first bifurcation: the mode is
    added with amplitude ``branch_switch`` x the model size and equilibrium re-solved at the step's load factor)."""

    def __init__(self, model, cond, *, rtol: float = 1e-4, branch_switch: float | None = None,
                 stop_after: int | None = None, tol: float = 1e-9, max_iter: int = 30, equilibrium=None) -> None:
        if not (math.isfinite(rtol) and 0.0 < rtol < 1.0):
            raise ValueError(f"rtol must lie in (0, 1), got {rtol!r}")
        if branch_switch is not None and not (math.isfinite(branch_switch) and branch_switch > 0.0):
            raise ValueError(f"branch_switch must be a positive fraction of the model size or None, got {branch_switch!r}")
        self.model, self.cond = model, cond
        # dead loads: a symmetric tangent, whose inertia counts the crossings; a moment's load stiffness is not
        # symmetric (its symmetric part turns indefinite in a plain roll-up, measured, with no real eigenvalue of
        # the tangent anywhere near zero), so there the real eigenvalues of the tangent itself are followed
        self.symmetric = not model.has_moments
        self.rtol, self.branch_switch, self.stop_after = float(rtol), branch_switch, stop_after
        self.tol, self.max_iter = tol, max_iter
        self.points: list[CriticalPoint] = []
        self._last: tuple[np.ndarray, float, int] | None = None
        self._switched = False
        self._switch_lam: float | None = None
        self._pending = None             # (z, lam, count, points) located by crossed_on_path, not yet committed
        # the static solver's ancf_fem.solvers.static.Equilibrium: its assembly and linear solver give the determinant's
        # sign at a converged state cheaply (moments); None: a sparse LU of the tangent assembled here
        self.equilibrium = equilibrium
        self._eigen: dict = {}           # (lam, z bytes) -> real eigenpairs of the tangent, kept for one step
        #: real eigensolves of the tangent done (moments), and determinant signs taken
        self.eigen_solves = 0
        self.sign_checks = 0

    @property
    def done(self) -> bool:
        return self.stop_after is not None and len(self.points) >= self.stop_after

    # ---- equilibrium pieces -------------------------------------------------------------------
    def _system(self, z: np.ndarray, lam: float, tangent: bool = True):
        """Reduced residual r, load vector f_r, d r / d lam and the reduced (unsymmetric) tangent."""
        m, c = self.model, self.cond
        q = c.expand(z, lam)
        if m.has_moments:
            f, dF = m.external_force(q, jacobian=True)
        else:
            f, dF = m.external_force(q), None
        if self.equilibrium is not None:          # the solver's kept evaluation (the same numbers as m.internal)
            _, dU, data = self.equilibrium.internal_data(q, 2 if tangent else 1)
            K = m.pattern().csr(data) if data is not None else None
        else:
            _, dU, K = m.internal(q, 2 if tangent else 1)
        r = c.T.T @ (dU - lam * f)
        if not tangent:
            return r, c.T.T @ f, None, None
        if dF is not None:
            K = K - lam * dF
        ramp = c.target - c.base
        r_lam = c.T.T @ (-f + (K @ ramp if np.any(ramp) else 0.0))
        return r, c.T.T @ f, r_lam, (c.T.T @ K @ c.T).tocsc()

    def _scale(self, z, lam, r, fr, K) -> float:
        """Residual tolerance: tol |lam f| (or tol |r| at zero load), not below the round-off floor eps |K| |q|."""
        load = abs(lam) * float(np.linalg.norm(fr))
        q = self.cond.expand(z, lam)
        floor = 10.0 * np.finfo(float).eps * float(abs(K).sum(axis=1).max()) * float(np.max(np.abs(q))) * \
            math.sqrt(K.shape[0])
        return max(self.tol * (load if load > 0.0 else float(np.linalg.norm(r))), floor, 1e-300)

    def _tangent(self, z: np.ndarray, lam: float) -> sp.csc_matrix:
        return self._system(z, lam)[3]

    def _solve_on_plane(self, z: np.ndarray, lam: float, normal: np.ndarray, value: float):
        """Equilibrium with normal . z = value (lambda free) by Newton on the bordered system, from (z, lam).
        Returns (z, lam, converged)."""
        nz = z.size
        scale = None
        for _ in range(self.max_iter):
            r, fr, r_lam, K = self._system(z, lam)
            g = float(normal @ z - value)
            if scale is None:
                scale = self._scale(z, lam, r, fr, K)
                gscale = max(float(np.linalg.norm(normal)) * float(np.max(np.abs(z))), 1e-300)
            if np.linalg.norm(r) <= scale and abs(g) <= 1e-12 * gscale:
                return z, lam, True
            A = sp.bmat([[K, sp.csc_matrix(r_lam[:, None])], [sp.csr_matrix(normal[None, :]), None]], format="csc")
            d = np.abs(A.diagonal())
            d[-1] = 0.0
            dd = 1.0 / np.sqrt(np.where(d > 0.0, d, 1.0))
            S = sp.diags(dd)
            try:
                step = dd * spla.spsolve((S @ A @ S).tocsc(), -dd * np.concatenate([r, [g]]))
            except RuntimeError:
                return z, lam, False
            if not np.all(np.isfinite(step)):
                return z, lam, False
            z, lam = z + step[:nz], lam + float(step[nz])
            if np.max(np.abs(step[:nz])) <= 1e-13 * max(1.0, float(np.max(np.abs(z)))) and \
                    np.linalg.norm(self._system(z, lam, tangent=False)[0]) <= 1e4 * scale:
                return z, lam, True
        return z, lam, False

    # ---- monitoring ---------------------------------------------------------------------------
    def _count(self, z: np.ndarray, lam: float) -> int | None:
        """Inertia at (z, lam) (symmetric tangent) or the number of negative real eigenvalues of the tangent (not
        symmetric), or None (with a warning) where it cannot be had: monitoring never fails a solve."""
        try:
            if self.symmetric:
                if self._stable(z, lam):
                    return 0
                return negative_count(_scaled(self._tangent(z, lam))[0])
            self.sign_checks += 1
            s = self._solver_sign(z, lam)
            if s != 0:
                return 0 if s > 0 else 1
            return det_parity(self._tangent(z, lam))
        except (ValueError, RuntimeError, np.linalg.LinAlgError, spla.ArpackError) as exc:
            warnings.warn(f"critical-point monitoring skipped at load factor {lam:.6g}: {exc}", RuntimeWarning,
                          stacklevel=4)
            return None

    def _solver_sign(self, z: np.ndarray, lam: float) -> int:
        """sign(det K_t) at (z, lam) from the static solver's own assembly and factorization (the exact tangent:
        no mixed-point correction without an increment), or 0 where there is none (or a zero pivot)."""
        eq = self.equilibrium
        if eq is None:
            return 0
        q, _, _, data = eq.residual(z, lam, True)
        F = eq.factor(q, data)[0]
        return int(F.det_sign()) if hasattr(F, "det_sign") else 0

    def _stable(self, z: np.ndarray, lam: float) -> bool:
        """Whether the (symmetric) tangent at (z, lam) is positive definite by the solver's banded Cholesky
        (``LinearSolver.positive_definite``): then no eigenvalue is negative and the count is 0 without a sparse
        L D L^T. False where it is not, or where there is no such test (then the count decides)."""
        eq = self.equilibrium
        if eq is None:
            return False
        return bool(eq.solver.positive_definite(eq.residual(z, lam, True)[3]))

    # ---- the cable's spin ---------------------------------------------------------------------
    def _spins(self, z: np.ndarray, lam: float) -> np.ndarray:
        """Orthonormal basis (nz, k) of the cables' free spins at (z, lam) in reduced coordinates
        (``Model.spin_modes``; k = 0 without cables)."""
        S = self.cond.reduce(self.model.spin_modes(self.cond.expand(z, lam)))
        return np.linalg.qr(S)[0] if S.shape[1] else S

    def _is_spin(self, z: np.ndarray, lam: float, phi: np.ndarray, S: np.ndarray | None = None) -> bool:
        """Whether the mode phi (reduced coordinates) at (z, lam) is a cable's spin: its share in the span of the
        spins (``S``, from ``_spins`` when not given) at least SPIN_SHARE."""
        S = self._spins(z, lam) if S is None else S
        if not S.shape[1]:
            return False
        return float(np.linalg.norm(S.T @ phi)) >= SPIN_SHARE * max(float(np.linalg.norm(phi)), 1e-300)

    def _near_zero(self, z: np.ndarray, lam: float) -> np.ndarray:
        """The eigenvector (reduced coordinates) of the tangent's real eigenvalue nearest zero at (z, lam)."""
        if self.symmetric:
            A, d = _scaled(self._tangent(z, lam))
            mu, V = sl.eigh(A.toarray()) if A.shape[0] <= DENSE_LIMIT else _smallest(A, _SPARSE_K)
            return d * V[:, int(np.argmin(np.abs(mu)))]
        mu, V = self._real_pairs(z, lam, _SPARSE_K)
        if not mu.size:
            return np.zeros(z.size)
        return V[:, int(np.argmin(np.abs(mu)))]

    def _spin_crossing(self, z0, lam0, z1, lam1) -> bool:
        """Whether the eigenvalue that crossed zero within the step is a cable's spin, judged at the step's ends:
        the eigenvector of the real eigenvalue nearest zero is a spin at either end. A cable has no torsion, so
        turning it about a clamped tangent costs no energy once it is curved off that axis, and the loads alone
        give the turn a stiffness, of either sign (the roll-up's end moment M: s^T K s / s^T s of order
        -M sin(2 theta) / 2 at tip rotation theta, an eigenvalue of the tangent crossing zero at theta = pi/2
        and 3 pi/2 with the spin as its eigenvector, to 3e-7). The rod the cable stands for holds that turn by
        its torsional stiffness (the structural model, with G J, has no crossing there): such a crossing is a
        point of the torsion-free cable, not a critical point of the rod, and it is neither located nor
        reported. Where neither end tells (a long step), the crossing is located and its mode judged there."""
        for z, lam in ((z1, lam1), (z0, lam0)):
            S = self._spins(z, lam)
            if S.shape[1] and self._is_spin(z, lam, self._near_zero(z, lam), S):
                return True
        return False

    def _not_spins(self, points: list[CriticalPoint]) -> list[CriticalPoint]:
        """The located points whose mode is not a cable's spin (see _spin_crossing)."""
        return [p for p in points if not self._is_spin(self.cond.reduce(p.state), p.load_factor,
                                                        self.cond.reduce(p.mode))]

    def _real_pairs(self, z: np.ndarray, lam: float, k: int) -> tuple[np.ndarray, np.ndarray]:
        """_real_eigenpairs of the tangent at (z, lam), each state's once within a step (the dense route returns
        all of them, whatever k)."""
        key = (float(lam), z.tobytes(), k if z.size > DENSE_LIMIT else 0)
        hit = self._eigen.get(key)
        if hit is None:
            self.eigen_solves += 1
            hit = self._eigen[key] = _real_eigenpairs(self._tangent(z, lam), k)
        return hit[0].copy(), hit[1].copy()

    def start(self, z: np.ndarray, lam: float) -> None:
        c = self._count(z, lam)
        self._last = None if c is None else (z.copy(), float(lam), c)

    def crossed_on_path(self, z1: np.ndarray, lam1: float) -> bool:
        """Whether a critical point of the path lies between the last converged state and (z1, lam1): located with
        every trial equilibrium converged and the crossing eigenvalue driven to zero (a jump to another branch makes
        it jump instead). Used by load control to tell a bifurcation crossed from a jump; the points are kept for
        ``after_step``."""
        self._pending = None
        if self._last is None or self.done:
            return False
        z0, lam0, c0 = self._last
        c1 = self._count(z1, lam1)
        if c1 is None or c1 <= c0 or not self.symmetric:
            return False
        if self._spin_crossing(z0, lam0, z1, lam1):        # the path goes on: a cable's spin turned
            self._pending = (z1.copy(), float(lam1), c1, [])
            return True
        try:
            with warnings.catch_warnings():      # a failed location is an answer here (a jump), not a warning
                warnings.simplefilter("ignore", RuntimeWarning)
                points, ok = self._locate(z0, lam0, c0, z1, lam1, c1)
        except (ValueError, RuntimeError, np.linalg.LinAlgError, spla.ArpackError):
            return False
        rod = self._not_spins(points)
        ok = ok and bool(points) and (not rod or all(p.kind == "bifurcation" for p in rod))
        points = rod
        if ok:
            self._pending = (z1.copy(), float(lam1), c1, points)
        return ok

    def switched_at(self, lam: float) -> bool:
        """Whether the last after_step switched branches at load factor lam."""
        return self._switch_lam is not None and self._switch_lam == lam

    def after_step(self, z: np.ndarray, lam: float) -> np.ndarray:
        if self._last is None:
            self.start(z, lam)
            return z
        z0, lam0, c0 = self._last
        self._eigen = {}
        pending, self._pending = self._pending, None
        if pending is not None and pending[1] == lam and np.array_equal(pending[0], z):
            c1, located = pending[2], True
            self.points.extend(pending[3])
        else:
            c1, located = self._count(z, lam), False
        if c1 is None:
            return z
        crossed = c1 > c0 if self.symmetric else c1 != c0
        if crossed and not self.done and not self.symmetric and not located:
            # the determinant's sign flipped: count the negative real eigenvalues at both ends
            c0r = int(np.sum(self._real_pairs(z0, lam0, _SPARSE_K)[0] < 0.0))
            c1r = int(np.sum(self._real_pairs(z, lam, _SPARSE_K)[0] < 0.0))
            crossed = c1r > c0r
            c0_loc, c1_loc = c0r, c1r
        else:
            c0_loc, c1_loc = c0, c1
        if crossed and not self.done and not located and self._spin_crossing(z0, lam0, z, lam):
            crossed = False                                  # a cable's spin: no critical point of the rod
        if crossed and not self.done:
            if not located:
                try:
                    points, _ = self._locate(z0, lam0, c0_loc, z, lam, c1_loc)
                    rod = self._not_spins(points)
                    self.points.extend(rod)
                    crossed = bool(rod) or not points
                except (ValueError, RuntimeError, np.linalg.LinAlgError, spla.ArpackError) as exc:
                    warnings.warn(f"critical point between load factors {lam0:.6g} and {lam:.6g} not located: {exc}",
                                  RuntimeWarning, stacklevel=3)
            if crossed and self.branch_switch is not None and not self._switched:
                z = self._switch(z, lam)
                self._switch_lam = lam
                c1 = self._count(z, lam)
                if c1 is None:
                    self._last = None
                    return z
        self._last = (z.copy(), float(lam), c1)
        self._eigen = {}
        return z

    def _point(self, z0, dz, t, guess):
        """Equilibrium at path parameter t of the step; (z, lam, converged)."""
        zg, lg = guess
        return self._solve_on_plane(zg, lg, dz, float(dz @ z0) + t * float(dz @ dz))

    def _locate(self, z0, lam0, c0, z1, lam1, c1) -> tuple[list[CriticalPoint], bool]:
        """The critical points crossed between two converged states, and whether every one was located cleanly
        (all trial equilibria converged, the crossing eigenvalue driven to zero rather than jumping)."""
        found: list[CriticalPoint] = []
        clean = True
        dz = z1 - z0
        if not np.any(dz):
            return found, False
        index = c0
        ta, la, za, fa = 0.0, lam0, z0, None
        while index < c1 and not (self.stop_after is not None and len(self.points) + len(found) >= self.stop_after):
            if fa is None:
                fa = self._mu(za, la, index)[0]
            tb, lb, zb = 1.0, lam1, z1
            fb = self._mu(zb, lb, index)[0]
            if not (fa > 0.0 > fb):
                clean = False
                break
            span = max(abs(fa), abs(fb))
            side = 0
            zt, lt = za, la
            for _ in range(60):
                t = (ta * fb - tb * fa) / (fb - fa)
                t = min(max(t, ta + 1e-3 * (tb - ta)), tb - 1e-3 * (tb - ta))
                guess = (za + (t - ta) / (tb - ta) * (zb - za), la + (t - ta) / (tb - ta) * (lb - la))
                zt, lt, ok = self._point(z0, dz, t, guess)
                if not ok:
                    clean = False
                    break
                ft = self._mu(zt, lt, index)[0]
                if ft > 0.0:
                    ta, la, za, fa = t, lt, zt, ft
                    if side == 1:
                        fb *= 0.5              # Illinois: halve the stale end's value
                    side = 1
                else:
                    tb, lb, zb, fb = t, lt, zt, ft
                    if side == -1:
                        fa *= 0.5
                    side = -1
                lam_scale = max(abs(la), abs(lb), 1e-300)
                if abs(la - lb) <= self.rtol * lam_scale and tb - ta <= 1e-2:
                    break
            mu, phi = self._mu(zt, lt, index)
            # false position on a continuous mu(t) ends at |mu| of order 1e-2 of its span; a jump between branches
            # leaves it of the order of the span
            this = abs(mu) <= 0.05 * span and clean
            clean = clean and this
            point = self._make(zt, lt, phi, index, mu)
            point.located = this
            if not this:
                warnings.warn(f"a critical point between load factors {lam0:.6g} and {lam1:.6g} was not located (a trial "
                              "equilibrium failed or the eigenvalue jumped: the step may have jumped branches); "
                              "reported with located=False at the last bracket", RuntimeWarning, stacklevel=4)
            found.append(point)
            # continue past this crossing for further ones within the step
            index += 1
            ta, la, za, fa = tb, lb, zb, None
        return found, clean

    def _mu(self, z, lam, index):
        """The (index+1)-th smallest eigenvalue of the scaled tangent at (z, lam) and its vector in z-coordinates
        (not symmetric: of the real eigenvalues of the tangent itself, in ascending order)."""
        if not self.symmetric:
            mu, V = self._real_pairs(z, lam, max(_SPARSE_K, index + 2))
            if mu.size <= index:
                raise ValueError("no real eigenvalue of the tangent near zero to follow")
            return float(mu[index]), V[:, index]
        A, d = _scaled(self._tangent(z, lam))
        mu, V = _smallest(A, index + 1)
        return float(mu[index]), d * V[:, index]

    def _make(self, z, lam, phi, index, mu) -> CriticalPoint:
        from .modal import amplitude

        m, c = self.model, self.cond
        r, fr, _, K = self._system(z, lam)
        _, d = _scaled(K)
        ps, fs = phi / d, d * fr                           # Jacobi-scaled coordinates (as solve_buckling)
        share = abs(float(ps @ fs)) / max(float(np.linalg.norm(ps) * np.linalg.norm(fs)), 1e-300)
        mode = np.asarray(c.T @ phi)
        mode = mode / max(float(amplitude(m, mode[:, None])[0]), 1e-300)
        if mode[np.argmax(np.abs(mode))] < 0.0:
            mode = -mode
        kind = "limit" if share > LOAD_SHARE_LIMIT else "bifurcation"
        return CriticalPoint(float(lam), c.expand(z, lam), mode, kind, share, int(index), mu)

    def _switch(self, z: np.ndarray, lam: float) -> np.ndarray:
        """Onto the buckled branch of the last bifurcation, at the step's load factor lam: the mode's amplitude
        a = phi . (z - z_c) is prescribed (lambda free) from ``branch_switch`` x the model size, doubled while the
        branch's load factor stays below lam, then found by secant so that lambda(a) = lam (a stable symmetric
        branch: lambda - lambda_c grows like a^2)."""
        from .modal import model_size

        self._switched = True
        cp = next((p for p in reversed(self.points) if p.kind == "bifurcation"), None)
        if cp is None:
            return z
        phi = self.cond.reduce(cp.mode)
        zc = self.cond.reduce(cp.state)
        base = float(phi @ zc)
        pp = float(phi @ phi)
        # amplitude a: the largest material-point displacement along the mode (cp.mode has it 1), i.e.
        # z = z_c + a phi on the plane phi . (z - z_c) = a |phi|^2
        unit = phi
        a = self.branch_switch * model_size(self.model)
        zt, lt, ok = self._solve_on_plane(zc + a * unit, cp.load_factor, phi, base + a * pp)
        prev, older, grow = None, (0.0, cp.load_factor, zc), 2.0
        while ok and lt < lam and abs(lt - lam) > self.rtol * abs(lam):
            # continuation in the amplitude, secant predictor; a failed corrector shortens the step
            a_new = a * grow
            guess = zt + (zt - older[2]) * (a_new - a) / (a - older[0])
            zn, ln, okn = self._solve_on_plane(guess, lt, phi, base + a_new * pp)
            if not okn:
                grow = math.sqrt(grow)
                if grow < 1.01:
                    ok = False
                continue
            older, prev = (a, lt, zt), (a, lt, zt)
            a, zt, lt = a_new, zn, ln
        if ok and prev is not None:                     # secant on lambda(a) between the last two amplitudes
            (a0, l0, z0), (a1, l1, z1) = prev, (a, lt, zt)
            for _ in range(30):
                if abs(l1 - lam) <= self.rtol * abs(lam) or l1 == l0:
                    break
                a2 = a1 + (lam - l1) * (a1 - a0) / (l1 - l0)
                z2, l2, ok = self._solve_on_plane(z1 + (z1 - z0) * (a2 - a1) / (a1 - a0), l1, phi, base + a2 * pp)
                if not ok:
                    break
                (a0, l0, z0), (a1, l1, z1) = (a1, l1, z1), (a2, l2, z2)
            zt, lt = z1, l1
        if ok:
            zf, ok = self._solve_fixed_load(zt, lam)
        if not ok or float(phi @ (zf - zc)) < 0.5 * pp * self.branch_switch * model_size(self.model):
            warnings.warn("branch switch: no equilibrium on the buckled branch at the step's load factor; staying on "
                          "the fundamental path", RuntimeWarning, stacklevel=3)
            return z
        return zf

    def _solve_fixed_load(self, z: np.ndarray, lam: float) -> tuple[np.ndarray, bool]:
        scale = None
        for _ in range(self.max_iter):
            r, fr, _, K = self._system(z, lam)
            if scale is None:
                scale = self._scale(z, lam, r, fr, K)
            if np.linalg.norm(r) <= scale:
                return z, True
            A, d = _scaled(K)
            Ks = sp.diags(d) @ K @ sp.diags(d)
            try:
                dz = d * spla.spsolve(Ks.tocsc(), -d * r)
            except RuntimeError:
                return z, False
            z = z + dz
        return z, False
