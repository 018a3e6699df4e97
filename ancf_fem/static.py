"""Static equilibrium: Newton's method with load stepping, step cut-back and line search, and the
linear solve about the reference configuration."""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


from .errors import SolverError  # noqa: F401  (re-exported: ancf_fem.static.SolverError)
from .validate import finite_positive, integer_at_least


@dataclass
class StaticResult:
    """Converged static state and how it was reached."""

    model: object
    state: np.ndarray
    load_factors: list[float] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    history: list[dict] = field(default_factory=list)
    #: limit and bifurcation points crossed (ancf_fem.critical.CriticalPoint), when monitored
    critical_points: list = field(default_factory=list)

    def position(self, beam, where, y: float = 0.0, z: float = 0.0) -> np.ndarray:
        """Position (3,) of a material point in the final state."""
        return self.model.position(self.state, beam, where, y, z)

    def displacement(self, beam, where) -> np.ndarray:
        return self.position(beam, where) - self.model.position(self.model.reference_state(), beam, where)

    @property
    def iterations(self) -> int:
        return sum(h["iterations"] for h in self.history if h["converged"])

    def section_forces(self, beam, s=None, method: str = "stress"):
        """Section forces N, Q2, Q3, T, M2, M3 of a beam in the final state (``ancf_fem.resultants``)."""
        from .resultants import section_forces
        return section_forces(self.model, self.state, beam, s, method)

    def stress(self, beam, s=None, points: int = 32, method: str = "stress"):
        """Fibre stresses on the surface of a beam in the final state (``ancf_fem.fibre_stress``)."""
        from .fibre_stress import fibre_stresses
        return fibre_stresses(self.section_forces(beam, s, method), self.model.beam(beam).section, points)


def _residual(model, cond, z, lam):
    q = cond.expand(z, lam)
    if model.has_moments:
        f, dF = model.external_force(q, jacobian=True)
    else:
        f, dF = model.external_force(q), None
    _, dU, K = model.internal(q, 2)
    r = dU - lam * f
    if dF is not None:
        K = K - lam * dF
    T = cond.T
    return q, T.T @ r, T.T @ f, (T.T @ K @ T).tocsc()


def scaled_solve(K: sp.spmatrix, b: np.ndarray) -> np.ndarray:
    """Solve K x = b with symmetric Jacobi scaling D K D (D = |diag K|^-1/2): slope and position
    coordinates of slender beams differ in stiffness by (L/h)^2, and scaling cuts the condition number
    by one to two orders of magnitude before the sparse LU."""
    d = np.abs(K.diagonal())
    d = 1.0 / np.sqrt(np.where(d > 0.0, d, 1.0))
    D = sp.diags(d)
    return d * spla.spsolve((D @ K @ D).tocsc(), d * b)


def _newton(model, cond, z: np.ndarray, lam: float, tol: float, max_iter: int, line_search: bool,
            qscale: float) -> tuple[np.ndarray, bool, list[float]]:
    """Newton iterations at a fixed load factor from z; returns (z, converged, residual norms)."""
    norms: list[float] = []
    step_norm = np.inf
    for it in range(max_iter):
        q, r, fr, K = _residual(model, cond, z, lam)
        rn = float(np.linalg.norm(r))
        norms.append(rn)
        if not np.isfinite(rn):
            return z, False, norms
        fscale = max(lam * float(np.linalg.norm(fr)), norms[0], 1e-300)
        if it == 0:
            # round-off floor of the residual: eps |K| |q| (slender beams cannot go below it)
            floor = 10.0 * np.finfo(float).eps * float(abs(K).sum(axis=1).max()) * \
                float(np.max(np.abs(q))) * math.sqrt(K.shape[0])
        if it > 0 and rn <= max(tol * fscale, floor) and step_norm <= 1e-8 * qscale:
            return z, True, norms
        try:
            dz = scaled_solve(K, -r)
        except (RuntimeError, ValueError, np.linalg.LinAlgError):  # singular iteration matrix
            return z, False, norms
        if not np.all(np.isfinite(dz)):
            return z, False, norms
        alpha = _line_search(model, cond, z, dz, r, lam) if line_search and it > 0 else 1.0
        z = z + alpha * dz
        step_norm = float(np.max(np.abs(alpha * dz)))
        if step_norm <= 1e-14 * qscale and rn <= 1e-4 * fscale:
            # increment at round-off: the residual is as small as the conditioning allows
            norms.append(float(np.linalg.norm(_residual_light(model, cond, z, lam))))
            return z, True, norms
    return z, False, norms


