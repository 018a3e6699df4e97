"""Run every convergence study of benchmarks/convergence.py (ours, both elastic models, and Exudyn's cable and beam
where it is installed) one case at a time, and write benchmarks/RESULTS.md with the plots in benchmarks/results/.

    python benchmarks/run_all.py [--repeats 3] [--max-repeat-time 2] [--only NAME ...]
"""
from __future__ import annotations

import argparse
import cProfile
import io
import os
import platform
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import convergence  # noqa: E402
import ancf_fem as af  # noqa: E402
from ancf_fem import peers, study  # noqa: E402

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"


def side_by_side(res: study.StudyResult) -> str:
    """Error and wall time of every series at equal coordinates (or equal dt), one row per refinement."""
    series = res.series
    key = "value" if res.rows and res.rows[0]["parameter"] == "dt" else "coordinates"
    values = sorted({r[key] for r in res.rows if r.get(key) is not None}, key=float,
                    reverse=key == "value")
    head = [("dt [s]" if key == "value" else "coordinates")] + [f"{s}: error / time [s]" for s in series]
    out = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for v in values:
        cells = [study.short(v, 4)]
        for s in series:
            r = next((r for r in res.table(s) if r.get(key) == v), None)
            if r is None:
                cells.append("")
            elif r["status"] != "ok":
                cells.append(r["status"])
            else:
                e = "reference" if r.get("is_reference") else study.short(r.get("error"), 2)
                cells.append(f"{e} / {r['wall_time_s']:.3g}")
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def headline(res: study.StudyResult) -> list[str]:
    """One line per series: order and the cheapest setting to 1e-3."""
    lines = []
    for s, f in res.fits.items():
        c3, c4 = res.cheapest[s][1e-3], res.cheapest[s][1e-4]
        fmt = (lambda c: "not reached" if c is None else
               f"{c['parameter']} = {study.short(c['value'], 4)} ({c['coordinates']} coord., {c['wall_time_s']:.3g} s)")
        lines.append(f"{s}: order {'–' if f is None else format(f.order, '.2f')}; 1e-3: {fmt(c3)}; 1e-4: {fmt(c4)}")
    return lines


def profile_static(defn, elastic: str, elements: int, top: int = 12) -> tuple[str, float]:
    """cProfile of our static solve of a study's scene (top entries by own time) and its wall time."""
    d = study.scene_dict(defn.scene)
    study.set_elastic(d, elastic)
    d["beams"][0]["elements"] = elements
    d["output"] = {"vtk": False, "png": False}
    scene = af.Scene.from_dict(d)
    model = scene.build_model()
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    af.solve_static(model, load_steps=scene.analysis.parameters()["load_steps"])
    prof.disable()
    wall = time.perf_counter() - t0
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(top)
    lines = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    body = [ln.replace(str(Path(af.__file__).parent.parent) + "/", "") for ln in lines[start:start + top + 1]]
    body = [ln.replace(sys.prefix, "<python>") for ln in body]
    return "\n".join(body), wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--max-repeat-time", type=float, default=2.0)
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args(argv)
    RESULTS.mkdir(exist_ok=True)
    have_exudyn = peers.exudyn_available()
    peer_list = study.PEERS if have_exudyn else ()
    t_all = time.perf_counter()
    sections, heads, results = [], [], {}
    for defn in convergence.definitions():
        if args.only and defn.name not in args.only:
            continue
        print(f"== {defn.name}", file=sys.stderr, flush=True)
        t0 = time.perf_counter()
        res = convergence.run(defn, repeats=args.repeats, max_repeat_time=args.max_repeat_time, jobs=1,
                              peers=peer_list, progress=sys.stderr)
        results[defn.name] = res
        files = res.write(RESULTS, defn.name)
        took = time.perf_counter() - t0
        pngs = [files[k] for k in ("error_vs_coordinates", "error_vs_time", "time_vs_coordinates")]
        heads.append((defn, res))
        body = [f"## {defn.title}", "", defn.why, "",
                f"Files: [{defn.name}.csv](results/{defn.name}.csv), [{defn.name}.json](results/{defn.name}.json). "
                f"Study time {took:.0f} s.", "",
                " ".join(f"![{p.stem}](results/{p.name})" for p in pngs), "",
                "### At equal coordinates" if res.rows[0]["parameter"] != "dt" else "### At equal time steps", "",
                side_by_side(res), "",
                "### Convergence orders and cheapest settings", "", study.fits_markdown(res), "",
                "<details><summary>Full table</summary>", "", res.markdown(defn.title, level=3), "</details>", ""]
        sections.append("\n".join(body))
    profiles = []
    if not args.only or "elastica" in args.only:
        defn = next(d for d in convergence.definitions() if d.name == "elastica")
        for elastic in ("continuum", "structural"):
            text, wall = profile_static(defn, elastic, 23)
            profiles.append((elastic, text, wall))
    loop = None
    if not args.only or "newton" in args.only:
        import newton_loop
        print("== newton loop", file=sys.stderr, flush=True)
        loop = newton_loop.table()
    total = time.perf_counter() - t_all
    write_results(heads, sections, profiles, total, have_exudyn, args, loop)
    print(f"wrote {HERE / 'RESULTS.md'} in {total:.0f} s", file=sys.stderr)
    return 0


