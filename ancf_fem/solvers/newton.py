"""One Newton loop for every nonlinear solve (load steps of statics, the arc-length corrector, the implicit time
steps of dynamics): each caller hands in a ``problem`` with its own residual and tangent closure; the loop owns the
convergence tests, the round-off floor, the line search, the reuse of a factorization (modified Newton) and the
record of what happened (``NewtonResult``).

Policy lives in ``NewtonSettings`` (a frozen dataclass whose defaults are the thresholds the solvers used so far).
One meaning per name: ``tol`` is a *residual* tolerance (relative to the force scale the problem reports),
``xtol`` an *increment* tolerance (relative to the coordinate scale)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..fe.assembly import Factorization, SingularMatrix
from ..validate import finite_positive, integer_at_least, nonnegative

#: the machine epsilon of float (np.finfo's lookup costs a microsecond per call)
_EPS = float(np.finfo(float).eps)


def norm2(x: np.ndarray) -> float:
    """|x|_2 of a vector, as np.linalg.norm computes it (sqrt of x . x), without its dispatch (the solvers' hot
    loops take several per iteration of small vectors)."""
    return math.sqrt(float(x @ x))


@dataclass(frozen=True)
class NewtonSettings:
    """How Newton's method iterates and when it stops.

    Convergence after at least one correction: |r| <= max(tol x force scale, round-off floor) and the last
    correction is small, either in size, max |dx| <= xtol x coordinate scale, or in energy, |dx . r| <=
    energy_tol x |dx_0 . r_0| (the work of the last correction against that of the first, Bathe's energy test:
    quadratic in the error, so its tolerance is the square of a residual tolerance). The round-off floor is
    ``floor_factor`` eps |A|_inf |q|_max sqrt(n) of the first iteration matrix: the residual of a stiff slender
    beam cannot go below it. An increment at round-off (max |dx| <= stall_xtol x scale) with a residual within
    ``stall_rtol`` of the force scale is accepted as converged (as small as the conditioning allows).

    ``line_search``: halve the step (at most ``line_search_tries`` times) while the trial residual is not finite
    or exceeds ``line_search_growth`` times the current one; ANCF iterations legitimately pass through large axial
    residuals, so a norm-decrease rule would stall them.

    ``reuse`` (modified Newton): keep the last factorization while the residual contracts by at least
    ``contraction`` per iteration; when it does not, refresh (a new tangent at the current iterate).

    ``rate_test`` (off by default; the implicit time steps turn it on): the increment test and the refresh rule use
    the observed contraction rate of the increments, Theta_k = |dx_k| / |dx_{k-1}| (max norms, ``Problem.size``), as
    in the simplified Newton iteration of implicit integrators (Hairer & Wanner, Solving Ordinary Differential
    Equations II, 2nd ed. 1996, section IV.8, the stopping criterion of the simplified Newton iteration). For a
    contraction, the distance of the new iterate from the solution is at most eta_k |dx_k| with eta_k = Theta_k / (1
    - Theta_k), so the increment test may also hold as eta_k |dx_k| <= xtol x scale once a rate is known (the plain
    |dx_k| <= xtol x scale still counts: the rate only lets a fast contraction stop a correction earlier). A kept
    factorization is refreshed when Theta_k > ``contraction`` instead of on the residual ratio, and when the
    residual grows above the tolerance; a factorization handed in that diverges so (the residual grows, or Theta_k
    >= 1) before any refresh stops the solve (the caller restarts with a fresh one). ``mixed``:
    the mixed-integration-point tangent where the problem offers it (``Model.mixed_data``: exact for the continuum,
    structural and cable energies). ``probe``: once
    the increment test holds, evaluate the residual alone first (the tangent only if that is not yet converged).

    ``monotonicity`` (None: on with the mixed tangent, ``mixed``, and without ``reuse``; True, False: on, off): stop
    as soon as a correction is not smaller than the one before, Theta_k = |dx_k+1| / |dx_k| >= 1 (``Problem.size``
    of the undamped corrections), while the residual and the correction are above their tolerances: the contraction
    test of the local Newton method (Deuflhard, Newton Methods for Nonlinear Problems, 2004, section 2.1: the affine
    covariant Newton-Mysovskikh theorem bounds |dx_k+1| <= (omega / 2) |dx_k|^2, so Theta_k <= h_k / 2 with the
    Kantorovich quantity h_k = omega |dx_k|; the iteration is guaranteed to converge only for h_k < 2, and Theta_k
    >= 1 shows h_k >= 2: the iterate has left the region where convergence is guaranteed). The theorem is for the
    exact Jacobian; the mixed tangent, whose matrix differs from it by the stresses of the last correction, agrees
    with it as the corrections shrink, and the bound 1 is the theorem's carried over, not a value fitted to cases:
    it is a heuristic there, and it may hand back a step that would have converged after a growing correction (the
    cut step then converges: measured on the cable roll-up, 3 attempts instead of 1). A load step whose
    corrections stop contracting is handed back after a few iterations (the caller cuts it) instead of running to
    ``max_iter``. The test is on the corrections, not on the residual: the residual is not
    affine invariant, and ANCF iterations that converge pass through residuals many times their start. Deuflhard's
    own test takes the simplified correction -J_k^-1 r(x_k+1) of the old matrix; with the mixed tangent, whose
    matrix holds stresses other than those of r(x_k+1), that correction is no estimate of the next one (measured:
    10^2 to 10^8 |dx_k| on steps that converge quadratically), so the ordinary correction is compared, as in his
    a-posteriori estimate [h_k] = 2 Theta_k. Not by default with the displacement tangent (``mixed=False``): its
    stresses of the spurious stretch make the corrections alternate between axial and bending modes, the zig-zag the
    mixed tangent removes, so they are not monotone even on steps that converge (measured Theta up to 13 on roll-up
    steps that converge in 10-13 iterations); the test would cut every such step. Modified Newton (``reuse``) has
    its own tests."""

    tol: float = 1e-8
    xtol: float = 1e-8
    energy_tol: float = 1e-16
    max_iter: int = 30
    floor_factor: float = 10.0
    stall_xtol: float = 1e-14
    stall_rtol: float = 1e-4
    line_search: bool = True
    line_search_growth: float = 1e8
    line_search_tries: int = 8
    reuse: bool = False
    contraction: float = 0.25
    mixed: bool = True
    probe: bool = True
    rate_test: bool = False
    monotonicity: bool | None = None

    def __post_init__(self) -> None:
        for name in ("tol", "floor_factor", "line_search_growth", "contraction"):
            finite_positive(name, getattr(self, name))
        if not (isinstance(self.xtol, (int, float)) and self.xtol > 0):       # inf: no increment test
            raise ValueError(f"xtol must be a positive number (inf: no increment test), got {self.xtol!r}")
        for name in ("energy_tol", "stall_xtol", "stall_rtol"):
            nonnegative(name, getattr(self, name))
        integer_at_least("max_iter", self.max_iter, 1)
        integer_at_least("line_search_tries", self.line_search_tries, 0)
        if self.monotonicity not in (None, True, False):
            raise ValueError(f"monotonicity must be None, True or False, got {self.monotonicity!r}")

    def round_off_floor(self, floor_scale: float, n: int) -> float:
        """The residual norm below which round-off hides convergence: ``floor_factor`` eps |A|_inf |q|_max sqrt(n)
        for an iteration matrix and state with |A|_inf |q|_max = ``floor_scale`` and n unknowns (the one formula
        of the loop and of the callers that test the residual themselves)."""
        return self.floor_factor * _EPS * floor_scale * math.sqrt(max(n, 1))


@dataclass
class Evaluation:
    """What a problem returns for an iterate x: the residual ``r`` (what the linear solve zeroes), the norm that is
    tested and recorded, the force scale the tolerance is relative to, the factorized iteration matrix (when asked
    for), |A|_inf |q|_max of that matrix and state (the round-off floor is eps times it), whether side conditions (constraints) hold, and
    anything the caller wants back with the converged iterate (``extra``)."""

    r: np.ndarray
    norm: float
    scale: float
    factorization: Factorization | None = None
    floor_scale: float = 0.0
    side_ok: bool = True
    extra: object = None


@dataclass
class NewtonResult:
    """The end of one Newton solve: iterate, whether it converged, every residual norm (one per evaluation with a
    correction after it, and the last), why it stopped, and how many factorizations it made."""

    x: np.ndarray
    converged: bool
    residuals: list[float] = field(default_factory=list)
    reason: str = ""
    extra: object = None
    factorizations: int = 0
    factorization: Factorization | None = None

    @property
    def iterations(self) -> int:
        """Corrections made (linear solves)."""
        return max(len(self.residuals) - 1, 0)


class Problem:
    """Interface of what Newton solves. ``evaluate(x, tangent, step)`` returns an Evaluation (with a factorization
    when ``tangent``); ``step`` is the last correction applied (None at the start), for mixed tangents.
    ``correction(x, ev, F)`` returns the correction dx (default: -F^-1 r); ``residual_norm(x)`` the norm alone (line
    search); ``size(dx)`` the increment measure max |dx| over the coordinates the increment test is about."""

    def evaluate(self, x: np.ndarray, tangent: bool, step: np.ndarray | None) -> Evaluation:
        raise NotImplementedError

    def correction(self, x: np.ndarray, ev: Evaluation, F: Factorization) -> np.ndarray:
        return F.solve(-ev.r)

    def residual_norm(self, x: np.ndarray) -> float:
        return self.evaluate(x, False, None).norm

    def size(self, dx: np.ndarray) -> float:
        return float(np.abs(dx).max()) if dx.size else 0.0


def newton(problem: Problem, x0: np.ndarray, settings: NewtonSettings, xscale: float,
           factorization: Factorization | None = None, increment=None) -> NewtonResult:
    """Newton's method on problem from x0 (see NewtonSettings for the tests). ``factorization``: a factorization to
    start from when ``settings.reuse`` (modified Newton across calls, e.g. time steps); the result hands back the
    one in use, for the next call. ``increment``: what led to x0 (a predictor's step, or any object the problem's
    ``evaluate`` understands), handed to the first evaluation in place of the last correction (for mixed tangents)."""
    x = np.array(x0, dtype=float, copy=True)
    out = NewtonResult(x, False)
    norms = out.residuals
    F = factorization if settings.reuse else None
    floor = None
    step = math.inf
    e0 = None
    energy = math.inf
    dx_last = increment
    theta = None                        # contraction rate of the increments (rate_test)
    full = 0.0                          # size of the last undamped correction (monotonicity)
    monotone = settings.monotonicity if settings.monotonicity is not None else (settings.mixed and not settings.reuse)
    pending = None                      # the line search's accepted trial: this iteration's evaluation
    for it in range(settings.max_iter + 1):
        # a residual-only evaluation first when the last correction was already small (the final test) or when a
        # kept factorization serves the next correction
        small_dx = it > 0 and (min(step, _distance(step, theta)) <= settings.xtol * xscale or
                               energy <= settings.energy_tol * (e0 or 0.0))
        probe = small_dx and settings.probe
        cheap = probe or (settings.reuse and F is not None)
        if pending is not None and (cheap or pending.factorization is not None):
            ev = pending
        else:
            ev = problem.evaluate(x, not cheap, dx_last)
        pending = None
        if not cheap:
            F, out.factorizations = ev.factorization, out.factorizations + 1
        norms.append(ev.norm)
        if not (math.isfinite(ev.norm)):
            return _stop(out, x, False, "non-finite residual", ev, F)
        if floor is None and ev.floor_scale:
            floor = settings.round_off_floor(ev.floor_scale, x.size)
        small_r = ev.norm <= max(settings.tol * ev.scale, floor or 0.0)
        if small_dx and small_r and ev.side_ok:
            return _stop(out, x, True, "converged", ev, F)
        if it == settings.max_iter:
            break
        slow = False
        if settings.reuse and settings.rate_test:
            # the residual grows (above the tolerance: at round-off it only scatters) or the increments do
            grew = it > 0 and not small_r and (norms[-1] > norms[-2] or (theta or 0.0) >= 1.0)
            if grew and out.factorizations == 0:
                # diverging on a factorization handed in: stop, the caller restarts with a fresh one
                return _stop(out, x, False, "diverging on the kept factorization", ev, None)
            slow = grew or (theta is not None and theta > settings.contraction)
        elif settings.reuse:
            slow = it > 0 and norms[-1] > settings.contraction * norms[-2]
        if cheap and (not settings.reuse or slow or F is None):
            # the residual alone was not enough: a fresh tangent (a slow contraction refreshes a kept one)
            ev = problem.evaluate(x, True, dx_last)
            F, out.factorizations = ev.factorization, out.factorizations + 1
            if floor is None and ev.floor_scale:
                floor = settings.round_off_floor(ev.floor_scale, x.size)
        try:
            dx = problem.correction(x, ev, F)
        except (SingularMatrix, RuntimeError, ValueError, np.linalg.LinAlgError):
            return _stop(out, x, False, "singular iteration matrix", ev, None)
        if not np.isfinite(dx).all():
            return _stop(out, x, False, "non-finite correction", ev, None)
        size = None                     # problem.size(dx), taken once for the tests below
        if monotone:
            size, previous_full = problem.size(dx), full
            full = size
            # only above the tolerances: corrections at the increment tolerance and residuals at the round-off floor
            # scatter, and the convergence tests decide there
            if it > 0 and previous_full > 0.0 and not small_r and size > settings.xtol * xscale and \
                    size >= previous_full:
                return _stop(out, x, False, f"diverging: the correction grew by Theta = {size / previous_full:.3g} "
                             ">= 1 (monotonicity test)", ev, F)
        alpha = 1.0
        if settings.line_search and it > 0:
            # the full step is tried with the evaluation the next iteration needs (residual and, unless that will
            # be a residual-only test, the tangent): accepted, it is reused there and no work is repeated
            if size is None:
                size = problem.size(dx)
            nxt = size <= settings.xtol * xscale or \
                abs(float(dx[:ev.r.size] @ ev.r[:dx.size])) <= settings.energy_tol * (e0 or 0.0)
            tangent = not ((nxt and settings.probe) or settings.reuse)
            xt = x + dx
            try:
                trial = problem.evaluate(xt, tangent, dx)
            except (ValueError, ArithmeticError, np.linalg.LinAlgError):   # e.g. a section crushed at the trial
                trial = None
            if trial is not None and math.isfinite(trial.norm) and \
                    trial.norm <= settings.line_search_growth * max(ev.norm, 1e-300):
                pending = trial
            else:
                alpha = _line_search(problem, x, dx, ev.norm, settings, start=0.5)
        if alpha != 1.0:
            dx = alpha * dx
            size = None
            x = x + dx
        else:
            x = xt if pending is not None else x + dx      # the accepted trial point is x + dx
        dx_last = dx
        step, previous = (problem.size(dx) if size is None else size), step
        if settings.rate_test and it > 0:
            theta = step / previous if previous > 0.0 else 0.0
        energy = abs(float(dx[:ev.r.size] @ ev.r[:dx.size]))
        if e0 is None:
            e0 = energy
        if step <= settings.stall_xtol * xscale and ev.norm <= settings.stall_rtol * ev.scale:
            # increment at round-off: the residual is as small as the conditioning allows
            norms.append(problem.residual_norm(x))
            return _stop(out, x, True, "increment at round-off", ev, F)
    return _stop(out, x, False, f"no convergence in {settings.max_iter} iterations", ev, F)


def _distance(step: float, theta: float | None) -> float:
    """Estimated distance of the iterate from the solution after a correction of size ``step``: Hairer & Wanner's
    eta |dx| for a contraction rate theta < 1, the plain |dx| without a rate, infinite when diverging."""
    if theta is None:
        return step
    return theta / (1.0 - theta) * step if theta < 1.0 else math.inf


def _stop(out: NewtonResult, x, ok: bool, reason: str, ev: Evaluation, F) -> NewtonResult:
    out.x, out.converged, out.reason, out.extra, out.factorization = x, ok, reason, ev.extra, F
    return out


def _line_search(problem: Problem, x, dx, rn: float, settings: NewtonSettings, start: float = 1.0) -> float:
    a = start
    for _ in range(settings.line_search_tries - (start < 1.0)):
        rt = problem.residual_norm(x + a * dx)
        if math.isfinite(rt) and rt <= settings.line_search_growth * max(rn, 1e-300):
            return a
        a *= 0.5
    return a
