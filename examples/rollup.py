"""Roll-up of a cantilever under an end moment M = k pi EI / L (REFERENCE.md section 3): the beam
bends into circular arcs and closes into a full circle at k = 2. Writes the deformed tubes."""
import os
import sys
from pathlib import Path

import numpy as np

import ancf_fem as af
from ancf_fem.io import output

SMALL = os.environ.get("ANCF_EXAMPLES_SMALL") == "1"     # the reduced run of tests/test_examples.py
out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/rollup")
mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
sec = af.Rectangle(width=0.01, height=0.01)
L = 1.0
EI = mat.E * sec.Iy
beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 16 if SMALL else 32, sec, mat, name="strip")
model = af.Model([beam], elastic="structural")
model.clamp(beam, "start")
model.moment(beam, "end", (0, -2 * np.pi * EI / L, 0))     # dead moment about -y: planar bending
res = af.solve_static(model, load_steps=8)
print("| k | x_tip/L | exact | z_tip/L | exact | error/L |")
print("| --- | --- | --- | --- | --- | --- |")
for lam, q in zip(res.load_factors, res.states):
    k = 2 * lam
    p = model.position(q, beam, "end") / L
    ex = np.array([np.sin(k * np.pi), 0, 1 - np.cos(k * np.pi)]) / (k * np.pi)
    print(f"| {k:.2f} | {p[0]:+.6f} | {ex[0]:+.6f} | {p[2]:+.6f} | {ex[2]:+.6f} | {np.linalg.norm(p - ex):.1e} |")
print(f"load steps {len(res.history)}, Newton iterations {res.iterations}")
output.write_series(model, res.states, res.load_factors, out, "rollup")
print("wrote", out / "rollup.pvd")
