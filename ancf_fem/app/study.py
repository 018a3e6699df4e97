"""Convergence studies: a scene family varied in one setting, each run's error against a reference and its wall time,
written as CSV, markdown, JSON and plots (what accuracy costs in time).

A study takes a scene (``ancf_fem.Scene`` or its dict, the TOML layout), one or more variations (``Vary``; at most one
refinement: ``elements``, ``quadrature`` = the model's ``axial_points``, or ``dt``; any number of categorical ones:
``elastic``, ``element``), builds the family by editing the scene's dict and rebuilding it, runs every case with the
scene's own analysis, and reads one quantity of interest per analysis kind:

- static: the position of the first load point; reference the closed form (small tip force PL^3/3EI + PL/(k G A), pure
  tip moment: the circular arc) or the Euler elastica (``ancf_fem.app.reference.elastica_tip``) where the scene is a
  planar cantilever, else the finest run;
- modal: the lowest bending frequencies; reference Euler-Bernoulli (both bending planes) for a clamped-free straight
  beam, else the finest run;
- dynamic: the position of the beam's end at t_end; varied in dt, each series' reference is its finest run with
  its own time-discretization error bounded by the Richardson estimate from its three finest runs
  (``richardson_reference``; every scene integrator is of order 2); otherwise the finest run.

The error of a position is |x - x_ref| / |x_ref - x_0| (relative to the reference displacement), of frequencies the
largest relative error over the modes; where the reference carries a bounded error of its own (``reference_error``),
a row reaches an error threshold only when its error plus that bound is below it (``error_bound``). Wall times are
medians of repeated solves (the first ``Scene.run``'s solve time, the repeats ``Scene.analyse``: the solver alone, no
files) measured inside the process that ran the case. Cases run in parallel on the local cores (``jobs``) or on a
Dask cluster (``scheduler``); run one at a time, a series skips the refinements whose estimated time exceeds
``max_case_time`` and, with ``until_reference``, those after its Richardson reference is established.
"""
from __future__ import annotations

import copy
import csv
import io
import math
import os
import re
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import StudyError  # noqa: F401  (also importable from ancf_fem.app.study)
from ..io.atomic import atomic_path, atomic_write
from ..io.output import write_json
from ..io.progress import Bar
from .peers import PEER_ELEMENTS
from .scene import Effects, Scene

#: what can be varied: refinements (one per study) and categorical settings (each value a series)
REFINEMENTS = ("elements", "quadrature", "dt")
CATEGORIES = ("elastic", "element")
VARIABLES = REFINEMENTS + CATEGORIES
#: element values: ours (the beam element), our cable (r, r_x) and the Exudyn peers
OURS, CABLE = "beam", "cable"
PEERS = tuple(PEER_ELEMENTS)
ELEMENTS = (OURS, CABLE) + PEERS
THRESHOLDS = (1e-2, 1e-3, 1e-4)
#: Euler-Bernoulli cantilever eigenvalues beta_n L (REFERENCE.md section 4)
CANTILEVER_BETA_L = (1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349, 14.1371683910, 17.2787595320)
#: tip load parameter P L^2 / EI up to which the small-deflection closed form is the reference (its nonlinear
#: correction is about 0.11 alpha^2 relative: 1e-7 here)
SMALL_LOAD = 1e-3
#: the order of accuracy in dt of every integrator a scene can name: generalized-alpha (Chung & Hulbert 1993), HHT
#: (Hilber, Hughes & Taylor 1977), Newmark's average acceleration (the scenes' newmark: beta = 1/4, gamma = 1/2), the
#: energy-momentum scheme (an implicit-midpoint method: order 2, Hairer, Lubich & Wanner, Geometric Numerical
#: Integration, ch. V) and central differences are all second order (Hairer, Norsett & Wanner I, ch. II)
TIME_ORDER = 2
CSV_COLUMNS = ("series", "case", "parameter", "value", "element", "elastic", "coordinates", "quantity", "result",
               "reference", "reference_source", "error", "reference_error", "error_bound", "mode_errors",
               "wall_time_s", "repeats", "iterations", "status", "note")


# ---- variations ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Vary:
    """One varied setting and its values, in order."""

    name: str
    values: tuple

    @property
    def refinement(self) -> bool:
        return self.name in REFINEMENTS


def parse_vary(text: str) -> Vary:
    """``NAME=V1,V2,...``: elements (integers >= 1), quadrature (axial Gauss points, 1..20), dt (positive numbers),
    elastic (continuum, structural), element (beam, cable, exudyn-cable, exudyn-beam). ``a,b,...,z`` continues a
    geometric (b/a) or arithmetic (b - a) sequence up to z: ``elements=1,2,4,...,256``."""
    where = f"--vary {text!r}"
    if not isinstance(text, str) or "=" not in text:
        raise StudyError(f"{where}: expected NAME=VALUES, e.g. elements=1,2,4,...,64 (names: {', '.join(VARIABLES)})")
    name, _, rest = text.partition("=")
    name = name.strip()
    if name not in VARIABLES:
        import difflib
        close = difflib.get_close_matches(name, VARIABLES, n=1)
        raise StudyError(f"{where}: unknown setting {name!r}{'; did you mean ' + repr(close[0]) + '?' if close else ''}"
                         f" (known: {', '.join(VARIABLES)})")
    tokens = [t.strip() for t in rest.split(",")]
    if not rest.strip() or any(not t for t in tokens):
        raise StudyError(f"{where}: empty value in {rest!r}")
    if name in CATEGORIES:
        options = ("continuum", "structural") if name == "elastic" else ELEMENTS
        for t in tokens:
            if t not in options:
                raise StudyError(f"{where}: {t!r} is not a value of {name} (values: {', '.join(options)})")
        values = tuple(dict.fromkeys(tokens))
        return Vary(name, values)
    integer = name in ("elements", "quadrature")
    values: list = []
    i = 0
    while i < len(tokens):
        t = tokens[i]
        if t in ("...", "…"):
            if len(values) < 2 or i + 1 >= len(tokens):
                raise StudyError(f"{where}: '...' needs two values before it and one after it")
            end = _number(where, tokens[i + 1], integer)
            values.extend(_continue(where, values[-2], values[-1], end, integer))
            i += 2
            continue
        values.append(_number(where, t, integer))
        i += 1
    for v in values:
        if name == "quadrature" and not 3 <= v <= 20:
            raise StudyError(f"{where}: quadrature = {v} (axial Gauss points) must lie in 3..20 "
                             "(fewer leave zero-energy modes)")
        if v <= 0:
            raise StudyError(f"{where}: {name} = {v!r} must be positive")
    if len(set(values)) != len(values):
        raise StudyError(f"{where}: a value repeats")
    return Vary(name, tuple(values))


def _number(where: str, t: str, integer: bool):
    try:
        if integer:
            if not re.fullmatch(r"[+]?\d+", t):
                raise ValueError
            return int(t)
        x = float(t)
        if not math.isfinite(x):
            raise ValueError
        return x
    except ValueError:
        raise StudyError(f"{where}: {t!r} is not {'an integer' if integer else 'a number'}") from None


