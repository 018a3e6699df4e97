"""Time-step schemes on a MotionSystem: the Newmark family (Newmark, HHT-alpha, Chung-Hulbert generalized-alpha),
the energy-momentum scheme (implicit midpoint with a discrete gradient) and explicit central differences."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, fields, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..fe.assembly import FailedFactorization, SingularMatrix
from .newton import Evaluation, NewtonSettings, Problem, newton, norm2
from ..fe.quadrature import gauss3

INTEGRATORS = ("generalized-alpha", "hht", "newmark", "explicit", "energy-momentum")


@dataclass
class State:
    """Everything a step needs from the previous one (reduced z-space and full q-space)."""

    t: float
    z: np.ndarray            # (nz,) free coordinates
    zd: np.ndarray           # (nz,) their rates
    zdd: np.ndarray          # (nz,) accelerations (mean acceleration of the last step for energy-momentum)
    lam: np.ndarray          # (m,) joint multipliers
    q: np.ndarray            # (n,) full state, velocity, acceleration
    v: np.ndarray
    acc: np.ndarray
    U: float                 # strain energy
    F: np.ndarray            # (nz,) reduced force T^T (dU + f_damp - Q + G^T lam): the alpha-averaged term
    inertia: np.ndarray      # (nz,) T^T M acc
    Q: np.ndarray            # (n,) total external force at q
    Q_other: np.ndarray      # (n,) non-gravity part of it (its work is booked)
    f_damp: np.ndarray       # (n,) damping force
    reaction: np.ndarray     # (k,) generalized force of the drivers on the driven coordinates
    d: np.ndarray            # (k,) driven coordinates

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_arrays(cls, data: dict) -> "State":
        kw = {}
        for f in fields(cls):
            a = np.asarray(data[f.name])
            kw[f.name] = float(a) if f.name in ("t", "U") else a.copy()
        return cls(**kw)


@dataclass
class StepInfo:
    iterations: int = 0
    residuals: list = field(default_factory=list)
    dW_ext: float = 0.0
    dW_diss: float = 0.0


def dynamic_settings(tol: float = 1e-8, xtol: float = 1e-10, max_iter: int = 25, reuse: bool = True,
                     contraction: float = 0.1, rate_test: bool = True) -> NewtonSettings:
    """The Newton policy of an implicit time step: residual tolerance ``tol`` (relative to the force scale of the
    step), increment tolerance ``xtol`` (relative to the coordinate scale), no line search (a time step is cut
    instead), no energy test, and modified Newton across steps (``reuse``; see ``step_newton``).

    ``rate_test``: the simplified-Newton tests of implicit integrators (Hairer & Wanner 1996, section IV.8; see
    ``NewtonSettings``): converged when the residual is below ``tol`` and the distance to the solution estimated
    from the contraction rate Theta of the increments, Theta / (1 - Theta) |dx|, is below ``xtol``; the kept
    factorization is refreshed (a new iteration matrix at the current iterate) when Theta exceeds
    ``contraction``. Its default 0.1 is Hairer & Wanner's value for the Jacobian-refresh threshold when Jacobians
    are costly (RADAU5, WORK(3): "increase to 0.1, say, when Jacobian evaluations are costly"; 0.001 otherwise):
    here a refresh (tangent assembly and factorization) costs about three residual evaluations and solves
    (benchmarks/dynamics.py prints both)."""
    return NewtonSettings(tol=tol, xtol=xtol, max_iter=max_iter, line_search=False, energy_tol=0.0, mixed=False,
                          reuse=reuse, contraction=contraction, rate_test=rate_test)


def alpha_parameters(integrator: str, rho_inf: float, beta: float | None = None,
                     gamma: float | None = None) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, beta, gamma) of the weighted equilibrium
    (1 - alpha_m) M a_{n+1} + alpha_m M a_n + (1 - alpha_f) F_{n+1} + alpha_f F_n = 0."""
    if not (isinstance(rho_inf, (int, float)) and math.isfinite(rho_inf) and 0.0 <= rho_inf <= 1.0):
        raise ValueError(f"rho_inf must be a number in [0, 1], got {rho_inf!r}")
    if integrator == "generalized-alpha":          # Chung & Hulbert 1993
        am, af = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0), rho_inf / (rho_inf + 1.0)
        g = 0.5 - am + af
        return am, af, 0.25 * (1.0 - am + af) ** 2, g
    if integrator == "hht":                        # Hilber, Hughes & Taylor 1977: alpha in [-1/3, 0]
        if rho_inf < 0.5:
            raise ValueError(f"rho_inf must lie in [0.5, 1] for HHT-alpha (alpha >= -1/3), got {rho_inf!r}")
        a = (rho_inf - 1.0) / (rho_inf + 1.0)
        return 0.0, -a, 0.25 * (1.0 - a) ** 2, 0.5 - a
    if integrator == "newmark":                   # average acceleration unless told otherwise
        g = 0.5 if gamma is None else float(gamma)
        b = 0.25 * (g + 0.5) ** 2 if beta is None else float(beta)
        if not (math.isfinite(g) and g >= 0.5):
            raise ValueError(f"gamma must be a finite number >= 0.5 (unconditional stability needs it), got {gamma!r}")
        if not (math.isfinite(b) and b > 0.0):
            raise ValueError(f"beta must be a finite positive number (beta = 0 is explicit), got {beta!r}")
        return 0.0, 0.0, b, g
    raise ValueError(f"integrator {integrator!r} is not a Newmark-family scheme")


