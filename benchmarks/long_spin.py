"""Long-run conservation of the energy-momentum scheme: a one-element free beam (soft, E = 1 MPa) released in a rigid
spin about the non-principal axis w = (0.3, 0.5, 2.0) rad/s, 100,000 steps of dt = 1/64 s (1562.5 s, about 510
turns; omega dt = 0.033). The centrifugal load stretches the beam from the rigid start, so axial vibration and the
precession of the symmetric top run for the whole time. Prints the maximal relative drift of the total energy and of
the angular momentum over the run (and over all steps but the last), the linear momentum, the last step and the wall
time.

    python benchmarks/long_spin.py [STEPS] [DT]

dt = 1/64 is a binary fraction: solve_dynamic's running time sum stays exact and the run has exactly STEPS steps.
With a decimal dt (try 0.02) the sum falls short of t_end after ~10^4 steps and solve_dynamic appends a sliver step
of ~1e-9 s, which alone spoils the conservation (see the strict xfail in tests/hard/test_stiff_dynamics.py).
tests/hard/test_stiff_dynamics.py runs the same case for 30,000 steps (the test time budget does not hold 100,000:
1.2 to 1.4 ms per step, 120 to 140 s, on the 2-core test machine).

Measured on that machine: dt = 1/64: 100,000 steps in 120 s, max |E - E0| / E0 = 2.26e-12, max |L - L0| / |L0| =
1.11e-12, max |p| = 1.2e-13 N s. dt = 0.02: 100,001 steps (the last of 1.53e-9 s), 3.62e-9 and 2.59e-9; without that
last step 2.70e-12 and 1.65e-12.
"""
import sys
import time

import numpy as np

import ancf_fem as af

OMEGA = (0.3, 0.5, 2.0)
DT = 1.0 / 64.0


def spinning_beam():
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 1, af.Rectangle(0.02, 0.02),
                            af.Material(E=1e6, nu=0.0, rho=1000.0), name="spin")
    model = af.Model([beam])
    q0, v0 = af.rigid_state(model, angular_velocity=OMEGA)
    return model, q0, v0


def drifts(sim, upto=None) -> dict:
    e, L, p = sim.energy["total"][:upto], sim.momentum["angular"][:upto], sim.momentum["linear"][:upto]
    return {"energy": float(np.abs(e - e[0]).max() / abs(e[0])),
            "angular": float(np.linalg.norm(L - L[0], axis=1).max() / np.linalg.norm(L[0])),
            "linear": float(np.abs(p - p[0]).max()),
            "strain_over_kinetic": float(sim.energy["strain"].max() / sim.energy["kinetic"][0])}


def run(steps: int, dt: float = DT) -> None:
    model, q0, v0 = spinning_beam()
    t0 = time.perf_counter()
    sim = af.solve_dynamic(model, t_end=steps * dt, dt=dt, integrator="energy-momentum", q0=q0, v0=v0)
    wall = time.perf_counter() - t0
    d, before = drifts(sim), drifts(sim, -1)
    its = np.mean([h["iterations"] for h in sim.history[1:]])
    print("| steps asked | steps taken | dt [s] | last step [s] | wall [s] | ms / step | Newton / step | "
          "max abs(E - E0) / E0 | max abs(L - L0) / abs(L0) | the same without the last step | max abs(p) [N s] | "
          "max U / K0 |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    print(f"| {steps} | {sim.steps} | {dt:g} | {sim.history[-1]['dt']:.3g} | {wall:.1f} | "
          f"{1e3 * wall / sim.steps:.2f} | {its:.2f} | {d['energy']:.2e} | {d['angular']:.2e} | "
          f"{before['energy']:.2e}, {before['angular']:.2e} | {d['linear']:.2e} | {d['strain_over_kinetic']:.2e} |")


if __name__ == "__main__":
    run(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000, float(sys.argv[2]) if len(sys.argv) > 2 else DT)