def _continue(where: str, a, b, end, integer: bool) -> list:
    """The values after a, b up to ``end`` (inclusive): the geometric sequence (ratio b/a) if it reaches ``end``
    exactly, else the arithmetic one (step b - a) if that does."""
    def walk(step) -> list | None:
        out, x = [], b
        for _ in range(10_000):
            x = step(x)
            if integer:
                x = int(round(x))
            if (b > a and x > end * (1 + 1e-9)) or (b < a and x < end * (1 - 1e-9)):
                return None
            out.append(x)
            if abs(x - end) <= 1e-9 * abs(end):
                return out[:-1] + [end]
        return None

    if a == b:
        raise StudyError(f"{where}: the two values before '...' are equal")
    tries = []
    if a > 0 and b > 0:
        tries.append(("ratio", b / a, lambda x: x * (b / a)))
    tries.append(("step", b - a, lambda x: x + (b - a)))
    for _, _, step in tries:
        seq = walk(step)
        if seq is not None:
            return seq
    how = " or ".join(f"{name} {value:g}" for name, value, _ in tries)
    raise StudyError(f"{where}: the sequence {a}, {b}, ... does not reach {end} ({how})")


# ---- the family --------------------------------------------------------------------------------------------------
@dataclass
class Case:
    """One run of the family: the scene dict to build, which element runs it, and how often to time it."""

    index: int
    series: str
    parameter: str
    value: Any
    element: str
    elastic: str
    scene: dict
    axial_points: int | None = None
    repeats: int = 3
    max_repeat_time: float = math.inf
    n_modes: int = 4
    note: str = ""
    coordinates: int | None = None     # expected (before supports), so that a failed row still has it
    max_case_time: float = math.inf    # skip the case when its estimated solve time exceeds this (sequential runs)


@dataclass(kw_only=True)
class _QuadratureEffects(Effects):
    """The scene's effects plus the axial Gauss points of the model (not a scene key: the study's own setting)."""

    axial_points: int = 5

    def model_options(self) -> dict:
        return {**super().model_options(), "axial_points": self.axial_points}


def scene_dict(scene) -> dict:
    """A scene as plain data (the TOML layout), validated."""
    if isinstance(scene, Scene):
        return scene.to_dict()
    if isinstance(scene, (str, Path)):
        return Scene.from_toml(scene).to_dict()
    if isinstance(scene, dict):
        return Scene.from_dict(copy.deepcopy(scene)).to_dict()
    raise StudyError(f"scene must be an ancf_fem.Scene, its dict or a TOML path, got {type(scene).__name__}")


def _per_node(d: dict, element: str) -> int:
    """Coordinates per node of ``element`` on the (first) beam of scene dict ``d``: the peers' from
    ``peers.PEER_ELEMENTS``; ours from the element family the scene runs (the cubic beam 12, the quintic 21, the
    cable 6; ``element = 'auto'`` resolved by ``element_choice``)."""
    if element in PEERS:
        return PEER_ELEMENTS[element][0]
    from ..fe.element import FAMILIES
    if element == CABLE:
        return FAMILIES["cable"].per_node
    from .element_choice import choose
    b = d["beams"][0]
    key = b.get("element") or "beam"
    if key == "auto":
        key = {"cubic": "beam", "quintic": "beam"}.get(choose(Scene.from_dict(copy.deepcopy(d)), 0)[0], "cable")
    if key == "cable":
        return FAMILIES["cable"].per_node
    return FAMILIES[5 if int(b.get("order") or 3) == 5 else 3].per_node


def set_elastic(d: dict, elastic: str) -> None:
    """Set ``effects.elastic`` of a scene table ``d``, dropping the effects the other energy owns."""
    eff = d.setdefault("effects", {})
    eff["elastic"] = elastic
    foreign = ("poisson",) if elastic == "structural" else ("axial", "bending", "torsion", "section_deformation")
    for k in foreign:
        eff.pop(k, None)


def _apply(d: dict, name: str, value) -> str:
    """Set one refinement in a scene dict; returns a note for the table ('' if none)."""
    note = ""
    if name == "elements":
        for b in d["beams"]:
            if b.pop("nodes", None) is not None:
                note = "graded mesh replaced by a uniform one"
            b["elements"] = int(value)
    elif name == "dt":
        a = d.setdefault("analysis", {})
        if a.get("kind", "static") != "dynamic":
            raise StudyError(f"--vary dt applies to dynamic scenes; this scene's analysis is {a.get('kind', 'static')!r}")
        if value > a["t_end"]:
            raise StudyError(f"--vary dt: dt = {value:g} exceeds the scene's t_end = {a['t_end']:g}")
        a["dt"] = float(value)
    return note


def family(scene, varies, *, peers=(), repeats: int = 3, max_repeat_time: float = math.inf, n_modes: int = 4,
           equal_coordinates: bool = True, max_case_time: float = math.inf) -> list[Case]:
    """The cases of a study: the product of the variations, plus the peer elements (each a series) at the same
    refinements. A peer varied by elements gets the element count with as many coordinates as ours where one exists
    (ours: the scene's beam element, its coordinates per node from the element family: 12 cubic, 21 quintic, 6
    cable); so does our cable (series "ours cable", one series: it has no elastic model to vary) when the study
    also runs our beam element."""
    base = scene_dict(scene)
    varies = [parse_vary(v) if isinstance(v, str) else v for v in varies]
    names = [v.name for v in varies]
    if len(set(names)) != len(names):
        raise StudyError(f"--vary: {', '.join(n for n in set(names) if names.count(n) > 1)} given twice")
    refine = [v for v in varies if v.refinement]
    if len(refine) > 1:
        raise StudyError(f"--vary: one refinement per study ({', '.join(v.name for v in refine)} given)")
    kind = base.get("analysis", {}).get("kind", "static")
    if kind not in ("static", "modal", "dynamic"):
        raise StudyError(f"a study reads static, modal or dynamic scenes; this one's analysis is {kind!r}")
    r = refine[0] if refine else Vary("case", ("base",))
    cats = {v.name: v.values for v in varies if not v.refinement}
    elastic_values = cats.get("elastic", (base.get("effects", {}).get("elastic", "continuum"),))
    element_values = list(cats.get("element", (OURS,)))
    for p in peers:
        if p not in PEERS:
            raise StudyError(f"peer {p!r} is not known (peers: {', '.join(PEERS)})")
        if p not in element_values:
            element_values.append(p)
    cases: list[Case] = []
    # equal coordinates: the reference is our beam element of the scene (12 per node cubic, 21 quintic; 6 where
    # the scene's beam is a cable) when it is in the study, else our cable (6 per node)
    ref_per_node = _per_node(base, OURS) if OURS in element_values else _per_node(base, CABLE)
    for element in element_values:
        ours_like = element in (OURS, CABLE)
        # the cable has no section: one energy (axial strain and bending) whichever elastic model is asked for
        elastics = (elastic_values[:1] if element == CABLE else elastic_values) if ours_like else (None,)
        for elastic in elastics:
            series = f"ours {elastic}" if element == OURS else "ours cable" if element == CABLE else element
            for value in r.values:
                d = copy.deepcopy(base)
                if elastic is not None:
                    set_elastic(d, elastic)
                note, axial = "", None
                if r.name == "quadrature":
                    axial = int(value)
                elif r.name != "case":
                    note = _apply(d, r.name, value)
                if element == CABLE:                  # our cable: the same scene, every beam on the r, r_x element
                    for b in d["beams"]:
                        b["element"] = "cable"
                per_node = _per_node(d, element)
                if (element in PEERS or (element == CABLE and OURS in element_values)) and equal_coordinates \
                        and len(d["beams"]) == 1 and per_node != ref_per_node:
                    total = ref_per_node * (int(d["beams"][0]["elements"]) + 1)
                    m = total // per_node - 1 if total % per_node == 0 and total // per_node >= 2 else None
                    if m is None:
                        m = max(1, round(total / per_node) - 1)
                        note = "; ".join(x for x in (note, "no element count with equal coordinates: the nearest")
                                         if x)
                    for b in d["beams"]:
                        b["elements"] = m
                coords = sum(per_node * (int(b["elements"]) + 1) for b in d["beams"])
                cases.append(Case(len(cases), series, r.name, value, element, elastic or "", d, axial, int(repeats),
                                  float(max_repeat_time), int(n_modes), note, coords, float(max_case_time)))
    return cases