def solve_static(model, load_steps: int = 10, *, tol: float = 1e-8, max_iter: int = 30,
                 line_search: bool = True, min_step: float = 1e-5, verbose: bool = False,
                 q_start: np.ndarray | None = None, stream=None, critical="auto",
                 branch_switch: float | None = None) -> StaticResult:
    """Equilibrium dU/dq = lam Q_ext(q) for lam from 0 to 1 in ``load_steps`` equal steps (prescribed
    coordinates ramp with lam). A step that fails is cut in half, down to ``min_step``; then
    SolverError is raised with the history. Convergence: |r| <= tol * |lam Q_ext| (and the scale of
    the first residual of the step) together with a small increment.

    ``critical``: watch the tangent's inertia and locate every limit or bifurcation point crossed
    (``ancf_fem.critical``; True, False or "auto": on up to ``critical.AUTO_LIMIT`` free coordinates);
    they are in ``result.critical_points``. ``branch_switch``: after the first bifurcation continue on the
    buckled branch, its mode added with this amplitude (a fraction of the model size)."""
    integer_at_least("load_steps", load_steps, 1)
    finite_positive("tol", tol)
    _check_iterations(max_iter)
    model.check_supported()
    out = stream if stream is not None else sys.stdout
    cond = model.condensation()
    if q_start is None:
        q = model.reference_state()
    else:
        q = model._check_state(q_start, "q_start").copy()
        # prescribed coordinates ramp from the start state's values, not from the reference
        cond = cond.starting_from(q)
    z = cond.reduce(q).copy()
    lam, dlam = 0.0, 1.0 / load_steps
    res = StaticResult(model, q.copy())
    qscale = max(1.0, float(np.max(np.abs(model.reference_state()))))
    monitor = _monitor(model, cond, critical, branch_switch, z)
    while lam < 1.0 - 1e-14:
        target = min(1.0, lam + dlam)
        zt, ok, norms = _newton(model, cond, z.copy(), target, tol, max_iter, line_search, qscale)
        it = len(norms) - 1
        entry = {"load_factor": target, "iterations": len(norms) - 1, "residuals": norms, "converged": ok}
        res.history.append(entry)
        if verbose:
            print(f"  load {target:8.4f}  iterations {entry['iterations']:3d}  |r| {norms[-1]:.3e}"
                  f"{'' if ok else '  (not converged, cutting step)'}", file=out)
        if ok:
            z, lam = zt, target
            if monitor is not None:
                z = monitor.after_step(z, lam)
            res.load_factors.append(lam)
            res.states.append(cond.expand(z, lam))
            if it <= 4 and dlam < 1.0 / load_steps:
                dlam = min(2.0 * dlam, 1.0 / load_steps)
        else:
            dlam *= 0.5
            if dlam < min_step:
                raise SolverError(
                    f"static solve failed at load factor {target:.6g} (step {dlam * 2:.3g} after cut-backs): "
                    f"{len(norms) - 1} iterations, residual {norms[-1]:.3e}", res.history, cond.expand(z, lam))
    res.state = cond.expand(z, 1.0)
    res.critical_points = monitor.points if monitor is not None else []
    return res


def _monitor(model, cond, critical, branch_switch, z, lam: float = 0.0, stop_after=None):
    """The path monitor of ancf_fem.critical, started at (z, lam), or None when monitoring is off."""
    from . import critical as crit

    if not crit.check_option(critical, cond.free.size):
        if branch_switch is not None:
            raise ValueError("branch_switch needs critical-point monitoring: pass critical=True")
        return None
    monitor = crit.PathMonitor(model, cond, branch_switch=branch_switch, stop_after=stop_after)
    monitor.start(z, lam)
    return monitor


def _line_search(model, cond, z, dz, r0, lam, max_tries: int = 8) -> float:
    """Safeguard of the Newton step: halve it while the trial residual is not finite (an inverted
    section) or exceeds 1e8 times the current one; ANCF iterations legitimately pass through large
    axial residuals, so a norm-decrease rule would stall them."""
    rn = float(np.linalg.norm(r0))
    a = 1.0
    for _ in range(max_tries):
        rt = float(np.linalg.norm(_residual_light(model, cond, z + a * dz, lam)))
        if np.isfinite(rt) and rt <= 1e8 * max(rn, 1e-300):
            return a
        a *= 0.5
    return a


def _residual_light(model, cond, z, lam) -> np.ndarray:
    """Reduced residual only (no tangent), for the line search."""
    q = cond.expand(z, lam)
    return cond.T.T @ (model.internal(q, 1)[1] - lam * model.external_force(q))


def _check_iterations(max_iter) -> None:
    integer_at_least("max_iter", max_iter, 1)


def solve_linear(model) -> StaticResult:
    """Linear static solve about the reference configuration: K0 dq = Q_ext (small loads)."""
    model.check_supported()
    cond = model.condensation()
    q0 = model.reference_state()
    z0 = cond.reduce(q0)
    q, r, _, K = _residual(model, cond, z0, 1.0)
    dz = scaled_solve(K, -r)
    res = StaticResult(model, cond.expand(z0 + dz, 1.0), [1.0])
    res.states.append(res.state)
    res.history.append({"load_factor": 1.0, "iterations": 1, "residuals": [float(np.linalg.norm(r))], "converged": True})
    return res