class _Timer:
    def __init__(self, timing: dict, key: str) -> None:
        self.timing, self.key = timing, key

    def __enter__(self):
        self.t0 = time.perf_counter()

    def __exit__(self, *exc):
        self.timing[self.key] += time.perf_counter() - self.t0


def new_timing() -> dict:
    """Seconds spent in assembly (residuals and iteration matrices), factorization, solves, bookkeeping (energies,
    momenta, the energy check, the records) and streaming (writing chunks), and the counts of residual
    evaluations, of those with an iteration matrix (``tangents``) and of factorizations."""
    return {"assembly": 0.0, "factorization": 0.0, "solve": 0.0, "bookkeeping": 0.0, "streaming": 0.0,
            "factorizations": 0, "evaluations": 0, "tangents": 0}


class _Saddle:
    """Factorization of the saddle-point matrix [[A, kappa B], [kappa G, 0]] of a step with joints (SuperLU)."""

    kind = "saddle"

    def __init__(self, S: sp.csc_matrix) -> None:
        self.lu = spla.splu(S)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.lu.solve(b)


class _StepProblem(Problem):
    """One implicit time step for ``ancf_fem.solvers.newton``: x = (z, lam), r(z, lam) = 0 and g(z) = 0. ``assemble(z, lam,
    tangent)`` returns (r, g, A, B_lam, G_z, force scale, extra) with A the reduced iteration-matrix data. The
    multipliers are scaled by kappa (the mean iteration-matrix diagonal, fixed with each factorization) so that
    the saddle-point system stays well conditioned.

    ``exact`` (the conserving schemes: energy-momentum, and the Newmark members without numerical dissipation):
    what such a scheme conserves (energy, linear and angular momentum) it conserves up to the residual left at the
    end of the step: each balance is off by a linear functional of it (the energy by r . (z1 - z0), the momenta by
    its resultant and moment). So once the tolerance tests are met the step iterates on, to the round-off of the
    residual: the side condition holds once two evaluations within the tolerance failed to bring a new least
    residual (a converging iteration keeps reducing it, down to its round-off, where it scatters; one slow or
    scattered iteration is not yet round-off).
    Full Newton's quadratic last correction got there in passing; modified Newton gets there with one or two more
    residual-only iterations, cheaper than a fresh iteration matrix."""

    def __init__(self, sys, assemble, qscale: float, timing: dict, settings: NewtonSettings, exact: bool = False,
                 kept=None) -> None:
        self.sys, self.assemble, self.qscale, self.timing, self.settings = sys, assemble, qscale, timing, settings
        self.nz = sys.nz
        self.exact = exact
        self._best, self._flat = math.inf, 0          # the least residual within the tolerance, evaluations above it
        self.floor_scale = getattr(kept, "floor_scale", 0.0)     # Newton's round-off floor of the kept matrix

    def evaluate(self, x, tangent, step):
        nz, sys = self.nz, self.sys
        with _Timer(self.timing, "assembly"):
            r, g, A, Bl, Gz, fscale, extra = self.assemble(x[:nz], x[nz:], tangent)
        self.timing["evaluations"] += 1
        self.timing["tangents"] += bool(tangent)
        rn = norm2(r)
        gn = float(np.max(np.abs(g))) if g.size else 0.0
        side_ok = gn <= self.settings.xtol * self.qscale
        F, floor_scale = None, 0.0
        if tangent and math.isfinite(rn) and math.isfinite(gn):
            with _Timer(self.timing, "factorization"):
                F = self._factor(A, Bl, Gz)
            self.timing["factorizations"] += 1
            rowsum = np.bincount(sys.reduction.rows, weights=np.abs(A), minlength=nz) if A.size else np.zeros(1)
            floor_scale = float(rowsum.max()) * self.qscale
            F.floor_scale = self.floor_scale = floor_scale
        if self.exact and math.isfinite(rn):
            st = self.settings
            floor = st.round_off_floor(self.floor_scale, x.size)
            if rn <= max(st.tol * fscale, floor):              # within the tolerance: is it still falling?
                if rn < self._best:
                    self._best = rn
                else:
                    self._flat += 1
            side_ok = side_ok and self._flat >= 2              # twice no new minimum: round-off
        self.g = g
        norm = rn if math.isfinite(gn) else math.nan
        return Evaluation(np.concatenate([r, g]) if g.size else r, norm, fscale, F, floor_scale or self.floor_scale,
                          side_ok, extra)

    def _factor(self, A, Bl, Gz):
        return factor_iteration(self.sys, A, Bl, Gz)

    def correction(self, x, ev, F):
        nz = self.nz
        kappa = getattr(F, "kappa", 1.0)
        rhs = -ev.r.copy()
        if rhs.size > nz:
            rhs[nz:] *= kappa
        with _Timer(self.timing, "solve"):
            dx = F.solve(rhs)
        if dx.size > nz:
            dx[nz:] *= kappa
        return dx

    def size(self, dx):
        return float(np.max(np.abs(dx[:self.nz]))) if self.nz else 0.0