# ---- running one case (in a worker) ------------------------------------------------------------------------------
def run_case(case: Case) -> dict:
    """Run one case and return its raw row: status, coordinates, the quantity's raw values, the initial position of
    the probed point, the median wall time of the solve over the repeats (measured here, in the process running the
    case), the times, iterations and a note. Never raises: failures are rows with status "failed"."""
    row = {"index": case.index, "series": case.series, "parameter": case.parameter, "value": case.value,
           "element": case.element, "elastic": case.elastic, "note": case.note, "pid": os.getpid(),
           "host": os.uname().nodename, "elements_used": sum(int(b["elements"]) for b in case.scene["beams"]),
           "coordinates": case.coordinates}
    kind = case.scene.get("analysis", {}).get("kind", "static")
    row["kind"] = kind
    cpu = time.process_time()
    try:
        if case.element in PEERS:
            row.update(_run_peer(case, kind))
        else:
            row.update(_run_ours(case, kind))
        row.setdefault("status", "ok")
        # CPU seconds of this process per solve (set-up and output included): what the next refinement's estimate
        # scales, unlike the wall time nearly independent of other work on the machine
        row["cpu_per_solve_s"] = (time.process_time() - cpu) / max(1, int(row.get("repeats") or 1))
    except Exception as exc:  # noqa: BLE001  (a failed case is a row of the table, not the end of the study)
        from .peers import PeerUnavailable
        status = "not available" if isinstance(exc, PeerUnavailable) else "failed"
        row.update(status=status, note="; ".join(x for x in (case.note, f"{type(exc).__name__}: {exc}") if x)[:400])
    return row


def _probe(d: dict) -> tuple[str, Any]:
    """(beam, where) of the quantity: the first point load, else the end of the first beam."""
    for ld in d.get("loads", []):
        if ld.get("at") is not None:
            return ld["beam"], ld["at"]
    return d["beams"][0]["name"], "end"


