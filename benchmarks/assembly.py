"""Time residual + exact tangent per element (kernel and full sparse assembly) of the continuum energy and of the
structural energy (eq. 27, ancf_fem/structural.py), for 10 to 10,000 elements, against the scikit-fem form assembly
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
                d = model._disc[beam.name]
                ev = model._energy(d)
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

if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or (10, 100, 1000, 10000))