def factor_iteration(sys, A, Bl=None, Gz=None, saddle=None):
    """Factorize a step's iteration matrix: the reduced data A alone (``sys.solver``: banded LAPACK or SuperLU), or
    with joints the saddle-point matrix [[A, kappa B], [kappa G, 0]] (SuperLU; ``saddle`` is that matrix as
    (data, indices, indptr), when refactorizing a restart point's). kappa is the mean |diagonal| of A. The
    factorization carries what it was made of (``source``), so that a restart point can rebuild it bit for bit."""
    diag = np.abs(sys.solver.diagonal(A))
    kappa = float(np.mean(diag)) if diag.size and np.mean(diag) > 0 else 1.0
    try:
        if saddle is None and (Gz is None or Gz.shape[0] == 0):
            F = sys.solver.factor(A)
            F.source = {"A": A}
        else:
            if saddle is None:
                K = sys.reduction.csr(A)
                S = sp.bmat([[K, kappa * Bl], [kappa * Gz, None]], format="csc")
            else:
                n = sys.nz + sys.m
                S = sp.csc_matrix(tuple(saddle), shape=(n, n))
            F = _Saddle(S)
            F.source = {"A": A, "S_data": S.data, "S_indices": S.indices, "S_indptr": S.indptr}
    except (SingularMatrix, RuntimeError) as exc:
        F = FailedFactorization(str(exc))
        F.source = None
    F.kappa = kappa
    return F


