"""Nonlinear dynamics: ``solve_dynamic`` (implicit and explicit time stepping with step control, energy and
momentum bookkeeping, streaming), rigid-body initial conditions and the explicit scheme's critical step."""
from __future__ import annotations

import math
import sys as _sys
import time as _time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla


from .equations_of_motion import MotionSystem
from .integrators import (INTEGRATORS, CentralDifference, EnergyMomentum, NewmarkFamily, State, dynamic_settings,
                          initial_state, new_timing)
from .newton import NewtonSettings
from ..io.progress import Bar
from ..fe.rotations import as_finite
from ..errors import SolverError
from ..validate import finite_positive, integer_at_least
from ..io.stream import ENERGY_FIELDS, ArrayReader, RunStore


@dataclass
class DynamicResult:
    """A time history: ``time`` (N,), ``states`` and ``velocities`` (N, n; arrays, or readers over the streamed
    chunks), ``energy`` (kinetic, strain, gravity = -q . f_g, external_work, dissipated, total = kinetic + strain +
    gravity - external_work + dissipated), ``momentum`` (linear, angular about the origin; (N, 3) each),
    ``history`` (per accepted step: time, dt, Newton iterations and residuals, failed attempts before it),
    ``timing`` (seconds in assembly, factorization, solve, and the whole stepping loop)."""

    model: object
    integrator: str
    time: np.ndarray
    states: object
    velocities: object
    energy: dict
    momentum: dict
    history: list = field(default_factory=list)
    timing: dict = field(default_factory=dict)
    complete: bool = True

    @property
    def steps(self) -> int:
        """Number of accepted time steps."""
        return int(self.time.size) - 1

    @property
    def final_state(self) -> np.ndarray:
        return np.asarray(self.states[-1])

    def section_forces(self, beam, s=None, step: int = -1, method: str = "stress"):
        """Section forces of a beam at a recorded step (default: the last; ``ancf_fem.post.resultants``): the
        elastic part only, without inertia or damping forces (``method`` 'nodal' is then not a balance)."""
        from ..post.resultants import section_forces
        return section_forces(self.model, np.asarray(self.states[step]), beam, s, method)

    def stress(self, beam, s=None, step: int = -1, points: int = 32):
        """Fibre stresses on the surface of a beam at a recorded step (``ancf_fem.post.fibre_stress``)."""
        from ..post.fibre_stress import fibre_stresses
        return fibre_stresses(self.section_forces(beam, s, step), self.model.beam(beam).section, points)

    def _columns(self, data, idx: np.ndarray) -> np.ndarray:
        return data.columns(idx) if isinstance(data, ArrayReader) else np.asarray(data)[:, idx]

    def position(self, beam, where, y: float = 0.0, z: float = 0.0) -> np.ndarray:
        """Position (N, 3) of the material point (s, y, z) of a beam over the history."""
        return self._point(self.states, beam, where, y, z)

    def velocity(self, beam, where, y: float = 0.0, z: float = 0.0) -> np.ndarray:
        """Velocity (N, 3) of a material point over the history (the field is linear in q)."""
        return self._point(self.velocities, beam, where, y, z)

    def _point(self, data, beam, where, y, z) -> np.ndarray:
        b = self.model.beam(beam)
        dofs, N = b.shape_at(b.arc_length(where, "where"))
        w = N[0] * np.array([1.0, float(y), float(z)])[b.family.scalar_columns()]
        cols = self._columns(data, self.model.offset(b) + dofs[0])
        return np.einsum("s,tsc->tc", w, cols.reshape(cols.shape[0], -1, 3))


