"""Time residual + exact tangent per element (kernel and full sparse assembly) of the continuum energy and of the
structural energy (eq. 27, ancf_fem/energy/structural.py), for 10 to 10,000 elements, against the scikit-fem form assembly
of the continuum energy (the readable oracle) where affordable. The structural/continuum column is the ratio of
the kernel times (issue 13 asks for at most 1.5)."""
import sys
import time

import numpy as np
import skfem

import ancf_fem as af
from forms.continuum import continuum_forms
from timing import median_time




def main(sizes=(10, 100, 1000, 10000)):
    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    sec = af.Rectangle(width=0.02, height=0.01)
    rng = np.random.default_rng(0)
    print("| elements | kinds | model | setup [s] | kernel R+K [us/el] | assembled R+K [us/el] | residual only [us/el] | "
          "scikit-fem forms R+K [us/el] | structural / continuum kernel |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in sizes:
        for kind in ("uniform", "graded"):
            nodes = None if kind == "uniform" else np.sort(np.r_[0.0, rng.uniform(0, 1, n - 1), 1.0])
            beam = af.Beam.straight((0, 0, 0), (1, 0, 0), n, sec, mat, nodes=nodes)
            base = None
            for elastic in ("continuum", "structural"):
                model = af.Model([beam], elastic=elastic)
                q = model.reference_state() + 1e-3 * rng.standard_normal(model.n)
                t0 = time.perf_counter()
                model.internal(q, 2)              # builds reference data and the sparse pattern once
                setup = time.perf_counter() - t0
                d = model.discretization(beam)
                ev = model.evaluator(d.beam)
                qe = q[d.element_dofs]
                reps = 7 if n <= 1000 else 3
                tk = median_time(lambda: ev(qe, 2), reps) / n * 1e6
                ta = median_time(lambda: model.internal(q, 2), reps) / n * 1e6
                tr = median_time(lambda: model.internal(q, 1), reps) / n * 1e6
                tf = "-"
                if n <= 10 and elastic == "continuum":
                    _, res, tan = continuum_forms(mat, sec)
                    b = d.basis
                    qi, q0i = b.interpolate(q), b.interpolate(model.reference_state())
                    tf = f"{median_time(lambda: (skfem.asm(res, b, q=qi, q0=q0i), skfem.asm(tan, b, q=qi, q0=q0i)), 1) / n * 1e6:.0f}"
                ratio = "-" if base is None else f"{tk / base:.2f}"
                base = tk if base is None else base
                print(f"| {n} | {kind} | {elastic} | {setup:.2f} | {tk:.1f} | {ta:.1f} | {tr:.1f} | {tf} | {ratio} |",
                      flush=True)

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
    from ancf_fem.solvers.newton import NewtonSettings
    from ancf_fem.solvers.static import Equilibrium, LoadStep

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
            cond = model.condensation()
            prob = LoadStep(Equilibrium(model, cond, NewtonSettings()), 1.0)
            z = cond.reduce(q)
            dz = 1e-6 * rng.standard_normal(z.size)

            def iteration():
                e = prob.evaluate(z, True, dz)
                return e.factorization.solve(-e.r)
            ti = median_time(iteration, reps) / n * 1e6
            name = "cable" if element == "cable" else f"3243 {elastic}"
            print(f"| {name} | {n} | {model.n} | {model.linear_solver().kind} | {tk:.1f} | {ta:.1f} | {ti:.1f} | "
                  f"{ti / tk:.2f} |", flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["cable"]:
        cable(tuple(int(a) for a in sys.argv[2:]) or (100, 1000, 10000))
    elif sys.argv[1:2] == ["newton"]:
        newton_iteration(tuple(int(a) for a in sys.argv[2:]) or (100, 1000, 10000))
    else:
        main(tuple(int(a) for a in sys.argv[1:]) or (10, 100, 1000, 10000))
        cable()
        newton_iteration()
