"""Work done once (issue 13 "no work repeated", issue 15 "one Newton"): counts, not times, so they hold on a loaded
machine.

- the path monitor's location (``ancf_fem.solvers.critical``, its trial equilibria in ``newton.newton``): located
  load factor, trial equilibria per crossing, Newton iterations of the trials, for the cases of tests/test_critical.py;
- factorizations of ``solve_arclength`` per converged step (the corrector's last tangent is the next predictor's);
- element section-force evaluations (``evaluator.section_forces`` calls) and nodal section-force computations of one
  scene run with VTK and PNG output: the shown state's are shared by all writers (``resultants.Resultants``), the
  remaining evaluations are the path's other frames.

    OPENBLAS_NUM_THREADS=1 python benchmarks/repeated_work.py        # prints markdown tables
"""
from __future__ import annotations

import os
import sys
import tempfile
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import ancf_fem as af  # noqa: E402
from ancf_fem.fe import assembly  # noqa: E402
from ancf_fem.post import resultants  # noqa: E402
from ancf_fem.solvers import critical  # noqa: E402

from test_critical import clamped_arch, column, fork_beam  # noqa: E402


class _Counting:
    """Counts calls of functions replaced on their modules or classes (restored on exit)."""

    def __init__(self, targets) -> None:
        self.targets, self.counts, self._orig = targets, {}, []

    def __enter__(self):
        for owner, name in self.targets:
            fn = getattr(owner, name)
            self._orig.append((owner, name, fn))
            self.counts[name] = 0

            def counted(*args, _fn=fn, _name=name, **kwargs):
                self.counts[_name] += 1
                return _fn(*args, **kwargs)
            setattr(owner, name, counted)
        return self

    def __exit__(self, *exc) -> None:
        for owner, name, fn in self._orig:
            setattr(owner, name, fn)


def location_rows() -> list[str]:
    out = ["| case | model | load factor | kind | located | trial equilibria | trial Newton iterations |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    cases = {"column 1.5 P_E, 6 steps": lambda el: af.solve_static(column(el, 1.5)[0], load_steps=6, critical=True),
             "column 1.5 P_E, 2 steps": lambda el: af.solve_static(column(el, 1.5)[0], load_steps=2, critical=True),
             "fork beam (LTB), path": lambda el: af.solve_buckling(fork_beam(el), k=1, method="path"),
             "clamped arch, path": lambda el: af.solve_buckling(clamped_arch(el)[0], k=1, method="path")}
    iterations = []
    orig_newton = critical.newton

    def counted_newton(problem, *args, **kwargs):
        res = orig_newton(problem, *args, **kwargs)
        if isinstance(problem, critical._OnPlane):
            iterations.append(res.iterations)
        return res
    for label, solve in cases.items():
        for elastic in ("continuum", "structural"):
            iterations.clear()
            critical.newton = counted_newton
            try:
                with warnings.catch_warnings(), _Counting([(critical.PathMonitor, "_point")]) as c:
                    warnings.simplefilter("ignore")
                    res = solve(elastic)
            finally:
                critical.newton = orig_newton
            p = res.critical_points[0]
            out.append(f"| {label} | {elastic} | {p.load_factor:.8f} | {p.kind} | {p.located} | {c.counts['_point']} | "
                       f"{sum(iterations)} ({len(iterations)} solves) |")
    return out


def arclength_rows() -> list[str]:
    out = ["| case | steps | factorizations | per step |", "| --- | --- | --- | --- |"]
    for elastic, model in ((el, clamped_arch(el)[0]) for el in ("continuum", "structural")):
        with _Counting([(assembly.LinearSolver, "factor")]) as c:
            res = af.solve_arclength(model, arc_length=1e-3, max_steps=60, critical=False)
        n = len(res.history)
        out.append(f"| clamped arch, {elastic}, arc length 1e-3 | {n} | {c.counts['factor']} | "
                   f"{c.counts['factor'] / max(n, 1):.2f} |")
    return out


def scene_rows() -> list[str]:
    out = ["| scene | beams | path frames | section-force evaluations | nodal computations |",
           "| --- | --- | --- | --- | --- |"]
    for name in ("frame_static.toml", "arch_arclength.toml"):
        scene = af.Scene.from_toml(ROOT / "examples" / "scenes" / name)
        with tempfile.TemporaryDirectory() as d, \
                _Counting([(resultants, "evaluator_section_forces"), (resultants, "_nodal")]) as c:
            run = scene.run(out=d, quiet=True)
        frames = len(run.result.states) + 1
        out.append(f"| {name} | {len(run.model.beams)} | {frames} | {c.counts['evaluator_section_forces']} | "
                   f"{c.counts['_nodal']} |")
    return out


if __name__ == "__main__":
    print("## Location of critical points\n")
    print("\n".join(location_rows()))
    print("\n## Arc length: factorizations\n")
    print("\n".join(arclength_rows()))
    print("\n## Scene runs: section forces of the shown state once\n")
    print("\n".join(scene_rows()))
