"""Static equilibrium: Newton's method with load stepping, step cut-back and line search, and the
linear solve about the reference configuration."""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np


from ..fe.assembly import FailedFactorization, Factorization, SingularMatrix
from ..errors import SolverError  # noqa: F401  (re-exported: ancf_fem.solvers.static.SolverError)
from .newton import Evaluation, NewtonSettings, Problem, newton, norm2
from .predictor import PathPredictor, Prediction
from ..io.progress import Bar
from ..validate import finite_positive, integer_at_least


@dataclass
class StaticResult:
    """Converged static state and how it was reached."""

    model: object
    state: np.ndarray
    load_factors: list[float] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    history: list[dict] = field(default_factory=list)
    #: limit and bifurcation points crossed (ancf_fem.solvers.critical.CriticalPoint), when monitored
    critical_points: list = field(default_factory=list)
    _forces: object = field(default=None, init=False, repr=False, compare=False)

    def position(self, beam, where, y: float = 0.0, z: float = 0.0) -> np.ndarray:
        """Position (3,) of a material point in the final state."""
        return self.model.position(self.state, beam, where, y, z)

    def displacement(self, beam, where) -> np.ndarray:
        return self.position(beam, where) - self.model.position(self.model.reference_state(), beam, where)

    def write_path(self, directory, stem: str = "path", per_element: int = 8):
        """The load path as ``stem.pvd`` with a .vtu frame per converged step (``output.write_path``)."""
        from ..io.output import write_path
        return write_path(self.model, self.states, self.load_factors, directory, stem, per_element)

    @property
    def iterations(self) -> int:
        return sum(h["iterations"] for h in self.history if h["converged"])

    def section_forces(self, beam, s=None, method: str = "stress"):
        """Section forces N, Q2, Q3, T, M2, M3 of a beam in the final state (``ancf_fem.post.resultants``); the
        nodal method balances the loads at the final load factor."""
        lam = self.load_factors[-1] if self.load_factors else 0.0
        return self.resultants().section_forces(beam, s, method, lam)

    def resultants(self):
        """The section forces of the final state, each value computed once however often it is asked for
        (``ancf_fem.post.resultants.Resultants``; section_forces and stress read it)."""
        from ..post.resultants import of_state
        self._forces = of_state(self.model, self.state, self._forces)
        return self._forces

    def stress(self, beam, s=None, points: int = 32, method: str = "stress"):
        """Fibre stresses on the surface of a beam in the final state (``ancf_fem.post.fibre_stress``)."""
        from ..post.fibre_stress import fibre_stresses
        return fibre_stresses(self.section_forces(beam, s, method), self.model.beam(beam).section, points)

    @property
    def iterations_per_step(self) -> list[int]:
        """Newton iterations (linear solves) of every converged load step, in order."""
        return [int(h["iterations"]) for h in self.history if h["converged"]]

    @property
    def mean_iterations(self) -> float:
        """Mean Newton iterations per converged load step (0 without steps)."""
        its = self.iterations_per_step
        return float(np.mean(its)) if its else 0.0


@dataclass(frozen=True)
class LoadStepping:
    """Load-step control of ``solve_static``. A step that fails is cut by ``cut`` (down to ``min_step``, then
    SolverError); after a step converged in at most ``grow_below`` iterations the step grows by ``growth``, up to
    ``max_step`` (None: 1 / load_steps, the user's step; a larger value lets easy paths take fewer, longer steps).

    ``stay_on_branch``: a step whose converged tangent has a determinant of the other sign than the last converged
    state's is refused and cut like a failed one. Under load control the path cannot pass a critical point (the
    tangent would be singular there), so a sign change means Newton jumped to another, unstable branch (e.g. the
    near-straight equilibrium of an imperfect column above its buckling load) rather than following the path, unless
    a bifurcation of the path itself is located inside the step (by the path monitor; with monitoring off by one
    built for that step alone): then the step is kept, as a perfect column's straight path past its buckling load.
    A step refused down to ``min_step`` raises SolverError saying so. Only for models under dead loads (a
    symmetric tangent); moments carry a non-symmetric load stiffness.

    ``predictor``: start each step after the first at the path extrapolated from the converged states
    (``ancf_fem.solvers.predictor``: the tangent from the factorization the last step ended with, a
    back-substitution instead of Newton's first tangent and factorization, and the curvature from the state before);
    a step that fails, jumps branch or goes against the predicted start (``Prediction.missed``) is
    solved again from the converged state before it is cut. False: every step starts at the converged state."""

    cut: float = 0.5
    growth: float = 2.0
    grow_below: int = 4
    min_step: float = 1e-5
    max_step: float | None = None
    stay_on_branch: bool = True
    predictor: bool = True


