"""Static analysis of a steel cantilever: small tip load against Timoshenko theory, then a large tip
load against the Euler elastica; writes deformed tubes for ParaView and a PNG."""
import sys
from pathlib import Path

import numpy as np

import ancf_fem as af
from ancf_fem.io import output
from ancf_fem.io import pictures

out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/cantilever")
mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
sec = af.Rectangle(width=0.02, height=0.01)
L = 1.0
EI = mat.E * sec.Iy
k_s = sec.shear_factor(mat.nu)

# 1. small tip load: PL^3/3EI + PL/(k G A)
beam = af.Beam.straight(start=(0, 0, 0), end=(L, 0, 0), elements=20, section=sec, material=mat, name="arm")
model = af.Model([beam], elastic="continuum")
model.clamp(beam, "start")
P = -10.0
model.force(beam, "end", (0, 0, P))
res = af.solve_static(model, load_steps=1)
w = res.displacement(beam, "end")[2]
theory = P * L**3 / (3 * EI) + P * L / (k_s * mat.G * sec.area)
print(f"small load   P = {P:g} N      tip w = {w:.6e} m   theory {theory:.6e} m   ratio {w / theory:.5f}")

# 2. large tip load PL^2/EI = 3 against the elastica (REFERENCE.md section 2)
model = af.Model([beam], elastic="continuum")
model.clamp(beam, "start")
model.force(beam, "end", (0, 0, -3.0 * EI / L**2))
res = af.solve_static(model, load_steps=6, verbose=True)
d = res.displacement(beam, "end")
print(f"elastica     PL^2/EI = 3   u/L = {-d[0] / L:.5f} (0.25442)   w/L = {-d[2] / L:.5f} (0.60325)")

files = output.write_state(model, res.state, out, "cantilever")
png = pictures.state_picture(model, res.state, out / "cantilever.png", title="cantilever, PL^2/EI = 3", units="SI")
path = res.write_path(out, "cantilever_path")       # the load path for ParaView, time = load factor
plot = pictures.load_path_plot(model, res.states, res.load_factors, out / "cantilever_load_path.png", units="SI")
print("wrote", *(str(p) for p in files.values()), png, path, plot)
