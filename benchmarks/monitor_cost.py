"""What critical-point monitoring costs a static solve (issue 13, "simulate only the effects a scene calls for"):
wall time of ``solve_static`` with ``critical="auto"`` against ``critical=False`` and the monitor's work per solve
(determinant signs, inertia counts, real eigensolves), for the 16-element cable roll-up (moments: determinant sign
per step, eigenvalues only where it flips) in 1 and 4 load steps and the 11-element structural elastica (dead
loads: inertia per step).

    OPENBLAS_NUM_THREADS=1 python benchmarks/monitor_cost.py [repeats]     # prints a markdown table
"""
from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import ancf_fem as af  # noqa: E402
from ancf_fem.solvers import critical  # noqa: E402
from ancf_fem.app.cases import steel_cantilever  # noqa: E402



def _model(n: int, element, elastic: str, load: str):
    return steel_cantilever(n, elastic, element, load=load)[0]


CASES = (("cable roll-up, 16 el., 1 step", (16, "cable", "continuum", "rollup"), 1),
         ("cable roll-up, 16 el., 4 steps", (16, "cable", "continuum", "rollup"), 4),
         ("structural elastica, 11 el., 10 steps", (11, None, "structural", "elastica"), 10))


def _counting():
    """Wrap the monitor's entry points to count the work per solve (restored by the caller)."""
    counts = {"inertia": 0, "monitors": []}
    orig_init, orig_nc = critical.PathMonitor.__init__, critical.negative_count

    def init(self, *a, **k):
        orig_init(self, *a, **k)
        counts["monitors"].append(self)

    def nc(A):
        counts["inertia"] += 1
        return orig_nc(A)
    critical.PathMonitor.__init__, critical.negative_count = init, nc
    return counts, (orig_init, orig_nc)


def rows(repeats: int) -> list[str]:
    out = ["| case | critical | median [ms] | min-max [ms] | critical points | per solve: sign checks | inertia counts | "
           "real eigensolves |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for label, spec, steps in CASES:
        for crit in ("auto", False):
            af.solve_static(_model(*spec), load_steps=steps, critical=crit)       # warm-up (caches, numba)
            counts, orig = _counting()
            times, res = [], None
            try:
                for _ in range(repeats):
                    m = _model(*spec)
                    t = time.perf_counter()
                    res = af.solve_static(m, load_steps=steps, critical=crit)
                    times.append(time.perf_counter() - t)
            finally:
                critical.PathMonitor.__init__, critical.negative_count = orig
            mons = counts["monitors"]
            signs = sum(mo.sign_checks for mo in mons) / repeats
            eig = sum(mo.eigen_solves for mo in mons) / repeats
            out.append(f"| {label} | {crit} | {1e3 * statistics.median(times):.2f} | {1e3 * min(times):.2f}-"
                       f"{1e3 * max(times):.2f} | {len(res.critical_points)} | {signs:g} | "
                       f"{counts['inertia'] / repeats:g} | {eig:g} |")
    return out


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 9
    print(f"load average {os.getloadavg()[0]:.2f}; medians of {n}")
    print("\n".join(rows(n)))
