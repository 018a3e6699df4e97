"""Natural frequencies of a slender steel cantilever (8, 16, 32 elements) against Euler-Bernoulli, about both
section axes; writes the mode animations of the 16-element model (8 in the reduced run) for ParaView."""
import os
import sys
from pathlib import Path

import numpy as np

import ancf_fem as af

SMALL = os.environ.get("ANCF_EXAMPLES_SMALL") == "1"     # the reduced run of tests/test_examples.py
out = Path(sys.argv[1] if len(sys.argv) > 1 else "out/modes")
mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
sec = af.Rectangle(width=0.02, height=0.01)        # L/h = 100 about y, 50 about z
L = 1.0
beta_l = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])   # REFERENCE.md section 4
axes = {"bending-y": mat.E * sec.Iy, "bending-z": mat.E * sec.Iz}

results = {}
for elements in (8,) if SMALL else (8, 16, 32):
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), elements, sec, mat, name="cantilever")
    model = af.Model([beam])
    model.clamp(beam, "start")
    results[elements] = af.solve_modes(model, k=12)

print("| axis | mode | Euler-Bernoulli [Hz] | " + " | ".join(f"{n} el. [Hz] | error" for n in results) + " |")
print("| --- | --- | --- | " + " | ".join("--- | ---" for _ in results) + " |")
for kind, EI in axes.items():
    exact = beta_l**2 * np.sqrt(EI / (mat.rho * sec.area * L**4)) / (2 * np.pi)
    for i, f in enumerate(exact):
        cells = []
        for modes in results.values():
            fi = modes.frequency_hz[modes.select(kind)[i]]
            cells.append(f"{fi:.4f} | {100 * (fi / f - 1):+.3f} %")
        print(f"| {kind} | {i + 1} | {f:.4f} | " + " | ".join(cells) + " |")

shown = 8 if SMALL else 16
modes = results[shown]
print(f"\n{shown} elements, all computed modes:")
print(modes.table())
paths = modes.write_vtk(out, stem="cantilever_mode", frames=4 if SMALL else 24)
print("wrote", len(paths), "animations to", out, "(open the .pvd files in ParaView)")
