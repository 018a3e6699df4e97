"""Residual + exact tangent per element of the three element energies (issue 13): the continuum model
(ancf_fem/energy/kernel.py), the structural model (eq. 27, ancf_fem/energy/structural.py, compiled by
structural_kernel.py) and the gradient-deficient cable (ancf_fem/energy/cable.py), at 100, 1,000 and 10,000
elements: the element kernel alone, the same assembled on the model's sparsity pattern, the residual alone, and
one whole iteration of the static Newton loop on a clamped beam (residual and tangent with the mixed correction,
condensation, banded or sparse factorization, solve), with the structural/continuum ratio of the kernels (issue
13 asks for at most 1.5), plus the scikit-fem form assembly of the continuum energy (the readable oracle) where
affordable. Times are medians (and minima) of repeated calls, wall clock; the machine is shared, so run with

    OPENBLAS_NUM_THREADS=1 python3 benchmarks/assembly.py [sizes...]      (default 100 1000 10000)
    OPENBLAS_NUM_THREADS=1 python3 benchmarks/assembly.py cable [sizes]   (the cable and its three timed targets)
    OPENBLAS_NUM_THREADS=1 python3 benchmarks/assembly.py newton [sizes]  (the Newton-iteration table alone)
"""
import os
import sys
import time

import numpy as np
import skfem

import ancf_fem as af
from forms.continuum import continuum_forms
from timing import median_time

#: (label, Beam.straight element, Model elastic)
MODELS = (("continuum", "cubic", "continuum"), ("structural", "cubic", "structural"), ("cable", "cable", "continuum"))


def _times(fn, repeats: int) -> tuple[float, float]:
    """(median, min) wall time [s] of ``repeats`` calls."""
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), float(np.min(ts))



def iteration_call(model, q, rng):
    """One Newton iteration of a static load step at q as a call: residual and tangent assembled and reduced, the
    tangent factorized, the increment solved (a random 1e-6 step stands for the previous increment)."""
    from ancf_fem.solvers.newton import NewtonSettings
    from ancf_fem.solvers.static import Equilibrium, LoadStep

    cond = model.condensation()
    prob = LoadStep(Equilibrium(model, cond, NewtonSettings()), 1.0)
    z = cond.reduce(q)
    dz = 1e-6 * rng.standard_normal(z.size)

    def iteration():
        e = prob.evaluate(z, True, dz)
        return e.factorization.solve(-e.r)
    return iteration


