"""p against h: the paper's cubic element refined in h against the quintic element (order 5) refined in h, on the
elastica, the roll-up and the first four cantilever frequencies, for both elastic models.

Run: ``python benchmarks/p_vs_h.py [--quick]``; writes ``benchmarks/results/p_vs_h.md`` and prints it.

Two errors per case:
- ``vs theory``: against the closed forms (inextensible, shear-rigid elastica u/L = 0.2544202, w/L = 0.6032534 at
  PL^2/EI = 3; roll-up: a full circle, tip gap 0; Euler-Bernoulli frequencies). They contain the model error of an
  extensible, shear-deformable beam at L/h = 100 (about 1e-5 for the elastica, 1e-3 for the 4th frequency,
  rotary inertia and shear), so they level off there whatever the mesh;
- ``vs self``: against the finest quintic mesh of the same elastic model: the discretization error alone, the
  measure for the 1e-4 / 1e-6 thresholds.
Wall time: one solve including model set-up (reference tensors), median of ``repeats`` runs.
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import ancf_fem as af  # noqa: E402

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
L = 1.0
SEC = af.Rectangle(width=0.01, height=0.01)          # L/h = 100, square
EI = MAT.E * SEC.Iy
ELASTICA = np.array([0.2544202, 0.6032534])
BL = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])
EB = BL**2 * math.sqrt(EI / (MAT.rho * SEC.area * L**4))


def _cantilever(order, elements, elastic):
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), elements, SEC, MAT, name="arm", order=order)
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    return beam, model


def elastica(order, elements, elastic):
    beam, model = _cantilever(order, elements, elastic)
    model.force(beam, "end", (0, 0, -3.0 * EI / L**2))
    tip = af.solve_static(model, load_steps=10).position(beam, "end")
    return np.array([(L - tip[0]) / L, -tip[2] / L])


def rollup(order, elements, elastic):
    beam, model = _cantilever(order, elements, elastic)
    model.moment(beam, "end", (0, -2.0 * math.pi * EI / L, 0))
    tip = af.solve_static(model, load_steps=8).position(beam, "end")
    return tip / L                                       # the root is at the origin: tip gap / L = |tip| / L


def frequencies(order, elements, elastic):
    beam, model = _cantilever(order, elements, elastic)
    modes = af.solve_modes(model, k=min(40, model.condensation().free.size - 1))
    # the square section has degenerate pairs (bending about y and z): which member is called bending-y is
    # arbitrary, so take the lower member of each pair of the sorted bending frequencies
    bending = np.sort([w for w, k in zip(modes.omega, modes.kind) if k.startswith("bending")])[::2][:4]
    out = np.full(4, np.nan)
    out[:bending.size] = bending
    return out


def theory_error(problem, value):
    if problem == "elastica":
        return float(np.max(np.abs(value - ELASTICA)))
    if problem == "rollup":
        return float(np.linalg.norm(value))
    return float(np.max(np.abs(value / EB - 1.0)))


def self_error(problem, value, ref):
    if problem == "frequencies":
        return float(np.max(np.abs(value / ref - 1.0)))
    return float(np.max(np.abs(value - ref)))


PROBLEMS = {"elastica": elastica, "rollup": rollup, "frequencies": frequencies}


def run(quick: bool = False, repeats: int = 3):
    meshes = {3: [2, 4, 8, 16, 32] if quick else [2, 4, 8, 16, 32, 64, 128],
              5: [1, 2, 4, 8] if quick else [1, 2, 4, 8, 16, 32]}
    rows = []
    for problem, fn in PROBLEMS.items():
        for elastic in ("continuum", "structural"):
            cases = {}
            for order in (5, 3):
                for n in meshes[order]:
                    times, value, status = [], None, "ok"
                    for _ in range(repeats):
                        t0 = time.perf_counter()
                        try:
                            value = fn(order, n, elastic)
                        except Exception as exc:             # a coarse mesh that does not converge is a result
                            status = f"failed: {type(exc).__name__}"
                            break
                        times.append(time.perf_counter() - t0)
                        if sum(times) > 2.0:
                            break
                    cases[(order, n)] = (value, statistics.median(times) if times else math.nan, status)
                    print(f"{problem:11s} {elastic:10s} order {order} elements {n:4d} {status} "
                          f"{cases[(order, n)][1]:.3f} s", file=sys.stderr)
            ref = cases[(5, meshes[5][-1])][0]
            for (order, n), (value, t, status) in sorted(cases.items()):
                ncoord = (n + 1) * (12 if order == 3 else 21)
                ok = status == "ok" and value is not None and np.all(np.isfinite(value))
                rows.append(dict(problem=problem, elastic=elastic, order=order, elements=n, coordinates=ncoord,
                                 theory=theory_error(problem, value) if ok else math.nan,
                                 self=(self_error(problem, value, ref) if (order, n) != (5, meshes[5][-1]) else 0.0)
                                 if ok else math.nan,
                                 time=t, status=status))
    return rows


def first_below(rows, problem, elastic, order, key, tol):
    for r in sorted((r for r in rows if (r["problem"], r["elastic"], r["order"]) == (problem, elastic, order)),
                    key=lambda r: r["coordinates"]):
        if r[key] < tol and not (key == "self" and r["self"] == 0.0):
            return r
    return None


def report(rows) -> str:
    out = ["# p against h: cubic (order 3) and quintic (order 5) elements refined in h", "",
           "L/h = 100 square steel section, E = 2.1e11, nu = 0.3. Error `vs theory`: closed form (contains the "
           "model error of a shear-deformable extensible beam); `vs self`: against the finest quintic mesh of the "
           "same elastic model (the discretization error). Wall time per solve incl. set-up.", "",
           "| problem | model | order | elements | coordinates | error vs theory | error vs self | wall time [s] | status |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        self_txt = "(reference)" if r["self"] == 0.0 else f"{r['self']:.2e}"
        out.append(f"| {r['problem']} | {r['elastic']} | {r['order']} | {r['elements']} | {r['coordinates']} | "
                   f"{r['theory']:.2e} | {self_txt} | {r['time']:.3f} | {r['status']} |")
    out += ["", "## Fewest coordinates and wall time to reach a tolerance", "",
            "| problem | model | measure | tol | cubic: coordinates / time | quintic: coordinates / time | fewer coords | less time |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for problem in PROBLEMS:
        for elastic in ("continuum", "structural"):
            for key in ("theory", "self"):
                for tol in (1e-4, 1e-6):
                    c = first_below(rows, problem, elastic, 3, key, tol)
                    q = first_below(rows, problem, elastic, 5, key, tol)
                    fmt = lambda r: "not reached" if r is None else f"{r['coordinates']} / {r['time']:.3f} s"
                    fewer = ("-" if c is None and q is None else "quintic" if c is None else "cubic" if q is None
                             else "quintic" if q["coordinates"] < c["coordinates"] else "cubic")
                    less = ("-" if c is None and q is None else "quintic" if c is None else "cubic" if q is None
                            else "quintic" if q["time"] < c["time"] else "cubic")
                    out.append(f"| {problem} | {elastic} | {key} | {tol:g} | {fmt(c)} | {fmt(q)} | {fewer} | {less} |")
    return "\n".join(out) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="coarser mesh series (for a smoke run)")
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args(argv)
    text = report(run(args.quick, args.repeats))
    path = Path(__file__).resolve().parent / "results" / "p_vs_h.md"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
