"""Torsion and stability of both elastic models against closed forms (issue 12 items 2-3): tip twist under a torque
against TL/GJ, torsion frequencies, lateral-torsional buckling of a fork-supported narrow beam (linear buckling and
the nonlinear path's critical point), the Euler column, and a clamped shallow arch's limit point.

    python benchmarks/stability.py          # prints the tables, writes benchmarks/results/stability.md

The cases are those of tests/test_torsion.py and tests/test_critical.py, on more meshes.
"""
from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import ancf_fem as af  # noqa: E402
from ancf_fem.io.atomic import atomic_write  # noqa: E402

from test_critical import M_CR, clamped_arch, column, fork_beam  # noqa: E402
from test_torsion import STEEL, tip_twist  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "stability.md"


def torsion_table() -> list[str]:
    rows = ["| section | elements | twist / (TL/GJ), saint-venant | twist / (TL/GJ), section-field |", "|---|---|---|---|"]
    for ratio in (1, 4, 10):
        sec = af.Rectangle(width=0.01 * ratio, height=0.01)
        for n in (2, 4, 16):
            rows.append(f"| {ratio}:1 | {n} | {tip_twist(sec, n):.7f} | {tip_twist(sec, n, 'section-field'):.5f} |")
    return rows


def frequency_table() -> list[str]:
    rows = ["| section | elements | torsion modes 1-3: omega / closed form - 1 |", "|---|---|---|"]
    for w, h, L in ((0.02, 0.02, 0.2), (0.1, 0.01, 1.0)):
        sec = af.Rectangle(width=w, height=h)
        for n in (8, 16, 32):
            beam = af.Beam.straight((0, 0, 0), (L, 0, 0), n, sec, STEEL, name="b")
            model = af.Model([beam])
            model.clamp(beam, "start")
            modes = af.solve_modes(model, k=16)
            idx = modes.select("torsion")[:3]
            exact = (2 * np.arange(1, idx.size + 1) - 1) * np.pi / (2 * L) * np.sqrt(
                STEEL.G * sec.torsion_constant / (STEEL.rho * sec.Ip))
            rows.append(f"| {w / h:.0f}:1 | {n} | " + ", ".join(f"{e:+.2e}" for e in modes.omega[idx] / exact - 1) + " |")
    return rows


def ltb_table() -> list[str]:
    rows = ["| model | elements | linear M/M_cr | reliable | path M/M_cr | kind | time linear / path [s] |",
            "|---|---|---|---|---|---|---|"]
    for elastic in ("continuum", "structural"):
        for n in (8, 16, 32):
            t = time.perf_counter()
            lin = af.solve_buckling(fork_beam(elastic, n), k=1)
            t1 = time.perf_counter() - t
            t = time.perf_counter()
            cp = af.solve_buckling(fork_beam(elastic, n), k=1, method="path").critical_points[0]
            t2 = time.perf_counter() - t
            rows.append(f"| {elastic} | {n} | {lin.load_factors[0]:.5f} | {bool(lin.reliable[0])} | {cp.load_factor:.5f} "
                        f"| {cp.kind} | {t1:.2f} / {t2:.2f} |")
    return rows


def column_arch_table() -> list[str]:
    rows = ["| case | model | linear (first, reliable) | path critical point (kind) |", "|---|---|---|---|"]
    for elastic in ("continuum", "structural"):
        model, _ = column(elastic, 1.0, elements=16)
        lin = af.solve_buckling(model, k=1)
        model2, _ = column(elastic, 1.5, elements=16)
        res = af.solve_static(model2, load_steps=6, critical=True)
        cp = res.critical_points[0]
        rows.append(f"| column P/P_E | {elastic} | {lin.load_factors[0]:.6f} ({bool(lin.reliable[0])}) | "
                    f"{1.5 * cp.load_factor:.6f} ({cp.kind}) |")
    for elastic in ("continuum", "structural"):
        model, _ = clamped_arch(elastic)
        lin = af.solve_buckling(model, k=1)
        cp = af.solve_buckling(model, k=1, method="path").critical_points[0]
        rows.append(f"| clamped arch (rise 8 r, 16 el.) | {elastic} | {lin.load_factors[0]:.4f} ({bool(lin.reliable[0])}; "
                    f"limit estimate {lin.limit_estimate:.3f}) | {cp.load_factor:.5f} ({cp.kind}) |")
    return rows


def main() -> None:
    with warnings.catch_warnings():
        # the solvers' RuntimeWarnings (unreliable linear buckling factors, critical points not located) are what
        # the tables print (the reliability flag, the kind of each critical point): silenced for these runs only
        warnings.simplefilter("ignore", RuntimeWarning)
        parts = ["# Torsion and stability (benchmarks/stability.py)", "",
                 f"M_cr = (pi/L) sqrt(E I_z G J) = {M_CR:.6g} N m for the fork beam (b/h = 1/10, L = 2 m).", "",
                 "## Tip torque: twist / (T L / G J)", *torsion_table(), "",
                 "## Torsion frequencies of a cantilever, (2n - 1) pi / (2L) sqrt(GJ / (rho I_p))",
                 *frequency_table(), "",
                 "## Lateral-torsional buckling, fork supports, equal end moments "
                 "(path expected 1 / sqrt((1 - EI_z/EI_y)(1 - GJ/EI_y)) = 1.0123)", *ltb_table(), "",
                 "## Euler column and clamped shallow arch", *column_arch_table(), ""]
    text = "\n".join(parts)
    print(text)
    atomic_write(RESULTS, lambda fh: fh.write(text.encode()))


if __name__ == "__main__":
    main()