def write_results(heads, sections, profiles, total, have_exudyn, args, loop=None) -> None:
    try:
        import exudyn
        exu_version = exudyn.__version__
    except ImportError:
        exu_version = None
    out = ["# Convergence and cost: ancf-fem against references and peers", "",
           "Written by `python benchmarks/run_all.py` (do not edit by hand). Every study varies one setting, runs "
           "the scene for both elastic models of the 24-coordinate element (continuum: St. Venant-Kirchhoff over the "
           "section with the Poisson-locking remedy; structural: paper eq. 27) and, at equal coordinates, for "
           "Exudyn's 12-coordinate ANCF cable and 18-coordinate ANCF beam, and measures the error against the "
           "reference named in each table and the wall time.", "",
           f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy "
           f"{np.__version__}, ancf-fem {af.__version__}"
           + (f", Exudyn {exu_version}" if exu_version else ", Exudyn not installed (peer columns missing)")
           + f". Total run time {total:.0f} s.", "",
           f"Timing: one case at a time (jobs = 1), median of up to {args.repeats} solves per case (fewer once a "
           f"case's solves passed {args.max_repeat_time:g} s), measured inside the process that ran the case. Ours: "
           "the analysis (`Scene.run`'s solve time: assembly of the forms it needs and the solver); Exudyn: "
           "`mbs.Assemble()` and the solve (modal: the matrices and scipy's dense eigensolver). The machine is shared "
           "with other work, so single timings can scatter by a factor of two; compare orders of magnitude.", "",
           "Errors: static and dynamic positions |x - x_ref| / |x_ref - x_0| (relative to the reference "
           "displacement; for the small-load closed form the deflection component); frequencies: the largest "
           "relative error over bending modes 1-4 of both planes.", "",
           "## Headlines", ""]
    for defn, res in heads:
        out.append(f"**{defn.title}**")
        out.append("")
        out += [f"- {line}" for line in headline(res)]
        out.append("")
    out += sections
    if profiles:
        out += ["## Where we are slower", "",
                "At equal coordinates Exudyn's cable is one to three orders of magnitude faster (tables above). A "
                "profile of our elastica solve at 23 elements (288 coordinates, 10 load steps), top entries by own "
                "time:", ""]
        for elastic, text, wall in profiles:
            out += [f"### {elastic} ({wall:.2f} s with the profiler)", "", "```", text, "```", ""]
        out += [WHY, ""]
    if loop:
        out += ["## The Newton loop: where an iteration's time goes, and how many iterations", "",
                "`python benchmarks/newton_loop.py` (steel, L = 1 m, 10 mm square, clamped, 10 load steps; medians of 3). "
                "Per iteration: the whole loop, the element kernel's residual + tangent, factorization + solves "
                "(banded LAPACK for these chains), and the rest (scatter into the pattern, condensation map, loads, "
                "convergence tests). \"mixed\": the mixed-integration-point tangent (the continuum default); "
                "\"approximate mixed\": its second-order form from the evaluator's initial-stress matrix (opt-in); "
                "\"displacement\": the plain tangent, as before issue 13 (then 9-13 iterations per step and about 12 ms per iteration at 8 "
                "continuum elements, of which 0.8 ms kernel).", ""] + loop + [""]
    out += [FINDINGS]
    (HERE / "RESULTS.md").write_text("\n".join(out))


