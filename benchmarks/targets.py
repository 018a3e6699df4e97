"""Issue 13's absolute targets, each the whole user-side cost of one run (model built, supported, loaded, solved),
as median and spread (min-max) of repeated runs, for the cable and the structural model:

- roll-up of a 16-element beam under M = 2 pi EI / L to a tip gap of 1e-3 L (target <= 0.1 s);
- the elastica PL^2/EI = 3 to 1e-3 (target <= 0.05 s);
- the bending frequencies 1-4 of a 16-element cantilever (target <= 0.02 s).

Steel, L = 1 m, 10 mm square (the frequencies: the same beam; the cable and the Euler-Bernoulli reference have no
rotary inertia or shear, so the structural model's error there includes the Rayleigh-Timoshenko correction of
order (r_g / L)^2 ~ 1e-4 for mode 4). The roll-up and the elastica take, among the load steps (1, 2, 4, 8) and
for the elastica the elements (4, 6, 8, 12, 16, 23) whose run converges to the target error, the fastest
(time-to-accuracy: each screened by a median of 3 runs); the table says which. Run with OPENBLAS_NUM_THREADS=1 (benchmarks/run_all.py sets it): small dense LAPACK calls are 10-100 x slower
with BLAS threads on a shared 2-core machine.

    OPENBLAS_NUM_THREADS=1 python benchmarks/targets.py [--repeats 9]
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import ancf_fem as af  # noqa: E402
from ancf_fem.app.cases import ELASTICA_3, steel_cantilever  # noqa: E402
from ancf_fem.errors import SolverError  # noqa: E402

U, W = ELASTICA_3
BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])
#: (label, Beam.straight element, Model elastic)
CHOICES = (("ours cable", "cable", "continuum"), ("ours structural", None, "structural"))


def rollup(n: int, steps: int, element, elastic: str) -> float:
    """Tip gap / L under the roll-up moment (bending in the x-z plane)."""
    m, b = steel_cantilever(n, elastic, element, load="rollup")
    return float(np.linalg.norm(af.solve_static(m, load_steps=steps).position(b, "end")))


def elastica(n: int, steps: int, element, elastic: str) -> float:
    """|x_tip - x_ref| / |x_ref - x_0| (the study's error) against the elastica table."""
    m, b = steel_cantilever(n, elastic, element, load="elastica")
    tip = np.asarray(af.solve_static(m, load_steps=steps).position(b, "end"))
    ref = np.array([1 - U, 0.0, -W])
    return float(np.linalg.norm(tip - ref) / np.linalg.norm(ref - np.array([1.0, 0, 0])))


def frequencies(n: int, element, elastic: str) -> float:
    """Largest relative error of bending modes 1-4 (one plane: the square section's two are equal) against
    Euler-Bernoulli."""
    m, b = steel_cantilever(n, elastic, element)
    modes = af.solve_modes(m, k=12)
    EI, rhoA = b.material.E * b.section.Iy, b.material.rho * b.section.area
    exact = BETA_L ** 2 * np.sqrt(EI / rhoA)
    sel = modes.select("bending-y")[:4]
    return float(np.max(np.abs(np.asarray(modes.omega)[sel] / exact - 1)))


def _fastest(candidates, fn, target: float, screen: int = 3):
    """Time-to-accuracy: among the candidate settings whose run converges with error <= target, the fastest
    (median of ``screen`` runs each): (setting, error), or (None, last error) when none reaches the target. Not the
    first in the list: more load steps or elements can be cheaper (a big step that Newton cuts costs more than
    two that converge)."""
    err, best = None, None
    for c in candidates:
        try:
            err = fn(*c)
        except SolverError:
            continue
        if err <= target:
            t = _timed(lambda: fn(*c), screen)[0]
            if best is None or t < best[0]:
                best = (t, c, err)
    return (best[1], best[2]) if best is not None else (None, err)


def _timed(fn, repeats: int) -> tuple[float, float, float]:
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), min(ts), max(ts)


def rows(repeats: int = 9) -> list[dict]:
    """One row per (target, choice): setting, error, goal, median, min, max."""
    out = []
    steps = (1, 2, 4, 8)
    for label, element, elastic in CHOICES:
        specs = (
            ("roll-up M = 2 pi EI/L, 16 elements: tip gap / L <= 1e-3", 0.1, 1e-3,
             [(16, s) for s in steps], lambda n, s: rollup(n, s, element, elastic),
             lambda n, s: f"16 el., {s} load step{'s' if s > 1 else ''}"),
            ("elastica PL^2/EI = 3: tip error <= 1e-3", 0.05, 1e-3,
             [(n, s) for n in (4, 6, 8, 12, 16, 23) for s in steps], lambda n, s: elastica(n, s, element, elastic),
             lambda n, s: f"{n} el., {s} load step{'s' if s > 1 else ''}"),
            ("frequencies 1-4, 16-element cantilever", 0.02, math.inf,
             [(16,)], lambda n: frequencies(n, element, elastic), lambda n: f"{n} el."),
        )
        for name, goal, target, candidates, fn, describe in specs:
            setting, err = _fastest(candidates, fn, target)
            row = {"target": name, "choice": label, "goal_s": goal, "error": err}
            if setting is None:
                row.update(setting="not reached", median_s=None, min_s=None, max_s=None)
            else:
                med, lo, hi = _timed(lambda: fn(*setting), repeats)
                row.update(setting=describe(*setting), median_s=med, min_s=lo, max_s=hi)
            out.append(row)
            print(f"  {label}: {name}: {row['setting']}, error {err}, median {row['median_s']}", file=sys.stderr,
                  flush=True)
    return out


def markdown(rs: list[dict], repeats: int) -> list[str]:
    out = [f"| target | goal [s] | choice | setting | error | median [s] | min-max [s] ({repeats} runs) | met |",
           "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rs:
        med = "–" if r["median_s"] is None else f"{r['median_s']:.4f}"
        spread = "–" if r["min_s"] is None else f"{r['min_s']:.4f}-{r['max_s']:.4f}"
        met = "–" if r["median_s"] is None else ("yes" if r["median_s"] <= r["goal_s"] else "no")
        err = "–" if r["error"] is None else f"{r['error']:.2e}"
        out.append(f"| {r['target']} | {r['goal_s']:g} | {r['choice']} | {r['setting']} | {err} | {med} | "
                   f"{spread} | {met} |")
    return out


if __name__ == "__main__":
    from timing import repeats_option
    repeats = repeats_option(__doc__, 9)
    print("\n".join(markdown(rows(repeats), repeats)))
