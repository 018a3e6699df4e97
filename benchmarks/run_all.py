"""Run every convergence study of benchmarks/convergence.py (ours: both elastic models of the 24-coordinate element
and our cable; Exudyn's cable and beam where it is installed) one case at a time, issue 13's absolute targets
(benchmarks/targets.py) and the Newton-loop table, and write benchmarks/RESULTS.md with the plots and tables in
benchmarks/results/.

    python benchmarks/run_all.py [--repeats 9] [--max-repeat-time 2] [--only NAME ...]

BLAS runs single-threaded (OPENBLAS_NUM_THREADS=1, set here before numpy is imported; an explicit value in the
environment is kept): on this shared 2-core machine BLAS threads make the small dense solves and eigensolves 10-100 x
slower (a 102 x 102 eigh: 80 ms with threads, 0.9 ms without), and Exudyn runs single-threaded too.
"""
from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import cProfile  # noqa: E402
import io  # noqa: E402
import platform  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

import convergence  # noqa: E402
import ancf_fem as af  # noqa: E402
from ancf_fem.app import peers, study  # noqa: E402
from ancf_fem.io.atomic import atomic_write  # noqa: E402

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
                if not r.get("is_reference") and r.get("reference_error") is not None:
                    e += f" (<= {study.short(r.get('error_bound'), 2)})"     # with the reference's own error
                cells.append(f"{e} / {r['wall_time_s']:.3g}")
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def headline(res: study.StudyResult) -> list[str]:
    """One line per series: order and the cheapest setting to 1e-3."""
    lines = []
    for s, f in res.fits.items():
        c3, c4 = res.cheapest[s][1e-3], res.cheapest[s][1e-4]
        fmt = (lambda c: "not reached" if c is None else
               f"{study.setting(c)} ({c['coordinates']} coord., {c['wall_time_s']:.3g} s)")
        lines.append(f"{s}: order {'–' if f is None else format(f.order, '.2f')}; 1e-3: {fmt(c3)}; 1e-4: {fmt(c4)}")
    return lines


OURS = ("ours continuum", "ours structural", "ours cable")
#: where the physics of a study differs between the elements (the headline's reasons)
PHYSICS = {
    "cantilever": "the cables have no shear: they are compared with PL^3/3EI, the beams with PL^3/3EI + PL/(k_s G A) "
                  "(their shear part is 8e-5 of the deflection); the cubic Hermite cable is exact for a tip force",
    "elastica": "the reference is inextensible and unshearable; the beams' shear and extension P/GA, P/EA leave a "
                "floor near 2e-5, the cables' extension alone",
    "rollup": "pure bending: the same physics for all elements (no shear force); Exudyn's cable takes the moment "
              "through a Python load user function (PEERS.md)",
    "frequencies": "the reference is Euler-Bernoulli (no shear, no rotary inertia): the cables have neither, the "
                   "beams both (below 1e-4 for mode 4 at L/h = 500)",
    "pendulum": "each series' reference is its own finest run, its error bounded by Richardson's estimate from its "
                "three finest runs (where they show order 2) and added to every scored error; a series whose "
                "finest runs do not show order 2, or that has fewer than three (its refinement stopped by "
                "max_case_time), has no bound and reaches no error (\"not reached\" then means unbounded, not "
                "inaccurate: Exudyn's ANCFBeam, observed order about 1.5, starts from zero accelerations with a "
                "singular Jacobian); the "
                "time-discretization error of different spatial models (Exudyn's ANCFBeam runs at spectral radius "
                "0.6, the others 0.8). The series are not scored against each other: at E = 0.7 MPa the axial "
                "strain is large (peak axial force 0.37 EA) and our continuum model (St. Venant-Kirchhoff, "
                "Green-Lagrange strain) is another material than the engineering-strain models (our structural "
                "model, both cables, Exudyn's ANCFBeam by its source): a static hanging bar gives our three models "
                "and Exudyn's cable their closed forms to 1e-6 (Exudyn's ANCFBeam: 9 % above the engineering-strain "
                "one, not looked into), and "
                "the tip positions at t = 1 s part (z = -0.10 against -0.31 m at 32 elements); from E = 7 MPa the "
                "models agree within mesh error",
}