WHY = """Why. Continuum: no single hot spot; the time is spread over scipy.sparse bookkeeping (thousands of
matrix constructions and format checks per solve: assembly from triplets, the condensation T^T K T, products),
SuperLU and the vectorized kernel, each called per Newton iteration and again in the line search. That is a fixed
cost of some milliseconds per iteration, where Exudyn's compiled element loop with a reused sparsity pattern takes
tens of microseconds; it grows slowly with the element count. Structural: one function,
`forms/structural.py:_invariant_curvature` (the dense product of the invariants' second derivatives with the
derivative map `Mc`, about 3 ms per call), takes 40 % of the solve (a third to a half between runs), and `structural_density` around it most of
the rest: the structural energy is several times dearer per iteration than the continuum one, although it needs far
fewer elements for the same error."""


FINDINGS = """## Findings in the core (slow or wrong), with reproduction

1. **The structural energy has no shear flexibility under a tip force.** The small-load cantilever converges to
   PL^3/3EI exactly (95 elements: -8e-8 relative), not to PL^3/3EI + PL/(k_s G A): the shear part of the deflection
   is missing (measured/expected shear part -0.001; the continuum model gives 0.64 and rising, Exudyn's ANCFBeam
   0.80). Its error therefore stalls at the shear ratio 7.7e-5 for L/h = 100 (larger for stockier beams).
   Reproduce: `python benchmarks/convergence.py cantilever` (ours structural rows), or `ancf study` on the same
   scene with `--vary elements=23,47,95 --vary elastic=structural`.
2. **The structural soft pendulum runs away.** With generalized-alpha (rho_inf 0.8 or 0.5) and 8 elements the
   structural pendulum stretches far more than the continuum one (distance tip-pin at t = 0.5 s: 1.59 m against 1.33
   m, for a 1.2 m rod, at dt = 5e-3; the energy is conserved to 1e-2 J, so it is not the integrator), and after
   about 0.8-0.98 s the energy check stops the run at every dt from 0.02 to 0.00125 s; at dt = 0.000625 s it
   completes in 1648 steps (20-50 s between runs) with the tip 4.95 m below the pin. The continuum model and both Exudyn elements
   keep the tip-pin distance within 2 % of L (dt <= 0.01 s). Reproduce: `python benchmarks/convergence.py pendulum`, or
   `af.solve_dynamic(model, t_end=0.5, dt=5e-3)` on `Model([Beam.straight((0,0,0), (1.2,0,0), 8,
   Rectangle(0.2, 0.009), Material(E=0.7e6, nu=0, rho=5540))], elastic="structural")` pinned at the start, gravity
   (0, 0, -9.81), against `elastic="continuum"`.
3. **The structural energy is slow**: `_invariant_curvature` (above) is a third to a half of every structural solve.
4. **The dense modal solver is used where the sparse one is faster**: `modal.DENSE_LIMIT = 600` free coordinates
   sends the 47-element cantilever (567 free) to the dense shift-invert (about 1 s), while 95 elements (1143 free)
   go to eigsh and take 0.3 s (frequencies table: time falls from 576 to 1152 coordinates).
5. **One or two axial Gauss points make the continuum model singular** (zero-energy modes): Newton fails at the first
   load step (`ancf study SCENE --vary quadrature=1,2,3,5`: 1 and 2 fail, 3 and 5 agree to 1e-11 on a linear
   problem). `Model(axial_points=...)` accepts 1..20 without saying so.
6. **The continuum element locks in slender bending**: at L/h = 500 (frequencies) it needs 191 elements for 1e-4
   where the structural energy needs 95, and in the roll-up it does not reach 1e-4 at 95 elements. This is the
   known behaviour of the linear section field, not a bug, but it is what the accuracy costs.
"""


if __name__ == "__main__":
    sys.exit(main())
