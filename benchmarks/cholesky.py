"""Explicit central differences in Cholesky coordinates against the library's explicit integrator on the soft
Berzeri-Shabana pendulum (16, 64, 256 elements, 0.05 s): factorization (backend, nnz of L), the trajectory difference
and the time per step (median over the steps, median of repeats).

Schemes: "library" is ``solve_dynamic(..., integrator="explicit")`` (velocity form, SuperLU of M_c, with its energy
and momentum bookkeeping every step); "q bare" is the same central difference written as a bare loop (factorized
M_c solve, no bookkeeping), the fair baseline for "p <backend>" (two triangular solves per step, mass = identity).
The last table times only the linear algebra of one step: one M_c solve against L^-T and L^-1. Timings of such
small steps depend on BLAS threading; run with OPENBLAS_NUM_THREADS=1 (or OMP_NUM_THREADS=1) on a shared machine."""
import math
import sys
import time

import numpy as np
import scipy.sparse.linalg as spla

import ancf_fem as af
from ancf_fem.app.cases import soft_pendulum
from ancf_fem.solvers.cholesky import CholeskyCoordinates, cholmod_available, solve_explicit_p
from timing import median_time

T_END = 0.05


def pendulum(elements: int):
    return soft_pendulum(elements)


def library(model, dt):
    stamps = []
    sim = af.solve_dynamic(model, t_end=T_END, dt=dt, integrator="explicit",
                           callback=lambda *a: stamps.append(time.perf_counter()))
    return np.asarray(sim.states), float(np.median(np.diff(stamps)))


def q_bare(model, dt):
    """z_{n+1} = 2 z_n - z_{n-1} + h^2 M_c^-1 T^T (Q - dU/dq)(q_n) with M_c factorized once (SuperLU)."""
    cond = model.condensation()
    T = cond.T.tocsr()
    TT = T.T.tocsr()
    solve = spla.factorized((TT @ model.mass_matrix() @ T).tocsc())
    steps = int(round(T_END / dt))

    def acc(z):
        q = cond.expand(z)
        return q, solve(TT @ (model.external_force(q) - model.internal(q, 1)[1]))

    Z = np.empty((steps + 1, T.shape[1]))
    Q = np.empty((steps + 1, model.n))
    Z[0] = cond.reduce(model.reference_state())
    Q[0], a = acc(Z[0])
    stamps = [time.perf_counter()]
    for k in range(steps):
        Z[k + 1] = Z[0] + 0.5 * dt * dt * a if k == 0 else 2.0 * Z[k] - Z[k - 1] + dt * dt * a
        Q[k + 1], a = acc(Z[k + 1])
        stamps.append(time.perf_counter())
    return Q, float(np.median(np.diff(stamps)))


def p_run(model, dt, chol):
    run = solve_explicit_p(model, T_END, dt, chol=chol, check_stability=False)
    return run.states, run.timing["per_step_median"]


def solve_times(model, chols, repeats: int = 2000) -> dict:
    """Median time of the linear algebra of one step: M_c^-1 f (SuperLU, as the library) and L^-T p + L^-1 f."""
    c0 = next(iter(chols.values()))
    lu = spla.splu(c0.Mc)
    f = np.random.default_rng(0).standard_normal(c0.nz)

    def median(fn):
        return median_time(fn, repeats)

    out = {"M_c solve (SuperLU)": median(lambda: lu.solve(f))}
    for name, c in chols.items():
        out[f"L^-T + L^-1 ({name})"] = median(lambda c=c: (c.to_z(f), c.force_to_p(f)))
    return out


def main(sizes=(16, 64, 256), repeats: int = 5) -> None:
    backends = (["cholmod"] if cholmod_available() else []) + ["superlu"]
    if not cholmod_available():
        print("scikit-sparse (CHOLMOD) is not installed: only the scipy fallback runs")
    rows, la_rows = [], []
    for n in sizes:
        model = pendulum(n)
        model.mass_matrix()
        model.internal(model.reference_state(), 2)
        dt_crit = af.critical_time_step(model)
        steps = math.ceil(T_END / (0.9 * dt_crit))
        dt = T_END / steps
        chols = {}
        for b in backends:
            t0 = time.perf_counter()
            chols[b] = CholeskyCoordinates(model, b)
            chols[b].wall = time.perf_counter() - t0
        ref, _ = library(model, dt)
        motion = np.abs(ref - ref[0]).max()
        schemes = {"library": lambda: library(model, dt), "q bare": lambda: q_bare(model, dt)}
        schemes.update({f"p {b}": (lambda c=c: p_run(model, dt, c)) for b, c in chols.items()})
        per = {name: [] for name in schemes}
        diff = {}
        for _ in range(repeats):                 # interleaved, so that a busy machine slows all schemes alike
            for name, fn in schemes.items():
                states, t_step = fn()
                per[name].append(t_step)
                diff[name] = np.abs(states - ref).max() / motion
        for name in schemes:
            c = chols.get(name[2:]) if name.startswith("p ") else None
            rows.append((n, model.n, steps, dt, name, c, diff[name], float(np.median(per[name]))))
        la_rows.append((n, solve_times(model, chols)))

    print(f"| elements | n | steps | dt [s] | scheme | nnz L | factorization [ms] | max abs(q - q_library) / "
          "max abs(q - q0) | median per step [ms] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n, nn, steps, dt, name, c, diff, t in rows:
        fac = f"{c.nnz_L} | {1e3 * c.wall:.2f}" if c is not None else "- | -"
        print(f"| {n} | {nn} | {steps} | {dt:.3e} | {name} | {fac} | {diff:.1e} | {1e3 * t:.3f} |")
    print()
    print("| elements | " + " | ".join(f"{k} [us]" for k in la_rows[0][1]) + " |")
    print("| --- | " + " | ".join("---" for _ in la_rows[0][1]) + " |")
    for n, d in la_rows:
        print(f"| {n} | " + " | ".join(f"{1e6 * v:.1f}" for v in d.values()) + " |")


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or (16, 64, 256))