def main(sizes=(100, 1000, 10000)):
    """One row per size, mesh kind and model: setup, kernel R+K, assembled R+K, R only, one Newton iteration
    (all per element), the structural/continuum kernel ratio and the iteration/kernel ratio."""
    from ancf_fem.energy import structural_kernel

    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    sec = af.Rectangle(width=0.01, height=0.01)          # square: the cable has one bending stiffness
    rng = np.random.default_rng(0)
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, structural kernel "
          f"{'compiled (numba)' if structural_kernel.AVAILABLE else 'numpy reference (no numba)'}; "
          "times per element in us, median (min)")
    print("| elements | mesh | model | setup [s] | kernel R+K | assembled R+K | residual only | Newton iteration | "
          "iteration / kernel | structural / continuum kernel | scikit-fem forms R+K |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in sizes:
        for kind in ("uniform", "graded"):
            nodes = None if kind == "uniform" else np.sort(np.r_[0.0, rng.uniform(0, 1, n - 1), 1.0])
            kernel = {}
            for label, element, elastic in MODELS:
                beam = af.Beam.straight((0, 0, 0), (1, 0, 0), n, sec, mat, nodes=nodes, element=element)
                t0 = time.perf_counter()
                model = af.Model([beam], elastic=elastic)
                model.clamp(beam, "start")
                q = model.reference_state() + 1e-4 * rng.standard_normal(model.n)
                model.internal(q, 2)              # builds the evaluator, reference data and the sparse pattern once
                setup = time.perf_counter() - t0
                d = model.discretization(beam)
                ev, qe = model.evaluator(d.beam), q[d.element_dofs]
                reps = 21 if n <= 100 else (7 if n <= 1000 else 3)
                tk = _times(lambda: ev(qe, 2), reps)
                ta = _times(lambda: model.internal_data(q, 2), reps)
                tr = _times(lambda: model.internal_data(q, 1), reps)
                ti = _times(iteration_call(model, q, rng), reps)
                kernel[label] = tk
                tf = "-"
                if n <= 10 and label == "continuum":
                    _, res, tan = continuum_forms(mat, sec)
                    b = d.basis
                    qi, q0i = b.interpolate(q), b.interpolate(model.reference_state())
                    tf = f"{median_time(lambda: (skfem.asm(res, b, q=qi, q0=q0i), skfem.asm(tan, b, q=qi, q0=q0i)), 1) / n * 1e6:.0f}"
                ratio = "-"
                if label == "structural":
                    ratio = f"{tk[0] / kernel['continuum'][0]:.2f} ({tk[1] / kernel['continuum'][1]:.2f})"
                f = lambda t: f"{t[0] / n * 1e6:.1f} ({t[1] / n * 1e6:.1f})"   # noqa: E731
                print(f"| {n} | {kind} | {label} | {setup:.2f} | {f(tk)} | {f(ta)} | {f(tr)} | {f(ti)} | "
                      f"{ti[0] / tk[0]:.2f} | {ratio} | {tf} |", flush=True)


def fixed_cost(sizes=(1, 8, 16), repeats: int = 201):
    """The kernel's whole cost per call on small meshes (its fixed cost shows at 1 element), continuum against
    structural, in us per call: median (min)."""
    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    sec = af.Rectangle(width=0.01, height=0.01)
    rng = np.random.default_rng(0)
    print("| elements | continuum R+K [us/call] | structural R+K [us/call] | structural / continuum |")
    print("| --- | --- | --- | --- |")
    for n in sizes:
        beam = af.Beam.straight((0, 0, 0), (1, 0, 0), n, sec, mat)
        t = {}
        for elastic in ("continuum", "structural"):
            model = af.Model([beam], elastic=elastic)
            q = model.reference_state() + 1e-4 * rng.standard_normal(model.n)
            d = model.discretization(beam)
            ev, qe = model.evaluator(d.beam), q[d.element_dofs]
            ev(qe, 2)
            t[elastic] = _times(lambda: ev(qe, 2), repeats)
        c, s = t["continuum"], t["structural"]
        print(f"| {n} | {c[0] * 1e6:.0f} ({c[1] * 1e6:.0f}) | {s[0] * 1e6:.0f} ({s[1] * 1e6:.0f}) | "
              f"{s[0] / c[0]:.2f} ({s[1] / c[1]:.2f}) |", flush=True)


# ---- the cable element (issue 13): kernel cost per element and its three timed targets ---------------------------
def cable(sizes=(100, 1000, 10000), repeats: int = 7):
    """The cable's residual + exact tangent per element (kernel, and assembled by the model), and the three timed
    targets of issue 13, each the whole user-side cost (model built, supported, loaded, solved), as median and
    spread (min-max) of ``repeats`` runs. Small dense LAPACK calls suffer badly from BLAS threads on a shared
    2-core machine (measured: a 102 x 102 eigh 80 ms with threads, 0.9 ms without): run with
    OPENBLAS_NUM_THREADS=1, as the single-threaded peers do."""
    import os

    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    sec = af.Rectangle(width=0.01, height=0.01)
    EI = mat.E * sec.Iy
    rng = np.random.default_rng(0)
    print(f"cable element (OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')})")
    print("| elements | kernel R+K [us/el] | kernel R only [us/el] | assembled R+K [us/el] |")
    print("| --- | --- | --- | --- |")
    for n in sizes:
        beam = af.Beam.straight((0, 0, 0), (1, 0, 0), n, sec, mat, element="cable")
        model = af.Model([beam])
        q = model.reference_state() + 1e-3 * rng.standard_normal(model.n)
        model.internal(q, 2)
        d = model.discretization(beam)
        ev, qe = model.evaluator(d.beam), q[d.element_dofs]
        reps = repeats if n <= 1000 else 3
        tk = median_time(lambda: ev(qe, 2), reps) / n * 1e6
        tr = median_time(lambda: ev(qe, 1), reps) / n * 1e6
        ta = median_time(lambda: model.internal(q, 2), reps) / n * 1e6
        print(f"| {n} | {tk:.2f} | {tr:.2f} | {ta:.2f} |", flush=True)

    def clamped(n):
        b = af.Beam.straight((0, 0, 0), (1, 0, 0), n, sec, mat, element="cable")
        m = af.Model([b])
        m.clamp(b, "start")
        return b, m

    def rollup():
        b, m = clamped(16)
        m.moment(b, "end", (0, 0, 2 * np.pi * EI))
        return float(np.linalg.norm(af.solve_static(m, load_steps=1).position(b, "end")))

    def elastica():
        b, m = clamped(8)
        m.force(b, "end", (0, 0, -3 * EI))
        tip = af.solve_static(m, load_steps=1).position(b, "end")
        return max(abs(tip[0] - (1 - 0.2544202)), abs(-tip[2] - 0.6032534))      # REFERENCE.md, alpha = 3

    def frequencies():
        b, m = clamped(16)
        modes = af.solve_modes(m, k=8)
        exact = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])**2 * np.sqrt(
            EI / (mat.rho * sec.area))
        return float(np.max(np.abs(modes.omega[modes.select("bending-y")[:4]] / exact - 1)))

    # wall time is the target; the process's CPU time beside it shows how much of it the machine's load took
    print("| target | error | goal [s] | median [s] | min-max [s] | CPU median [s] |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, fn, goal in (("roll-up M = 2 pi EI/L, 16 el., 1 load step: tip gap / L", rollup, 0.1),
                           ("elastica PL^2/EI = 3, 8 el., 1 load step: max tip error / L", elastica, 0.05),
                           ("cantilever f1-f4, 16 el.: max relative error", frequencies, 0.02)):
        err = fn()
        ts, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            fn()
            ts.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        print(f"| {name} | {err:.2e} | {goal} | {np.median(ts):.4f} | {min(ts):.4f}-{max(ts):.4f} | "
              f"{np.median(cpu):.4f} |", flush=True)


