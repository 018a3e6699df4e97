"""Convergence of the first four cantilever bending frequencies with 4 to 64 elements (error against
Euler-Bernoulli and Timoshenko, observed order) and the time per eigen solve, and LAPACK's two symmetric-definite
drivers on a cable's bending block (``python benchmarks/modal.py drivers`` for that table alone); prints markdown
tables."""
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


def drivers(sizes=(11, 23, 46, 92), k: int = 12) -> None:
    """LAPACK's two symmetric-definite drivers on the shift-invert pencil of a straight cable's bending block (the
    block ``modal._block_pencil`` solves): divide and conquer (all pairs) against the subset driver (k pairs), CPU
    time, median of 200; ``modal._largest_of_pencil`` takes the subset driver where k < n / 4."""
    from ancf_fem.app.cases import steel_cantilever
    from ancf_fem.solvers import modal

    def cpu(f, repeats=200):
        return median_time(f, repeats, clock=time.process_time)

    print(f"\n| cable elements | block size n | divide and conquer, all pairs [us] | subset, {k} pairs [us] |")
    print("| --- | --- | --- | --- |")
    for n in sizes:
        model = steel_cantilever(n, element="cable", height=0.002)[0]
        _, K, M = modal._reduced_dense(model, model.reference_state(), 0.0, model.mass_matrix())
        labels = modal.coupling_components(K, M)
        i = np.flatnonzero(labels == labels[-1])          # a bending block
        Kc, Mc = K[np.ix_(i, i)], M[np.ix_(i, i)]
        B = Kc - modal._default_shift(K, M) * Mc
        nb = i.size
        gvd = cpu(lambda: modal._SYGVD(Mc, B, itype=1, jobz="V", uplo="L"))
        gvx = cpu(lambda: modal._SYGVX(Mc, B, itype=1, jobz="V", range="I", uplo="L", il=nb - k + 1, iu=nb))
        print(f"| {n} | {nb} | {1e6 * gvd:.0f} | {1e6 * gvx:.0f} |")


if __name__ == "__main__":
    if sys.argv[1:] == ["drivers"]:
        drivers()
        sys.exit()
    main(tuple(int(a) for a in sys.argv[1:]) or (4, 8, 16, 32, 64))
    drivers()
