"""Cost per time step of the soft Berzeri-Shabana pendulum (continuum and structural models) and where it goes
(assembly, factorization, solve, bookkeeping, streaming, the rest: the Newton loop itself), medians of repeated
runs, with single-threaded BLAS ("per step" and its parts: wall time of the stepping loop; "CPU per step": the
process's CPU time of the whole call, set-up included, less sensitive to a loaded machine); then the energy-momentum conservation of a spinning free beam over 10,000 steps.

Rows per model and size: the integrator (generalized-alpha, rho_inf = 0.8, and energy-momentum) under three Newton
policies: "full (before)" is full Newton with the plain increment test (what solve_dynamic ran before modified
Newton became its default: ``dynamic_settings(reuse=False, rate_test=False)``), "full" full Newton with Hairer &
Wanner's rate test, "modified" the default (kept factorization, refreshed by the contraction rule). The streamed
row writes chunks of 100 steps to a temporary directory (``out=``).

    OPENBLAS_NUM_THREADS=1 python3 benchmarks/dynamics.py            # 16, 64, 256 continuum elements
    OPENBLAS_NUM_THREADS=1 python3 benchmarks/dynamics.py 16         # sizes on the command line
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")      # before numpy: BLAS threads make small solves slower

import sys                                              # noqa: E402
import tempfile                                         # noqa: E402
import time                                             # noqa: E402

import numpy as np                                      # noqa: E402

import ancf_fem as af                                   # noqa: E402
from ancf_fem.app.cases import bent_spinning_state, soft_free_beam  # noqa: E402
from ancf_fem.app.cases import soft_pendulum            # noqa: E402
from ancf_fem.solvers.integrators import dynamic_settings   # noqa: E402

PARTS = ("assembly", "factorization", "solve", "bookkeeping", "streaming")
POLICIES = {"full (before)": dynamic_settings(reuse=False, rate_test=False),
            "full": dynamic_settings(reuse=False),
            "modified": None}


def run(model, integrator: str, steps: int, dt: float, settings, out=None):
    """One run; (per-step seconds of each part and of the whole stepping loop, the result)."""
    cpu = time.process_time()
    sim = af.solve_dynamic(model, t_end=steps * dt, dt=dt, integrator=integrator, rho_inf=0.8, settings=settings,
                           out=out)
    cpu = time.process_time() - cpu
    t = sim.timing
    per = {k: t[k] / sim.steps for k in PARTS}
    per["step"] = t["stepping"] / sim.steps
    per["rest"] = per["step"] - sum(per[k] for k in PARTS)
    per["cpu"] = cpu / sim.steps                 # the process's CPU time over the whole call: robust to load
    return per, sim


def medians(model, integrator, steps, dt, settings, repeats, stream=False):
    rows = []
    for _ in range(repeats):
        if stream:
            with tempfile.TemporaryDirectory() as d:
                per, sim = run(model, integrator, steps, dt, settings, out=os.path.join(d, "run"))
        else:
            per, sim = run(model, integrator, steps, dt, settings)
        rows.append(per)
    return {k: float(np.median([r[k] for r in rows])) for k in rows[0]}, sim


def step_table(sizes=(16, 64, 256), elastic: str = "continuum", steps: int = 300, dt: float = 1e-3,
               repeats: int = 5) -> None:
    print(f"\n{elastic} model, {steps} steps of dt = {dt:g} s from the release, medians of {repeats} runs "
          f"(OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}); per step [ms]")
    print("| elements | coordinates | integrator | Newton | per step | CPU per step | assembly | factorization | "
          "solve | bookkeeping | streaming | rest | corrections / step | residuals / step | factorizations / step |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in sizes:
        model = soft_pendulum(n, elastic=elastic)
        af.solve_dynamic(model, t_end=5 * dt, dt=dt)        # set-up (mass matrix, evaluators) left out
        for integrator in ("generalized-alpha", "energy-momentum"):
            cases = [(name, s, False) for name, s in POLICIES.items()] + [("modified, streamed", None, True)]
            for name, settings, stream in cases:
                med, sim = medians(model, integrator, steps, dt, settings, repeats, stream)
                t = sim.timing
                its = np.mean([h["iterations"] for h in sim.history[1:]])
                print(f"| {n} | {model.n} | {integrator} | {name} | **{1e3 * med['step']:.3f}** | "
                      f"{1e3 * med['cpu']:.3f} | "
                      + " | ".join(f"{1e3 * med[k]:.3f}" for k in PARTS + ("rest",))
                      + f" | {its:.2f} | {t['evaluations'] / sim.steps:.2f} | {t['factorizations'] / sim.steps:.2f} |",
                      flush=True)


def conservation(steps: int = 10_000, dt: float = 2e-3) -> None:
    """Spinning, bent free beam (the test's case) over ``steps`` steps with the energy-momentum scheme."""
    model = soft_free_beam()
    q, v = bent_spinning_state(model)
    print()
    print("| Newton | steps | wall [s] | max abs(E - E0) / E0 | max abs(L - L0) / abs(L0) | max abs(p - p0) [N s] |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, reuse in (("full", False), ("modified", True)):
        t0 = time.perf_counter()
        sim = af.solve_dynamic(model, t_end=steps * dt, dt=dt, integrator="energy-momentum", q0=q, v0=v, tol=1e-6,
                               xtol=1e-8, reuse=reuse)
        wall = time.perf_counter() - t0
        e, Lm, p = sim.energy["total"], sim.momentum["angular"], sim.momentum["linear"]
        print(f"| {name} | {sim.steps} | {wall:.1f} | {np.abs(e - e[0]).max() / e[0]:.2e} | "
              f"{np.abs(Lm - Lm[0]).max() / np.linalg.norm(Lm[0]):.2e} | {np.abs(p - p[0]).max():.2e} |")


if __name__ == "__main__":
    sizes = tuple(int(a) for a in sys.argv[1:]) or (16, 64, 256)
    step_table(sizes)
    step_table(tuple(s for s in sizes if s <= 16) or (8,), elastic="structural", steps=100, repeats=3)
    conservation()