# ---- one Newton iteration beside the kernel (issue 13): assembly, condensation, factorization, solve ------------
def newton_iteration(sizes=(100, 1000, 10000)):
    """Per element: the kernel's residual + tangent, the same assembled on the model's pattern, and one whole
    iteration of the static Newton loop (residual and tangent with the mixed correction, condensation map, banded
    or sparse factorization, solve; ``ancf_fem.solvers.newton``), for each element and model, clamped."""
    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    sec = af.Rectangle(width=0.01, height=0.01)         # square: the cable has one bending stiffness
    rng = np.random.default_rng(0)
    print("| element / model | elements | coordinates | solver | kernel R+K [us/el] | assembled R+K [us/el] | "
          "Newton iteration [us/el] | iteration / kernel |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for elastic, element in (("continuum", "cubic"), ("structural", "cubic"), ("continuum", "cable")):
        for n in sizes:
            beam = af.Beam.straight((0, 0, 0), (1, 0, 0), n, sec, mat, element=element)
            model = af.Model([beam], elastic=elastic)
            model.clamp(beam, "start")
            q = model.reference_state() + 1e-4 * rng.standard_normal(model.n)
            model.internal(q, 2)
            d = model.discretization(beam)
            ev, qe = model.evaluator(d.beam), q[d.element_dofs]
            reps = 5 if n <= 1000 else 3
            tk = median_time(lambda: ev(qe, 2), reps) / n * 1e6
            ta = median_time(lambda: model.internal_data(q, 2), reps) / n * 1e6
            ti = median_time(iteration_call(model, q, rng), reps) / n * 1e6
            name = "cable" if element == "cable" else f"3243 {elastic}"
            print(f"| {name} | {n} | {model.n} | {model.linear_solver().kind} | {tk:.1f} | {ta:.1f} | {ti:.1f} | "
                  f"{ti / tk:.2f} |", flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["cable"]:
        cable(tuple(int(a) for a in sys.argv[2:]) or (100, 1000, 10000))
    elif sys.argv[1:2] == ["newton"]:
        newton_iteration(tuple(int(a) for a in sys.argv[2:]) or (100, 1000, 10000))
    else:
        main(tuple(int(a) for a in sys.argv[1:]) or (100, 1000, 10000))
        fixed_cost()
