"""The ``ancf`` command: run a scene file, run a convergence study of it, run the built-in demo, or run the element
self-checks."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from . import selfcheck
from .demo import demo_scene
from .scene import AnalysisUnavailable, Scene, SceneError, SceneRun
from ..solvers.static import SolverError

#: exit codes: 1 a check or a solve failed, 2 the input is wrong, 3 the analysis is not available
EXIT_FAILED, EXIT_INPUT, EXIT_UNAVAILABLE = 1, 2, 3


def summary(run: SceneRun) -> str:
    """Printable summary of a run: end positions (against the elastica where it applies), the analysis'
    own numbers, iterations, wall time and the files written."""
    d = run.data
    head = (f"{d['title'] or 'scene'}\n  {d['analysis']['kind']} analysis, {d['elastic']} energy, "
            f"{d['n_coordinates']} coordinates ({d['n_free']} free), element {d['element']}")
    rows = [head, "", f"  {'beam':<12} {'point':<6} {'x [m]':>13} {'y [m]':>13} {'z [m]':>13}"]
    for name, b in d["beams"].items():
        for where in ("start", "end"):
            rows.append(f"  {name:<12} {where:<6} " + " ".join(f"{v:13.6f}" for v in np.asarray(b[where])))
    for lp in d.get("load_points", []):
        if isinstance(lp["at"], str):
            continue  # a beam end, shown above
        rows.append(f"  {lp['beam']:<12} {'s=' + format(lp['at'], '.4g'):<6} "
                    + " ".join(f"{v:13.6f}" for v in np.asarray(lp["position"])) + f"   ({lp['kind']} {lp['load']})")
    if d.get("load_factors") and d["analysis"]["kind"] == "arclength":
        lf = np.asarray(d["load_factors"])
        falls = np.flatnonzero(np.diff(lf) < 0)
        limit = f"; limit point at load factor {lf[falls[0]]:.6g} (step {falls[0] + 1})" if falls.size else ""
        rows.append(f"  load factor  {lf[-1]:.6g} after {lf.size} steps{limit}")
    ref = d.get("reference")
    if ref is not None:
        name = next(iter(d["beams"]))
        tip, got = np.asarray(ref["tip"]), np.asarray(d["beams"][name]["end"])
        L = d["beams"][name]["length"]
        rows.append(f"  {'elastica':<12} {'end':<6} " + " ".join(f"{v:13.6f}" for v in tip))
        rows.append(f"  {'difference':<12} {'':<6} " + " ".join(f"{v:13.2e}" for v in got - tip)
                    + f"   |diff| / L = {np.linalg.norm(got - tip) / L:.2e}")
        rows.append(f"  (elastica: PL^2/EI = {ref['alpha']:.4g}, ML/EI = {ref['beta']:.4g}, inextensible and "
                    "unshearable; the difference shrinks with more elements)")
    if "modes" in d:
        f = np.asarray(d["modes"]["frequency_hz"])
        rows.append("")
        rows += [f"  mode {i + 1:2d}  {fi:12.5e} Hz  {k}" for i, (fi, k) in enumerate(zip(f, d["modes"]["kind"]))]
    if "buckling" in d:
        rows.append("")
        rows += [f"  buckling mode {i + 1:2d}  load factor {lf:.6g}"
                 for i, lf in enumerate(np.asarray(d["buckling"]["load_factors"]))]
    if "dynamic" in d:
        dyn = d["dynamic"]
        rows.append(f"\n  {dyn['steps']} time steps to t = {np.asarray(dyn['time'])[-1]:.6g} s")
        for k, v in dyn["energy"].items():
            v = np.asarray(v)
            if v.size:
                rows.append(f"  energy {k:<12} start {v[0]:13.6e}  end {v[-1]:13.6e}")
    rows.append("")
    conv = d.get("convergence")
    if conv is not None:
        retried = conv.get("retried", 0)
        cut = conv["attempts"] - conv["steps"] - retried
        notes = ([f"{cut} cut back"] if cut else []) + ([f"{retried} again from the converged state"] if retried else [])
        rows.append(f"  iterations   {conv['iterations']} in {conv['steps']} steps"
                    + (f" ({', '.join(notes)})" if notes else ""))
        per_step = conv.get("iterations_per_step") or []
        if per_step:
            rows.append(f"  per step     {' '.join(map(str, per_step))} (mean {sum(per_step) / len(per_step):.2f})")
    t = d["wall_time_s"]
    rows.append(f"  wall time    {t['total']:.3f} s (solve {t['solve']:.3f} s)")
    rows.append(f"  written      {', '.join(str(p) for p in run.files.values())}")
    return "\n".join(rows)


def _run(scene: Scene, args) -> int:
    run = scene.run(out=args.out, quiet=args.quiet, verbose=args.verbose)
    if not args.quiet:
        print(summary(run))
    return 0


def _cmd_run(args) -> int:
    return _run(Scene.from_toml(args.scene), args)


def _cmd_demo(args) -> int:
    return _run(demo_scene(), args)


def _cmd_check(args) -> int:
    scene = Scene.from_toml(args.scene) if args.scene else demo_scene()
    model = scene.build_model()
    checks = selfcheck.run_checks(model, seed=args.seed)
    print(f"element self-checks on {scene.title or args.scene or 'the demo'} ({model.elastic} energy, "
          f"{model.n} coordinates, seed {args.seed})")
    print(selfcheck.table(checks))
    failed = [c.name for c in checks if not c.passed]
    print(f"{'FAILED: ' + ', '.join(failed) if failed else 'all checks passed'}")
    return EXIT_FAILED if failed else 0


def _cmd_study(args) -> int:
    from . import study

    if not args.vary:
        raise study.StudyError("ancf study needs at least one --vary NAME=VALUES (e.g. --vary elements=1,2,4,...,64)")
    varies = [study.parse_vary(v) for v in args.vary]
    peers: list[str] = []
    for p in args.peers or []:
        peers += list(study.PEERS) if p == "exudyn" else [p]
    scene = Scene.from_toml(args.scene)
    out = args.out if args.out is not None else Path("out") / "study" / args.scene.stem
    res = study.run_study(scene, varies, repeats=args.repeats, jobs=args.jobs, scheduler=args.scheduler,
                          reference=args.reference, peers=tuple(dict.fromkeys(peers)), n_modes=args.modes,
                          max_repeat_time=args.max_repeat_time, progress=not args.quiet, verbose=args.verbose)
    files = res.write(out)
    if not args.quiet:
        print(res.markdown())
        print("written " + ", ".join(str(p) for p in files.values()))
    return 0


def schema_text() -> str:
    """The JSON Schema of the scene format as ``ancf schema`` prints it (docs/scene.schema.json holds it)."""
    from ..io.scene_schema import json_schema
    return json.dumps(json_schema(), indent=2) + "\n"


def _cmd_schema(args) -> int:
    sys.stdout.write(schema_text())
    return 0


def _progress_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--quiet", action="store_true", help="print nothing, no progress bar (errors still go to stderr)")
    g.add_argument("--verbose", action="store_true", help="print every step (and every Newton residual norm)")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ancf", description="Large-deformation 3D beams with the ANCF 24-coordinate "
                                "element of Shabana & Yakoub (2000).")
    sub = p.add_subparsers(dest="command", required=True, metavar="{run,study,demo,check,schema}")
    run = sub.add_parser("run", help="solve a scene file and write result.json, VTK files and a PNG")
    run.add_argument("scene", type=Path, help="scene file (TOML, see docs/scene.md)")
    run.add_argument("--out", type=Path, default=None, help="output directory (default: the scene's output.directory)")
    _progress_flags(run)
    run.set_defaults(handler=_cmd_run)
    st = sub.add_parser("study", help="convergence study: vary a setting, measure error against a reference and "
                        "wall time; write a table (CSV, markdown, JSON) and plots",
                        description="Run a scene family (one setting varied), each case's error against a reference "
                        "(closed form, elastica, Euler-Bernoulli, or the finest run) and its median wall time; write "
                        "study.csv, study.md, study.json and three PNG plots.")
    st.add_argument("scene", type=Path, help="scene file (TOML, see docs/scene.md)")
    st.add_argument("--vary", action="append", metavar="NAME=VALUES",
                    help="elements=1,2,4,...,256 | quadrature=2,3,5 (axial Gauss points) | dt=0.01,0.005,... | "
                         "elastic=continuum,structural | element=beam,cable; repeat for a product (one refinement)")
    st.add_argument("--repeats", type=int, default=3, help="timed solves per case; the median is reported (default 3)")
    st.add_argument("--max-repeat-time", type=float, default=float("inf"), metavar="S",
                    help="stop repeating a case once its solves took S seconds (default: always --repeats)")
    st.add_argument("--jobs", type=int, default=None, help="parallel local processes (default: the number of cores; "
                    "1 gives uncontended timings)")
    st.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="run the cases on this Dask scheduler instead (needs the 'cluster' extra)")
    st.add_argument("--reference", choices=("auto", "finest"), default="auto",
                    help="auto: closed form / elastica / Euler-Bernoulli where they apply, else the finest run")
    st.add_argument("--peers", action="append", choices=("exudyn", "exudyn-cable", "exudyn-beam"),
                    help="add Exudyn's ANCF cable and/or beam as series at equal coordinates (needs the 'peers' extra)")
    st.add_argument("--modes", type=int, default=4, help="modal: bending modes compared (default 4)")
    st.add_argument("--out", type=Path, default=None, help="output directory (default: out/study/<scene stem>)")
    _progress_flags(st)
    st.set_defaults(handler=_cmd_study)
    demo = sub.add_parser("demo", help="run the built-in cantilever example (large tip load and tip moment)")
    demo.add_argument("--out", type=Path, default=Path("out/demo"), help="output directory (default: out/demo)")
    _progress_flags(demo)
    demo.set_defaults(handler=_cmd_demo)
    check = sub.add_parser("check", help="element self-checks on a scene's model (default: the demo's)")
    check.add_argument("scene", type=Path, nargs="?", default=None, help="scene file (TOML)")
    check.add_argument("--seed", type=int, default=0, help="seed of the random motions and states (default 0)")
    check.set_defaults(handler=_cmd_check)
    schema = sub.add_parser("schema", help="print the JSON Schema of scene files (docs/scene.schema.json; TOML "
                            "editors read it from a '#:schema' line)")
    schema.set_defaults(handler=_cmd_schema)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ancf`` console script; returns the exit code."""
    args = parser().parse_args(argv)
    try:
        return args.handler(args)
    except SceneError as exc:
        print(f"ancf: error in the scene: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except (FileNotFoundError, IsADirectoryError) as exc:
        print(f"ancf: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except AnalysisUnavailable as exc:
        print(f"ancf: error: {exc}", file=sys.stderr)
        return EXIT_UNAVAILABLE
    except SolverError as exc:
        print(f"ancf: the solver failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except ValueError as exc:  # a solver refusing a parameter the scene reader cannot know about
        print(f"ancf: error: {exc}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
