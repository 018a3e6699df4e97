"""Time per step of the soft Berzeri-Shabana pendulum with 16, 64 and 256 elements (median over the steps; share of
assembly, factorization and solve) and the energy-momentum conservation of a spinning free beam over 10,000 steps."""
import sys
import time

import numpy as np

import ancf_fem as af
from ancf_fem.app.cases import soft_pendulum



def pendulum(elements: int):
    return soft_pendulum(elements)


def time_steps(model, integrator: str, steps: int, dt: float, reuse: bool = False):
    stamps = []
    t0 = time.perf_counter()
    sim = af.solve_dynamic(model, t_end=steps * dt, dt=dt, integrator=integrator, rho_inf=0.8, reuse=reuse,
                           callback=lambda *a: stamps.append(time.perf_counter()))
    total = time.perf_counter() - t0
    per_step = np.diff(np.concatenate([[stamps[0] - (stamps[1] - stamps[0])], stamps]))
    return sim, float(np.median(per_step)), total


def step_table(sizes=(16, 64, 256), steps: int = 60, dt: float = 1e-3) -> None:
    # shares of the stepping loop (set-up excluded); "assembly" is everything in the residual and iteration matrix
    # (forces, tangent, reduction to the free coordinates), "rest" the Newton bookkeeping, energies and momenta
    print("| elements | coordinates | integrator | Newton | median per step [ms] | Newton iterations / step | "
          "factorizations | assembly | factorization | solve | rest |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in sizes:
        model = pendulum(n)
        model.mass_matrix()                                  # set-up cost (scikit-fem mass assembly) left out
        model.internal(model.reference_state(), 2)
        for integrator, reuse in (("generalized-alpha", False), ("generalized-alpha", True),
                                  ("energy-momentum", False), ("energy-momentum", True)):
            sim, median, _ = time_steps(model, integrator, steps, dt, reuse)
            t = sim.timing
            share = {k: t[k] / t["stepping"] for k in ("assembly", "factorization", "solve")}
            its = np.mean([h["iterations"] for h in sim.history[1:]])
            print(f"| {n} | {model.n} | {integrator} | {'modified (reuse)' if reuse else 'full'} | "
                  f"{1e3 * median:.2f} | {its:.2f} | {t['factorizations']} | "
                  f"{100 * share['assembly']:.0f} % | {100 * share['factorization']:.0f} % | {100 * share['solve']:.0f} % | "
                  f"{100 * (1 - sum(share.values())):.0f} % |", flush=True)


def conservation(steps: int = 10_000, dt: float = 2e-3) -> None:
    """Spinning, bent free beam (the test's case) over ``steps`` steps with the energy-momentum scheme."""
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 4, af.Rectangle(0.02, 0.02), af.Material(E=1e6, nu=0.0, rho=1000.0),
                            name="f")
    model = af.Model([beam])
    q, v = af.rigid_state(model, angular_velocity=(0.3, 0.5, 2.0))
    th = 0.6 * (beam.s_nodes - 0.5)
    nodes = q.reshape(-1, 4, 3)
    nodes[:, 0] = np.stack([0.5 + np.sin(th) / 0.6, 0 * th, (1 - np.cos(th)) / 0.6], 1)
    nodes[:, 1] = np.stack([np.cos(th), 0 * th, np.sin(th)], 1)
    nodes[:, 3] = np.stack([-np.sin(th), 0 * th, np.cos(th)], 1)
    t0 = time.perf_counter()
    sim = af.solve_dynamic(model, t_end=steps * dt, dt=dt, integrator="energy-momentum", q0=q, v0=v, tol=1e-6,
                           xtol=1e-8)
    wall = time.perf_counter() - t0
    e, Lm, p = sim.energy["total"], sim.momentum["angular"], sim.momentum["linear"]
    print()
    print("| steps | wall [s] | max abs(E - E0) / E0 | max abs(L - L0) / abs(L0) | max abs(p - p0) [N s] |")
    print("| --- | --- | --- | --- | --- |")
    print(f"| {sim.steps} | {wall:.1f} | {np.abs(e - e[0]).max() / e[0]:.2e} | "
          f"{np.abs(Lm - Lm[0]).max() / np.linalg.norm(Lm[0]):.2e} | {np.abs(p - p[0]).max():.2e} |")


if __name__ == "__main__":
    sizes = tuple(int(a) for a in sys.argv[1:]) or (16, 64, 256)
    step_table(sizes)
    conservation()
