"""Where the time of the static Newton loop goes and how many iterations it takes (issue 13): the roll-up
M = 2 pi EI / L and the elastica PL^2/EI = 3 (10 load steps, steel, L = 1 m, 10 mm square, clamped) at 8 and 16
elements for each element/model, with the defaults (the path predictor and the mixed-integration-point tangent where
the evaluator has it: ancf_fem.solvers.predictor, Model.mixed_data), without the predictor, and as before both (the
displacement tangent from the converged state). Per Newton iteration: the whole loop, the element kernel's residual +
tangent (the mixed one included), the factorization + solve, the state-dependent load items (the roll-up's tip
moment: force and Jacobian) and the rest of the assembly (scatter, condensation, dead loads); and the largest
difference of the final state from the one of the displacement Newton. Medians of 3 runs; the machine may be loaded
(run with OPENBLAS_NUM_THREADS=1)."""
import sys
import time

import numpy as np

import ancf_fem as af
from ancf_fem.app.cases import steel_cantilever
from ancf_fem.solvers.static import LoadStepping

KINDS = (("continuum", "cubic"), ("structural", "cubic"), ("continuum", "cable"))


def _case(case: str, elastic: str, element: str, n: int):
    model, beam = steel_cantilever(n, elastic, element, load="rollup" if case == "roll-up" else "elastica")
    return beam, model


class _Clock:
    """Wall time spent in the kernel (element residual + tangent), in factorization + solves and in the
    state-dependent load items (the point moments: force and Jacobian)."""

    def __init__(self, model):
        self.kernel = self.linear = self.loads = 0.0
        self.evaluators = []
        for d in model.discretizations:
            ev = model.evaluator(d.beam)
            self.evaluators.append(ev)

    def wrap(self, model):
        clock = self
        for d in model.discretizations:
            ev = d.energy

            def timed(qe, order, _ev=ev, mixed=None):
                t = time.perf_counter()
                out = _ev(qe, order) if mixed is None else _ev.mixed(qe, *mixed)
                clock.kernel += time.perf_counter() - t
                return out
            d.energy = _Timed(ev, timed)
        for ld in model.loads:
            if ld.depends_on_state:
                for name in ("force", "jacobian", "force_and_jacobian"):
                    setattr(ld, name, self._timed_load(getattr(ld, name)))
        solver = model.linear_solver()
        factor = solver.factor

        def timed_factor(data, jacobi=None, symmetric=False):
            t = time.perf_counter()
            F = factor(data, jacobi, symmetric)
            clock.linear += time.perf_counter() - t
            solve = F.solve

            def timed_solve(b):
                t0 = time.perf_counter()
                x = solve(b)
                clock.linear += time.perf_counter() - t0
                return x
            F.solve = timed_solve
            return F
        solver.factor = timed_factor

    def _timed_load(self, fn):
        def timed(q):
            t = time.perf_counter()
            out = fn(q)
            self.loads += time.perf_counter() - t
            return out
        return timed


class _Timed:
    """An evaluator whose call is timed (the other methods pass through)."""

    def __init__(self, ev, call):
        self._ev, self._call = ev, call

    def __call__(self, qe, order=2):
        return self._call(qe, order)

    def mixed(self, qe, dqe, base=None):
        return self._call(qe, order=2, mixed=(dqe, base))

    def __getattr__(self, name):
        return getattr(self._ev, name)


def run(case, elastic, element, n, settings, stepping):
    rows = []
    for _ in range(3):
        beam, model = _case(case, elastic, element, n)
        model.internal(model.reference_state(), 2)
        clock = _Clock(model)
        clock.wrap(model)
        t = time.perf_counter()
        res = af.solve_static(model, load_steps=10, settings=settings, stepping=stepping)
        wall = time.perf_counter() - t
        its = sum(h["iterations"] for h in res.history)          # every attempt, failed ones too
        rows.append((wall, its, res.mean_iterations, clock.kernel, clock.linear, clock.loads))
    wall, its, mean, kern, lin, loads = (float(np.median([r[k] for r in rows])) for k in range(6))
    return wall, int(its), mean, kern, lin, loads, res.state


VARIANTS = (("predictor + mixed (default)", af.NewtonSettings(), LoadStepping()),
            ("mixed, no predictor", af.NewtonSettings(), LoadStepping(predictor=False)),
            ("displacement, no predictor (before)", af.NewtonSettings(mixed=False), LoadStepping(predictor=False)))


def table(sizes=(8, 16), out=None) -> list[str]:
    """The profile table as markdown lines (printed to ``out`` as they come, when given)."""
    lines = ["| case | element / model | elements | variant | iterations per step | total iterations | solve [s] | "
             "per iteration [ms] | kernel R+K [ms] | factor + solve [ms] | moment loads [ms] | rest [ms] | "
             "state vs before |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    if out:
        print("\n".join(lines), file=out, flush=True)
    for case in ("elastica", "roll-up"):
        for elastic, element in KINDS:
            for n in sizes:
                runs = [(label,) + run(case, elastic, element, n, settings, stepping)
                        for label, settings, stepping in VARIANTS]
                before = runs[-1][-1]
                for label, wall, its, mean, kern, lin, loads, state in runs:
                    per = 1e3 * wall / max(its, 1)
                    k, f, ml = (1e3 * x / max(its, 1) for x in (kern, lin, loads))
                    name = "cable" if element == "cable" else f"3243 {elastic}"
                    lines.append(f"| {case} | {name} | {n} | {label} | {mean:.1f} | {its} | {wall:.3f} | {per:.2f} | "
                                 f"{k:.2f} | {f:.2f} | {ml:.3f} | {per - k - f - ml:.2f} | "
                                 f"{np.abs(state - before).max():.0e} |")
                    if out:
                        print(lines[-1], file=out, flush=True)
    return lines


def main(sizes=(8, 16)):
    table(sizes, sys.stdout)


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or (8, 16))