class Equilibrium:
    """The reduced equilibrium of a model, T^T (dU/dq - lam Q_ext(q)) with q = cond.expand(z, lam), and its
    tangent T^T (K - lam dQ_ext/dq (+ the mixed correction)) T, factorized by the model's linear solver."""

    def __init__(self, model, cond, settings: NewtonSettings) -> None:
        self.model, self.cond, self.settings = model, cond, settings
        self.red = model.reduction()
        self.solver = model.linear_solver()
        self._memo = None
        #: residuals evaluate the tangent as well (kept for the same state): on while a path monitor watches the
        #: tangent at every converged state, where Newton's last evaluation is a residual alone (its probe)
        self.keep_tangents = False
        # dead loads: a symmetric tangent, factorized by the banded Cholesky where it is positive definite
        self._symmetric = not model.has_moments
        # dead loads only: Q_ext and T^T Q_ext are constants of the solve, taken once (read-only)
        self._dead = None
        if self._symmetric:
            f = model.dead_load().copy()
            fr = self.red.vector(f)
            f.flags.writeable = fr.flags.writeable = False
            self._dead = (f, fr, norm2(fr))

    @property
    def dead_load_norm(self) -> float | None:
        """|T^T Q_ext| where the loads are all dead (a constant of the solve), else None."""
        return self._dead[2] if self._dead is not None else None

    def internal_data(self, q, order: int):
        """model.internal_data(q, order), the last second-order evaluation kept (read-only) for the same q: the
        path monitor's tangent at a converged state is the one the next load step's first iteration needs (dead
        loads and no prescribed ramp give the same q), so monitoring adds no kernel evaluation there; a residual
        at a state whose tangent was just evaluated reads it too."""
        key = q.tobytes()
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]              # (a first-order request reads U and dU/dq of it)
        if order < 2 and not (self.keep_tangents and order == 1):
            return self.model.internal_data(q, order)
        order = 2
        out = self.model.internal_data(q, order)
        for a in out[1:]:
            a.flags.writeable = False
        self._memo = (key, out)
        return out

    def residual(self, z, lam, tangent: bool, step=None):
        """(q, reduced residual r, reduced load T^T Q_ext, reduced tangent data or None)."""
        m, cond, red = self.model, self.cond, self.red
        q = cond.expand(z, lam)
        mixed = None
        if tangent and self.settings.mixed and step is not None:
            if isinstance(step, Prediction):        # a predicted start: the stresses of its tangent part
                mixed = m.mixed_data(q, cond.lift(step.stress_increment), base=cond.expand(step.base, lam))
            else:
                mixed = m.mixed_data(q, cond.lift(step))
        _, dU, data = mixed if mixed is not None else self.internal_data(q, 2 if tangent else 1)
        if self._dead is not None:
            f, fr, _ = self._dead
            r = red.vector(dU - lam * f)
            return (q, r, fr, red.data(data)) if tangent else (q, r, fr, None)
        # the load stiffness as data on the element pattern (None without state-dependent loads)
        f, J = m.external_data(q) if tangent else (m.external_force(q), None)
        r, fr = red.vector(dU - lam * f), red.vector(f)
        if not tangent:
            return q, r, fr, None
        if J is not None:
            data = data - lam * J
        return q, r, fr, red.data(data)

    def tangent_data(self, z, lam: float) -> np.ndarray:
        """The reduced exact tangent T^T (K - lam dQ_ext/dq) T at (z, lam) as data on the reduced pattern: what
        ``residual(z, lam, True)[3]`` gives, without the residual vectors under dead loads (the path monitor's
        inertia test reads the matrix alone)."""
        if self._dead is None:
            return self.residual(z, lam, True)[3]
        return self.red.data(self.internal_data(self.cond.expand(z, lam), 2)[2])

    def floor_scale(self, q, data) -> float:
        """|A|_inf |q|_max of the reduced matrix with ``data`` at state q (Newton's round-off floor is eps times it)."""
        rowsum = np.bincount(self.red.rows, weights=np.abs(data), minlength=self.red.nz)
        return float(rowsum.max() if rowsum.size else 0.0) * float(np.abs(q).max())

    def factor(self, q, data):
        """(the factorization of the reduced matrix ``data``, or a FailedFactorization; ``floor_scale``)."""
        return self.factor_only(data), self.floor_scale(q, data)

    def factor_only(self, data):
        """The factorization of the reduced matrix ``data`` (a FailedFactorization on a zero pivot)."""
        try:
            return self.solver.factor(data, symmetric=self._symmetric)
        except SingularMatrix as exc:
            return FailedFactorization(str(exc))