def step_newton(sys, assemble, z, lam, settings: NewtonSettings, qscale: float, timing: dict, kept=None,
                exact: bool = False):
    """Newton on one time step (``ancf_fem.solvers.newton``) from (z, lam). With ``settings.reuse`` (modified Newton) the
    factorization ``kept`` of an earlier step with the same step size serves until the iteration contracts too
    slowly (``NewtonSettings.rate_test``/``contraction``), which refreshes it at the current iterate; a step that
    modified Newton fails (or that diverges on the kept factorization) is restarted once with full Newton. ``exact``: iterate to the round-off
    of the residual (the conserving schemes, see ``_StepProblem``). Returns (z, lam, extra, ok, residuals, factorization, restarted)."""
    x0 = np.concatenate([z, lam])
    res = newton(_StepProblem(sys, assemble, qscale, timing, settings, exact, kept), x0, settings, qscale, kept)
    restarted = not res.converged and settings.reuse
    if restarted:
        # full Newton from the predictor: modified Newton never fails a step that full Newton solves
        first = res.residuals
        full = replace(settings, reuse=False)
        res = newton(_StepProblem(sys, assemble, qscale, timing, full, exact), x0, full, qscale, None)
        res.residuals[:0] = first          # the record keeps the evaluations of the abandoned attempt
    nz = sys.nz
    return res.x[:nz], res.x[nz:], res.extra, res.converged, res.residuals, res.factorization, restarted


# ---- initial state ----------------------------------------------------------------------------------------------
def initial_state(sys, t0: float, q0: np.ndarray, v0: np.ndarray | None, mass_lu, qscale: float) -> State:
    """A consistent start: q0, v0 checked against supports, drivers and joints; accelerations and multipliers from
    M a + G^T lam = Q - dU - f_damp, G a = -G c_ddot - G'[v] v."""
    c, cd, cdd, d = sys.offsets(t0)
    z = sys.coordinates(q0)
    q = sys.expand(z, c)
    bad = np.flatnonzero(np.abs(q - q0) > 1e-8 * qscale)
    if bad.size:
        i = int(bad[np.argmax(np.abs(q - q0)[bad])])
        raise ValueError(f"q0 violates the supports or driven nodes at coordinate {i}: q0[{i}] = {q0[i]:.9g}, "
                         f"required {q[i]:.9g} (at t = {t0:g})")
    if v0 is None:
        zd = np.zeros(sys.nz)
        v = sys.expand(zd, cd)
    else:
        zd = sys.coordinates(v0)
        v = sys.expand(zd, cd)
        vscale = max(float(np.max(np.abs(v0))) if v0.size else 0.0, 1e-300)
        bad = np.flatnonzero(np.abs(v - v0) > 1e-8 * vscale)
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"v0 violates the supports or driven nodes at coordinate {i}: v0[{i}] = {v0[i]:.9g}, "
                             f"required {v[i]:.9g}")
    g, G = sys.constraints(q)
    if sys.m and np.max(np.abs(g)) > 1e-8 * qscale:
        raise ValueError(f"q0 violates the joints: max |g| = {np.max(np.abs(g)):.3e}")
    if sys.m and np.max(np.abs(G @ v)) > 1e-8 * max(float(np.max(np.abs(v))), 1e-300):
        raise ValueError(f"v0 violates the joints at velocity level: max |G v| = {np.max(np.abs(G @ v)):.3e}")
    U, dU, _ = sys.model.internal(q, 1)
    Q, Qo, _ = sys.external(q, False)
    fd, _, _ = sys.damping_force(q, v, False)
    rhs = sys.reduce_vector(Q - dU - fd - sys.M @ cdd)
    lam = np.zeros(sys.m)
    if sys.m:
        Gz = (G @ sys.T).tocsr()
        S = sp.bmat([[sys.Mz, Gz.T], [Gz, None]], format="csc")
        x = spla.splu(S).solve(np.concatenate([rhs, -(G @ cdd) - sys.curvature(q, v)]))
        zdd, lam = x[:sys.nz], x[sys.nz:]
    else:
        zdd = mass_lu.solve(rhs) if sys.nz else np.zeros(0)
    acc = sys.expand(zdd, cdd)
    Ff = dU + fd - Q + (G.T @ lam if sys.m else 0.0)
    reaction = sys.Td.T @ (sys.M @ acc + Ff) if d.size else np.zeros(0)
    return State(t0, z, zd, zdd, lam, q, v, acc, U, sys.reduce_vector(Ff), sys.reduce_vector(sys.M @ acc),
                 Q, Qo, fd, reaction, d)