# ---- rigid-body initial conditions ------------------------------------------------------------------------------
def rigid_state(model, position=None, rotation=None, velocity=None, angular_velocity=None,
                about=None) -> tuple[np.ndarray, np.ndarray]:
    """Nodal q and q_dot (n,) of the whole model moving as a rigid body (paper section 8): the reference turned by
    ``rotation`` R about the point ``about`` (default: the centre of mass), which is moved to ``position``
    (default: stays), translating with ``velocity`` v (of that point) and spinning with ``angular_velocity`` w:
    r -> p + R (r0 - about), gradients -> R gradients; rates v + w x (r - p) and w x gradient."""
    q0 = model.reference_state()
    # per beam (nodes, nodal vectors, 3): the first vector of every node is its position r, the others
    # (r_x, r_y, r_z and, on the quintic element, their x-derivatives) are gradients that only turn
    layout = [(model.offset(b), b.nodes, b.family.nvec) for b in model.beams]
    if about is None:
        M = model.mass_matrix()
        t = np.zeros((3, model.n))
        for o, nn, nv in layout:
            for c in range(3):
                t[c, o + c:o + 3 * nv * nn:3 * nv] = 1.0     # rigid translation: r = e_c at every node
        mass = float(t[0] @ (M @ t[0]))
        about = (t @ (M @ q0)) / mass
    a = as_finite("about", about, (3,)).reshape(3)
    p = a if position is None else as_finite("position", position, (3,)).reshape(3)
    R = np.eye(3) if rotation is None else as_finite("rotation", rotation, (3, 3)).reshape(3, 3)
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) <= 0.0:
        raise ValueError(f"rotation must be a proper rotation matrix (R^T R = I, det R = 1), got {R.tolist()}")
    v = np.zeros(3) if velocity is None else as_finite("velocity", velocity, (3,)).reshape(3)
    w = np.zeros(3) if angular_velocity is None else as_finite("angular_velocity", angular_velocity, (3,)).reshape(3)
    q, qd = np.empty(model.n), np.empty(model.n)
    for o, nn, nv in layout:
        nodes = q0[o:o + 3 * nv * nn].reshape(nn, nv, 3)
        qb = nodes @ R.T                                  # gradients (and positions, fixed below) turned by R
        qb[:, 0] = p + (nodes[:, 0] - a) @ R.T
        qdb = np.cross(w, qb)                             # w x gradient
        qdb[:, 0] = v + np.cross(w, qb[:, 0] - p)
        q[o:o + qb.size], qd[o:o + qb.size] = qb.reshape(-1), qdb.reshape(-1)
    return q, qd


# ---- explicit stability limit -------------------------------------------------------------------------------------
def _critical_step(Kz, Mz) -> float:
    nz = Kz.shape[0]
    if nz < 3:
        lam = float(sla.eigh(Kz.toarray(), Mz.toarray(), eigvals_only=True)[-1])
    else:
        lam = float(spla.eigsh(Kz, k=1, M=Mz, which="LA", tol=1e-10, return_eigenvectors=False)[0])
    if not lam > 0.0:
        raise ValueError(f"the model has no positive stiffness eigenvalue (largest {lam:.3e}): no critical step")
    return 2.0 / math.sqrt(lam)


def critical_time_step(model) -> float:
    """2 / omega_max of the supported model at its reference state: omega_max^2 the largest eigenvalue of
    M^-1 K (reduced by the supports), from scipy's eigsh (Lanczos, mode 2 with the factorized mass matrix)."""
    sys = MotionSystem(model)
    Kz = sys.reduce_matrix(model.internal(model.reference_state(), 2)[2])
    return _critical_step(Kz, sys.Mz)


