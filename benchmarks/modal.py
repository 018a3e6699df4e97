"""Convergence of the first four cantilever bending frequencies with 4 to 64 elements (error against
Euler-Bernoulli and Timoshenko, observed order) and the time per eigen solve; prints markdown tables."""
import sys
import time

import numpy as np
import scipy.linalg as sl
import scipy.optimize as so

import ancf_fem as af
from timing import median_time

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)        # bending about y: L/h = 100
L = 1.0
BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])




def timoshenko(count=4):
    """Roots of the Timoshenko clamped-free frequency equation (shear k_s G A, rotary inertia rho I):
    the limit the continuum element converges to, a little below Euler-Bernoulli."""
    E, G, rho, A, I = MAT.E, MAT.G, MAT.rho, SEC.area, SEC.Iy
    kGA = SEC.shear_factor(MAT.nu) * G * A

    def det(w):
        Am = np.array([[0, 1, 0, 0], [-rho * A * w**2 / kGA, 0, 0, 1], [0, 0, 0, 1],
                       [0, -kGA / (E * I), (kGA - rho * I * w**2) / (E * I), 0]])
        P = sl.expm(Am * L)
        return np.linalg.det(np.array([P[3], P[1] - P[2]])[:, [1, 3]])

    w1 = BETA_L[0] ** 2 * np.sqrt(E * I / (rho * A * L**4))
    grid = np.linspace(0.5 * w1, 40 * w1, 4000)
    d = np.array([det(w) for w in grid])
    return np.array([so.brentq(det, grid[i], grid[i + 1], xtol=1e-12 * w1)
                     for i in np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))][:count])


def main(sizes=(4, 8, 16, 32, 64)):
    eb = BETA_L**2 * np.sqrt(MAT.E * SEC.Iy / (MAT.rho * SEC.area * L**4))
    ti = timoshenko()
    rows, prev = [], None
    for n in sizes:
        beam = af.Beam.straight((0, 0, 0), (L, 0, 0), n, SEC, MAT)
        model = af.Model([beam])
        model.clamp(beam, "start")
        t0 = time.perf_counter()
        model.mass_matrix()
        model.tangent_stiffness(model.reference_state())      # kernel reference tensors, sparsity pattern
        setup = time.perf_counter() - t0
        k = min(16, model.condensation().free.size - 1)
        modes = af.solve_modes(model, k=k)
        t_solve = median_time(lambda: af.solve_modes(model, k=k))
        t_sparse = median_time(lambda: af.solve_modes(model, k=k, dense=False))
        idx = modes.select("bending-y")[:4]
        w = np.full(4, np.nan)
        w[:idx.size] = modes.omega[idx]
        err_eb, err_ti = w / eb - 1, w / ti - 1
        order = np.log2(np.abs(prev / err_ti)) if prev is not None else np.full(4, np.nan)
        prev = err_ti
        rows.append((n, model.condensation().free.size, err_eb, err_ti, order, setup, t_solve, modes.method, t_sparse))
    print(f"Cantilever, steel, L = {L} m, {SEC.width} x {SEC.height} rectangle, bending about y (L/h = 100), "
          "continuum model with the Poisson remedy.\n")
    print("Timoshenko / Euler-Bernoulli - 1: " + ", ".join(f"{100 * (t / e - 1):+.3f} %" for t, e in zip(ti, eb)) + "\n")
    print("| elements | mode 1 vs EB | mode 2 vs EB | mode 3 vs EB | mode 4 vs EB | "
          "mode 1 vs Tim. (order) | mode 2 vs Tim. (order) | mode 3 vs Tim. (order) | mode 4 vs Tim. (order) |")
    print("| --- " * 9 + "|")
    for n, _, e_eb, e_ti, order, *_ in rows:
        cells = [f"{100 * e:+.4f} %" for e in e_eb]
        cells += [f"{100 * e:+.4f} % ({o:.2f})" if np.isfinite(o) else f"{100 * e:+.4f} %" for e, o in zip(e_ti, order)]
        print(f"| {n} | " + " | ".join(cells) + " |")
    print("\n| elements | free coordinates | setup (mass + kernel) [s] | solve_modes [ms] | solver | forced eigsh [ms] |")
    print("| --- | --- | --- | --- | --- | --- |")
    for n, nz, *_, setup, t_solve, method, t_sparse in rows:
        print(f"| {n} | {nz} | {setup:.2f} | {1e3 * t_solve:.1f} | {method} | {1e3 * t_sparse:.1f} |")
    print("\nsolve_modes: median of 3, 16 modes (the assembled mass matrix is cached by the model; each solve "
          "assembles the tangent, reduces, solves and classifies).")


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or (4, 8, 16, 32, 64))