def solve_arclength(model, arc_length: float | None = None, *, max_steps: int = 100, lam_max: float = 1.0,
                    tol: float = 1e-8, max_iter: int = 25, target_iter: int = 6, verbose: bool = False,
                    stream=None, critical="auto", branch_switch: float | None = None,
                    stop_after: int | None = None) -> StaticResult:
    """Follow the equilibrium path through limit points with Crisfield's cylindrical arc-length method:
    unknowns (z, lam) with |dz| = arc_length per step on the free coordinates (load control is lost at a
    limit point, so lam may decrease). Stops when lam reaches ``lam_max`` or after ``max_steps``; the
    step length adapts to the iteration count. Prescribed coordinates must be at their reference values
    (the path parameter is the load factor of the model's loads).

    ``critical``, ``branch_switch``: as in ``solve_static`` (critical points in ``result.critical_points``);
    ``stop_after``: stop once this many critical points are located."""
    _check_iterations(max_iter)
    model.check_supported()
    cond = model.condensation()
    if np.any(cond.target != cond.base):
        raise ValueError("solve_arclength follows load paths: prescribed coordinates must equal their reference values")
    out = stream if stream is not None else sys.stdout
    q = model.reference_state()
    z = cond.reduce(q).copy()
    lam = 0.0
    res = StaticResult(model, q.copy())
    _, _, fr, K = _residual(model, cond, z, 0.0)
    if not np.any(fr):
        raise ValueError("solve_arclength follows the path of the model's loads, and the model has none "
                         "(add force, moment, gravity or line_load)")
    dz_f = scaled_solve(K, fr)
    ds = float(arc_length) if arc_length is not None else float(np.linalg.norm(dz_f)) * lam_max / 10.0
    if not (math.isfinite(ds) and ds > 0):
        raise ValueError(f"arc_length must be a finite positive number, got {arc_length!r}")
    prev = dz_f / np.linalg.norm(dz_f)
    ds_min = ds * 1e-4
    monitor = _monitor(model, cond, critical, branch_switch, z, stop_after=stop_after)
    qscale = max(1.0, float(np.max(np.abs(q))))
    for step in range(max_steps):
        _, r, fr, K = _residual(model, cond, z, lam)
        dz_f = scaled_solve(K, fr)
        sign = 1.0 if dz_f @ prev >= 0.0 else -1.0
        dlam = sign * ds / np.linalg.norm(dz_f)
        Dz, Dlam = dlam * dz_f, dlam
        ok, norms = False, []
        for it in range(max_iter):
            q, r, fr, K = _residual(model, cond, z + Dz, lam + Dlam)
            rn = float(np.linalg.norm(r))
            norms.append(rn)
            if not np.isfinite(rn):
                break
            fscale = max(abs(lam + Dlam) * float(np.linalg.norm(fr)), 1e-300)
            if it == 0:
                floor = 10.0 * np.finfo(float).eps * float(abs(K).sum(axis=1).max()) * \
                    float(np.max(np.abs(q))) * math.sqrt(K.shape[0])
            elif rn <= max(tol * fscale, floor):
                ok = True
                break
            lu = spla.splu(K.tocsc())
            dr, df = lu.solve(-r), lu.solve(fr)
            # |Dz + dr + x df|^2 = ds^2
            a = df @ df
            b = 2.0 * df @ (Dz + dr)
            c = (Dz + dr) @ (Dz + dr) - ds * ds
            disc = b * b - 4.0 * a * c
            if disc < 0.0:
                break
            roots = [(-b + sgn * math.sqrt(disc)) / (2.0 * a) for sgn in (1.0, -1.0)]
            # the root that keeps the increment closest to the previous one
            x = max(roots, key=lambda t: (Dz + dr + t * df) @ Dz)
            Dz, Dlam = Dz + dr + x * df, Dlam + x
        entry = {"load_factor": lam + Dlam, "iterations": len(norms) - 1, "residuals": norms,
                 "converged": ok, "arc_length": ds}
        res.history.append(entry)
        if verbose:
            print(f"  arc step {step:3d}  load {lam + Dlam:9.5f}  iterations {entry['iterations']:3d}  "
                  f"|r| {norms[-1]:.3e}{'' if ok else '  (not converged, halving arc length)'}", file=out)
        if not ok:
            ds *= 0.5
            if ds < ds_min:
                raise SolverError(f"arc-length solve failed at load factor {lam:.6g}: arc length {ds * 2:.3g} "
                                  f"did not converge ({len(norms) - 1} iterations, residual {norms[-1]:.3e})",
                                  res.history, cond.expand(z, lam))
            continue
        if lam + Dlam > lam_max and lam < lam_max:
            # land exactly on lam_max: Newton at fixed load from the interpolated state
            t = (lam_max - lam) / Dlam
            zl, okl, nl = _newton(model, cond, z + t * Dz, lam_max, tol, max_iter, True, qscale)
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
        if monitor is not None:
            zm = monitor.after_step(z, lam)
            if zm is not z:
                prev = zm - (z - Dz)          # switched branch: continue along it
            z = zm
        res.load_factors.append(lam)
        res.states.append(cond.expand(z, lam))
        if monitor is not None and monitor.done:
            break
        ds *= min(2.0, max(0.5, math.sqrt(target_iter / max(entry["iterations"], 1))))
        if lam >= lam_max:
            break
    res.state = cond.expand(z, lam)
    res.critical_points = monitor.points if monitor is not None else []
    return res