def _run_ours(case: Case, kind: str) -> dict:
    d = copy.deepcopy(case.scene)
    d["output"] = {**d.get("output", {}), "vtk": False, "png": False}
    scene = Scene.from_dict(d)
    if case.axial_points is not None:
        scene.effects = _QuadratureEffects(**{f.name: getattr(scene.effects, f.name) for f in fields(Effects)},
                                           axial_points=int(case.axial_points))
    model = scene.build_model()
    beam, where = _probe(d)
    x0 = model.position(model.reference_state(), beam, where)
    if kind == "modal":
        free = int(model.condensation().free.size)
        scene.analysis.k = max(1, min(2 * case.n_modes + 4, free - 2))
    # the scene runs once whole (result.json in a scratch directory: the data read below); the repeats time the
    # analysis alone (Scene.analyse: a fresh model, its solver, no output), what the tables call the solve time
    tmp = tempfile.mkdtemp(prefix="ancf-study-")
    try:
        run = scene.run(out=tmp, quiet=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    times = [float(run.data["wall_time_s"]["solve"])]
    spent = times[0]
    while len(times) < max(1, case.repeats) and spent <= case.max_repeat_time:
        times.append(float(scene.analyse()[1]))
        spent += times[-1]
    data = run.data
    out = {"coordinates": int(data["n_coordinates"]), "wall_time_s": float(np.median(times)), "times": times,
           "repeats": len(times), "initial": x0.tolist()}
    if kind == "modal":
        res = run.result
        f = np.asarray(res.frequency_hz)[[i for i, k in enumerate(res.kind) if k in ("bending-y", "bending-z")]]
        out.update(bending_hz=np.sort(f).tolist(), iterations=res.method)
    elif kind == "dynamic":
        out.update(position=np.asarray(run.position(beam, where)).tolist(), iterations=int(data["dynamic"]["steps"]))
        out["note"] = "; ".join(x for x in (case.note, f"{data['dynamic']['steps']} steps") if x)
    else:
        out.update(position=np.asarray(run.position(beam, where)).tolist(),
                   iterations=int(data["convergence"]["iterations"]))
    return out


def _run_peer(case: Case, kind: str) -> dict:
    from .peers import PeerUnavailable, run_exudyn
    if case.parameter == "quadrature":
        raise PeerUnavailable("the quadrature (axial_points) is a setting of ours")
    res = run_exudyn(case.scene, case.element, repeats=case.repeats, max_repeat_time=case.max_repeat_time)
    beam, where = _probe(case.scene)
    b = case.scene["beams"][0]
    start, end = np.asarray(b["start"], float), np.asarray(b["end"], float)
    s = np.linalg.norm(end - start) if where == "end" else 0.0 if where == "start" else float(where)
    x0 = start + (end - start) / np.linalg.norm(end - start) * s
    out = {"coordinates": int(res["n_coordinates"]), "wall_time_s": res["wall_time_s"], "times": res["times"],
           "repeats": len(res["times"]), "initial": x0.tolist(),
           "note": "; ".join(x for x in (case.note, f"{case.scene['beams'][0]['elements']} elements",
                                         res.get("note", "")) if x)}
    if kind == "modal":
        out["bending_hz"] = np.asarray(res["bending_hz"]).tolist()
    else:
        out["position"] = np.asarray(res["position"]).tolist()
    return out


# ---- references ----------------------------------------------------------------------------------------------------
@dataclass
class Reference:
    """An explicit reference: a position (static, dynamic) or bending frequencies in Hz (modal), and where it
    comes from (e.g. "REFERENCE.md section 2 table")."""

    value: Any
    source: str
    direction: Any = None      # compare only the component along this unit vector (the deflection of a closed form)


def closed_form(d: dict, element: str = OURS) -> Reference | None:
    """The closed-form or elastica reference of a static scene that is a planar cantilever with tip loads (None
    otherwise): small tip force (PL^2/EI <= SMALL_LOAD): PL^3/3EI + PL/(k G A) (without the shear term for a model
    without shear: the cable); pure tip moment: the circular arc; else the Euler elastica (elastica_tip)."""
    scene = Scene.from_dict(copy.deepcopy(d))
    ref = scene.elastica_reference()
    if ref is None:
        return None
    alpha, beta = ref["alpha"], ref["beta"]
    if alpha == 0.0:
        return Reference(np.asarray(ref["tip"]), f"closed form: circular arc, kappa = M/EI (ML/EI = {beta:.6g})")
    if beta == 0.0 and alpha <= SMALL_LOAD:
        spec = scene.beams[0]
        a, b = np.asarray(spec.start), np.asarray(spec.end)
        L = float(np.linalg.norm(b - a))
        t = (b - a) / L
        mat, sec = scene.materials[spec.material], scene.sections[spec.section]
        F = sum((np.asarray(ld.vector) for ld in scene.loads if ld.kind == "force"), np.zeros(3))
        P = float(np.linalg.norm(F))
        EI = P * L ** 2 / alpha
        shear = element not in ("exudyn-cable", CABLE) and scene.effects.shear is not False
        delta = P * L ** 3 / (3.0 * EI) + (P * L / (sec.shear_factor(mat.nu) * mat.G * sec.area) if shear else 0.0)
        src = "closed form PL^3/3EI + PL/(k_s G A)" if shear else "closed form PL^3/3EI (no shear in this element)"
        # the small-deflection closed form is the deflection along the force: the axial shortening (order delta^2/L)
        # is not part of it, so only that component is compared
        return Reference(a + L * t + delta * F / P, src + ", deflection along the load", F / P)
    return Reference(np.asarray(ref["tip"]), f"Euler elastica (elastica_tip, PL^2/EI = {alpha:.6g}, ML/EI = {beta:.6g})")


def euler_bernoulli(d: dict, n_modes: int = 4) -> tuple[np.ndarray, np.ndarray] | None:
    """Euler-Bernoulli cantilever bending frequencies in Hz of both planes, ascending, with their mode numbers
    ((2 n_modes,), (2 n_modes,)), where the scene is one straight beam clamped at its start and nothing else."""
    scene = Scene.from_dict(copy.deepcopy(d))
    if len(scene.beams) != 1 or scene.beams[0].kind != "straight" or len(scene.supports) != 1 \
            or scene.supports[0].kind not in ("clamp", "fix_all") or scene.supports[0].at not in ("start", 0.0) \
            or scene.analysis.prestressed:
        return None
    spec = scene.beams[0]
    L = float(np.linalg.norm(np.subtract(spec.end, spec.start)))
    mat, sec = scene.materials[spec.material], scene.sections[spec.section]
    if getattr(sec, "Iyz", 0.0):
        return None
    n = min(int(n_modes), len(CANTILEVER_BETA_L))
    bl = np.asarray(CANTILEVER_BETA_L[:n])
    f, m = [], []
    for I in (sec.Iy, sec.Iz):
        f.append(bl ** 2 * math.sqrt(mat.E * I / (mat.rho * sec.area * L ** 4)) / (2.0 * math.pi))
        m.append(np.arange(1, n + 1))
    f, m = np.concatenate(f), np.concatenate(m)
    order = np.argsort(f, kind="stable")
    return f[order], m[order]


# ---- the study -----------------------------------------------------------------------------------------------------
@dataclass
class Fit:
    """Observed convergence order of one series, fitted on its asymptotic part: error ~ h^p (elements: h = 1/n),
    error ~ dt^p, and the accuracy-cost slope error ~ time^-q."""

    order: float
    cost_order: float | None
    values: list
    points: int


@dataclass
class StudyResult:
    """The table of a study (one dict per row, CSV_COLUMNS and the raw values), the fits and the cheapest settings
    per series, and how it ran (``meta``)."""

    rows: list[dict]
    fits: dict[str, Fit | None]
    cheapest: dict[str, dict[float, dict | None]]
    meta: dict
    files: dict[str, Path] = field(default_factory=dict)

    @property
    def series(self) -> list[str]:
        return list(dict.fromkeys(r["series"] for r in self.rows))

    def table(self, series: str | None = None) -> list[dict]:
        return [r for r in self.rows if series is None or r["series"] == series]

    def markdown(self, title: str | None = None, level: int = 2) -> str:
        return _markdown(self, title, level)

    def write(self, directory, stem: str = "study") -> dict[str, Path]:
        """study.csv, study.md, study.json and the three plots, each written whole (temporary file, then rename)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        files = plot(self, d, stem)
        files["csv"] = _write_text(d / f"{stem}.csv", _csv(self))
        files["markdown"] = _write_text(d / f"{stem}.md", self.markdown())
        files["json"] = write_json(d / f"{stem}.json", {"meta": self.meta, "rows": self.rows,
                                                          "fits": {k: (vars(v) if v else None)
                                                                   for k, v in self.fits.items()},
                                                          "cheapest": {k: {f"{t:g}": c for t, c in v.items()}
                                                                       for k, v in self.cheapest.items()}})
        self.files = files
        return files


def run_study(scene, varies, *, repeats: int = 3, jobs: int | None = None, scheduler: str | None = None,
              reference: str | Reference = "auto", peers=(), n_modes: int = 4, max_repeat_time: float = math.inf,
              equal_coordinates: bool = True, progress=None, verbose: bool = False,
              max_case_time: float = math.inf, until_reference: bool = False) -> StudyResult:
    """Run a study (see the module docstring). ``reference``: "auto" (closed form, elastica or Euler-Bernoulli
    where the scene allows, else the finest run), "finest", or a Reference. ``jobs``: parallel local processes
    (default: the number of cores; 1 runs in this process); ``scheduler``: a Dask scheduler address instead.
    ``max_repeat_time``: stop repeating a case once its solves took this long (seconds); ``max_case_time``: run one
    at a time, a series skips its further refinements once the next one's time, estimated from the last one's
    (``estimated_time``), exceeds this (seconds; rows with status "skipped"); ``until_reference``: run one at a
    time, a dt series of a dynamic scene also skips them once its Richardson reference is established
    (``reference_established``). ``progress``: a bar over
    the cases with rate and time estimate (True: on stderr, or a stream; shown on a terminal only);
    ``verbose``: one line per finished case (to the ``progress`` stream, else stderr)."""
    if isinstance(reference, str) and reference not in ("auto", "finest"):
        raise StudyError(f"reference = {reference!r}: must be 'auto', 'finest' or a Reference")
    if isinstance(repeats, bool) or not isinstance(repeats, (int, np.integer)) or repeats < 1:
        raise StudyError(f"repeats = {repeats!r}: must be an integer >= 1")
    cases = family(scene, varies, peers=peers, repeats=repeats, max_repeat_time=max_repeat_time, n_modes=n_modes,
                   equal_coordinates=equal_coordinates, max_case_time=max_case_time)
    jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if jobs < 1:
        raise StudyError(f"jobs = {jobs}: must be >= 1")
    if (until_reference or math.isfinite(max_case_time)) and (jobs != 1 or scheduler is not None) and len(cases) > 1:
        # both rules read the cases run before in the same series: one case at a time
        raise StudyError(f"until_reference = {until_reference!r} and max_case_time = {max_case_time!r} need "
                         f"jobs = 1 and no scheduler (one case at a time), got jobs = {jobs}, scheduler = "
                         f"{scheduler!r}")
    t0 = time.perf_counter()
    kind = scene_dict(scene).get("analysis", {}).get("kind", "static")
    # a dt series of a dynamic scene stops refining once its Richardson reference is established (if asked)
    until = reference_established if until_reference and reference == "auto" and kind == "dynamic" else None
    raw = execute(cases, jobs=jobs, scheduler=scheduler, progress=progress, verbose=verbose, until=until)
    elapsed = time.perf_counter() - t0
    base = scene_dict(scene)
    rows = _evaluate(cases, raw, base, reference, n_modes)
    fits = {s: fit([r for r in rows if r["series"] == s]) for s in dict.fromkeys(r["series"] for r in rows)}
    cheapest = {s: cheapest_settings([r for r in rows if r["series"] == s]) for s in fits}
    workers = sorted({f"{r.get('host')}:{r.get('pid')}" for r in raw})
    meta = {"title": base.get("title", ""), "analysis": base.get("analysis", {}).get("kind", "static"),
            "varies": [{"name": v.name, "values": list(v.values)} for v in
                       (parse_vary(x) if isinstance(x, str) else x for x in varies)],
            "peers": list(peers), "repeats": repeats, "max_repeat_time_s": max_repeat_time,
            "max_case_time_s": max_case_time,
            "jobs": 1 if scheduler is None and jobs == 1 else jobs, "scheduler": scheduler,
            "cores": os.cpu_count(), "workers": len(workers), "elapsed_s": elapsed, "n_modes": n_modes,
            "concurrent": scheduler is not None or (jobs > 1 and len(cases) > 1), "scene": base}
    return StudyResult(rows, fits, cheapest, meta)


def execute(cases: list[Case], jobs: int = 1, scheduler: str | None = None, progress=None,
            verbose: bool = False, until=None) -> list[dict]:
    """Run the cases: one after another here (jobs = 1), in a local process pool, or on a Dask cluster.
    ``progress``/``verbose`` as in ``run_study``. One after another, a series skips its further refinements when
    ``until(rows)`` (its raw rows so far, coarse to fine) is true or the next one's estimated time
    (``estimated_time``) exceeds the case's ``max_case_time``."""
    bar = Bar(progress, len(cases), "study", "cases")
    lines = progress if hasattr(progress, "write") else sys.stderr

    def report(r: dict) -> None:
        bar.update(1, f"{r['series']}, {r['parameter']} = {r['value']}")
        if verbose:
            t = r.get("wall_time_s")
            bar.write(f"  [{r['index'] + 1}/{len(cases)}] {r['series']}, {r['parameter']} = {r['value']}: "
                      f"{r['status']}{'' if t is None else f', {t:.4g} s'}", lines)

    try:
        return _execute(cases, jobs, scheduler, report, until)
    finally:
        bar.close()


def _execute(cases: list[Case], jobs: int, scheduler: str | None, report, until=None) -> list[dict]:

    if scheduler is not None:
        try:
            from dask.distributed import Client, as_completed
        except ImportError:
            raise StudyError('--scheduler needs Dask: pip install "ancf-fem[cluster]" (dask[distributed])') from None
        client = Client(scheduler)
        try:
            futures = client.map(run_case, cases, pure=False)
            out = []
            for fut in as_completed(futures):
                out.append(fut.result())
                report(out[-1])
        finally:
            client.close()
        return sorted(out, key=lambda r: r["index"])
    if jobs == 1 or len(cases) == 1:
        out = []
        done: dict[str, list] = {}            # per series: the rows run so far, coarse to fine
        for c in cases:
            prev = done.setdefault(c.series, [])
            est = estimated_time(prev, c)
            if until is not None and prev and until(sorted(prev, key=_refinement_key)):
                out.append(_skipped(c, "its reference is established"))
            elif est is not None and est > c.max_case_time:
                out.append(_skipped(c, f"estimated {est:.3g} s > max_case_time {c.max_case_time:g} s"))
            else:
                out.append(run_case(c))
                prev.append(out[-1])
            report(out[-1])
        return out
    from concurrent.futures import ProcessPoolExecutor, as_completed as done
    out = []
    with ProcessPoolExecutor(max_workers=min(jobs, len(cases))) as pool:
        for fut in done([pool.submit(run_case, c) for c in cases]):
            out.append(fut.result())
            report(out[-1])
    return sorted(out, key=lambda r: r["index"])


def estimated_time(prev: list[dict], case: Case) -> float | None:
    """The solve time of ``case`` estimated from the rows its series ran before (``prev``): the fastest of their
    times per solve (CPU seconds of the process where recorded, ``cpu_per_solve_s``: nearly independent of other
    work on the machine; else the fastest wall time) scaled to it, proportional to the number of time steps
    (dt: dt_k / dt) or at least to the coordinates (elements, quadrature points); the fastest, so that one run
    slowed by a first compilation does not stop a series. None before two runs and for a categorical case."""
    ran = [r for r in prev if r.get("status") == "ok" and r.get("wall_time_s") is not None]
    if len(ran) < 2 or case.parameter not in REFINEMENTS:
        return None
    b = float(case.value)

    def seconds(r: dict) -> float:
        return float(r["cpu_per_solve_s"]) if r.get("cpu_per_solve_s") is not None else \
            min(r.get("times") or [r["wall_time_s"]])

    return min(seconds(r) * (float(r["value"]) / b if case.parameter == "dt" else b / float(r["value"]))
               for r in ran)


def _skipped(case: Case, why: str) -> dict:
    return {"index": case.index, "series": case.series, "parameter": case.parameter, "value": case.value,
            "element": case.element, "elastic": case.elastic, "coordinates": case.coordinates,
            "elements_used": sum(int(b["elements"]) for b in case.scene["beams"]), "status": "skipped",
            "note": "; ".join(x for x in (case.note, f"not run: {why}") if x)}


def _refinement_key(r: dict):
    """Sort key from coarse to fine."""
    if r["parameter"] == "dt":
        return (-float(r["value"]),)
    if r["parameter"] == "case":
        return (0,)
    return (r.get("coordinates") or 0, float(r["value"]))


def _evaluate(cases: list[Case], raw: list[dict], base: dict, reference, n_modes: int) -> list[dict]:
    kind = base.get("analysis", {}).get("kind", "static")
    rows = []
    for s in dict.fromkeys(c.series for c in cases):
        series = sorted([r for r in raw if r["series"] == s], key=_refinement_key)
        ok = [r for r in series if r["status"] == "ok"]
        ref, source, ref_row, direction = None, "", None, None
        if isinstance(reference, Reference):
            ref, source, direction = reference.value, reference.source, reference.direction
        elif reference == "auto" and series:
            case_scene = next(c.scene for c in cases if c.series == s)
            if kind == "static":
                cf = closed_form(case_scene, series[0]["element"])
                if cf is not None:
                    ref, source, direction = cf.value, cf.source, cf.direction
            elif kind == "modal":
                eb = euler_bernoulli(case_scene, n_modes)
                if eb is not None:
                    ref, source = eb, f"Euler-Bernoulli cantilever, modes 1-{n_modes}, both bending planes"
        ref_error, rich = None, None
        bounded = ref is None and reference == "auto" and kind == "dynamic" and ok and ok[0]["parameter"] == "dt"
        if bounded:
            rich = richardson_reference(ok)
        if rich is not None:
            ref_row, ref, source, ref_error = rich.row, rich.row["position"], rich.source, rich.relative_error()
        elif ref is None and ok and series[0]["parameter"] != "case":
            ref_row = ok[-1]
            ref = ref_row["bending_hz"] if kind == "modal" else ref_row["position"]
            source = f"finest run ({ref_row['parameter']} = {ref_row['value']})"
        for r in series:
            row = {k: r.get(k) for k in ("series", "parameter", "value", "element", "elastic", "coordinates",
                                         "elements_used", "wall_time_s", "repeats", "iterations", "status", "note",
                                         "times")}
            row["case"] = r["index"] + 1
            row["reference_source"] = source or "none"
            row["quantity"] = _quantity_name(kind, base, n_modes)
            row["result"], row["reference"], row["error"], row["mode_errors"] = None, None, None, None
            row["reference_error"], row["error_bound"] = None, None
            if r["status"] == "ok":
                if kind == "modal":
                    row["result"] = r["bending_hz"][:2 * n_modes]
                    if ref is not None:
                        row["reference"], row["error"], row["mode_errors"] = _modal_error(r["bending_hz"], ref,
                                                                                          n_modes)
                else:
                    row["result"] = r["position"]
                    if ref is not None:
                        x, xr, x0 = np.asarray(r["position"]), np.asarray(ref, float), np.asarray(r["initial"])
                        row["reference"] = xr.tolist()
                        if direction is not None:
                            e = np.asarray(direction, float)
                            row["error"] = float(abs((x - xr) @ e) / max(abs((xr - x0) @ e), 1e-300))
                        else:
                            row["error"] = float(np.linalg.norm(x - xr) / max(np.linalg.norm(xr - x0), 1e-300))
                row["error_bound"] = row["error"]
                if bounded and rich is None and r is not ref_row:
                    row["error_bound"] = None     # too few runs for Richardson's estimate: no bound, as below
                if rich is not None and r is not ref_row:
                    # the true error lies within the reference's own bound of the measured one; a row counts as
                    # reaching a threshold by the upper end; without a bound (no convergence seen) by none
                    row["reference_error"] = ref_error
                    row["error_bound"] = None if ref_error is None or row["error"] is None \
                        else row["error"] + ref_error
                if r is ref_row:
                    row["note"] = "; ".join(x for x in (row["note"], "the reference run") if x)
                    row["is_reference"] = True
                    row["reference_error"], row["error_bound"] = ref_error, None
            rows.append(row)
    return rows


def _quantity_name(kind: str, d: dict, n_modes: int) -> str:
    if kind == "modal":
        return f"bending frequencies [Hz], modes 1-{n_modes}"
    beam, where = _probe(d)
    label = where if isinstance(where, str) else f"s = {where:g}"
    return f"position of {beam} {label}" + (" at t_end" if kind == "dynamic" else "") + " [m]"


def _modal_error(f, ref, n_modes: int):
    """Largest relative frequency error over modes 1..n_modes (both planes), and the per-mode errors; a reference
    given as (frequencies, mode numbers) pairs entries in ascending order."""
    if isinstance(ref, tuple):
        fr, modes = np.asarray(ref[0]), np.asarray(ref[1])
    else:
        fr = np.asarray(ref, float)
        modes = np.repeat(np.arange(1, fr.size // 2 + 2), 2)[:fr.size]
    f = np.asarray(f, float)
    per = []
    for n in range(1, n_modes + 1):
        idx = np.flatnonzero(modes == n)
        if idx.size == 0 or idx.max() >= f.size:
            per.append(None)
            continue
        per.append(float(np.max(np.abs(f[idx] - fr[idx]) / fr[idx])))
    err = None if any(e is None for e in per) else max(per)
    return fr.tolist(), err, per


def fit(rows: list[dict]) -> Fit | None:
    """Convergence order on the asymptotic part of a series (elements: error ~ (1/n)^p with n the elements the
    element ran with; dt: error ~ dt^p): drop the reference run and a trailing plateau (local order below 0.5), then
    fit the finest (up to) three points whose error still falls. None for fewer than two such points, and for
    the quadrature (no power law in the number of points)."""
    pts = [r for r in sorted(rows, key=_refinement_key) if r["status"] == "ok" and r.get("error")
           and r["error"] > 0 and not r.get("is_reference") and r["parameter"] in ("elements", "dt")]
    if len(pts) < 2:
        return None
    dt = pts[0]["parameter"] == "dt"

    def h(r: dict) -> float:
        return float(r["value"]) if dt else 1.0 / float(r.get("elements_used") or r["value"])

    def local(a: dict, b: dict) -> float:
        return math.log(a["error"] / b["error"]) / math.log(h(a) / h(b))

    while len(pts) >= 3 and local(pts[-2], pts[-1]) < 0.5:
        pts = pts[:-1]
    start = len(pts) - 1
    while start > 0 and pts[start - 1]["error"] > pts[start]["error"] and len(pts) - start < 3:
        start -= 1
    pts = pts[start:]
    if len(pts) < 2:
        return None
    e = np.log([p["error"] for p in pts])
    order = float(np.polyfit(np.log([h(p) for p in pts]), e, 1)[0])
    t = [p["wall_time_s"] for p in pts]
    cost = -float(np.polyfit(np.log(t), e, 1)[0]) if len(set(t)) == len(t) and min(t) > 0 else None
    return Fit(order, cost, [p["value"] for p in pts], len(pts))


def cheapest_settings(rows: list[dict], thresholds=THRESHOLDS) -> dict[float, dict | None]:
    """Per error threshold, the fastest run of a series whose error is at most it (the reference run itself, whose
    error is zero by construction, does not count). Against a reference with an error of its own (Richardson) the
    test is on the upper bound, error + reference error (``error_bound``); a row whose reference has no bound
    reaches nothing."""
    def worst(r: dict) -> float | None:
        return r.get("error_bound", r.get("error"))

    ok = [r for r in rows if r["status"] == "ok" and r.get("error") is not None and not r.get("is_reference")
          and worst(r) is not None]
    out = {}
    for thr in thresholds:
        good = [r for r in ok if worst(r) <= thr]
        best = min(good, key=lambda r: r["wall_time_s"]) if good else None
        out[thr] = None if best is None else {k: best.get(k) for k in ("parameter", "value", "coordinates", "error",
                                                                       "error_bound", "wall_time_s",
                                                                       "elements_used")}
    return out


#: Roache's safety factor of the grid convergence index for a study of three or more refinements whose observed
#: order was checked (Roache, Verification and Validation in Computational Science and Engineering, 1998, ch. 5)
SAFETY = 1.25
#: a reference is good enough to stop refining a series when its error bound is below a tenth of the finest
#: threshold: it then moves no threshold decision by more than a tenth of the threshold
REFERENCE_SHARE = 0.1


@dataclass
class Richardson:
    """A dt series' reference: its finest run (``row``), the bound ``error`` on that run's own distance to the
    dt -> 0 limit (absolute, in the units of the position; None when the three finest runs are not in the
    scheme's asymptotic range), the observed order from the three finest runs and a description (``source``)."""

    row: dict
    error: float | None
    observed_order: float | None
    source: str

    def relative_error(self) -> float | None:
        """``error`` relative to the reference displacement |x_K - x_0| (as the study's errors)."""
        if self.error is None:
            return None
        x, x0 = np.asarray(self.row["position"], float), np.asarray(self.row["initial"], float)
        return self.error / max(float(np.linalg.norm(x - x0)), 1e-300)


def richardson_reference(ok: list[dict], order: int = TIME_ORDER) -> Richardson | None:
    """The reference of a series of runs refined in dt (rows sorted coarse to fine, status ok, with ``position``):
    its finest run x_K, with its own time-discretization error bounded by the Richardson estimate.

    With d_K = |x_K - x_{K-1}|, d_{K-1} = |x_{K-1} - x_{K-2}| over three steps refined by a common ratio q, the
    observed ratio is r = d_{K-1} / d_K and the observed order p_obs = log r / log q. In the asymptotic range of a
    scheme of order p the differences shrink by q^p per refinement (Richardson; Hairer, Norsett & Wanner I,
    section II.4) and the remaining error of x_K is the tail sum_{j > K} d_j = d_K / (q^p - 1). The runs are taken
    to be in that range when they show the order p rather than a neighbouring one, |p_obs - p| < 1/2 (a smaller
    ratio is a series still approaching it, a larger one a cancellation of error terms: both seen on the soft
    pendulum, where a single three-run ratio of 14 was followed by one of 1.4). Then the bound is Roache's grid
    convergence index SAFETY d_K / (s - 1) with s = min(r, q^p) (the observed ratio where it is below the
    asymptotic one: the slower tail; a larger one is not trusted). Outside the range there is no bound (``error``
    None). None for fewer than three runs or unequal refinement ratios."""
    if len(ok) < 3:
        return None
    last = ok[-3:]
    h = [float(r["value"]) for r in last]
    if not h[0] > h[1] > h[2] > 0.0:
        return None
    q = h[1] / h[2]
    if abs(h[0] / h[1] - q) > 1e-6 * q:
        return None
    x = [np.asarray(r["position"], float) for r in last]
    d1, d2 = float(np.linalg.norm(x[1] - x[0])), float(np.linalg.norm(x[2] - x[1]))
    row = last[-1]
    where = f"finest run ({row['parameter']} = {row['value']:g})"
    steps = ", ".join(f"{v:g}" for v in h)
    if d2 == 0.0:
        # two equal runs show no convergence rate: no bound (a series stalled, not an exact one)
        return Richardson(row, None, None, f"{where}, equal to the run before it: no error bound")
    r = d1 / d2
    p_obs = math.log(r) / math.log(q) if r > 0.0 else None
    if p_obs is None or not abs(p_obs - order) < 0.5:
        return Richardson(row, None, p_obs, f"{where}: not in the asymptotic range over dt = {steps} (observed "
                                            f"order {'–' if p_obs is None else format(p_obs, '.2f')}, scheme order "
                                            f"{order}), no error bound")
    s = min(r, q ** order)
    err = SAFETY * d2 / (s - 1.0)
    return Richardson(row, err, p_obs, f"{where}, its own error bounded by Richardson's estimate "
                                       f"{SAFETY:g} |x(dt) - x(q dt)| / (min(r, q^{order}) - 1) = {err:.2g} [m] "
                                       f"(observed order {p_obs:.2f} over dt = {steps}; scheme order {order})")


def reference_established(rows: list[dict], thresholds=THRESHOLDS) -> bool:
    """True when the ok rows of a dt series (sorted coarse to fine) give a Richardson reference whose relative
    error bound is at most REFERENCE_SHARE of the finest threshold: refining further changes no result."""
    rich = richardson_reference([r for r in rows if r.get("status") == "ok" and r.get("position") is not None])
    rel = None if rich is None else rich.relative_error()
    return rel is not None and rel <= REFERENCE_SHARE * min(thresholds)


# ---- writing ------------------------------------------------------------------------------------------------
def _write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda fh: fh.write(text.encode()))


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.10g}"
    if isinstance(v, (list, tuple)):
        return ";".join(_cell(x) for x in v)
    return str(v)


def _csv(res: StudyResult) -> str:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(CSV_COLUMNS)
    for r in res.rows:
        w.writerow([_cell(r.get(c)) for c in CSV_COLUMNS])
    return buf.getvalue()


def short(v, digits: int = 3) -> str:
    """A table cell: ``v`` to ``digits`` significant digits (a dash for None)."""
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.{digits}e}"
    return str(v)