class LoadStep(Problem):
    """Newton at a fixed load factor: x = z."""

    def __init__(self, eq: Equilibrium, lam: float, first: float | None = None) -> None:
        self.eq, self.lam = eq, lam
        self.first = first              # the residual norm the step starts from (its force scale)
        self._floor = False             # Newton has the round-off floor's scale (it reads the first one only)

    def evaluate(self, z, tangent, step):
        q, r, fr, data = self.eq.residual(z, self.lam, tangent, step)
        rn = norm2(r)
        if self.first is None:
            self.first = rn
        fn = self.eq.dead_load_norm
        scale = max(self.lam * (norm2(fr) if fn is None else fn), self.first, 1e-300)
        if not tangent:
            return Evaluation(r, rn, scale)
        if self._floor:
            return Evaluation(r, rn, scale, self.eq.factor_only(data), 0.0)
        F, fs = self.eq.factor(q, data)
        self._floor = fs > 0.0
        return Evaluation(r, rn, scale, F, fs)

    def residual_norm(self, z):
        return norm2(self.eq.residual(z, self.lam, False)[1])


def _newton(eq: Equilibrium, z: np.ndarray, lam: float, settings: NewtonSettings, qscale: float):
    """Newton iterations at a fixed load factor from z; returns (z, converged, residual norms)."""
    res = _solve_step(eq, z, lam, settings, qscale)
    return res.x, res.converged, res.residuals


def _solve_step(eq: Equilibrium, z: np.ndarray, lam: float, settings: NewtonSettings, qscale: float,
                prediction: Prediction | None = None):
    if prediction is None:
        return newton(LoadStep(eq, lam), z, settings, qscale)
    return newton(LoadStep(eq, lam, prediction.start_norm), prediction.z, settings, qscale, increment=prediction)


def _det_sign(F) -> int:
    return F.det_sign() if isinstance(F, Factorization) else 0


@lru_cache(maxsize=16)
def _settings(tol: float, xtol: float, max_iter: int, line_search: bool) -> NewtonSettings:
    """The NewtonSettings of solve_static's keyword shortcuts (frozen: one instance per combination, built once)."""
    return NewtonSettings(tol=tol, xtol=xtol, max_iter=max_iter, line_search=line_search)


@lru_cache(maxsize=16)
def _stepping(min_step: float) -> LoadStepping:
    """The LoadStepping of solve_static's ``min_step`` shortcut (frozen, built once per value)."""
    return LoadStepping(min_step=min_step)