# ---- Newmark family -----------------------------------------------------------------------------------------------
class _Implicit:
    """What the implicit schemes share: the factorization kept per step size (modified Newton) and the step's
    Newton from the constant-acceleration predictor."""

    def __init__(self, sys) -> None:
        self.sys = sys
        self._kept: dict = {}           # step size -> factorization of the iteration matrix (modified Newton)

    def kept_arrays(self) -> dict[str, np.ndarray]:
        """The kept factorization as the arrays it was made of (references, no copies; empty when none): stored
        with a restart point, so that a resumed run takes the very same iterates as the uninterrupted one."""
        for h, F in self._kept.items():
            if getattr(F, "source", None) is not None:
                return {"h": np.float64(h), **F.source}
        return {}

    def restore(self, arrays: dict) -> None:
        """Rebuild the kept factorization from ``kept_arrays`` (a restart point's)."""
        self._kept.clear()
        if "A" not in arrays:
            return
        saddle = (arrays["S_data"], arrays["S_indices"], arrays["S_indptr"]) if "S_data" in arrays else None
        F = factor_iteration(self.sys, np.asarray(arrays["A"]), saddle=saddle)
        self._kept = {float(arrays["h"]): F}

    def _newton(self, assemble, s: State, h: float, settings: NewtonSettings, qscale: float, timing: dict,
                exact: bool = False):
        """``step_newton`` from the constant-acceleration predictor; (z1, lam1, extra, ok, StepInfo). The
        factorization in use at the end is kept for the next step of the same size, unless this step had to
        restart without the one it was handed (then the next step starts fresh: an iteration matrix that went
        stale within one step, as in a fast rotation of a stiff body, would be so again)."""
        z1 = s.z + h * s.zd + 0.5 * h * h * s.zdd
        z1, lam1, extra, ok, norms, F, restarted = step_newton(self.sys, assemble, z1, s.lam, settings, qscale,
                                                               timing, self._kept.get(h), exact)
        self._kept = {h: F} if settings.reuse and ok and F is not None and not restarted else {}
        return z1, lam1, extra, ok, StepInfo(len(norms) - 1, norms)