def _result_text(r: dict, digits: int = 7) -> str:
    v = r.get("result")
    if v is None:
        return "–"
    return "(" + ", ".join(f"{x:.{digits}g}" for x in v[:4]) + (", ...)" if len(v) > 4 else ")")


def timing_note(meta: dict) -> str:
    """How the wall times were taken."""
    rep = f"median of up to {meta['repeats']} solves per case"
    if math.isfinite(meta.get("max_repeat_time_s", math.inf)):
        rep += f" (fewer once a case's solves passed {meta['max_repeat_time_s']:g} s)"
    where = "measured inside the process that ran the case"
    if meta.get("scheduler"):
        how = f"cases ran on the Dask cluster at {meta['scheduler']}: times include any contention there"
    elif meta.get("concurrent"):
        how = (f"{meta['jobs']} cases ran at once on {meta['cores']} cores: times include contention for cores and "
               "memory bandwidth (use --jobs 1 for clean timings)")
    else:
        how = "cases ran one at a time"
    return f"Wall time: {rep}, {where}; {how}."


def _markdown(res: StudyResult, title: str | None, level: int) -> str:
    h = "#" * level
    meta = res.meta
    out = [f"{h} {title or meta.get('title') or 'Convergence study'}", ""]
    varied = ", ".join(f"{v['name']} = {', '.join(map(str, v['values']))}" for v in meta["varies"])
    out.append(f"{meta['analysis']} analysis; varied: {varied or 'nothing'}"
               + (f"; peers: {', '.join(meta['peers'])}" if meta["peers"] else "") + ".")
    refs = dict.fromkeys((r["series"], r["reference_source"]) for r in res.rows)
    out.append("Reference: " + "; ".join(f"{s}: {src}" for s, src in refs) + ".")
    if any(r.get("reference_error") is not None for r in res.rows):
        out.append("Reference error: the bound on the reference's own error (relative, as the errors); error bound: "
                   "error + reference error, what the thresholds are tested on.")
    if meta["analysis"] == "modal":
        out.append("Error: largest relative frequency error over the modes (per mode in the last column).")
    else:
        out.append("Error: |x - x_ref| / |x_ref - x_0| (relative to the reference displacement"
                   + ("; the deflection component only, for a closed form" if any("deflection along" in
                                                                                  r["reference_source"] for r in res.rows)
                      else "") + ").")
    out.append(timing_note(meta))
    out.append("")
    modal = meta["analysis"] == "modal"
    bounded = any(r.get("reference_error") is not None for r in res.rows)
    head = ["series", "parameter", "value", "coordinates", "result", "error"] + \
        (["reference error", "error bound"] if bounded else []) + \
        ["wall time [s]", "repeats", "iterations", "status", "note"] + (["error per mode"] if modal else [])
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + " --- |" * len(head))
    for r in res.rows:
        cells = [r["series"], r["parameter"], short(r["value"], 6), short(r.get("coordinates")), _result_text(r),
                 short(r.get("error"))] + \
            ([short(r.get("reference_error")), short(r.get("error_bound"))] if bounded else []) + \
            [short(r.get("wall_time_s")), short(r.get("repeats")), short(r.get("iterations")), r["status"],
             (r.get("note") or "").replace("|", "/")]
        if modal:
            cells.append(", ".join(short(e, 2) for e in (r.get("mode_errors") or [])) or "–")
        out.append("| " + " | ".join(cells) + " |")
    out += ["", fits_markdown(res)]
    return "\n".join(out) + "\n"