def solve_static(model, load_steps: int = 10, *, tol: float = 1e-8, max_iter: int = 30,
                 line_search: bool = True, min_step: float = 1e-5, verbose: bool = False,
                 q_start: np.ndarray | None = None, stream=None, progress=False, xtol: float = 1e-8,
                 settings: NewtonSettings | None = None, stepping: LoadStepping | None = None,
                 critical="auto", branch_switch: float | None = None, critical_settings=None) -> StaticResult:
    """Equilibrium dU/dq = lam Q_ext(q) for lam from 0 to 1 in ``load_steps`` equal steps (prescribed
    coordinates ramp with lam). A step that fails is cut in half, down to ``min_step``; then
    SolverError is raised with the history. Convergence: |r| <= tol * |lam Q_ext| (and the scale of
    the first residual of the step) together with a small increment (max |dz| <= xtol, or the energy test of
    ``NewtonSettings``). ``settings`` (NewtonSettings) and ``stepping`` (LoadStepping) replace the policy
    wholesale; the keywords above are shortcuts for their common fields. Each load step starts from the last
    converged state moved along the extrapolated path (``ancf_fem.solvers.predictor``, ``LoadStepping.predictor``:
    the tangent K^-1 Q_ext from the factorization the last step ended with, and the curvature from the state before)
    and iterates with the mixed-integration-point tangent (``Model.mixed_data``). ``verbose``: a
    line per step to ``stream`` (stdout); ``progress``: a bar over the load factor (``progress.Bar``: True, or a
    stream).

    ``critical``: watch the tangent's inertia and locate every limit or bifurcation point crossed
    (``ancf_fem.solvers.critical``; True, False or "auto": on up to ``critical.AUTO_LIMIT`` free coordinates);
    they are in ``result.critical_points``. With it, a step across which the determinant changes sign is kept
    when a bifurcation of the path is located inside it (the fundamental path continues through a bifurcation;
    only a jump to another branch is refused). ``branch_switch``: after the first bifurcation continue on the
    buckled branch, its mode added with this amplitude (a fraction of the model size). ``critical_settings``
    (``af.CriticalSettings``): the location and branch-switch policy."""
    integer_at_least("load_steps", load_steps, 1)
    finite_positive("tol", tol)
    integer_at_least("max_iter", max_iter, 1)
    finite_positive("min_step", min_step)
    model.check_supported()
    if settings is None:
        settings = _settings(float(tol), float(xtol), int(max_iter), bool(line_search))
    if stepping is None:
        stepping = _stepping(float(min_step))
    out = stream if stream is not None else sys.stdout
    cond = model.condensation()
    if q_start is None:
        q = model.reference_state()
    else:
        q = model.check_state(q_start, "q_start").copy()
        # prescribed coordinates ramp from the start state's values, not from the reference
        cond = cond.starting_from(q)
    if settings.monotonicity is None and cond.ramps:
        # Newton's monotonicity test hands a step back to be cut; a cut shortens a load path, but a prescribed ramp
        # interpolates coordinates linearly, so a cut step of a prescribed rotation ends at a chord (a shrunk,
        # strained root), not part way along the motion (measured: the 30 degree spins of tests/hard, cut down to
        # min_step, fail there; uncut they converge in 38 iterations)
        settings = replace(settings, monotonicity=False)
    eq = Equilibrium(model, cond, settings)
    z = cond.reduce(q).copy()
    base = 1.0 / load_steps
    top = base if stepping.max_step is None else max(float(stepping.max_step), base)
    lam, dlam = 0.0, base
    res = StaticResult(model, q.copy())
    qscale = max(1.0, float(np.abs(q if q_start is None else model.reference_state()).max()))
    # the sign test needs a symmetric tangent (its determinant's sign then counts negative eigenvalues): dead loads
    # only; a moment's load stiffness is not symmetric and turns the sign without any loss of stability
    check = stepping.stay_on_branch and not model.has_moments
    monitor = _monitor(model, cond, critical, branch_switch, z, eq=eq, settings=critical_settings)
    sign = 0
    if check:
        # the monitor's inertia at the start gives the sign, (-1)^(negative eigenvalues), without a factorization
        count = monitor.count() if monitor is not None else None
        sign = (-1) ** count if count is not None else _det_sign(eq.factor(q, eq.residual(z, 0.0, True)[3])[0])
    bar = Bar(progress, 1.0, "static", "load")
    predictor = PathPredictor(stepping.predictor)
    predictor.record(z, lam, None)
    while lam < 1.0 - 1e-14:
        target = min(1.0, lam + dlam)
        pred = predictor.predict(eq, z, lam, target)
        for start in ((pred, None) if pred is not None else (None,)):
            # a step that fails from the predicted start is solved again from the converged state before it is cut
            step = _solve_step(eq, z.copy(), target, settings, qscale, start)
            zt, ok, norms = step.x, step.converged, step.residuals
            it = len(norms) - 1
            entry = {"load_factor": target, "iterations": len(norms) - 1, "residuals": norms, "converged": ok,
                     "factorizations": step.factorizations, "predictor": start is not None, "reason": step.reason}
            jumped = False
            if not ok and start is not None:
                entry["note"] = "not converged from the predicted start: again from the converged state"
            elif ok and start is not None and start.missed(zt, z):
                ok = entry["converged"] = False
                entry["note"] = ("converged against the direction of the predicted start (another branch): again "
                                 "from the converged state")
            if ok and sign:
                s_new = _det_sign(step.factorization)
                jumped = s_new != 0 and s_new != sign
                if jumped:
                    on_path, points = _crossed_on_path(monitor, model, cond, eq, critical_settings, z, lam, zt,
                                                       target)
                    if on_path:
                        jumped, sign = False, s_new          # a bifurcation of the path lies inside the step
                        if monitor is None and points:
                            entry["note"] = (f"passed a bifurcation of the path at load factor "
                                             f"{points[0].load_factor:.6g} (located; not reported with "
                                             "critical=False): the states beyond it are on the unstable fundamental "
                                             "path")
                if jumped:
                    ok = entry["converged"] = False
                    entry["note"] = "converged on another branch (the tangent's determinant changed sign)" + \
                        (": again from the converged state" if start is not None else ": step cut")
            res.history.append(entry)
            if ok:
                break
        if verbose:
            why = "" if ok else ("  (jumped to another branch, cutting step)" if jumped else
                                 f"  ({entry['reason']}; cutting step)")
            bar.write(f"  load {target:8.4f}  iterations {entry['iterations']:3d}  |r| {norms[-1]:.3e}{why}", out)
        if ok:
            z, lam = zt, target
            if monitor is not None:
                # the determinant's sign (moments) from the factorization Newton ended on: the (mixed) tangent at
                # the iterate before the last, converged correction, which differs from the converged state's by
                # the size of the last corrections: its sign differs only at a crossing to that order. Not with
                # modified Newton (reuse): its matrix may be many iterations old, from the step's start
                z = monitor.after_step(z, lam, None if settings.reuse else step.factorization)
                if check and monitor.switched_at(lam):
                    count = monitor.count()          # the inertia at the switched state
                    sign = (-1) ** count if count is not None else \
                        _det_sign(eq.factor(cond.expand(z, lam), eq.residual(z, lam, True)[3])[0])
            # a switched branch has no factorization of its own yet: the next step starts at its state
            predictor.record(z, lam, step.factorization if z is zt else None)
            bar.update_to(lam, f"{entry['iterations']} iterations")
            res.load_factors.append(lam)
            res.states.append(cond.expand(z, lam))
            if it <= stepping.grow_below and dlam < top:
                dlam = min(stepping.growth * dlam, top)
        else:
            dlam *= stepping.cut
            if dlam < stepping.min_step:
                bar.close()
                if jumped:
                    raise SolverError(
                        f"static solve stopped at load factor {lam:.6g}: the load step to {target:.6g} (step "
                        f"{dlam / stepping.cut:.3g} after cut-backs) converged ({len(norms) - 1} iterations, residual "
                        f"{norms[-1]:.3e}) on another branch: the tangent's determinant changed sign and no critical "
                        "point of the path was located inside the step (LoadStepping.stay_on_branch refuses such "
                        "states; stay_on_branch=False accepts them, solve_arclength follows the path through a "
                        "limit point)", res.history, cond.expand(z, lam))
                raise SolverError(
                    f"static solve failed at load factor {target:.6g} (step {dlam / stepping.cut:.3g} after "
                    f"cut-backs): {len(norms) - 1} iterations, residual {norms[-1]:.3e} ({entry['reason']})", res.history,
                    cond.expand(z, lam))
    bar.close()
    res.state = cond.expand(z, 1.0)
    res.critical_points = monitor.points if monitor is not None else []
    if verbose and res.history:
        its = res.iterations_per_step
        bar.write(f"  iterations per load step: {' '.join(map(str, its))} (mean {res.mean_iterations:.2f})", out)
    return res