# ---- the driver -----------------------------------------------------------------------------------------------------
def solve_dynamic(model, t_end: float = 1.0, dt: float = 1e-3, integrator: str = "generalized-alpha",
                  rho_inf: float = 0.8, q0=None, v0=None, out=None, damping=None, adaptive: bool = False,
                  verbose: bool = False, *, beta: float | None = None, gamma: float | None = None,
                  prescribed=None, joints=(), discrete_gradient: str | None = None, tol: float | None = None,
                  rtol: float | None = None, max_iter: int = 25, min_dt: float | None = None, max_dt: float | None = None,
                  energy_growth: float = 0.1, chunk: int = 100, resume: bool = False, callback=None,
                  max_steps: int | None = None, stream=None, progress=False, xtol: float | None = None,
                  reuse: bool | None = None, settings: NewtonSettings | None = None,
                  step_control: "StepControl | None" = None) -> DynamicResult:
    """Integrate M q_dd + f_damp + dU/dq + G^T lam = Q_ext, g(q) = 0 from t = 0 to ``t_end``.

    integrator: "generalized-alpha" (Chung-Hulbert, spectral radius ``rho_inf``; 1 is the trapezoidal rule),
    "hht" (alpha = (rho_inf - 1)/(rho_inf + 1), rho_inf in [0.5, 1]), "newmark" (``beta``, ``gamma``; average
    acceleration by default), "energy-momentum" (implicit midpoint with a discrete gradient, see
    ``integrators.EnergyMomentum``), "explicit" (central differences; refuses dt above ``critical_time_step``).
    Supports of the model are condensed out; ``prescribed`` ({(beam, where): t -> (r, R)} or DrivenNode objects)
    drives nodes by elimination; ``joints`` (Spherical, Revolute) are index-3 constraints with multipliers;
    ``damping``: Rayleigh and/or KelvinVoigt. Each implicit step is Newton with the exact tangent; a failed step is
    halved down to ``min_dt`` (default dt / 1024), then SolverError. ``adaptive``: Newton-iteration-count control
    (``StepControl``: grow x1.5 after two steps of <= 3 iterations, halve at >= 8; up to ``max_dt``, default 10 dt).
    Newton (``ancf_fem.solvers.newton``): ``tol`` the residual tolerance relative to the step's force scale (default
    1e-8), ``xtol`` the increment tolerance relative to the coordinate scale (default 1e-10); the former call
    ``tol=<increment>, rtol=<residual>`` still works (with ``rtol`` given, ``tol`` keeps its old meaning).
    Convergence uses the contraction rate of the iteration (``integrators.dynamic_settings``, Hairer & Wanner's
    simplified-Newton tests): the residual below ``tol`` and the estimated distance to the solution below ``xtol``.
    ``reuse`` (modified Newton; default: on with fixed steps, off with ``adaptive``, whose step control counts
    full-Newton iterations): the factorized iteration matrix is kept across steps of equal size and refreshed at
    the current iterate when the increments contract by less than a factor 10 per iteration
    (``dynamic_settings``); a step modified Newton fails is restarted with full Newton. The step solves the same
    equations to the same tolerances, only the path is cheaper.
    The energy-momentum scheme (where it is exact) and the Newmark members with gamma = 1/2 conserve up to the
    residual left at the end of each step (the energy balance of a step is off by r . dq, the momenta by its
    resultant and moment), so their steps iterate on to the residual's round-off once ``tol`` and ``xtol`` are
    met: exact with either Newton. A restart point stores the kept
    iteration matrix, so a resumed run is bit for bit the uninterrupted one. ``settings`` replaces the Newton
    policy wholesale. The total
    energy is watched: non-finite, or grown by more than ``energy_growth`` times the energy scale of the run,
    raises SolverError. ``out``: a directory to stream chunks of ``chunk`` steps to; ``resume=True`` continues the
    run stored there. ``callback(step, t, q, v)`` runs after every accepted step; ``max_steps`` stops early
    (``complete=False``). ``progress``: a bar over the simulated time with rate and time estimate
    (``progress.Bar``: True, or a stream); ``verbose``: a line per step to ``stream`` (stderr)."""
    t_end, dt = finite_positive("t_end", t_end), finite_positive("dt", dt)
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator must be one of {INTEGRATORS}, got {integrator!r}")
    if rtol is not None:              # the former signature: tol = increment, rtol = residual tolerance
        res_tol, inc_tol = finite_positive("rtol", rtol), finite_positive("tol", 1e-10 if tol is None else tol)
        if xtol is not None:
            raise ValueError("give either tol (residual) and xtol (increment), or the former tol (increment) and "
                             f"rtol (residual), not rtol together with xtol (got rtol={rtol!r}, xtol={xtol!r})")
    else:
        res_tol = finite_positive("tol", 1e-8 if tol is None else tol)
        inc_tol = finite_positive("xtol", 1e-10 if xtol is None else xtol)
    finite_positive("energy_growth", energy_growth)
    control = StepControl() if step_control is None else step_control
    integer_at_least("chunk", chunk, 1)
    if integrator == "explicit" and adaptive:
        raise ValueError("adaptive stepping is for the implicit integrators; the explicit step is fixed by stability")
    h_min = dt / 1024.0 if min_dt is None else finite_positive("min_dt", min_dt)
    h_max = (10.0 * dt if adaptive else dt) if max_dt is None else finite_positive("max_dt", max_dt)
    if discrete_gradient is None:
        # the Gram form (exact in energy and angular momentum) is built on the cubic element's kernel
        cubic = all(b.element == "cubic" for b in model.beams)
        discrete_gradient = "gram" if model.elastic == "continuum" and cubic else "average"
    out_stream = stream if stream is not None else _sys.stderr
    system = MotionSystem(model, prescribed, joints, damping,
                          gram=integrator == "energy-momentum" and discrete_gradient == "gram", step=dt)
    mass_lu = spla.splu(system.Mz) if system.nz else None
    if integrator == "explicit":
        Kz = system.reduce_matrix(model.internal(model.reference_state(), 2)[2])
        dt_crit = _critical_step(Kz, system.Mz)
        if dt > dt_crit:
            raise ValueError(f"dt = {dt:.6g} s exceeds the explicit scheme's critical step 2/omega_max = "
                             f"{dt_crit:.6g} s (omega_max = {2.0 / dt_crit:.6g} rad/s); use dt <= {dt_crit:.6g} "
                             "or an implicit integrator")
        scheme = CentralDifference(system, mass_lu)
    elif integrator == "energy-momentum":
        scheme = EnergyMomentum(system, discrete_gradient)
    else:
        scheme = NewmarkFamily(system, integrator, rho_inf, beta, gamma)
    integer_at_least("max_iter", max_iter, 1)
    if settings is None:
        settings = dynamic_settings(res_tol, inc_tol, int(max_iter), (not adaptive) if reuse is None else bool(reuse))
    q_ref = model.reference_state()
    qscale = max(1.0, float(np.max(np.abs(q_ref))))
    timing = new_timing()

    meta = {"n": model.n, "integrator": integrator, "rho_inf": float(rho_inf), "dt": dt, "adaptive": bool(adaptive),
            "t_end": t_end}
    store = RunStore(out, meta, resume) if out is not None else None
    mem: dict[str, list] = {k: [] for k in ("time", "q", "v") + ENERGY_FIELDS}
    history: list[dict] = []
    buffer: list[dict] = []

    def bookkeeping(st: State, W_ext: float, W_diss: float) -> dict:
        # per step only what the energy check needs; the momenta are computed over the records at once
        # (MotionSystem.momenta, for the whole run or per streamed chunk)
        K = system.kinetic(st.v)
        Vg = system.gravity_potential(st.q)
        return {"time": st.t, "q": st.q, "v": st.v, "kinetic": K, "strain": st.U, "gravity": Vg,
                "external_work": W_ext, "dissipated": W_diss, "total": K + st.U + Vg - W_ext + W_diss}

    ctrl: dict
    if store is not None and store.chunks:
        rs = store.restart()
        state = State.from_arrays({k[len("state_"):]: v for k, v in rs.items() if k.startswith("state_")})
        # the kept iteration matrix of modified Newton, refactorized: the resumed run takes the same iterates
        scheme.restore({k[len("kept_"):]: v for k, v in rs.items() if k.startswith("kept_")})
        ctrl = {k: float(v) for k, v in rs.items() if not k.startswith(("state_", "kept_"))}
    else:
        q_start = q_ref if q0 is None else as_finite("q0", q0, (model.n,)).reshape(model.n)
        v_start = None if v0 is None else as_finite("v0", v0, (model.n,)).reshape(model.n)
        state = initial_state(system, 0.0, q_start, v_start, mass_lu, qscale)
        rec = bookkeeping(state, 0.0, 0.0)
        ctrl = {"h": dt, "W_ext": 0.0, "W_diss": 0.0, "total0": rec["total"], "gravity0": rec["gravity"],
                "scale": rec["kinetic"] + abs(rec["strain"]), "easy": 0.0, "step": 0.0}
        entry = {"time": 0.0, "dt": 0.0, "iterations": 0, "residuals": [], "failed_attempts": 0}
        _remember(rec, entry, mem, history, buffer, store is not None, (state, dict(ctrl), {}))

    def flush() -> None:
        if store is None or not buffer:
            return
        # the restart point is the one recorded with the last buffered step, so a Ctrl-C anywhere in the
        # step loop leaves records and restart consistent; the buffer is emptied before writing so that
        # an interrupted write is not repeated by the final flush
        last = buffer[-1]
        t0 = _time.perf_counter()
        restart = {f"state_{k}": v for k, v in last["_state"].to_arrays().items()}
        restart.update({f"kept_{k}": v for k, v in last["_kept"].items()})
        restart.update({k: np.float64(v) for k, v in last["_ctrl"].items()})
        packed = _pack(buffer, system)
        buffer.clear()
        store.append(packed, restart)
        timing["streaming"] += _time.perf_counter() - t0

    bar = Bar(progress, t_end, "dynamic", "sim s")
    bar.update_to(state.t)
    steps_this_call = 0
    complete = True
    loop_start = _time.perf_counter()
    try:
        h = ctrl["h"]
        failed = 0
        while t_end - state.t > 1e-9 * dt:
            if max_steps is not None and steps_this_call >= max_steps:
                complete = False
                break
            remaining = t_end - state.t
            # a running sum of decimal steps misses t_end by round-off: within 1e-6 of the step, finish
            # exactly instead of leaving a sliver step for later
            h_try = remaining if remaining <= h * (1.0 + 1e-6) else h
            new, info = scheme.step(state, h_try, settings, qscale, timing)
            if new is None:
                failed += 1
                h = 0.5 * h_try
                ctrl["easy"] = 0.0
                if integrator == "explicit" or h < h_min:
                    raise SolverError(
                        f"time step failed at t = {state.t:.9g} s with dt = {h_try:.3g} s"
                        f"{'' if integrator == 'explicit' else f' (minimum {h_min:.3g} s)'}: {info.iterations} "
                        f"Newton iterations, residual {info.residuals[-1] if info.residuals else float('nan'):.3e}",
                        history, state.q)
                continue
            t_book = _time.perf_counter()
            rec = bookkeeping(new, ctrl["W_ext"] + info.dW_ext, ctrl["W_diss"] + info.dW_diss)
            ctrl["step"] += 1
            _check_energy(rec, ctrl, energy_growth, history, new)
            ctrl["W_ext"], ctrl["W_diss"] = rec["external_work"], rec["dissipated"]
            entry = {"time": new.t, "dt": h_try, "iterations": info.iterations, "residuals": info.residuals,
                     "failed_attempts": failed}
            h = _control(h, info.iterations, adaptive, dt, h_max, ctrl, control)
            ctrl["h"] = h
            # one list append commits the step with its restart point (a blown-up state never gets here)
            _remember(rec, entry, mem, history, buffer, store is not None,
                      (new, dict(ctrl), scheme.kept_arrays()) if store is not None else None)
            state = new
            failed = 0
            steps_this_call += 1
            timing["bookkeeping"] += _time.perf_counter() - t_book
            if store is not None and len(buffer) >= chunk:
                flush()
            if callback is not None:
                callback(int(ctrl["step"]), state.t, state.q, state.v)
            drift = rec["total"] - ctrl["total0"]
            if bar.shown:
                bar.update_to(state.t, f"step {int(ctrl['step'])}, energy drift {drift:+.2e} J")
            if verbose:
                bar.write(f"  t = {state.t:.6g} / {t_end:g} s  step {int(ctrl['step'])}  dt {h_try:.3g}  "
                          f"Newton {info.iterations}  energy drift {drift:+.3e}", out_stream)
    finally:
        timing["stepping"] = _time.perf_counter() - loop_start
        bar.close()
        flush()                                          # every completed step reaches the disk, also on Ctrl-C
    t0 = _time.perf_counter()
    result = _result(model, system, integrator, mem, history, store, timing, complete)
    timing["bookkeeping"] += _time.perf_counter() - t0
    return result