def setting(c: dict) -> str:
    """A row's setting: the refinement, and the elements the series ran with where that differs from its value
    (a peer or our cable at equal coordinates)."""
    text = f"{c['parameter']} = {short(c['value'], 4)}"
    used = c.get("elements_used")
    if c["parameter"] == "elements" and used is not None and int(used) != int(c["value"]):
        text += f" (ran {used})"
    return text


def fits_markdown(res: StudyResult) -> str:
    """The convergence orders and cheapest settings of a study as a markdown table."""
    rows = ["| series | observed order | fitted on | error ~ time^-q | " +
            " | ".join(f"cheapest to {t:g}" for t in THRESHOLDS) + " |",
            "| --- | --- | --- | --- |" + " --- |" * len(THRESHOLDS)]
    for s, f in res.fits.items():
        cells = [s, "–" if f is None else f"{f.order:.2f}",
                 "–" if f is None else f"{f.points} finest falling points ({', '.join(short(v, 4) for v in f.values)})",
                 "–" if f is None or f.cost_order is None else f"{f.cost_order:.2f}"]
        for t in THRESHOLDS:
            c = res.cheapest[s].get(t)
            cells.append("not reached" if c is None else
                         f"{setting(c)} ({c['coordinates']} coord.): {c['error']:.2g}"
                         + ("" if c.get("error_bound") in (None, c["error"]) else f" (<= {c['error_bound']:.2g})")
                         + f" in {c['wall_time_s']:.3g} s")
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def plot(res: StudyResult, directory, stem: str = "study") -> dict[str, Path]:
    """Three PNGs (matplotlib, Agg canvas): error vs coordinates (or dt), error vs wall time (the accuracy-cost
    curve, with the fitted orders in the legend), wall time vs coordinates (or dt)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    d = Path(directory)
    param = next((r["parameter"] for r in res.rows), "case")
    by_dt = param == "dt"
    xlabel = "time step dt [s]" if by_dt else "coordinates"
    title = res.meta.get("title") or "study"
    files = {}
    specs = (("error_vs_coordinates", "error vs " + ("dt" if by_dt else "coordinates"), xlabel, "relative error"),
             ("error_vs_time", "accuracy-cost: error vs wall time", "wall time [s]", "relative error"),
             ("time_vs_coordinates", "wall time vs " + ("dt" if by_dt else "coordinates"), xlabel, "wall time [s]"))
    for name, what, xl, yl in specs:
        fig = Figure(figsize=(6.4, 4.6), dpi=110)
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        drawn = False
        for s in res.series:
            pts = [r for r in sorted(res.table(s), key=_refinement_key) if r["status"] == "ok"
                   and not r.get("is_reference")]
            if name != "time_vs_coordinates":
                pts = [r for r in pts if r.get("error") and r["error"] > 0]
            if not pts:
                continue
            xs = [float(r["value"]) if by_dt else r["coordinates"] for r in pts]
            if name == "error_vs_time":
                xs = [r["wall_time_s"] for r in pts]
            ys = [r["wall_time_s"] for r in pts] if name == "time_vs_coordinates" else [r["error"] for r in pts]
            f = res.fits.get(s)
            label = s
            if name != "time_vs_coordinates" and f is not None:
                label += f" (order {f.order:.2f}" + (f", q {f.cost_order:.2f})" if name == "error_vs_time"
                                                     and f.cost_order is not None else ")")
            ax.loglog(xs, ys, "o-", label=label, ms=4)
            drawn = True
        if name != "time_vs_coordinates":
            for t in THRESHOLDS:
                ax.axhline(t, color="0.8", lw=0.8, ls="--", zorder=0)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_title(f"{title}: {what}", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        if drawn:
            ax.legend(fontsize=7)
        else:
            ax.text(0.5, 0.5, "no finite errors to plot", ha="center", va="center", transform=ax.transAxes)
        path = d / f"{stem}_{name}.png"
        with atomic_path(path, suffix=".png") as tmp:
            fig.savefig(tmp, format="png")
        files[name] = path
    return files


__all__ = ["Case", "Fit", "Reference", "Richardson", "StudyError", "StudyResult", "Vary", "closed_form",
           "cheapest_settings", "euler_bernoulli", "estimated_time", "execute", "family", "fit", "parse_vary", "plot",
           "reference_established", "richardson_reference",
           "run_case", "run_study"]
