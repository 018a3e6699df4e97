"""Euler elastica: a cantilever under a dead tip load P perpendicular to its axis, for both elastic
models, against the elliptic-integral table of REFERENCE.md section 2 (slender section, L/h = 100)."""
import os
import time

import ancf_fem as af

SMALL = os.environ.get("ANCF_EXAMPLES_SMALL") == "1"     # the reduced run of tests/test_examples.py
ELASTICA = {1: (0.05643324, 0.3017208), 2: (0.1606417, 0.4934575), 5: (0.3876284, 0.7137915),
            10: (0.5549956, 0.8106090)}
mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
sec = af.Rectangle(width=0.01, height=0.01)
L = 1.0
EI = mat.E * sec.Iy

rows = {}                                        # (model, elements, PL^2/EI) -> (u/L, w/L)
print("| model | elements | PL^2/EI | u/L | error | w/L | error | steps | iterations | time [s] |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for elastic, meshes in (("structural", (8,) if SMALL else (4, 8, 16)), ("continuum", (16,) if SMALL else (16, 32, 64))):
    for n in meshes:
        for alpha, (u_ref, w_ref) in ELASTICA.items():
            beam = af.Beam.straight((0, 0, 0), (L, 0, 0), n, sec, mat, name="arm")
            model = af.Model([beam], elastic=elastic)
            model.clamp(beam, "start")
            model.force(beam, "end", (0, 0, -alpha * EI / L**2))
            t = time.perf_counter()
            res = af.solve_static(model, load_steps=max(2, alpha))
            dt = time.perf_counter() - t
            d = res.displacement(beam, "end")
            u, w = -d[0] / L, -d[2] / L
            rows[elastic, n, alpha] = (u, w)
            print(f"| {elastic} | {n} | {alpha} | {u:.6f} | {(u - u_ref) / u_ref:+.1e} | {w:.6f} | "
                  f"{(w - w_ref) / w_ref:+.1e} | {len(res.history)} | {res.iterations} | {dt:.2f} |")