class NewmarkFamily(_Implicit):
    """Newmark, HHT-alpha and generalized-alpha in one form: Newmark updates of z, z_dot from the true
    accelerations and the alpha-weighted equilibrium; joint forces are weighted like the other forces. The
    members without numerical dissipation (gamma = 1/2) iterate each step to the round-off of the residual, as
    the energy-momentum scheme does (``_StepProblem``: what they conserve they conserve up to that residual)."""

    def __init__(self, sys, integrator: str, rho_inf: float, beta=None, gamma=None) -> None:
        super().__init__(sys)
        self.am, self.af, self.beta, self.gamma = alpha_parameters(integrator, rho_inf, beta, gamma)

    def step(self, s: State, h: float, settings: NewtonSettings, qscale: float, timing: dict):
        sys, am, af, b, gm = self.sys, self.am, self.af, self.beta, self.gamma
        t1 = s.t + h
        c1, cd1, cdd1, d1 = sys.offsets(t1)
        base = s.z + h * s.zd + h * h * (0.5 - b) * s.zdd
        cm = (1.0 - am) / ((1.0 - af) * b * h * h)
        cv = gm / (b * h)
        M = sys.M
        # what does not change within the step, once: the previous step's weighted terms, the driven part of
        # the inertia, and the external force when it does not depend on the state (no point moments)
        prior = am * s.inertia + af * s.F
        prior_scale = norm2(s.F) + norm2(s.inertia)
        inertia_c = sys.reduce_vector(M @ cdd1) if d1.size else None
        loads = None if sys.state_loads else sys.external(s.q, False)
        loads_scale = None if loads is None else norm2(sys.reduce_vector(loads[0]))
        no_damping = np.zeros(sys.n)

        k_acc = 1.0 / (b * h * h)
        zd_base = s.zd + h * (1.0 - gm) * s.zdd

        def assemble(z1, lam1, tangent):
            zdd1 = (z1 - base) * k_acc
            q1 = sys.expand(z1, c1)
            U1, dU1, Kd = sys.model.internal_data(q1, 2 if tangent else 1)
            Q1, Qo1, dQ1 = sys.external(q1, tangent) if loads is None else loads
            Ff = dU1 - Q1
            fd1 = Jq = Jv = None
            if sys.damping:
                fd1, Jq, Jv = sys.damping_force(q1, sys.expand(zd_base + (h * gm) * zdd1, cd1), tangent)
                Ff += fd1
            g1, G1 = sys.constraints(q1)
            if sys.m:
                Ff += G1.T @ lam1
            F1 = sys.reduce_vector(Ff)
            in1 = sys.Mz_csr @ zdd1 if inertia_c is None else sys.Mz_csr @ zdd1 + inertia_c
            r = ((1.0 - am) * in1 + prior + (1.0 - af) * F1) / (1.0 - af)
            fscale = norm2(in1) + norm2(sys.reduce_vector(dU1)) + prior_scale + \
                (norm2(sys.reduce_vector(Q1)) if loads_scale is None else loads_scale)
            A = Bl = Gz = None
            if tangent:
                data = cm * sys.M_data + sys.model_data(Kd)
                if Jq is not None:
                    data = data + Jq
                if Jv is not None:
                    data = data + cv * Jv
                if dQ1 is not None:             # the point moments' load Jacobian, pattern data like the rest
                    data = data - dQ1
                A = sys.iteration_data(data, sys.constraint_hessian(q1, lam1))
                if sys.m:
                    Gz = (G1 @ sys.T).tocsr()
                    Bl = Gz.T
            return r, g1, A, Bl, Gz, fscale, (q1, U1, Ff, F1, in1, Q1, Qo1, fd1)

        # the members without numerical dissipation (gamma = 1/2: the trapezoidal rule, rho_inf = 1) conserve
        # energy on linear problems: to the round-off of the residual, like the energy-momentum scheme
        z1, lam1, extra, ok, info = self._newton(assemble, s, h, settings, qscale, timing,
                                                 exact=self.gamma == 0.5)
        if not ok:
            return None, info
        q1, U1, Ff, F1, in1, Q1, Qo1, fd1 = extra
        zdd1 = (z1 - base) * k_acc
        zd1 = zd_base + (h * gm) * zdd1
        v1, acc1 = sys.expand(zd1, cd1), sys.expand(zdd1, cdd1)
        fd1 = no_damping if fd1 is None else fd1
        reaction = sys.Td.T @ (M @ acc1 + Ff) if d1.size else np.zeros(0)
        dq = q1 - s.q
        info.dW_ext = 0.5 * float((s.Q_other + Qo1) @ dq) + 0.5 * float((s.reaction + reaction) @ (d1 - s.d))
        info.dW_diss = 0.5 * float((s.f_damp + fd1) @ dq)
        return State(t1, z1, zd1, zdd1, lam1, q1, v1, acc1, U1, F1, in1, Q1, Qo1, fd1, reaction, d1), info