def _where(res: study.StudyResult, series: str, c: dict | None) -> str:
    if c is None:
        return "not reached"
    if c["parameter"] == "dt":
        return f"dt = {study.short(c['value'], 3)}"
    return f"{c.get('elements_used') or c['value']} el., {c['coordinates']} coord."


def _ratio(a: dict | None, b: dict | None) -> float | None:
    if a is None or b is None or not b["wall_time_s"]:
        return None
    return a["wall_time_s"] / b["wall_time_s"]


def _r(x: float | None) -> str:
    return "–" if x is None else (f"**{x:.2g}**" if x > 1 else f"{x:.2g}")


def headline_table(heads) -> tuple[list[str], list[str]]:
    """The headline: per study and threshold, the fastest of our series (element and model) to the error, its time,
    each Exudyn element's time in the same run and the ratio ours / Exudyn; beside it the like-for-like ratios
    (our cable / Exudyn's cable, our structural model / Exudyn's ANCFBeam). Returns the table and one line per ratio
    above 1 with its reason."""
    out = ["| study | error | best of ours | time [s] | exudyn-cable [s] | ours / exudyn-cable | exudyn-beam [s] | "
           "ours / exudyn-beam | ours cable / exudyn-cable | ours structural / exudyn-beam |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    over = []
    for defn, res in heads:
        for thr in (1e-3, 1e-4):
            c = {s: res.cheapest.get(s, {}).get(thr) for s in res.series}
            ours = [s for s in OURS if c.get(s) is not None]
            best = min(ours, key=lambda s: c[s]["wall_time_s"]) if ours else None
            cb, cc = c.get("exudyn-beam"), c.get("exudyn-cable")
            tb = None if best is None else c[best]
            r_cable, r_beam = _ratio(tb, cc), _ratio(tb, cb)
            like_c, like_b = _ratio(c.get("ours cable"), cc), _ratio(c.get("ours structural"), cb)
            t = lambda x: "not reached" if x is None else f"{x['wall_time_s']:.3g}"  # noqa: E731
            out.append(f"| {defn.name} | {thr:g} | "
                       + ("not reached" if best is None else f"{best} ({_where(res, best, tb)})")
                       + f" | {t(tb)} | {t(cc)} ({_where(res, 'exudyn-cable', cc)}) | {_r(r_cable)} | "
                       f"{t(cb)} ({_where(res, 'exudyn-beam', cb)}) | {_r(r_beam)} | {_r(like_c)} | {_r(like_b)} |")
            what = PHYSICS.get(defn.name, "")
            if best is None:
                over.append(f"{defn.name}, {thr:g}: none of our series reaches the error in the studied range.")
            for peer, ratio in (("exudyn-cable", r_cable), ("exudyn-beam", r_beam)):
                if ratio is None or ratio <= 1:
                    continue
                same = (best == "ours cable") == (peer == "exudyn-cable")
                if same and peer == "exudyn-cable":
                    why = f"the same element and physics ({best} against {peer}): ours is slower, x {ratio:.2g}"
                elif same:
                    why = (f"comparable physics ({best} against {peer}: beams with shear, torsion and section "
                           f"vectors; {what}): ours is slower, x {ratio:.2g}")
                else:
                    why = (f"the physics differs ({best} against {peer}: "
                           + ("a cable against a beam with shear and a section" if peer == "exudyn-beam" else
                              "a beam with shear and a section against a cable") + f"; {what}); ours x {ratio:.2g}")
                over.append(f"{defn.name}, {thr:g}, best of ours / {peer} = {ratio:.2g}: {why}.")
            for name, ratio, peer in (("ours cable", like_c, "exudyn-cable"), ("ours structural", like_b, "exudyn-beam")):
                if ratio is not None and ratio > 1 and name != best:
                    note = "the same element" if name == "ours cable" else \
                        "both with shear and torsion (Exudyn's ANCFBeam: linear in x, section vectors r_y, r_z)"
                    over.append(f"{defn.name}, {thr:g}, like for like {name} / {peer} = {ratio:.2g} ({note}): "
                                f"ours is slower.")
    return out, over


def every_series_table(heads) -> list[str]:
    """Every series' time to 1e-3 and 1e-4 (the setting in brackets), one row per study and threshold."""
    names = list(OURS) + list(study.PEERS)
    out = ["| study | error | " + " | ".join(names) + " |", "|" + " --- |" * (len(names) + 2)]
    for defn, res in heads:
        for thr in (1e-3, 1e-4):
            cells = []
            for s in names:
                c = res.cheapest.get(s, {}).get(thr) if s in res.series else None
                cells.append("–" if s not in res.series else "not reached" if c is None else
                             f"{c['wall_time_s']:.3g} s ({_where(res, s, c)})")
            out.append(f"| {defn.name} | {thr:g} | " + " | ".join(cells) + " |")
    return out


def _profile_summary(text: str, wall: float) -> str:
    """The element kernel's share of a profiled solve and the top three entries by own time."""
    rows = []
    for ln in text.splitlines()[1:]:
        parts = ln.split(None, 5)
        if len(parts) == 6:
            try:
                rows.append((float(parts[1]), float(parts[3]), parts[5]))
            except ValueError:
                pass
    # the evaluator's __call__, or (when its own time falls out of the top rows) the compiled kernel inside it
    kernel = max([cum for _, cum, name in rows if ("cable.py" in name and "__call__" in name)
                  or ("cable_kernel.py" in name and "(_evaluate)" in name)], default=0.0)
    top = ", ".join(f"{name.rsplit('/', 1)[-1]} {own:.3f} s" for own, _, name in rows[:3])
    return (f"the cable kernel (ancf_fem/energy/cable.py __call__, compiled in cable_kernel.py) "
            f"{100 * kernel / wall:.0f} % of the {wall:.3f} s; "
            f"top entries by own time: {top}")


def profile_static(defn, elastic: str, elements: int, top: int = 12, element: str | None = None) -> tuple[str, float]:
    """cProfile of our static solve of a study's scene (top entries by own time) and its wall time; ``element``
    'cable' runs it on our cable."""
    d = study.scene_dict(defn.scene)
    study.set_elastic(d, elastic)
    d["beams"][0]["elements"] = elements
    if element:
        d["beams"][0]["element"] = element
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
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--max-repeat-time", type=float, default=2.0)
    ap.add_argument("--target-repeats", type=int, default=9)
    ap.add_argument("--only", nargs="*", default=None,
                    help="study names, and/or 'targets', 'newton', 'fixed' (the profiles run with 'elastica')")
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
    for name, label, elastic, n, element in (("elastica", "elastica, continuum, 23 elements", "continuum", 23, None),
                                             ("elastica", "elastica, structural, 23 elements", "structural", 23, None),
                                             ("elastica", "elastica, cable, 23 elements", "continuum", 23, "cable"),
                                             ("rollup", "roll-up, cable, 11 elements", "continuum", 11, "cable")):
        if args.only and name not in args.only:
            continue
        defn = next(d for d in convergence.definitions() if d.name == name)
        text, wall = profile_static(defn, elastic, n, element=element)
        profiles.append((label, text, wall))
    targets_rows = None
    if not args.only or "targets" in args.only:
        import targets
        print("== targets", file=sys.stderr, flush=True)
        targets_rows = targets.rows(args.target_repeats)
    fixed = None
    if not args.only or "fixed" in args.only:
        import fixed_cost
        print("== fixed cost", file=sys.stderr, flush=True)
        fixed = fixed_cost.rows()
    loop = None
    if not args.only or "newton" in args.only:
        import newton_loop
        print("== newton loop", file=sys.stderr, flush=True)
        loop = newton_loop.table()
    total = time.perf_counter() - t_all
    write_results(heads, sections, profiles, total, have_exudyn, args, loop, targets_rows, fixed)
    print(f"wrote {HERE / 'RESULTS.md'} in {total:.0f} s", file=sys.stderr)
    return 0


def write_results(heads, sections, profiles, total, have_exudyn, args, loop=None, targets_rows=None,
                  fixed=None) -> None:
    try:
        import exudyn
        exu_version = exudyn.__version__
    except ImportError:
        exu_version = None
    try:
        load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        load = "unknown"
    blas = os.environ.get("OPENBLAS_NUM_THREADS")
    out = ["# Convergence and cost: ancf-fem against references and peers", "",
           "Written by `python benchmarks/run_all.py` (do not edit by hand). Every study varies one setting, runs "
           "the scene for both elastic models of the 24-coordinate element (continuum: St. Venant-Kirchhoff over the "
           "section with the Poisson-locking remedy and St. Venant torsion; structural: paper eq. 27 with the polar "
           "section frame and Timoshenko shear), for our gradient-deficient cable (r, r_x: 6 coordinates per node; "
           "axial strain and bending only) and, at equal coordinates, for Exudyn's 12-coordinate ANCF cable and "
           "18-coordinate ANCF beam, and measures the error against the reference named in each table and the wall "
           "time.", "",
           f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy "
           f"{np.__version__}, ancf-fem {af.__version__}"
           + (f", Exudyn {exu_version}" if exu_version else ", Exudyn not installed (peer columns missing)")
           + f". Total run time {total:.0f} s; load average at the end (1 / 5 / 15 min): {load}.", "",
           f"BLAS: OPENBLAS_NUM_THREADS={blas} (run_all.py sets 1 before numpy is imported unless the environment "
           "gives a value): with BLAS threads the small dense solves and eigensolves are 10-100 x slower on this "
           "shared 2-core machine; Exudyn runs single-threaded as well.", "",
           f"Timing: one case at a time (jobs = 1), median of up to {args.repeats} solves per case (fewer once a "
           f"case's solves passed {args.max_repeat_time:g} s), measured inside the process that ran the case. Ours: "
           "the analysis (`Scene.run`'s solve time for the first solve, `Scene.analyse` for the repeats: assembly "
           "of the forms it needs and the solver, no result.json or other output; modal: the matrices and the "
           "eigensolve, the modes' names (`Modes.kind`) being computed on first read, after the timed region); "
           "Exudyn: `mbs.Assemble()` and the solve (modal: the matrices and scipy's dense eigensolver; its bending "
           "modes are picked outside its timed region): both sides time the same steps, the matrices and an "
           "eigensolve, but not the same algorithm: ours solves the decoupled blocks of K and M "
           "(`modal.coupling_components`), the driver one full dense `scipy.linalg.eigh` of the whole pencil, most "
           "of its time at these sizes (0.39 ms at 67 free coordinates), so the frequencies rows measure that choice "
           "as well as Exudyn. The machine is shared "
           "with other work, so single timings can scatter by a factor of two; compare orders of magnitude.", "",
           "Errors: static and dynamic positions |x - x_ref| / |x_ref - x_0| (relative to the reference "
           "displacement; for the small-load closed form the deflection component); frequencies: the largest "
           "relative error over bending modes 1-4 of both planes. Equal coordinates: the refinement value is the "
           "element count of our 24-coordinate element (12 per node); our cable and Exudyn's elements run the count "
           "with as many coordinates (cable 2n + 1, ANCFBeam (4n + 1) / 3).", ""]
    if heads:
        table, over = headline_table(heads)
        out += ["## Headline: time to 1e-3 and 1e-4, the best of ours against Exudyn in the same run", "",
                "Per study and error: the fastest of our series that reaches it (element and model named, with its "
                "setting), its wall time, each Exudyn element's time to the same error and the ratio ours / Exudyn "
                "(bold: above 1, ours slower); the last two columns compare like with like. Within the studied "
                "refinements (elements 2-95, 191 for the frequencies; dt from 0.02 s halved per series until "
                "its reference is established or its next run would exceed max_case_time, its finest run the "
                "reference), so a time is that of the "
                "cheapest studied setting, not of the exact error.", ""] + table + [""]
        out += ["### Rows with a ratio above 1, and why", ""]
        out += [f"- {line}" for line in over] or ["- none"]
        for label, text, wall in profiles:
            if "cable" in label:
                out.append(f"- Where our cable's time goes ({label}, profiled below): {_profile_summary(text, wall)}.")
        if fixed:
            import fixed_cost
            out += ["- The cable rows above 1 are rows of fixed cost (`python benchmarks/fixed_cost.py`, CPU time, "
                    "median of 30 freshly built models, in this run): a solve's set-up (supports check, "
                    "condensation, reduction map, linear solver, element evaluator; for modes the mass matrix) "
                    "and a few Python-level array operations per Newton iteration or per eigensolve block, each "
                    "microseconds, against Exudyn's compiled loop; the mode naming is shown on its own, outside the "
                    "total, as it is outside both sides' timed analyses.", ""] + fixed_cost.markdown(fixed)
        out += ["", "Physics per study: " + "; ".join(f"**{k}**: {v}" for k, v in PHYSICS.items()) + ".", ""]
        out += ["### Every series' time to the error (cheapest studied setting)", ""] + every_series_table(heads) + [""]
    if targets_rows:
        import targets
        out += ["## Issue 13's absolute targets", "",
                "`OPENBLAS_NUM_THREADS=1 python benchmarks/targets.py` (steel, L = 1 m, 10 mm square, clamped): the "
                "whole user-side run (model built, supported, loaded, solved) through the Python API, median and "
                f"min-max of {args.target_repeats} runs; the fewest load steps (and, for the elastica, elements) "
                "that reach the error, found in the same run. Frequencies: largest relative error of bending modes "
                "1-4 against Euler-Bernoulli (the structural model has shear and rotary inertia, which Euler-Bernoulli "
                "leaves out: about 2e-3 for mode 4 at L/h = 100).", ""] \
            + targets.markdown(targets_rows, args.target_repeats) + [""]
    out += ["## Headlines per study (orders and cheapest settings)", ""]
    for defn, res in heads:
        out.append(f"**{defn.title}**")
        out.append("")
        out += [f"- {line}" for line in headline(res)]
        out.append("")
    out += sections
    if profiles:
        out += ["## Profiles of our static solves", "",
                "cProfile of our solves of the study scenes (elastica: 10 load steps; roll-up: 4), top entries by "
                "own time (the profiler's overhead inflates the wall time):", ""]
        for elastic, text, wall in profiles:
            out += [f"### {elastic} ({wall:.2f} s with the profiler)", "", "```", text, "```", ""]
    if loop:
        out += ["## The Newton loop: where an iteration's time goes, and how many iterations", "",
                "`python benchmarks/newton_loop.py` (steel, L = 1 m, 10 mm square, clamped, 10 load steps; medians of 3). "
                "Per iteration: the whole loop, the element kernel's residual + tangent, factorization + solves "
                "(banded LAPACK for these chains), and the rest (scatter into the pattern, condensation map, loads, "
                "convergence tests, the path predictor). Variants: the default (the path predictor, "
                "ancf_fem/solvers/predictor.py, and the mixed-integration-point tangent of every energy, "
                "Model.mixed_data), the mixed tangent without the predictor, and the displacement tangent from the "
                "converged state as before; the last column is the largest difference of the final state from the "
                "one the displacement Newton reaches.", ""] + loop + [""]
    text = "\n".join(out).encode()
    atomic_write(HERE / "RESULTS.md", lambda fh: fh.write(text))      # whole or not at all


if __name__ == "__main__":
    sys.exit(main())