@dataclass(frozen=True)
class StepControl:
    """Time-step control of ``solve_dynamic``. Adaptive: halve (``cut``) after a step of >= ``hard`` Newton
    iterations, grow by ``growth`` after ``streak`` steps in a row of <= ``easy`` iterations (up to max_dt). Fixed
    steps: after cut-backs, return to dt by ``recover`` once ``streak`` steps in a row took <= ``recover_below``
    iterations. The iterations are Newton's corrections (with modified Newton: with the kept factorization)."""

    hard: int = 8
    easy: int = 3
    growth: float = 1.5
    cut: float = 0.5
    streak: int = 2
    recover_below: int = 4
    recover: float = 2.0


def _control(h: float, iterations: int, adaptive: bool, dt: float, h_max: float, ctrl: dict,
             c: StepControl = StepControl()) -> float:
    """Next step size: Newton-iteration-count control when adaptive; otherwise return to dt after cut-backs."""
    if adaptive:
        if iterations >= c.hard:
            ctrl["easy"] = 0.0
            return c.cut * h
        if iterations <= c.easy:
            ctrl["easy"] += 1
            if ctrl["easy"] >= c.streak:
                ctrl["easy"] = 0.0
                return min(c.growth * h, h_max)
        return h
    if h < dt and iterations <= c.recover_below:
        ctrl["easy"] += 1
        if ctrl["easy"] >= c.streak:
            ctrl["easy"] = 0.0
            return min(c.recover * h, dt)
    return h