# ---- energy-momentum --------------------------------------------------------------------------------------------
class EnergyMomentum(_Implicit):
    """Implicit midpoint with a discrete gradient of the strain energy:
    M (v1 - v0)/h + dU(q0, q1) + f_damp(q_mid, v_mid) - (Q(q0) + Q(q1))/2 + G_avg^T lam = 0, (q1 - q0)/h = (v0 + v1)/2.

    ``discrete_gradient="gram"`` (continuum model): dU = Kg(g_mid) Q_mid per element, exact for the energy
    (U1 - U0 = dU . (q1 - q0)) and for angular momentum. ``"average"``: the averaged vector field
    int_0^1 dU/dq(q0 + s (q1 - q0)) ds with 3-point Gauss, exact in energy for the quartic continuum energy, not
    exactly momentum-conserving (any elastic model; three tangent assemblies per iteration).

    Where the scheme is exact (the Gram form; the average on the quartic continuum energy of beams with sections)
    each step iterates to the round-off of its residual (``_StepProblem``: the balances are off by linear
    functionals of it); elsewhere (the average on the structural or cable energies, not exact anyway) the
    tolerance tests end the step."""

    def __init__(self, sys, discrete_gradient: str = "gram") -> None:
        if discrete_gradient not in ("gram", "average"):
            raise ValueError(f"discrete_gradient must be 'gram' or 'average', got {discrete_gradient!r}")
        if discrete_gradient == "gram" and sys.gram is None:
            raise ValueError("discrete_gradient='gram' needs the continuum energy; use 'average'")
        super().__init__(sys)
        self.kind = discrete_gradient
        model = sys.model
        self.exact = discrete_gradient == "gram" or (
            model.elastic == "continuum" and all(b.family.has_section for b in model.beams))

    def _gradient(self, q0, q1, tangent, start=None):
        if self.kind == "gram":
            return self.sys.gram.discrete_gradient(q0, q1, tangent, data=True, start=start)
        dq = q1 - q0
        dU, J = np.zeros_like(q0), None
        for s, w in zip(*gauss3()):
            _, g, K = self.sys.model.internal_data(q0 + s * dq, 2 if tangent else 1)
            dU += w * g
            if tangent:
                J = (w * s) * K if J is None else J + (w * s) * K
        return self.sys.model.internal(q1, 0)[0], dU, J

    def step(self, s: State, h: float, settings: NewtonSettings, qscale: float, timing: dict):
        sys, M = self.sys, self.sys.M
        t1 = s.t + h
        c1, cd1, cdd1, d1 = sys.offsets(t1)
        # once per step: the driven part of the inertia and, without point moments, the averaged external force
        driven = bool(d1.size)
        loads = None if sys.state_loads else sys.external(s.q, False)
        avg = None if loads is None else 0.5 * (s.Q + loads[0])
        avg_z = None if avg is None else sys.reduce_vector(avg)
        avg_scale = None if avg_z is None else norm2(avg_z)
        start = self.sys.gram.start(s.q) if self.kind == "gram" else None      # the Gram terms of q0

        def assemble(z1, lam1, tangent):
            q1 = sys.expand(z1, c1)
            zd1 = 2.0 * (z1 - s.z) / h - s.zd
            U1, dU, J = self._gradient(s.q, q1, tangent, start)
            Q1, Qo1, dQ1 = sys.external(q1, tangent) if loads is None else loads
            Qa = 0.5 * (s.Q + Q1) if avg is None else avg
            if not driven:              # no driven coordinates: T^T M (v1 - v0) = M_z (zd1 - zd0)
                inertia = None
                in_z = sys.Mz_csr @ ((zd1 - s.zd) / h)
            else:
                inertia = M @ ((sys.expand(zd1, cd1) - s.v) / h)
                in_z = sys.reduce_vector(inertia)
            dU_z = sys.reduce_vector(dU)
            Qa_z = sys.reduce_vector(Qa) if avg_z is None else avg_z
            r = in_z + dU_z - Qa_z
            fd = Jq = Jv = None
            if sys.damping:
                fd, Jq, Jv = sys.damping_force(0.5 * (s.q + q1), (q1 - s.q) / h, tangent)
                r += sys.reduce_vector(fd)
            g1, G1 = sys.constraints(q1)
            Ga, Ha = sys.averaged_constraints(s.q, q1, lam1) if sys.m else (None, None)
            if sys.m:
                r += sys.reduce_vector(Ga.T @ lam1)
            fscale = norm2(in_z) + norm2(dU_z) + (norm2(Qa_z) if avg_scale is None else avg_scale)
            A = Bl = Gz = None
            if tangent:
                Jd = sys.model_data(J)    # model-pattern data (the Gram form and the averaged tangent)
                data = (2.0 / (h * h)) * sys.M_data + (Jd if Jd is not None else 0.0)
                if Jq is not None:
                    data = data + 0.5 * Jq
                if Jv is not None:
                    data = data + Jv / h
                if dQ1 is not None:             # the point moments' load Jacobian, pattern data like the rest
                    data = data - 0.5 * dQ1
                A = sys.iteration_data(data, Ha)
                if sys.m:
                    Gz = (G1 @ sys.T).tocsr()
                    Bl = (Ga @ sys.T).tocsr().T
            return r, g1, A, Bl, Gz, fscale, (zd1, q1, U1, dU, Qa, Q1, Qo1, fd, inertia, Ga, r)

        z1, lam1, extra, ok, info = self._newton(assemble, s, h, settings, qscale, timing, exact=self.exact)
        if not ok:
            return None, info
        zd1, q1, U1, dU, Qa, Q1, Qo1, fd, inertia, Ga, r1 = extra
        v1 = sys.expand(zd1, cd1)
        if inertia is None:
            inertia = M @ ((v1 - s.v) / h)
        fd = np.zeros(sys.n) if fd is None else fd
        Ff = inertia + dU + fd - Qa + (Ga.T @ lam1 if sys.m else 0.0)
        dq = q1 - s.q
        reaction = sys.Td.T @ Ff if d1.size else np.zeros(0)
        info.dW_ext = 0.5 * float((s.Q_other + Qo1) @ dq) + float(reaction @ (d1 - s.d))
        info.dW_diss = float(fd @ dq)
        zdd1 = (zd1 - s.zd) / h
        acc1 = (v1 - s.v) / h
        return State(t1, z1, zd1, zdd1, lam1, q1, v1, acc1, U1, sys.reduce_vector(Ff), sys.reduce_vector(M @ acc1),
                     Q1, Qo1, fd, reaction, d1), info