def _crossed_on_path(monitor, model, cond, eq, settings, z0, lam0, z1, lam1):
    """Whether the path itself crossed a critical point between the converged (z0, lam0) and (z1, lam1) (a
    bifurcation located there, or a cable's spin turning), not a jump to another branch (or a location that failed),
    and the points located. With monitoring off (``critical=False``, or "auto" above its size
    limit) a monitor is built for this step alone, only where the determinant's sign changed: the perfect column
    loaded past its buckling load then stays on its (unstable) fundamental path, as a plain load-controlled Newton
    solve does, instead of being refused as a jump."""
    from . import critical as crit

    if monitor is None:
        monitor = crit.PathMonitor(model, cond, settings=settings, equilibrium=eq)
        monitor.start(z0, lam0)
    if not monitor.crossed_on_path(z1, lam1):
        return False, []
    return True, monitor.pending_points()


def _monitor(model, cond, critical, branch_switch, z, lam: float = 0.0, stop_after=None, eq=None, settings=None):
    """The path monitor of ancf_fem.solvers.critical, started at (z, lam), or None when monitoring is off. ``eq``: the
    solve's Equilibrium, whose assembly and linear solver give the monitor the determinant's sign cheaply."""
    from . import critical as crit

    if not crit.check_option(critical, cond.free.size):
        if branch_switch is not None:
            raise ValueError("branch_switch needs critical-point monitoring: pass critical=True")
        return None
    monitor = crit.PathMonitor(model, cond, settings=settings, branch_switch=branch_switch, stop_after=stop_after,
                               equilibrium=eq)
    if eq is not None:
        # the monitor reads the tangent at each converged state, which Newton's final probe evaluates as a residual
        # alone: evaluated there with the residual, and kept, it costs no second kernel pass
        eq.keep_tangents = True
    monitor.start(z, lam)
    return monitor