def _check_energy(rec: dict, ctrl: dict, growth: float, history: list, state: State) -> None:
    """Raise when the total energy is not finite or (from the fifth step on) grew beyond ``growth`` times the run's
    energy scale (the largest kinetic + strain + |gravity change| + |work| + dissipated seen): a blown-up run is
    never returned."""
    scale = rec["kinetic"] + abs(rec["strain"]) + abs(rec["gravity"] - ctrl["gravity0"]) + \
        abs(rec["external_work"]) + abs(rec["dissipated"])
    ctrl["scale"] = max(ctrl["scale"], scale)
    total, gain = rec["total"], rec["total"] - ctrl["total0"]
    if not (math.isfinite(total) and np.all(np.isfinite(state.q)) and np.all(np.isfinite(state.v))):
        raise SolverError(f"the solution blew up at t = {state.t:.9g} s (non-finite state or energy)", history, state.q)
    # the first steps only set the scale: a run starting from rest has tiny energies there, against which the
    # trapezoidal booking of driver and load work is coarse; a real blow-up keeps growing and is caught after
    if ctrl["step"] >= 5 and gain > growth * ctrl["scale"] + 1e-12 * abs(ctrl["total0"]):
        raise SolverError(f"energy blow-up at t = {state.t:.9g} s: the total energy grew by {gain:.6g} J, "
                          f"{gain / ctrl['scale']:.3g} of the run's energy scale {ctrl['scale']:.6g} J "
                          f"(limit energy_growth = {growth:g}); reduce dt or use more numerical dissipation",
                          history, state.q)


