"""Critical points on the nonlinear equilibrium path: inertia monitoring of the tangent, location of every limit or
bifurcation point crossed, its mode, and the switch onto the buckled branch.

A state on the path z(lambda) is stable while the reduced symmetric tangent K_t = T^T (d2U/dq2 - lambda dQ/dq) T is
positive definite. Between two converged steps the number of its negative eigenvalues (its inertia, Sylvester's law:
the negative pivots of K = L D L^T) can only change where an eigenvalue crosses zero: a critical point (Wriggers,
Wagner & Miehe 1988, CMAME 70:329; Fujii & Ramm 1997, Eng. Struct. 19:385). A perfect symmetric bifurcation, such as
lateral-torsional buckling, does not show in the load-deflection curve: only the inertia reveals it.

Location. The path between the converged points (z0, lambda0) and (z1, lambda1) is parametrized by t in [0, 1]
through the hyperplane (z - z0) . dz = t |dz|^2, dz = z1 - z0 (displacement control along the step, regular also at
a limit point, where load control is not); at each trial t the equilibrium (z, lambda) is re-solved by the library's
Newton loop (``newton.newton`` on the bordered system, ``_OnPlane``), and the crossing eigenvalue mu(t) of the
Jacobi-scaled tangent D K D (a congruence: same inertia, same zero) is driven to zero by false position (Illinois
variant) until the load factors bracketing the root agree to ``rtol`` and the bracket in t is below sqrt(rtol) (at a
limit point lambda(t) is flat, so that bracket bounds the error by rtol of the step's rise). The mode phi is the
eigenvector there. The point is a limit point if the load does work on the mode, |phi . f| > ``load_share`` |phi| |f|
(Jacobi-scaled coordinates; at a limit point K_t dz/ds = f dlambda/ds forces dlambda/ds = 0 exactly when
phi . f != 0), else a bifurcation. Several eigenvalues crossing within one step are located one after the other
from the lower end of the last bracket; a repeated one (the two bending planes of a square column or of a cable)
gives one point per eigenvalue at one state, their modes from one eigensolve (a basis of the null space). The
policy and its reasons: ``CriticalSettings``; the branch switch's fixed-load
equilibrium is the static solvers' load step (``static.LoadStep``) in the same Newton loop.

Cost. Dead loads: a stable state (the common case) is told by the solver's banded Cholesky of the tangent
(``LinearSolver.positive_definite``: it succeeds exactly when no eigenvalue is negative), else the inertia is
counted from a sparse symmetric L D L^T (``negative_count``: one sparse factorization, like a Newton iteration's;
Newton's own banded LU pivots by rows and tells only the determinant's sign, not the inertia, so it cannot stand
in). Moments (a tangent that is not symmetric): the per-step detector is
the determinant's sign of the tangent at the converged state, from the solver's own factorization (the banded LAPACK
LU or SuperLU of ``Model.linear_solver``, the matrix Newton factorizes, assembled into its fixed pattern): one
residual-and-tangent evaluation and one cheap factorization per converged step, no eigensolver. The real
eigenvalues (dense ``scipy.linalg.eig`` up to DENSE_LIMIT, else shift-invert Arnoldi) are computed only after the
sign flipped, to count and locate the crossing, each state's eigenpairs once (kept for the step). The location work
is done only where the count (or the sign) changes; switched off, monitoring costs nothing (no call at all).

The cable's spin. A clamped cable curved off its clamped tangent turns about that tangent at no cost of energy
(it has no torsion, ``Model.spin_modes``); the loads alone give the turn a stiffness, and an eigenvalue of the
tangent crosses zero with the spin as its eigenvector (the roll-up: at tip rotations pi/2 and 3 pi/2). The rod the
cable stands for holds the turn by its torsional stiffness (the structural model has no crossing there), so such a
crossing is not reported: it is told where the crossing eigenvalue's root lies inside the step, from the ends'
eigenpairs nearest zero (shift-invert Arnoldi, only after the count or sign changed), halving the step in load where
that does not decide,
else after location by the located mode (``PathMonitor._spin_crossing``).

What the determinant's sign cannot see (moments): it flips where an odd number of real eigenvalues crosses zero
between two converged steps; an even number within one step (two simultaneous crossings, or one eigenvalue crossing
and crossing back) leaves it unchanged and is not reported. A complex pair passing the imaginary axis (a flutter-
type loss of stability under a non-conservative load) never changes it: a static path monitor does not see it.
Shorter load steps separate crossings that are close in load.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.assembly import Factorization, LinearSolver, SingularMatrix, SolverChoice, jacobi_scale, permutation_parity
from .newton import Evaluation, NewtonSettings, Problem, newton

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


@dataclass(frozen=True)
class CriticalSettings:
    """How ``PathMonitor`` locates a crossing and switches branches (the defaults and their reasons).

    Location (false position, Illinois variant, on the crossing eigenvalue mu(t) of the step's path parameter t):

    - ``rtol`` (1e-4): the load factors bracketing the root agree to this, relative: the accuracy asked of a
      located load factor (the one docs/stability.md quotes), a choice of the user's, not of the method.
    - ``bracket`` (None: sqrt(rtol) = 1e-2): the bracket in t must be below this as well. At a limit point
      lambda(t) is flat, lambda_c - lambda(t) ~ (t - t_c)^2 x the step's rise, so a bracket of sqrt(rtol) bounds
      the error of the load factor by rtol of the rise: derived, not a second tolerance.
    - ``max_trials`` (60): a cap on the trial equilibria per crossing, far above what a regular crossing takes
      (Illinois false position converges superlinearly, order 1.44: Dowell & Jarratt 1971, BIT 11:168; measured
      2-6 trials on the column, fork-beam and arch cases of tests/test_critical.py); it only bounds a
      pathological bracket, which is then reported as not located.
    - ``inset`` (1e-3): a trial t keeps this fraction of the bracket away from its ends, so that no trial
      repeats an end state (false position may otherwise land on the stale end to round-off).
    - ``jump`` (0.05): a crossing counts as located when |mu| at the last trial is at most this fraction of
      |mu| 's span over the step. mu(t) is continuous and to first order linear across the step, so at a bracket
      below ``bracket`` (1e-2) of the step it is at most about 1e-2 of the span; five times that still separates
      it from a jump between branches, which leaves |mu| of the order of the span.
    - ``load_share`` (LOAD_SHARE_LIMIT, 1e-2): a point is a limit point when |phi . f| > load_share |phi| |f|
      (Jacobi-scaled), the threshold ``solve_buckling`` flags a loaded linear mode with.
    - ``plane_tol`` (1e-12): the hyperplane condition holds to this, relative to |dz| max |z| (it is linear in
      z: after one exact correction it holds to round-off, 1e-16 x the terms, with four decades of margin for
      the accumulated sum).
    - ``newton``: the trial equilibria's Newton policy (``NewtonSettings``), run by ``newton.newton`` like every
      solve of the library; the residual tolerance 1e-9 is a decade below the static solvers' default 1e-8, so
      that the eigenvalue followed belongs to a state at least as converged as the path's own. Without the
      monotonicity test (``NewtonSettings.monotonicity``): that test hands a load step back for its caller to cut,
      and a trial equilibrium has no cut to fall back on (measured: the cable roll-up's equilibrium at load factor
      1/4 from the straight state converges in 10 iterations, stopped by the test at Theta = 1.19).

    Branch switch (``branch_switch``): the mode's amplitude is continued from ``branch_switch`` x the model size,
    multiplied by ``switch_growth`` (2: doubling, the quadratic lambda(a) of a stable symmetric branch then
    rises by a factor 4 per step) while the branch's load factor stays below the step's, a failed corrector
    shortening the growth to its square root down to ``switch_min_growth`` (1.01: a 1 % amplitude step); then
    at most ``switch_secant`` secant steps on lambda(a) = lambda_step (to ``rtol``). The final state is refused
    (the fundamental path kept, with a warning) when its mode amplitude is below ``switch_keep`` (1/2) of the
    starting one: Newton at the step's load fell back towards the fundamental path."""

    rtol: float = 1e-4
    bracket: float | None = None
    max_trials: int = 60
    inset: float = 1e-3
    jump: float = 0.05
    load_share: float = LOAD_SHARE_LIMIT
    plane_tol: float = 1e-12
    newton: NewtonSettings = field(default_factory=lambda: NewtonSettings(tol=1e-9, monotonicity=False))
    switch_growth: float = 2.0
    switch_min_growth: float = 1.01
    switch_secant: int = 30
    switch_keep: float = 0.5

    def __post_init__(self) -> None:
        from ..validate import finite_positive, integer_at_least
        if not (isinstance(self.rtol, (int, float)) and math.isfinite(self.rtol) and 0.0 < self.rtol < 1.0):
            raise ValueError(f"rtol must lie in (0, 1), got {self.rtol!r}")
        if self.bracket is not None and not (isinstance(self.bracket, (int, float)) and 0.0 < self.bracket <= 1.0):
            raise ValueError(f"bracket must lie in (0, 1] or be None (sqrt(rtol)), got {self.bracket!r}")
        for name in ("inset", "jump", "load_share", "switch_keep"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 < v < 1.0):
                raise ValueError(f"{name} must lie in (0, 1), got {v!r}")
        if not self.inset < 0.5:
            raise ValueError(f"inset must be below 0.5 (a trial inside the bracket), got {self.inset!r}")
        finite_positive("plane_tol", self.plane_tol)
        integer_at_least("max_trials", self.max_trials, 1)
        integer_at_least("switch_secant", self.switch_secant, 0)
        if not isinstance(self.newton, NewtonSettings):
            raise ValueError(f"newton must be a NewtonSettings, got {self.newton!r}")
        if self.newton.monotonicity is None:
            # a trial equilibrium has no cut to fall back on: the test is off unless asked for explicitly
            object.__setattr__(self, "newton", replace(self.newton, monotonicity=False))
        if not (isinstance(self.switch_min_growth, (int, float)) and
                1.0 < self.switch_min_growth < self.switch_growth and math.isfinite(self.switch_growth)):
            raise ValueError("switch_growth and switch_min_growth must satisfy 1 < switch_min_growth < switch_growth, "
                             f"got {self.switch_growth!r} and {self.switch_min_growth!r}")

    @property
    def bracket_width(self) -> float:
        """The bracket in t: ``bracket``, or sqrt(rtol)."""
        return float(self.bracket) if self.bracket is not None else math.sqrt(self.rtol)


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


#: the default policy (frozen, so one instance serves every monitor)
_DEFAULT_SETTINGS = CriticalSettings()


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


def _real_eigenpairs(K: sp.spmatrix, k: int, dense_limit: int = DENSE_LIMIT) -> tuple[np.ndarray, np.ndarray]:
    """Real eigenvalues (ascending) and right eigenvectors of the (not symmetric) K: all of them up to
    ``dense_limit`` coordinates, else the k nearest zero (shift-invert Arnoldi)."""
    n = K.shape[0]
    if n <= dense_limit:
        w, V = sl.eig(K.toarray())
    else:
        w, V = spla.eigs(sp.csc_matrix(K), k=min(k, n - 2), sigma=0.0, which="LM")
    scale = max(float(np.max(np.abs(w))), 1e-300)
    real = np.abs(w.imag) <= 1e-9 * scale
    w, V = w.real[real], V[:, real].real
    order = np.argsort(w)
    return w[order], V[:, order]


class _Bordered:
    """The bordered matrix [[K, r_lam], [n^T, 0]] of equilibrium on a hyperplane n . z = c (lambda free, regular
    at a limit point, where K alone is singular), factorized by the library's LinearSolver on a pattern built
    once: the reduced pattern of K plus a full last column and row. The border couples every coordinate, so band
    storage would be dense: SuperLU (``SolverChoice(band_fill=0)``), Jacobi-scaled like every iteration matrix
    (the border's zero diagonal unscaled)."""

    def __init__(self, red) -> None:
        nz = red.nz
        counts = np.diff(red.indptr).astype(np.int64)
        indptr = np.concatenate([[0], np.cumsum(counts + 1), [int(np.sum(counts + 1)) + nz + 1]])
        rows = np.repeat(np.arange(nz), counts)
        # row i: K's entries of row i, then column nz; row nz: columns 0..nz
        self.k_pos = rows + np.arange(red.indices.size)              # K's entry k of row i sits k + i along
        self.col_pos = indptr[1:nz + 1] - 1
        self.row_pos = indptr[nz] + np.arange(nz + 1)
        indices = np.empty(int(indptr[-1]), dtype=np.int32)
        indices[self.k_pos] = red.indices
        indices[self.col_pos] = nz
        indices[self.row_pos] = np.arange(nz + 1)
        self.nz = nz
        self.solver = LinearSolver(indptr.astype(np.int32), indices, nz + 1, SolverChoice(band_fill=0.0))

    def factor(self, kdata: np.ndarray, r_lam: np.ndarray, normal: np.ndarray) -> Factorization:
        data = np.zeros(self.solver.indices.size)
        data[self.k_pos] = kdata
        data[self.col_pos] = r_lam
        data[self.row_pos[:-1]] = normal
        try:
            return self.solver.factor(data)
        except SingularMatrix as exc:
            message = str(exc)

            def fail(b):
                raise SingularMatrix(message)
            return Factorization("singular", fail, None)


class _OnPlane(Problem):
    """Equilibrium on the hyperplane normal . z = value with the load factor free: x = (z, lambda), the residual
    (T^T (dU - lambda Q), normal . z - value) zeroed by the bordered system. The tested norm is the force part's,
    relative to |lambda f| (|r| of the start at zero load); the plane condition is the side condition
    (``CriticalSettings.plane_tol``); the increment test is on z."""

    def __init__(self, monitor: "PathMonitor", normal: np.ndarray, value: float, z0: np.ndarray) -> None:
        self.mon, self.normal, self.value = monitor, normal, float(value)
        self.gscale = max(float(np.linalg.norm(normal)) * float(np.max(np.abs(z0))), 1e-300)
        self.first = None

    def evaluate(self, x, tangent, step):
        mon, nz = self.mon, self.normal.size
        z, lam = x[:nz], float(x[nz])
        q, r, fr, data = mon.equilibrium.residual(z, lam, tangent)
        g = float(self.normal @ z - self.value)
        rn = float(np.linalg.norm(r))
        load = abs(lam) * float(np.linalg.norm(fr))
        if self.first is None:
            self.first = rn
        scale = max(load if load > 0.0 else self.first, 1e-300)
        side = abs(g) <= mon.settings.plane_tol * self.gscale
        if not tangent:
            return Evaluation(np.append(r, g), rn, scale, side_ok=side)
        F = mon.bordered().factor(data, mon.load_derivative(q, lam, fr), self.normal)
        return Evaluation(np.append(r, g), rn, scale, F, mon.equilibrium.floor_scale(q, data), side_ok=side)

    def residual_norm(self, x):
        nz = self.normal.size
        return float(np.linalg.norm(self.mon.equilibrium.residual(x[:nz], float(x[nz]), False)[1]))

    def size(self, dx):
        return float(np.max(np.abs(dx[:-1]))) if dx.size > 1 else 0.0


class PathMonitor:
    """Watches the inertia of the tangent along a static path and locates the critical points crossed.

    ``after_step(z, lam)`` is called by the solver after each converged step; it returns the state to continue from
    (the same z, or with ``branch_switch`` a point on the buckled branch after the first bifurcation: the mode is
    added with amplitude ``branch_switch`` x the model size and equilibrium re-solved at the step's load factor).
    ``settings`` (CriticalSettings): the location and switch policy. ``equilibrium``: the static solver's
    ``ancf_fem.solvers.static.Equilibrium`` (its assembly, kept kernel evaluation and linear solver); None: one
    of the monitor's own."""

    def __init__(self, model, cond, *, settings: CriticalSettings | None = None, branch_switch: float | None = None,
                 stop_after: int | None = None, equilibrium=None) -> None:
        if branch_switch is not None and not (math.isfinite(branch_switch) and branch_switch > 0.0):
            raise ValueError(f"branch_switch must be a positive fraction of the model size or None, got {branch_switch!r}")
        if settings is not None and not isinstance(settings, CriticalSettings):
            raise ValueError(f"settings must be a CriticalSettings, got {settings!r}")
        self.model, self.cond = model, cond
        self.settings = settings if settings is not None else _DEFAULT_SETTINGS
        # dead loads: a symmetric tangent, whose inertia counts the crossings; a moment's load stiffness is not
        # symmetric (its symmetric part turns indefinite in a plain roll-up, measured, with no real eigenvalue of
        # the tangent anywhere near zero), so there the real eigenvalues of the tangent itself are followed
        self.symmetric = not model.has_moments
        self.branch_switch, self.stop_after = branch_switch, stop_after
        self.points: list[CriticalPoint] = []
        self._last: tuple[np.ndarray, float, int] | None = None
        self._switched = False
        self._switch_lam: float | None = None
        self._pending = None             # (z, lam, count, points) located by crossed_on_path, not yet committed
        if equilibrium is None:
            from .static import Equilibrium
            equilibrium = Equilibrium(model, cond, NewtonSettings())
        self.equilibrium = equilibrium
        self._bordered: _Bordered | None = None
        self._eigen: dict = {}           # (lam, z bytes) -> real eigenpairs of the tangent, kept for one step
        self._mu_last = None             # (key, mu, vector, scaling) of the last _mu
        #: real eigensolves of the tangent done (moments), and determinant signs taken
        self.eigen_solves = 0
        self.sign_checks = 0

    @cached_property
    def xscale(self) -> float:
        """The coordinate scale of the increment tests (as the static solvers'), for the location's Newton solves."""
        return max(1.0, float(np.max(np.abs(self.model.reference_state()))))

    @property
    def done(self) -> bool:
        return self.stop_after is not None and len(self.points) >= self.stop_after

    # ---- equilibrium pieces -------------------------------------------------------------------
    def bordered(self) -> _Bordered:
        """The bordered system's pattern and solver (built on first use)."""
        if self._bordered is None:
            self._bordered = _Bordered(self.equilibrium.red)
        return self._bordered

    def load_derivative(self, q: np.ndarray, lam: float, fr: np.ndarray) -> np.ndarray:
        """d r / d lambda = T^T (-Q_ext + K_t dq/dlambda): the load, and the tangent along the ramp of prescribed
        coordinates where they ramp (their tangent is off the reduced pattern: assembled for it)."""
        c = self.cond
        ramp = c.target - c.base
        if not np.any(ramp):
            return -fr
        m = self.model
        _, _, data = self.equilibrium.internal_data(q, 2)
        Kr = m.pattern().csr(data) @ ramp
        if m.has_moments:
            Kr = Kr - lam * (m.external_force(q, jacobian=True)[1] @ ramp)
        return -fr + self.equilibrium.red.vector(Kr)

    def _tangent_data(self, z: np.ndarray, lam: float) -> np.ndarray:
        """The reduced tangent T^T (K - lam dQ/dq) T at (z, lam) as data on the reduced pattern, exact (no mixed
        correction)."""
        return self.equilibrium.tangent_data(z, lam)

    def _tangent(self, z: np.ndarray, lam: float) -> sp.csc_matrix:
        """The reduced (unsymmetric) tangent at (z, lam) as a sparse matrix."""
        return self.equilibrium.red.csr(self._tangent_data(z, lam)).tocsc()

    def _solve_on_plane(self, z: np.ndarray, lam: float, normal: np.ndarray, value: float):
        """Equilibrium with normal . z = value (lambda free) by Newton's method (``newton.newton``) on the bordered
        system, from (z, lam). Returns (z, lam, converged)."""
        res = newton(_OnPlane(self, normal, value, z), np.append(z, lam), self.settings.newton, self.xscale)
        nz = z.size
        return res.x[:nz], float(res.x[nz]), res.converged

    def _solve_fixed_load(self, z: np.ndarray, lam: float) -> tuple[np.ndarray, bool]:
        """Equilibrium at the load factor lam from z: the static solvers' load step (``static.LoadStep``)."""
        from .static import LoadStep
        res = newton(LoadStep(self.equilibrium, lam), z, self.settings.newton, self.xscale)
        return res.x, res.converged

    # ---- monitoring ---------------------------------------------------------------------------
    def _count(self, z: np.ndarray, lam: float, factorization=None) -> int | None:
        """Inertia at (z, lam) (symmetric tangent) or the number of negative real eigenvalues of the tangent (not
        symmetric), or None (with a warning) where it cannot be had: monitoring never fails a solve."""
        try:
            if self.symmetric:
                data = self._tangent_data(z, lam)          # one assembly for the Cholesky test and the count
                if self._stable(data):
                    return 0
                return negative_count(_scaled(self.equilibrium.red.csr(data).tocsc())[0])
            self.sign_checks += 1
            s = self._solver_sign(z, lam, factorization)
            if s != 0:
                return 0 if s > 0 else 1
            return det_parity(self._tangent(z, lam))
        except (ValueError, RuntimeError, np.linalg.LinAlgError, spla.ArpackError) as exc:
            warnings.warn(f"critical-point monitoring skipped at load factor {lam:.6g}: {exc}", RuntimeWarning,
                          stacklevel=4)
            return None

    def _solver_sign(self, z: np.ndarray, lam: float, factorization=None) -> int:
        """sign(det K_t) at (z, lam) from the static solver's own assembly and factorization (the exact tangent:
        no mixed-point correction without an increment), or 0 where there is none (or a zero pivot).
        ``factorization``: the solver's factorization of exactly that tangent, where it has one (the arc-length
        corrector's last), used instead of a new one."""
        eq = self.equilibrium
        if factorization is not None:
            F = factorization
        else:
            q, _, _, data = eq.residual(z, lam, True)
            F = eq.factor(q, data)[0]
        return int(F.det_sign()) if hasattr(F, "det_sign") else 0

    def _stable(self, data: np.ndarray) -> bool:
        """Whether the (symmetric) reduced tangent ``data`` is positive definite by the solver's banded Cholesky
        (``LinearSolver.positive_definite``): then no eigenvalue is negative and the count is 0 without a sparse
        L D L^T. False where it is not (then the count decides)."""
        return bool(self.equilibrium.solver.positive_definite(data))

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

    def _spin_crossing(self, z0, lam0, c0, z1, lam1, c1, depth: int | None = None) -> bool:
        """Whether what crossed zero within the step from (z0, lam0) to (z1, lam1), where the count (inertia, or
        the determinant's parity under moments) went from c0 to c1, is a cable's spin. A cable has no torsion, so
        turning it about a clamped tangent costs no energy once it is curved off that axis, and the loads alone
        give the turn a stiffness, of either sign (the roll-up's end moment M: s^T K s / s^T s of order
        -M sin(2 theta) / 2 at tip rotation theta, an eigenvalue of the tangent crossing zero at theta = pi/2
        and 3 pi/2 with the spin as its eigenvector, to 3e-7). The rod the cable stands for holds that turn by
        its torsional stiffness (the structural model, with G J, has no crossing there): such a crossing is a
        point of the torsion-free cable, not a critical point of the rod, and it is neither located nor
        reported.

        The eigenvector is the spin only at the crossing itself: away from it the spin mixes with a bending mode
        (measured in the 16-element roll-up: share 0.9987 at 0.05 in load factor from the crossing, 0.83 at
        0.25), so an end's eigenvector does not tell. The crossing is judged at its estimate inside the step
        (``_spin_pairs``: the crossing eigenpairs of the two ends interpolated linearly to the root of the
        eigenvalue, the error of the direction O(h^2) in the step h); where that does not decide (an end without
        a spin, the straight start; no matched pair), the step is halved in load (the equilibrium at the middle
        load factor by the static load step, its count telling the half that holds the crossing) down to the
        location's own resolution, ``CriticalSettings.bracket_width`` of the step; undecided there, the crossing
        is located and its mode judged (``_not_spins``)."""
        if depth is None:
            depth = max(1, math.ceil(math.log2(1.0 / self.settings.bracket_width)))
        S0, S1 = self._spins(z0, lam0), self._spins(z1, lam1)
        if not (S0.shape[1] or S1.shape[1]):
            return False
        try:
            # every crossing must be accounted for: the inertia's change under dead loads, its parity under moments
            crossings = abs(int(c1) - int(c0)) if self.symmetric else None
            verdict = self._spin_pairs(z0, lam0, S0, z1, lam1, S1, crossings, (int(c1) - int(c0)) % 2)
            if verdict is not None or depth == 0:
                return bool(verdict)
            lm = 0.5 * (lam0 + lam1)
            zm, ok = self._solve_fixed_load(z0.copy(), lm)
            cm = self._count(zm, lm) if ok else None
            if cm is None:
                return False
            halves = [h for h, changed in (((z0, lam0, c0, zm, lm, cm), cm != c0), ((zm, lm, cm, z1, lam1, c1),
                                                                                    c1 != cm)) if changed]
            return bool(halves) and all(self._spin_crossing(*h, depth=depth - 1) for h in halves)
        except (ValueError, RuntimeError, np.linalg.LinAlgError, spla.ArpackError):
            return False

    def _spin_pairs(self, z0, lam0, S0, z1, lam1, S1, crossings: int | None = None,
                    parity: int | None = None) -> bool | None:
        """Whether every real eigenvalue that crossed zero between two states (of opposite signs at the two; the
        pairs matched by their eigenvectors' largest |cosine|) has a spin as its eigenvector at
        its root: the root t* = mu0 / (mu0 - mu1) of the linear interpolation of the eigenvalue, the eigenvector
        (1 - t*) v0 + t* v1 and the spins' span (1 - t*) S0 + t* S1 W (W: the orthogonal polar factor of
        S1^T S0, aligning the bases) interpolated alike, the share at least SPIN_SHARE: True; None where it
        does not decide (a share below, no pair, an end without spins, an eigenvector of one end matched twice,
        or fewer pairs than the crossings the count says happened: ``crossings`` the inertia's change under dead
        loads, ``parity`` its parity under moments; a crossing outside the eigenpairs found is not a spin's)."""
        if not (S0.shape[1] and S0.shape[1] == S1.shape[1]):
            return None
        mu0, V0 = self._near_zero_pairs(z0, lam0)
        mu1, V1 = self._near_zero_pairs(z1, lam1)
        if not (mu0.size and mu1.size):
            return None
        V0 = V0 / np.linalg.norm(V0, axis=0)
        V1 = V1 / np.linalg.norm(V1, axis=0)
        cos = V0.T @ V1
        u, _, vt = np.linalg.svd(S1.T @ S0)
        S1a = S1 @ (u @ vt)
        pairs, matched = 0, set()
        for j in range(mu1.size):
            i = int(np.argmax(np.abs(cos[:, j])))
            if (mu0[i] > 0.0) == (mu1[j] > 0.0):
                continue
            if i in matched:
                return None
            matched.add(i)
            pairs += 1
            t = mu0[i] / (mu0[i] - mu1[j])
            v = (1.0 - t) * V0[:, i] + t * math.copysign(1.0, cos[i, j]) * V1[:, j]
            S = np.linalg.qr((1.0 - t) * S0 + t * S1a)[0]
            if float(np.linalg.norm(S.T @ v)) < SPIN_SHARE * float(np.linalg.norm(v)):
                return None
        if not pairs or (crossings is not None and pairs != crossings) or \
                (crossings is None and parity is not None and pairs % 2 != parity):
            return None
        return True

    def _not_spins(self, points: list[CriticalPoint]) -> list[CriticalPoint]:
        """The located points whose mode is not a cable's spin (see _spin_crossing)."""
        return [p for p in points if not self._is_spin(self.cond.reduce(p.state), p.load_factor,
                                                        self.cond.reduce(p.mode))]

    def _near_zero_pairs(self, z: np.ndarray, lam: float) -> tuple[np.ndarray, np.ndarray]:
        """The real eigenpairs among the _SPARSE_K eigenvalues of the tangent at (z, lam) nearest zero (ascending),
        by shift-invert Arnoldi at zero (one sparse LU; a dense eigensolve costs O(n^3), measured 56 ms against
        8 ms at 283 coordinates), each state's once within a step. A crossing eigenvalue near a step's end is
        among them; one that is not leaves its pair unmatched, and the step is halved."""
        key = ("near", float(lam), z.tobytes())
        hit = self._eigen.get(key)
        if hit is None:
            # Arnoldi from a few more coordinates than eigenpairs asked (ARPACK needs k < n - 1)
            hit = _real_eigenpairs(self._tangent(z, lam), _SPARSE_K, dense_limit=_SPARSE_K + 2)
            self.eigen_solves += 1
            self._eigen[key] = hit
        return hit[0].copy(), hit[1].copy()

    def _real_pairs(self, z: np.ndarray, lam: float, k: int) -> tuple[np.ndarray, np.ndarray]:
        """_real_eigenpairs of the tangent at (z, lam), each state's once within a step (the dense route returns
        all of them, whatever k)."""
        key = (float(lam), z.tobytes(), k if z.size > DENSE_LIMIT else 0)
        hit = self._eigen.get(key)
        if hit is None:
            self.eigen_solves += 1
            hit = self._eigen[key] = _real_eigenpairs(self._tangent(z, lam), k)
        return hit[0].copy(), hit[1].copy()

    def count(self) -> int | None:
        """The negative eigenvalues of the symmetric tangent at the last state watched (None: not symmetric, or
        not counted)."""
        return self._last[2] if self.symmetric and self._last is not None else None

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
        if self._spin_crossing(z0, lam0, c0, z1, lam1, c1):   # the path goes on: a cable's spin turned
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

    def pending_points(self) -> list[CriticalPoint]:
        """The points the last ``crossed_on_path`` located (committed by the next ``after_step``)."""
        return list(self._pending[3]) if self._pending is not None else []

    def switched_at(self, lam: float) -> bool:
        """Whether the last after_step switched branches at load factor lam."""
        return self._switch_lam is not None and self._switch_lam == lam

    def after_step(self, z: np.ndarray, lam: float, factorization=None) -> np.ndarray:
        """(See the class.) ``factorization``: the solver's factorization of the tangent at (z, lam), where it has
        one (the arc-length corrector's last; a load step's last iteration matrix, at the iterate before the
        converged correction), read for the determinant's sign under moments instead of a new factorization."""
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
            c1, located = self._count(z, lam, factorization), False
        if c1 is None:
            return z
        crossed = c1 > c0 if self.symmetric else c1 != c0
        if crossed and not self.done and not located and self._spin_crossing(z0, lam0, c0, z, lam, c1):
            crossed = False                                  # a cable's spin: no critical point of the rod
        if crossed and not self.done and not self.symmetric and not located:
            # the determinant's sign flipped: count the negative real eigenvalues at both ends
            c0r = int(np.sum(self._real_pairs(z0, lam0, _SPARSE_K)[0] < 0.0))
            c1r = int(np.sum(self._real_pairs(z, lam, _SPARSE_K)[0] < 0.0))
            crossed = c1r > c0r
            c0_loc, c1_loc = c0r, c1r
        else:
            c0_loc, c1_loc = c0, c1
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
        cs = self.settings
        width = cs.bracket_width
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
            for _ in range(cs.max_trials):
                if not tb > ta:                # the bracket closed to round-off: located as far as it goes
                    break
                t = (ta * fb - tb * fa) / (fb - fa)
                t = min(max(t, ta + cs.inset * (tb - ta)), tb - cs.inset * (tb - ta))
                guess = (za + (t - ta) / (tb - ta) * (zb - za), la + (t - ta) / (tb - ta) * (lb - la))
                zt, lt, ok = self._point(z0, dz, t, guess)
                if not ok:
                    # a failed trial is no state of the path (its load factor anything, measured 1643 in a cable
                    # roll-up step from 0 to 0.5): the point is reported at the end of the bracket nearer the root,
                    # an equilibrium between the step's ends
                    clean = False
                    zt, lt = (za, la) if abs(fa) <= abs(fb) else (zb, lb)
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
                if abs(la - lb) <= cs.rtol * lam_scale and tb - ta <= width:
                    break
            mu, phi = self._mu(zt, lt, index)
            # false position on a continuous mu(t) ends at |mu| of order ``width`` of its span; a jump between
            # branches leaves it of the order of the span (CriticalSettings.jump)
            this = abs(mu) <= cs.jump * span and clean
            clean = clean and this
            point = self._make(zt, lt, phi, index, mu)
            point.located = this
            if not this:
                warnings.warn(f"a critical point between load factors {lam0:.6g} and {lam1:.6g} was not located (a trial "
                              "equilibrium failed or the eigenvalue jumped: the step may have jumped branches); "
                              "reported with located=False at the last bracket", RuntimeWarning, stacklevel=4)
            if this and self.symmetric and found and found[-1].located and \
                    abs(found[-1].load_factor - lt) <= cs.rtol * max(abs(lt), 1e-300):
                # a repeated eigenvalue (the two bending planes of a square column): one point of the path with a
                # multiple zero eigenvalue; its modes from one eigensolve at one state, so that they span the
                # null space (separately located, each is any vector of it, possibly the same one)
                group = [p for p in found if p.located and abs(p.load_factor - lt) <= cs.rtol * max(abs(lt), 1e-300)]
                first = index - len(group)
                A, d = _scaled(self._tangent(zt, lt))
                mus, V = _smallest(A, index + 1)
                found[len(found) - len(group):] = [self._make(zt, lt, d * V[:, j], j, float(mus[j]))
                                                   for j in range(first, index)]
            found.append(point)
            # further crossings within the step: the next eigenvalue from this bracket's lower end, where it is at
            # least the one just located, so positive; it crosses later in the step or here as well (a repeated
            # eigenvalue), and [ta, 1] brackets it either way
            index += 1
            fa = None
        return found, clean

    def _mu(self, z, lam, index):
        """The (index+1)-th smallest eigenvalue of the scaled tangent at (z, lam) and its vector in z-coordinates
        (not symmetric: of the real eigenvalues of the tangent itself, in ascending order). The last state's
        answer is kept: the location ends on the trial it has just evaluated, and ``_make`` reads its scaling."""
        key = (z.tobytes(), float(lam), int(index))
        if self._mu_last is not None and self._mu_last[0] == key:
            return self._mu_last[1], self._mu_last[2]
        if not self.symmetric:
            mu, V = self._real_pairs(z, lam, max(_SPARSE_K, index + 2))
            if mu.size <= index:
                raise ValueError("no real eigenvalue of the tangent near zero to follow")
            out, d = (float(mu[index]), V[:, index]), None
        else:
            A, d = _scaled(self._tangent(z, lam))
            mu, V = _smallest(A, index + 1)
            out = (float(mu[index]), d * V[:, index])
        self._mu_last = (key, *out, d)
        return out

    def _make(self, z, lam, phi, index, mu) -> CriticalPoint:
        from .modal import amplitude

        m, c = self.model, self.cond
        fr = self.equilibrium.residual(z, lam, False)[2]
        last = self._mu_last
        if last is not None and last[0][:2] == (z.tobytes(), float(lam)) and last[3] is not None:
            d = last[3]                                    # the scaling _mu used at this state
        else:
            d = _scaled(self._tangent(z, lam))[1]
        ps, fs = phi / d, d * fr                           # Jacobi-scaled coordinates (as solve_buckling)
        share = abs(float(ps @ fs)) / max(float(np.linalg.norm(ps) * np.linalg.norm(fs)), 1e-300)
        mode = np.asarray(c.T @ phi)
        mode = mode / max(float(amplitude(m, mode[:, None])[0]), 1e-300)
        if mode[np.argmax(np.abs(mode))] < 0.0:
            mode = -mode
        kind = "limit" if share > self.settings.load_share else "bifurcation"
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
        cs = self.settings
        prev, older, grow = None, (0.0, cp.load_factor, zc), cs.switch_growth
        while ok and lt < lam and abs(lt - lam) > cs.rtol * abs(lam):
            # continuation in the amplitude, secant predictor; a failed corrector shortens the step
            a_new = a * grow
            guess = zt + (zt - older[2]) * (a_new - a) / (a - older[0])
            zn, ln, okn = self._solve_on_plane(guess, lt, phi, base + a_new * pp)
            if not okn:
                grow = math.sqrt(grow)
                if grow < cs.switch_min_growth:
                    ok = False
                continue
            older, prev = (a, lt, zt), (a, lt, zt)
            a, zt, lt = a_new, zn, ln
        if ok and prev is not None:                     # secant on lambda(a) between the last two amplitudes
            (a0, l0, z0), (a1, l1, z1) = prev, (a, lt, zt)
            for _ in range(cs.switch_secant):
                if abs(l1 - lam) <= cs.rtol * abs(lam) or l1 == l0:
                    break
                a2 = a1 + (lam - l1) * (a1 - a0) / (l1 - l0)
                z2, l2, ok = self._solve_on_plane(z1 + (z1 - z0) * (a2 - a1) / (a1 - a0), l1, phi, base + a2 * pp)
                if not ok:
                    break
                (a0, l0, z0), (a1, l1, z1) = (a1, l1, z1), (a2, l2, z2)
            zt, lt = z1, l1
        if ok:
            zf, ok = self._solve_fixed_load(zt, lam)
        if not ok or float(phi @ (zf - zc)) < cs.switch_keep * pp * self.branch_switch * model_size(self.model):
            warnings.warn("branch switch: no equilibrium on the buckled branch at the step's load factor; staying on "
                          "the fundamental path", RuntimeWarning, stacklevel=3)
            return z
        return zf