def solve_linear(model) -> StaticResult:
    """Linear static solve about the reference configuration: K0 dq = Q_ext (small loads)."""
    model.check_supported()
    cond = model.condensation()
    eq = Equilibrium(model, cond, NewtonSettings())
    q0 = model.reference_state()
    z0 = cond.reduce(q0)
    q, r, _, data = eq.residual(z0, 1.0, True)
    dz = eq.factor(q, data)[0].solve(-r)
    res = StaticResult(model, cond.expand(z0 + dz, 1.0), [1.0])
    res.states.append(res.state)
    res.history.append({"load_factor": 1.0, "iterations": 1, "residuals": [float(np.linalg.norm(r))], "converged": True})
    return res


class _NoRoot(ValueError):
    """The arc-length constraint has no real root along the corrections (the step is too long)."""


class _ArcCorrector(Problem):
    """Crisfield's cylindrical arc-length corrector from the converged (z, lam): x = (Dz, Dlam); each correction
    solves K dr = -r, K df = Q_ext with one factorization and picks the root x of |Dz + dr + x df|^2 = ds^2 that
    keeps the increment closest to the previous one."""

    def __init__(self, eq: Equilibrium, z, lam, ds) -> None:
        self.eq, self.z, self.lam, self.ds = eq, z, lam, ds

    def evaluate(self, x, tangent, step):
        Dz, Dlam = x[:-1], float(x[-1])
        q, r, fr, data = self.eq.residual(self.z + Dz, self.lam + Dlam, tangent)
        scale = max(abs(self.lam + Dlam) * float(np.linalg.norm(fr)), 1e-300)
        F, fs = self.eq.factor(q, data) if tangent else (None, 0.0)
        return Evaluation(r, float(np.linalg.norm(r)), scale, F, fs, extra=fr)

    def correction(self, x, ev, F):
        Dz = x[:-1]
        dr, df = F.solve(-ev.r), F.solve(ev.extra)
        a = df @ df
        b = 2.0 * df @ (Dz + dr)
        c = (Dz + dr) @ (Dz + dr) - self.ds * self.ds
        disc = b * b - 4.0 * a * c
        if disc < 0.0:
            raise _NoRoot("no real root of the arc-length constraint")
        roots = [(-b + sgn * math.sqrt(disc)) / (2.0 * a) for sgn in (1.0, -1.0)]
        t = max(roots, key=lambda t: (Dz + dr + t * df) @ Dz)
        return np.concatenate([dr + t * df, [t]])

    def size(self, dx):
        return 0.0                      # the corrector stops on the residual alone