# ---- explicit ---------------------------------------------------------------------------------------------------
class CentralDifference:
    """Explicit central differences (velocity form): z_dot_{n+1/2} = z_dot_n + h/2 a_n, z_{n+1} = z_n + h z_dot_{n+1/2},
    M_z a_{n+1} = T^T (Q - dU - f_damp(q_{n+1}, v_{n+1/2}) - M c_ddot), z_dot_{n+1} = z_dot_{n+1/2} + h/2 a_{n+1}.
    The reduced mass matrix is factorized once. Stable for h <= 2 / omega_max (undamped)."""

    def __init__(self, sys, mass_lu) -> None:
        if sys.m:
            raise ValueError("the explicit scheme does not take joints (Lagrange multipliers); use supports "
                             "(condensation) or an implicit integrator")
        self.sys, self.lu = sys, mass_lu

    def kept_arrays(self) -> dict[str, np.ndarray]:
        return {}

    def restore(self, arrays: dict) -> None:
        """Nothing to restore."""

    def step(self, s: State, h: float, settings: NewtonSettings, qscale: float, timing: dict):
        sys, M = self.sys, self.sys.M
        t1 = s.t + h
        c1, cd1, cdd1, d1 = sys.offsets(t1)
        zd_half = s.zd + 0.5 * h * s.zdd
        z1 = s.z + h * zd_half
        q1 = sys.expand(z1, c1)
        with _Timer(timing, "assembly"):
            U1, dU1, _ = sys.model.internal(q1, 1)
            Q1, Qo1, _ = sys.external(q1, False)
            fd1, _, _ = sys.damping_force(q1, sys.expand(zd_half, cd1), False)
            rhs = sys.reduce_vector(Q1 - dU1 - fd1 - M @ cdd1)
        with _Timer(timing, "solve"):
            zdd1 = self.lu.solve(rhs)
        zd1 = zd_half + 0.5 * h * zdd1
        v1, acc1 = sys.expand(zd1, cd1), sys.expand(zdd1, cdd1)
        Ff = dU1 + fd1 - Q1
        reaction = sys.Td.T @ (M @ acc1 + Ff) if d1.size else np.zeros(0)
        info = StepInfo(0, [float(np.linalg.norm(rhs))])
        if not np.all(np.isfinite(zdd1)):
            return None, info
        dq = q1 - s.q
        info.dW_ext = 0.5 * float((s.Q_other + Qo1) @ dq) + 0.5 * float((s.reaction + reaction) @ (d1 - s.d))
        info.dW_diss = 0.5 * float((s.f_damp + fd1) @ dq)
        return State(t1, z1, zd1, zdd1, s.lam, q1, v1, acc1, U1, sys.reduce_vector(Ff), sys.reduce_vector(M @ acc1),
                     Q1, Qo1, fd1, reaction, d1), info
