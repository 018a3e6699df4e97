"""Where the time of a small cable solve goes, stage by stage, beside Exudyn's ANCF cable on the same case: the
headline rows whose ratio stays above 1 (the small-load cantilever at 5 elements, the frequencies at 11 and 23) are
rows of fixed cost, and this table says which.

Stages (CPU time, ``time.process_time``: on the shared machine wall time adds other processes' turns; median of the
repeats, each on a freshly built model as the study's scene runs are):

- set-up: what a first solve of a new model builds once: the supports check (free rigid modes), the condensation,
  the reduction map, the linear solver, the element evaluator (and for modes the mass, its data in the model's
  pattern: ``Model.mass_data``, also shown alone);
- solve: the rest of the analysis on the set-up model, and within it, for statics, the path monitor (the same solve
  with ``critical=False`` subtracted), for modes its two parts: the reduced dense K and M (``modal._reduced_dense``:
  the tangent at the state) and the eigensolve (``modal._block_pencil``: the coupling components and LAPACK's pencil
  per component);
- mode naming: the first read of ``Modes.kind`` (``modal._classify``: kinetic-energy shares and rigid-body share),
  its own column and not part of "total": ``solve_modes`` names the modes only when they are read, as Exudyn's
  driver classifies its bending modes (``peers._bending_modes``) outside its timed region, so both sides time the
  same steps, the matrices and the eigensolve (not the same algorithm: ours solves the decoupled blocks, the driver
  one full dense ``scipy.linalg.eigh``).

Exudyn: the study's own driver (``ancf_fem.app.peers``: mbs.Assemble and the solve; for modes Exudyn's matrices and
scipy's dense eigh), its median wall time.

    OPENBLAS_NUM_THREADS=1 python benchmarks/fixed_cost.py [--repeats 30]
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import ancf_fem as af  # noqa: E402
from ancf_fem.app import peers  # noqa: E402
from ancf_fem.app.cases import steel_cantilever  # noqa: E402
from ancf_fem.solvers import modal  # noqa: E402

#: (case, cable elements, analysis): the headline's cable settings that stay above Exudyn
CASES = (("small-load cantilever", 5, "static"), ("frequencies", 11, "modal"), ("frequencies", 23, "modal"))


def _model(case: str, n: int):
    if case == "frequencies":
        return steel_cantilever(n, element="cable", height=0.002)
    m, b = steel_cantilever(n, element="cable")
    m.force(b, "end", (0.0, 0.0, -0.01))
    return m, b


def _setup(m, b, analysis: str) -> None:
    m.check_supported()
    m.condensation()
    m.reduction()
    m.linear_solver()
    m.evaluator(b)
    if analysis == "modal":
        m.mass_data()              # what solve_modes reduces (the sparse mass is built when the names are read)


def _clock(f) -> float:
    t0 = time.process_time()
    f()
    return time.process_time() - t0


def stages(case: str, n: int, analysis: str, repeats: int) -> dict:
    """Median CPU times [s] of the stages of one case (see the module docstring)."""
    out = {k: [] for k in ("total", "setup", "mass", "solve", "monitor", "matrices", "eigensolver", "naming")}
    for _ in range(repeats):
        m, b = _model(case, n)
        if analysis == "static":
            out["total"].append(_clock(lambda: af.solve_static(m, load_steps=1)))
            m, b = _model(case, n)
            out["setup"].append(_clock(lambda: _setup(m, b, analysis)))
            out["solve"].append(_clock(lambda: af.solve_static(m, load_steps=1)))
            m, b = _model(case, n)
            _setup(m, b, analysis)
            out["monitor"].append(out["solve"][-1] - _clock(lambda: af.solve_static(m, load_steps=1, critical=False)))
        else:
            out["total"].append(_clock(lambda: af.solve_modes(m, k=12)))
            res = af.solve_modes(_model(case, n)[0], k=12)
            out["naming"].append(_clock(lambda: res.kind))           # the names, on first read
            m, b = _model(case, n)
            out["setup"].append(_clock(lambda: _setup(m, b, analysis)))
            out["solve"].append(_clock(lambda: af.solve_modes(m, k=12)))
            m, b = _model(case, n)
            _setup(m, b, "static")
            out["mass"].append(_clock(m.mass_data))
            q, Mf = m.reference_state(), m.mass_data()
            out["matrices"].append(_clock(lambda: modal._reduced_dense(m, q, 0.0, Mf)))
            _, K, M = modal._reduced_dense(m, q, 0.0, Mf)
            s = modal._default_shift(K, M)
            out["eigensolver"].append(_clock(lambda: modal._block_pencil(K, M, 12, s)))
    return {k: float(np.median(v)) if v else None for k, v in out.items()}


def exudyn_time(case: str, n: int, analysis: str, repeats: int) -> float | None:
    """Exudyn's cable on the same case through the study's driver (median wall time), None without Exudyn."""
    if not peers.exudyn_available():
        return None
    h = 0.002 if case == "frequencies" else 0.01
    scene = {"materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
             "sections": {"bar": {"kind": "rectangle", "width": h, "height": h}},
             "beams": [{"name": "arm", "kind": "straight", "start": [0.0, 0.0, 0.0], "end": [1.0, 0.0, 0.0],
                        "elements": n, "section": "bar", "material": "steel"}],
             "supports": [{"kind": "clamp", "beam": "arm", "at": "start"}],
             "loads": [] if analysis == "modal" else
             [{"kind": "force", "beam": "arm", "at": "end", "vector": [0.0, 0.0, -0.01]}],
             "analysis": {"kind": analysis, "load_steps": 1} if analysis == "static" else {"kind": "modal"}}
    return float(peers.run_exudyn(scene, "exudyn-cable", repeats=repeats)["wall_time_s"])


def rows(repeats: int = 30) -> list[dict]:
    af.solve_static(_model("small-load cantilever", 2)[0], load_steps=1)        # warm-up (numba's cache)
    out = []
    for case, n, analysis in CASES:
        r = stages(case, n, analysis, repeats)
        r.update(case=case, elements=n, analysis=analysis, exudyn=exudyn_time(case, n, analysis, repeats))
        out.append(r)
    return out


def markdown(rs: list[dict]) -> list[str]:
    ms = lambda x: "–" if x is None else f"{1e3 * x:.2f}"  # noqa: E731
    out = ["| case | cable elements | ours total [ms] | set-up [ms] | of it: mass [ms] | solve [ms] | "
           "of it: path monitor [ms] | of it: K, M reduced [ms] | of it: eigensolve [ms] | "
           "mode naming, on first read (not in total) [ms] | Exudyn's cable [ms] | ratio |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rs:
        ratio = "–" if not r["exudyn"] else f"{r['total'] / r['exudyn']:.2g}"
        out.append(f"| {r['case']} | {r['elements']} | {ms(r['total'])} | {ms(r['setup'])} | {ms(r['mass'])} | "
                   f"{ms(r['solve'])} | {ms(r['monitor'])} | {ms(r['matrices'])} | {ms(r['eigensolver'])} | "
                   f"{ms(r['naming'])} | {ms(r['exudyn'])} | {ratio} |")
    return out


#: the set-up stages in the order a first solve builds them (each on what the ones before built)
SETUP_PARTS = (("supports check", lambda m, b: m.check_supported()), ("condensation", lambda m, b: m.condensation()),
               ("pattern and reduction map", lambda m, b: m.reduction()),
               ("linear solver", lambda m, b: m.linear_solver()), ("element evaluator", lambda m, b: m.evaluator(b)),
               ("dead loads", lambda m, b: m.dead_load()))


def setup_parts(repeats: int = 30) -> list[str]:
    """The set-up split into its stages (median CPU time of each on freshly built models), per case: a table."""
    out = ["| case | cable elements | " + " | ".join(f"{name} [ms]" for name, _ in SETUP_PARTS) + " | sum [ms] |",
           "| --- | --- | " + "--- | " * len(SETUP_PARTS) + "--- |"]
    for case, n, _ in CASES[:2]:
        t = {name: [] for name, _ in SETUP_PARTS}
        for _ in range(repeats):
            m, b = _model(case, n)
            for name, f in SETUP_PARTS:
                t[name].append(_clock(lambda: f(m, b)))
        med = [float(np.median(t[name])) for name, _ in SETUP_PARTS]
        out.append(f"| {case} | {n} | " + " | ".join(f"{1e3 * x:.3f}" for x in med) + f" | {1e3 * sum(med):.3f} |")
    return out


if __name__ == "__main__":
    from timing import repeats_option
    _repeats = repeats_option(__doc__, 30)
    print("\n".join(markdown(rows(_repeats))))
    print()
    print("\n".join(setup_parts(_repeats)))