def _arc_newton(eq, z, lam, Dz, Dlam, ds, settings, qscale):
    """The corrector from the predictor (Dz, Dlam): (Dz, Dlam, converged, residual norms, predictor data) where the
    predictor data (T^T Q_ext, factorization) is the tangent at the converged state when the last evaluation was
    there (the corrector evaluates the tangent at every iterate), for the next step's predictor; else None."""
    res = newton(_ArcCorrector(eq, z, lam, ds), np.concatenate([Dz, [Dlam]]), settings, qscale)
    here = res.reason == "converged" and res.factorization is not None and res.extra is not None
    return res.x[:-1], float(res.x[-1]), res.converged, res.residuals, (res.extra, res.factorization) if here else None


def solve_arclength(model, arc_length: float | None = None, *, max_steps: int = 100, lam_max: float = 1.0,
                    tol: float = 1e-8, max_iter: int = 25, target_iter: int = 6, verbose: bool = False,
                    stream=None, progress=False, settings: NewtonSettings | None = None, critical="auto",
                    branch_switch: float | None = None, stop_after: int | None = None,
                    critical_settings=None) -> StaticResult:
    """Follow the equilibrium path through limit points with Crisfield's cylindrical arc-length method:
    unknowns (z, lam) with |dz| = arc_length per step on the free coordinates (load control is lost at a
    limit point, so lam may decrease). Stops when lam reaches ``lam_max`` or after ``max_steps``; the
    step length adapts to the iteration count. Prescribed coordinates must be at their reference values
    (the path parameter is the load factor of the model's loads). The corrector runs in the library's Newton
    loop (``ancf_fem.solvers.newton``) and converges on the residual alone; ``settings`` replaces its policy.
    ``verbose``: a line per step to ``stream`` (stdout); ``progress``: a bar over the steps (``progress.Bar``: True,
    or a stream). ``critical``, ``branch_switch``, ``critical_settings``: as in ``solve_static`` (critical points
    in ``result.critical_points``); ``stop_after``: stop once this many critical points are located."""
    integer_at_least("max_iter", max_iter, 1)
    model.check_supported()
    cond = model.condensation()
    if np.any(cond.target != cond.base):
        raise ValueError("solve_arclength follows load paths: prescribed coordinates must equal their reference values")
    out = stream if stream is not None else sys.stdout
    if settings is None:
        settings = NewtonSettings(tol=float(tol), max_iter=int(max_iter))
    corrector = replace(settings, xtol=math.inf, probe=False, line_search=False, mixed=False)
    eq = Equilibrium(model, cond, settings)
    q = model.reference_state()
    z = cond.reduce(q).copy()
    lam = 0.0
    res = StaticResult(model, q.copy())
    q0, _, fr, data = eq.residual(z, 0.0, True)
    if not np.any(fr):
        raise ValueError("solve_arclength follows the path of the model's loads, and the model has none "
                         "(add force, moment, gravity or line_load)")
    tangent = (fr, eq.factor(q0, data)[0])        # T^T Q_ext and the factorized tangent at (z, lam)
    dz_f = tangent[1].solve(fr)
    ds = float(arc_length) if arc_length is not None else float(np.linalg.norm(dz_f)) * lam_max / 10.0
    if not (math.isfinite(ds) and ds > 0):
        raise ValueError(f"arc_length must be a finite positive number, got {arc_length!r}")
    prev = dz_f / np.linalg.norm(dz_f)
    ds_min = ds * 1e-4
    monitor = _monitor(model, cond, critical, branch_switch, z, stop_after=stop_after, eq=eq,
                       settings=critical_settings)
    qscale = max(1.0, float(np.max(np.abs(q))))
    bar = Bar(progress, max_steps, "arc length", "steps")
    for step in range(max_steps):
        if tangent is None:
            qs, _, fr, data = eq.residual(z, lam, True)
            tangent = (fr, eq.factor(qs, data)[0])
            dz_f = None
        if dz_f is None:
            dz_f = tangent[1].solve(tangent[0])
        sign = 1.0 if dz_f @ prev >= 0.0 else -1.0
        dlam = sign * ds / np.linalg.norm(dz_f)
        Dz, Dlam, ok, norms, there = _arc_newton(eq, z, lam, dlam * dz_f, dlam, ds, corrector, qscale)
        entry = {"load_factor": lam + Dlam, "iterations": len(norms) - 1, "residuals": norms,
                 "converged": ok, "arc_length": ds}
        res.history.append(entry)
        if verbose:
            bar.write(f"  arc step {step:3d}  load {lam + Dlam:9.5f}  iterations {entry['iterations']:3d}  "
                      f"|r| {norms[-1]:.3e}{'' if ok else '  (not converged, halving arc length)'}", out)
        bar.update_to(step + 1, f"load factor {lam + Dlam:.4g}")
        if not ok:
            ds *= 0.5
            if ds < ds_min:
                bar.close()
                raise SolverError(f"arc-length solve failed at load factor {lam:.6g}: arc length {ds * 2:.3g} "
                                  f"did not converge ({len(norms) - 1} iterations, residual {norms[-1]:.3e})",
                                  res.history, cond.expand(z, lam))
            continue
        if lam + Dlam > lam_max and lam < lam_max:
            # land exactly on lam_max: Newton at fixed load from the interpolated state (to the end: no cut of the
            # landing would follow a failure of the monotonicity test)
            t = (lam_max - lam) / Dlam
            landing = replace(settings, line_search=True,
                              monotonicity=False if settings.monotonicity is None else settings.monotonicity)
            zl, okl, nl = _newton(eq, z + t * Dz, lam_max, landing, qscale)
            if okl:
                z, lam = zl, lam_max
                if monitor is not None:
                    z = monitor.after_step(z, lam)
                res.load_factors.append(lam)
                res.states.append(cond.expand(z, lam))
                res.history.append({"load_factor": lam, "iterations": len(nl) - 1, "residuals": nl, "converged": True})
                break
        prev = Dz.copy()
        z, lam = z + Dz, lam + Dlam
        # the corrector's last tangent is the one at the new state: the next predictor's (no refactorization)
        tangent, dz_f = there, None
        if monitor is not None:
            zm = monitor.after_step(z, lam, None if tangent is None else tangent[1])
            if zm is not z:
                prev = zm - (z - Dz)          # switched branch: continue along it
                tangent = None
            z = zm
        res.load_factors.append(lam)
        res.states.append(cond.expand(z, lam))
        if monitor is not None and monitor.done:
            break
        ds *= min(2.0, max(0.5, math.sqrt(target_iter / max(entry["iterations"], 1))))
        if lam >= lam_max:
            break
    bar.close()
    res.state = cond.expand(z, lam)
    res.critical_points = monitor.points if monitor is not None else []
    return res
