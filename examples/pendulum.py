"""The soft pendulum of Berzeri & Shabana: a very flexible bar (E = 0.7 MPa) pinned at one end and released
horizontally under gravity, integrated with the energy-momentum scheme; prints the tip position and the energy drift
and writes the deformed tubes as a ParaView time series (.pvd)."""
import os
import sys
from pathlib import Path

import numpy as np

import ancf_fem as af
from ancf_fem.io import output

SMALL = os.environ.get("ANCF_EXAMPLES_SMALL") == "1"     # the reduced run of tests/test_examples.py
out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/pendulum")
L, A, I, rho, E, g = 1.2, 0.0018, 1.215e-8, 5540.0, 0.7e6, 9.81
section = af.GeneralSection(area=A, Iy=I, Iz=I)
beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 16, section, af.Material(E=E, nu=0.0, rho=rho), name="pendulum")
model = af.Model([beam])
model.pin(beam, "start")
model.gravity((0, -g, 0))

sim = af.solve_dynamic(model, t_end=0.1 if SMALL else 1.0, dt=1e-3, integrator="energy-momentum", progress=not SMALL)

mgL = rho * A * L * g * L
tip = sim.position("pendulum", "end")
print(f"{'t [s]':>6} {'tip x [m]':>11} {'tip y [m]':>11} {'chord/L - 1':>11}")
for k in range(0, sim.steps + 1, 100):
    chord = np.linalg.norm(tip[k]) / L - 1.0
    print(f"{sim.time[k]:6.2f} {tip[k, 0]:11.5f} {tip[k, 1]:11.5f} {chord:11.4f}")
e = sim.energy
drift = np.abs(e["total"] - e["total"][0]).max()
print(f"energy drift max |E - E0| = {drift:.3e} J = {drift / mgL:.2e} m g L over {sim.steps} steps")
print(f"Newton iterations per step: {np.mean([h['iterations'] for h in sim.history[1:]]):.2f}; "
      f"time in assembly {sim.timing['assembly']:.2f} s, factorization {sim.timing['factorization']:.2f} s")

frames = range(0, sim.steps + 1, 20)
pvd = output.write_series(model, (sim.states[k] for k in frames), sim.time[list(frames)], out, "pendulum")
print("wrote", pvd)