def _remember(rec: dict, entry: dict, mem: dict, history: list, buffer: list, streaming: bool,
              restart: tuple) -> None:
    history.append(entry)
    if streaming:
        buffer.append({**rec, **{k: entry[k] for k in ("dt", "iterations", "failed_attempts", "residuals")},
                       "_state": restart[0], "_ctrl": restart[1], "_kept": restart[2]})
        return
    for k in mem:
        mem[k].append(rec[k])


def _pack(buffer: list[dict], system: MotionSystem) -> dict[str, np.ndarray]:
    out = {k: np.array([b[k] for b in buffer]) for k in ("time", "q", "v", "dt", "iterations",
                                                        "failed_attempts") + ENERGY_FIELDS}
    out["linear"], out["angular"] = system.momenta(out["q"], out["v"])
    out["residual_counts"] = np.array([len(b["residuals"]) for b in buffer])
    out["residuals"] = np.array([r for b in buffer for r in b["residuals"]], dtype=float)
    return out


def _result(model, system, integrator, mem, history, store, timing, complete) -> DynamicResult:
    if store is None:
        arr = {k: np.array(v) for k, v in mem.items()}
        p, L = system.momenta(arr["q"], arr["v"])
        return DynamicResult(model, integrator, arr["time"], arr["q"], arr["v"],
                             {k: arr[k] for k in ENERGY_FIELDS}, {"linear": p, "angular": L},
                             history, timing, complete)
    small = store.small_fields()
    splits = np.cumsum(small["residual_counts"])[:-1]
    residuals = np.split(small["residuals"], splits) if small["residual_counts"].size else []
    hist = [{"time": float(t), "dt": float(d), "iterations": int(i), "residuals": r.tolist(), "failed_attempts": int(f)}
            for t, d, i, r, f in zip(small["time"], small["dt"], small["iterations"], residuals,
                                     small["failed_attempts"])]
    return DynamicResult(model, integrator, small["time"], ArrayReader(store, "q", model.n),
                         ArrayReader(store, "v", model.n), {k: small[k] for k in ENERGY_FIELDS},
                         {"linear": small["linear"], "angular": small["angular"]}, hist, timing, complete)
