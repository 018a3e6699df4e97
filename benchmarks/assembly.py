"""Residual + exact tangent per element for the continuum, structural and cable elements (kernel alone, assembled on
the model's pattern, residual only) at 100, 1,000 and 10,000 elements, and beside it the cost of one iteration of the
Newton loop (assembly, condensation, banded or sparse factorization and solve; ``ancf_fem.newton``) per element.
A scikit-fem form assembly (the readable oracle) is timed at 10 elements. Medians; the machine may be loaded."""
import sys

import numpy as np
import skfem

import ancf_fem as af
from ancf_fem.newton import NewtonSettings
from ancf_fem.static import _Equilibrium, _LoadStep
from forms.continuum import continuum_forms
from timing import median_time

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)
KINDS = (("continuum", "cubic"), ("structural", "cubic"), ("continuum", "cable"))


def _model(n: int, elastic: str, element: str):
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), n, SEC, MAT, element=element)
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    return beam, model


def main(sizes=(100, 1000, 10000)):
    rng = np.random.default_rng(0)
    print("| element | model | elements | coordinates | solver | kernel R+K [us/el] | assembled R+K [us/el] | "
          "residual only [us/el] | Newton iteration [us/el] | iteration / kernel |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for elastic, element in KINDS:
        for n in sizes:
            beam, model = _model(n, elastic, element)
            q = model.reference_state() + 1e-4 * rng.standard_normal(model.n)
            model.internal(q, 2)                            # reference tensors and the pattern, once
            d = next(iter(model._disc.values()))
            ev = model._energy(d)
            qe = q[d.element_dofs]
            reps = 5 if n <= 1000 else 3
            tk = median_time(lambda: ev(qe, 2), reps) / n * 1e6
            ta = median_time(lambda: model.internal_data(q, 2), reps) / n * 1e6
            tr = median_time(lambda: model.internal_data(q, 1), reps) / n * 1e6
            cond = model.condensation()
            eq = _Equilibrium(model, cond, NewtonSettings())
            prob = _LoadStep(eq, 1.0)
            z = cond.reduce(q)
            dz = 1e-6 * rng.standard_normal(z.size)

            def iteration():
                ev_ = prob.evaluate(z, True, dz)              # residual, tangent (+ mixed correction), factorization
                return ev_.factorization.solve(-ev_.r)
            ti = median_time(iteration, reps) / n * 1e6
            name = "cable (ANCF 3233-like, r and r_x)" if element == "cable" else "ANCF 3243"
            print(f"| {name} | {elastic if element != 'cable' else 'cable'} | {n} | {model.n} | "
                  f"{model.linear_solver().kind} | {tk:.1f} | {ta:.1f} | {tr:.1f} | {ti:.1f} | {ti / tk:.2f} |",
                  flush=True)
    # the readable oracle: scikit-fem's form assembly of the continuum energy at 10 elements
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 10, SEC, MAT)
    model = af.Model([beam])
    q = model.reference_state() + 1e-4 * rng.standard_normal(model.n)
    d = next(iter(model._disc.values()))
    _, res, tan = continuum_forms(MAT, SEC)
    b = d.basis
    qi, q0i = b.interpolate(q), b.interpolate(model.reference_state())
    tf = median_time(lambda: (skfem.asm(res, b, q=qi, q0=q0i), skfem.asm(tan, b, q=qi, q0=q0i)), 1) / 10 * 1e6
    print(f"\nscikit-fem forms R+K (continuum, 10 elements): {tf:.0f} us/el")


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or (100, 1000, 10000))
