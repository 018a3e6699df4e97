"""Scenes: one run described whole (materials to output), read from TOML, built into a Model, solved and written.

The format (every key, its type, range and default; the checks and their messages) is ``ancf_fem.io.scene_schema``;
this module holds a scene's Python objects and the runner. The objects take their fields from the format's tables
(``scene_schema.scene_object``): a key is defined once, in its table, with its type, default and description."""
from __future__ import annotations

import math
import sys
import time
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from forms.structural import StructuralTerms

from . import element_choice
from ..fe.element import NODAL_VECTORS
from ..fe.geometry import Beam
from ..fe.material import Material
from ..model import Model
from ..version import __version__
from ..io import pictures
from ..io.output import StateSamples, write_json, write_path, write_series, write_state
from ..post.resultants import Resultants
from .reference import elastica_tip
from ..io import scene_schema as schema
from ..io.scene_schema import (ANALYSIS_PARAMETERS, CONTINUUM_EFFECTS, INTEGRATORS, OWN_EFFECTS,  # noqa: F401 (re-exported)
                           STRUCTURAL_EFFECTS, UNIT_SYSTEMS, SceneTable, parse, parse_analysis, scene_object)
from ..io.scene_schema import refuse as _fail
from ..solvers.dynamics import solve_dynamic
from ..errors import AnalysisUnavailable, SceneError, SolverError  # noqa: F401  (scene's names for them)
from ..solvers.modal import solve_buckling, solve_modes
from ..fe.section import Circle, GeneralSection, Rectangle
from ..solvers.static import solve_arclength, solve_static


Where = str | float


# ---- the parts of a scene --------------------------------------------------------------------
# Each part's fields are the keys of its table in the format (``scene_schema.scene_object``): one definition.
@scene_object(schema.BeamTable)
class BeamSpec:
    """What every beam has: a unique name, its element count, and its section and material by name.
    ``nodes`` optionally grades the mesh (elements + 1 fractions of the length from 0 to 1); ``order`` 3 is the
    cubic 24-coordinate element, 5 the quintic member; ``element`` 'beam' (of order), 'cable' or 'auto'
    (``ancf_fem.app.element_choice``)."""

    kind: ClassVar[str] = ""

    def build(self, section, material: Material, element: str | None = None) -> Beam:
        """The Beam; ``element`` 'cable' builds it on the cable (the scene's choice, ``element_choice.choose``)."""
        raise NotImplementedError

    def geometry(self) -> dict:
        """The kind-specific fields, as written in a scene file."""
        common = {f.name for f in fields(BeamSpec)}
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name not in common and getattr(self, f.name) is not None}


@scene_object(schema.StraightTable, inherited=schema.BeamTable)
class Straight(BeamSpec):
    """Straight beam from ``start`` to ``end``; ``y_axis`` orients the section (default: Z x axis)."""

    kind: ClassVar[str] = "straight"

    def build(self, section, material: Material, element: str | None = None) -> Beam:
        return Beam.straight(self.start, self.end, self.elements, section, material, self.name,
                             y_axis=self.y_axis, nodes=self.nodes, order=self.order,
                             element="cable" if element == "cable" else None)


@scene_object(schema.ArcTable, inherited=schema.BeamTable)
class Arc(BeamSpec):
    """Circular arc about ``center`` in the plane normal to ``normal``, from ``start_angle_deg``
    through ``angle_deg`` (degrees, signed)."""

    kind: ClassVar[str] = "arc"

    def build(self, section, material: Material, element: str | None = None) -> Beam:
        return Beam.arc(self.center, self.radius, math.radians(self.start_angle_deg), math.radians(self.angle_deg),
                        self.elements, section, material, normal=self.normal, name=self.name, nodes=self.nodes,
                        order="cable" if element == "cable" else self.order)


@scene_object(schema.HelixTable, inherited=schema.BeamTable)
class Helix(BeamSpec):
    """Helix about ``axis`` through ``center``: ``turns`` turns rising ``pitch`` per turn."""

    kind: ClassVar[str] = "helix"

    def build(self, section, material: Material, element: str | None = None) -> Beam:
        return Beam.helix(self.center, self.radius, self.pitch, self.turns, self.elements, section, material,
                          axis=self.axis, name=self.name, nodes=self.nodes,
                          order="cable" if element == "cable" else self.order)


BEAM_KINDS: dict[str, type[BeamSpec]] = {"straight": Straight, "arc": Arc, "helix": Helix}


@scene_object(*schema.SUPPORT_KINDS)
class Support:
    """A support at a node ``at`` of ``beam``: clamp (r, r_y, r_z fixed), pin (r fixed), fix_all (all 12),
    prescribe (nodal ``vector`` set to ``value``, ramped with the load factor), or connect (equal nodal
    ``vectors``, default all four, with node ``to_at`` of beam ``to``)."""


@scene_object(*schema.LOAD_KINDS)
class Load:
    """A dead load in global axes: ``force`` at the material point (at, y, z), ``moment`` at a centre-line
    point, or ``line_load`` (force per reference length) along the whole beam."""


@scene_object(schema.EffectsTable)
class Effects:
    """Named switches, each mapped to the form it assembles (None: the default, on). ``elastic`` picks
    the energy: "continuum" (``poisson``: Poisson-locking remedy, ``shear``: shear correction factor)
    or "structural" (paper eq. 27: ``axial``, ``shear``, ``bending``, ``torsion``, ``section_deformation``).
    ``rotary_inertia``: the section terms of the mass matrix (eq. 26); ``gravity``: the body force."""

    def _own(self) -> tuple[str, ...]:
        return OWN_EFFECTS[self.elastic]

    def switches(self) -> dict[str, bool]:
        """The elastic switches in force (defaults filled in), and rotary_inertia."""
        out = {name: getattr(self, name) is not False for name in self._own()}
        out["rotary_inertia"] = self.rotary_inertia is not False
        return out

    def model_options(self) -> dict:
        """Keyword arguments of ``Model`` for these effects."""
        s = self.switches()
        opts: dict[str, Any] = {"elastic": self.elastic, "rotary_inertia": s["rotary_inertia"]}
        if self.elastic == "structural":
            opts["structural_terms"] = StructuralTerms(axial=s["axial"], shear=s["shear"], bending=s["bending"],
                                                       torsion=s["torsion"], section=s["section_deformation"])
        else:
            opts["poisson_remedy"], opts["shear_correction"] = s["poisson"], s["shear"]
        return opts


@scene_object(*schema.ANALYSIS_KINDS, kind="static")
class Analysis:
    """What to solve and how; each kind takes only its own parameters (``ANALYSIS_PARAMETERS``), the
    rest stay None. ``prestressed`` (modal, buckling): about the static state under the loads,
    reached in ``load_steps``; otherwise about the unloaded reference."""

    def parameters(self) -> dict[str, Any]:
        """The parameters of this kind with the defaults of the format filled in."""
        given = {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}
        return parse_analysis(given).model_dump(exclude={"kind"})


@scene_object(schema.OutputTable)
class Output:
    """Where the results go (a relative directory is taken from the working directory) and which files:
    VTK tubes and centre lines, a PNG snapshot, ``per_element`` samples per element, every
    ``every``-th time step as a VTK frame (dynamic), file names starting with ``stem``."""


# ---- the scene ---------------------------------------------------------------------------------
@dataclass(kw_only=True)
class Scene:
    """Everything about one run. Build it in Python or read it with ``Scene.from_toml``; ``build_model``
    gives the ``Model`` (only the forms of the named effects and loads), ``run`` solves it and writes
    the results."""

    materials: dict[str, Material]
    sections: dict[str, Any]
    beams: list[BeamSpec]
    supports: list[Support] = field(default_factory=list)
    loads: list[Load] = field(default_factory=list)
    effects: Effects = field(default_factory=Effects)
    analysis: Analysis = field(default_factory=Analysis)
    output: Output = field(default_factory=Output)
    title: str = ""
    units: str | None = None            # a declared unit system: material values are checked against it

    TOP_KEYS: ClassVar[tuple[str, ...]] = tuple(SceneTable.model_fields)

    # ---- reading ---------------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path) -> "Scene":
        """Read a scene file; without ``output.directory`` the results go to out/<file stem>."""
        p = Path(path)
        try:
            with open(p, "rb") as fh:
                data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"{p}: not valid TOML ({exc})") from None
        out = data.get("output")
        if out is None or (isinstance(out, dict) and "directory" not in out):
            data = dict(data)
            data["output"] = {**(out or {}), "directory": str(Path("out") / p.stem)}
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: dict) -> "Scene":
        """A scene from plain data (the TOML layout); refuses unknown keys and bad values, naming the key
        path and the value (the checks are those of ``scene_schema.SceneTable``)."""
        return cls.from_table(parse(data))

    @classmethod
    def from_table(cls, table: SceneTable) -> "Scene":
        """The scene of a checked ``SceneTable`` (its Python objects: Material, sections, beam specs, ...)."""
        parts = _parts(table)
        return cls(materials={n: m.build() for n, m in table.materials.items()},
                   sections={n: s.build(n) for n, s in table.sections.items()}, title=table.title,
                   units=table.units, **parts)

    def to_dict(self) -> dict:
        """The scene in the TOML layout (``from_dict(to_dict())`` gives it back)."""
        def clean(d: dict) -> dict:
            return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items() if v is not None}

        materials = {n: {"E": m.E, "nu": m.nu, "G": m.G, "rho": m.rho} for n, m in self.materials.items()}
        sections = {n: _section_dict(s) for n, s in self.sections.items()}
        beams = [clean({"kind": b.kind, "name": b.name, "elements": b.elements, "section": b.section,
                        "material": b.material, "nodes": b.nodes, "order": None if b.order == 3 else b.order,
                        "element": None if b.element == "beam" else b.element,
                        **b.geometry()}) for b in self.beams]
        supports = [clean({f.name: getattr(s, f.name) for f in fields(s)}) for s in self.supports]
        loads = [clean({f.name: getattr(s, f.name) for f in fields(s)}) for s in self.loads]
        return {"title": self.title, **({"units": self.units} if self.units else {}), "materials": materials,
                "sections": sections, "beams": beams, "supports": supports, "loads": loads,
                "effects": clean({f.name: getattr(self.effects, f.name) for f in fields(Effects)}),
                "analysis": clean({f.name: getattr(self.analysis, f.name) for f in fields(Analysis)}),
                "output": clean({f.name: (str(v) if isinstance(v := getattr(self.output, f.name), Path) else v)
                                 for f in fields(Output)})}

    # ---- checking --------------------------------------------------------------------------
    def validate(self) -> None:
        """Check every field through the format (``scene_schema``) as ``to_dict`` writes it, naming the key
        path and the value of the first bad one; values are normalized in place (vectors as float tuples)."""
        for name, m in self.materials.items():
            if not isinstance(m, Material):
                _fail(f"materials.{name}", m, "must be an ancf_fem.Material")
        for name, s in self.sections.items():
            if not isinstance(s, (Rectangle, Circle, GeneralSection)):
                _fail(f"sections.{name}", s, "must be a section (Rectangle, Circle, GeneralSection)")
        if not isinstance(self.beams, list) or not self.beams:
            _fail("beams", self.beams, "must hold at least one beam")
        for group, items, classes in (("beams", self.beams, (BeamSpec,)), ("supports", self.supports, (Support,)),
                                      ("loads", self.loads, (Load,))):
            for i, s in enumerate(items):
                if not isinstance(s, classes):
                    _fail(f"{group}[{i}]", s, f"must be an ancf_fem.app.scene.{classes[0].__name__}")
        for name, obj, cls in (("effects", self.effects, Effects), ("analysis", self.analysis, Analysis),
                               ("output", self.output, Output)):
            if not isinstance(obj, cls):
                _fail(name, obj, f"must be an ancf_fem.app.scene.{cls.__name__}")
        checked = _parts(parse(self.to_dict()))
        for name in ("effects", "analysis", "output"):
            _update(getattr(self, name), checked[name])
        for name in ("beams", "supports", "loads"):
            for mine, good in zip(getattr(self, name), checked[name]):
                _update(mine, good)

    # ---- the model -------------------------------------------------------------------------
    def build_model(self) -> Model:
        """The ``Model``: the beams, the elastic energy and mass of the named effects, the supports and
        the loads; nothing else is assembled (and nothing at all before a solver asks)."""
        self.validate()
        beams = []
        for i, spec in enumerate(self.beams):
            try:
                beams.append(spec.build(self.sections[spec.section], self.materials[spec.material],
                                        element_choice.choose(self, i)[0]))
            except ValueError as exc:
                raise SceneError(f"beams[{i}] ({spec.kind} {spec.name!r}): {exc}") from None
        by_name = {b.name: b for b in beams}
        model = Model(beams, **self.effects.model_options())
        for i, s in enumerate(self.supports):
            path = f"supports[{i}]"
            _node(by_name[s.beam], s.at, f"{path}.at")
            if s.kind == "clamp":
                model.clamp(s.beam, s.at)
            elif s.kind == "pin":
                model.pin(s.beam, s.at)
            elif s.kind == "fix_all":
                model.fix_all(s.beam, s.at)
            elif s.kind == "prescribe":
                model.prescribe(s.beam, s.at, s.vector, s.value)
            else:
                _node(by_name[s.to], s.to_at, f"{path}.to_at")
                if s.beam == s.to and _node(by_name[s.beam], s.at, path) == _node(by_name[s.to], s.to_at, path):
                    _fail(f"{path}.to_at", s.to_at, "connects a node to itself")
                _connect(model, s, path)
        for i, load in enumerate(self.loads):
            path = f"loads[{i}]"
            if load.kind == "line_load":
                model.line_load(load.beam, load.vector)
                continue
            _arc(by_name[load.beam], load.at, f"{path}.at")
            if load.kind == "force":
                model.force(load.beam, load.at, load.vector, load.y or 0.0, load.z or 0.0)
            else:
                model.moment(load.beam, load.at, load.vector)
        if self.effects.gravity is not None:
            model.gravity(self.effects.gravity)
        return model

    # ---- running ---------------------------------------------------------------------------
    def run(self, out=None, quiet: bool = False, verbose: bool = False, stream=None) -> "SceneRun":
        """Solve the scene and write result.json, VTK files and a PNG to ``out`` (default
        ``output.directory``). On a terminal a progress bar with rate and time estimate goes to ``stream``
        (stderr); ``verbose`` prints a line per step and every Newton residual norm to ``stream`` (stdout),
        ``quiet`` prints nothing.
        A solver failure still writes result.json (status "failed", with the history) and re-raises."""
        model = self.build_model()
        directory = Path(out) if out is not None else Path(self.output.directory)
        bar = False if quiet else (stream if stream is not None else sys.stderr)
        progress = Progress(stream if stream is not None else sys.stdout, quiet=quiet, verbose=verbose,
                            label=self.analysis.kind, bar=bar)
        params = self.analysis.parameters()
        # the timed region holds all the analysis' set-up (the supports check, the condensation, ...), as Exudyn's
        # holds mbs.Assemble(); result.json's header reads the condensation after it (built by then, not again)
        t0 = time.perf_counter()
        try:
            outcome = _RUNNERS[self.analysis.kind](self, model, params=params, progress=progress)
        except SolverError as exc:
            elapsed = time.perf_counter() - t0
            progress.done()
            data = self._header(model)
            data.update(status="failed", error=str(exc), convergence=_convergence(exc.history),
                        wall_time_s={"solve": elapsed, "total": elapsed})
            if exc.state is not None and np.all(np.isfinite(exc.state)):
                # keep what was computed: the last converged state, its load factor, and its tubes
                forces = Resultants(model, exc.state)          # section forces once for both writers
                data["beams"] = _beam_entries(model, exc.state, self.units, forces=forces)
                data["load_factors"] = [h["load_factor"] for h in exc.history if h.get("converged")]
                if self.output.vtk:
                    data["files"] = {k: str(v) for k, v in
                                     write_state(model, exc.state, directory, f"{self.output.stem}_last_converged",
                                                 forces=forces).items()}
            write_json(directory / "result.json", data)
            raise
        solve_time = time.perf_counter() - t0
        if outcome.after is not None:
            outcome.after()
        data = self._header(model)          # bookkeeping of result.json: not part of the analysis' time
        progress.done()
        if verbose:
            progress.residuals(outcome.history)
        files = outcome.write(self, model, directory) if (self.output.vtk or self.output.png) else {}
        data.update(status="converged", **outcome.data, **(outcome.summary() if outcome.summary else {}))
        data["mass_matrix_assembled"] = model.mass_assembled
        data["beams"] = _beam_entries(model, outcome.state, self.units, _equilibrium_factor(self, outcome),
                                      outcome.forces(model))
        data["load_points"] = [{"load": i, "kind": ld.kind, "beam": ld.beam, "at": ld.at,
                                "position": model.position(outcome.state, ld.beam, ld.at)}
                               for i, ld in enumerate(self.loads) if ld.at is not None]
        reference = self.elastica_reference(model) if self.analysis.kind == "static" else None
        if reference is not None:
            data["reference"] = reference
        data["files"] = {k: str(v) for k, v in files.items()}
        data["wall_time_s"] = {"solve": solve_time, "total": time.perf_counter() - t0}
        files["result"] = write_json(directory / "result.json", data)
        return SceneRun(self, model, outcome.result, outcome.state, data, files, directory)

    def analyse(self, model: Model | None = None) -> tuple[Any, float]:
        """The analysis alone, timed as ``run`` times it (its ``wall_time_s.solve``): the solver on ``model``
        (default: a freshly built one, not timed) and nothing else, no result.json, files or messages. Returns the
        solver's result and the seconds it took (what a convergence study repeats)."""
        model = self.build_model() if model is None else model
        progress = Progress(sys.stdout, quiet=True, label=self.analysis.kind, bar=False)
        params = self.analysis.parameters()
        t0 = time.perf_counter()
        outcome = _RUNNERS[self.analysis.kind](self, model, params=params, progress=progress)
        return outcome.result, time.perf_counter() - t0

    def _header(self, model: Model) -> dict:
        effects = {"elastic": model.elastic, **self.effects.switches(),
                   "gravity": None if self.effects.gravity is None else list(self.effects.gravity),
                   "loads": [ld.kind for ld in self.loads]}
        if self.analysis.kind in ("static", "arclength", "buckling"):
            effects.pop("rotary_inertia")  # no mass in these analyses: the switch has nothing to act on
        # which member of the element family ran each beam, and why (element_choice)
        elements = [{"beam": b.name, "element": b.family.label, "reason": element_choice.choose(self, i)[1]}
                    for i, b in enumerate(model.beams)]
        return {"title": self.title, "version": __version__, "element": element_choice.labels(model),
                "elements": elements,
                "analysis": {"kind": self.analysis.kind, "parameters": self.analysis.parameters()},
                "n_coordinates": model.n, "n_free": int(model.condensation().free.size),
                "elastic": model.elastic, "effects": effects, "scene": self.to_dict()}

    def elastica_reference(self, model: Model | None = None) -> dict | None:
        """The planar elastica tip position, where it applies: one straight beam clamped (or fixed) at its
        start and nothing else, dead tip forces perpendicular to the axis and tip moments about the
        normal of their bending plane, which must be a principal plane of the section; no gravity or
        line loads. None otherwise. The elastica is inextensible and unshearable: expect differences of
        order P/EA and P/GA, and the discretization error."""
        if len(self.beams) != 1 or not isinstance(self.beams[0], Straight) or self.effects.gravity is not None:
            return None
        if len(self.supports) != 1 or self.supports[0].kind not in ("clamp", "fix_all") \
                or self.supports[0].at not in ("start", 0.0):
            return None
        spec = self.beams[0]
        a, b = np.asarray(spec.start), np.asarray(spec.end)
        L = float(np.linalg.norm(b - a))

        def at_tip(load: Load) -> bool:
            if load.kind == "line_load" or load.y or load.z:
                return False
            return load.at == "end" or (isinstance(load.at, float) and abs(load.at - L) <= 1e-12 * L)

        if not self.loads or not all(at_tip(ld) for ld in self.loads):
            return None
        t = (b - a) / L
        F = sum((np.asarray(ld.vector) for ld in self.loads if ld.kind == "force"), np.zeros(3))
        M = sum((np.asarray(ld.vector) for ld in self.loads if ld.kind == "moment"), np.zeros(3))
        scale = max(np.linalg.norm(F) * L, np.linalg.norm(M), 1e-300)
        if abs(F @ t) * L > 1e-12 * scale:
            return None  # an axial component: not the perpendicular-load elastica
        if np.linalg.norm(F) * L > 1e-12 * scale:
            e2 = F / np.linalg.norm(F)
        elif np.linalg.norm(M) > 0.0:
            e2 = np.cross(M / np.linalg.norm(M), t)
        else:
            return None
        e3 = np.cross(t, e2)
        if np.linalg.norm(M - (M @ e3) * e3) > 1e-12 * scale:
            return None  # a torque or an out-of-plane moment
        model = model or self.build_model()
        beam = model.beams[0]
        fam = beam.family
        mat, sec = beam.material, beam.section
        # the section axes of the root node, where the element family has them (the cable: isotropic, none)
        y_axis, z_axis = ((beam.reference[0, 3 * fam.index(v):3 * fam.index(v) + 3] for v in ("r_y", "r_z"))
                          if fam.has_section else (np.zeros(3), np.zeros(3)))
        # bending about e3 must be about a principal axis of the section: (I about y) = int z^2 dA = Iy
        if not fam.has_section:
            EI = mat.E * sec.Iy
        elif abs(abs(e3 @ y_axis) - 1.0) < 1e-9 and sec.Iyz == 0.0:
            EI = mat.E * sec.Iy
        elif abs(abs(e3 @ z_axis) - 1.0) < 1e-9 and sec.Iyz == 0.0:
            EI = mat.E * sec.Iz
        else:
            return None
        alpha, beta = float(np.linalg.norm(F)) * L**2 / EI, float(M @ e3) * L / EI
        u, w, theta = elastica_tip(alpha, beta)
        tip = a + L * ((1.0 - u) * t + w * e2)
        return {"model": "Euler elastica (inextensible, unshearable)", "alpha": alpha, "beta": beta,
                "tip": tip, "u_over_L": u, "w_over_L": w, "theta_L": theta}


def _parts(table: SceneTable) -> dict:
    """The Python objects of a checked scene's beams, supports, loads, effects, analysis and output: the keys
    given in the table (the rest keep their defaults: None, "use the default")."""
    def given(t) -> dict:
        return t.model_dump(exclude_unset=True)

    return {"beams": [BEAM_KINDS[b.kind](**{k: v for k, v in given(b).items() if k != "kind"}) for b in table.beams],
            "supports": [Support(**given(s)) for s in table.supports], "loads": [Load(**given(ld)) for ld in table.loads],
            "effects": Effects(**given(table.effects)), "analysis": Analysis(**given(table.analysis)),
            "output": Output(**given(table.output))}


def _update(mine, checked) -> None:
    """Normalize a scene object in place (keeping its class) from its checked twin."""
    for f in fields(checked):
        setattr(mine, f.name, getattr(checked, f.name))


def _section_dict(s) -> dict:
    if isinstance(s, Rectangle):
        return {"kind": "rectangle", "width": s.width, "height": s.height}
    if isinstance(s, Circle):
        return {"kind": "circle", "diameter": s.diameter}
    if isinstance(s, GeneralSection):
        d = {"kind": "general", "area": s.area, "Iy": s.Iy, "Iz": s.Iz, "Iyz": s.Iyz, "J": s.J}
        if s.shear_is_constant:
            d["shear_factor"] = s.shear_factor(0.0)
        return d
    return {"kind": type(s).__name__}


def _arc(beam: Beam, where: Where, path: str) -> float:
    """Reference arc length of ``where`` on ``beam``; outside the beam is a SceneError naming ``path``."""
    try:
        return beam.arc_length(where, "at")
    except ValueError:
        _fail(path, where, f"lies outside beam {beam.name!r} (arc length 0 to {beam.length:g})")


def _node(beam: Beam, where: Where, path: str) -> int:
    """Index of the node at ``where``; a point that is not a node is a SceneError naming ``path``."""
    _arc(beam, where, path)
    try:
        return beam.node_at(where, "at")
    except ValueError:
        _fail(path, where, f"is not a node of beam {beam.name!r} (nodes at s = "
              f"{', '.join(f'{s:g}' for s in beam.s_nodes[:12])}{', ...' if beam.nodes > 12 else ''})")


def _connect(model: Model, s: Support, path: str) -> None:
    """Join node ``at`` of ``beam`` to node ``to_at`` of ``to`` (``Model.connect``: equal vectors, or a
    joint at an angle that keeps the reference angle); its refusals name the scene keys."""
    try:
        model.connect(s.beam, s.at, s.to, s.to_at, tuple(s.vectors or NODAL_VECTORS))
    except ValueError as err:
        key = "to_at" if "where_b" in str(err) else "vectors" if "vectors" in str(err) else "at"
        _fail(f"{path}.{key}", getattr(s, key), str(err))


def _beam_entries(model: Model, q: np.ndarray, units: str | None = None, load_factor: float | None = None,
                  forces: Resultants | None = None) -> dict:
    """Per beam: element count, length, the nodal coordinates (per node r, r_x, r_y, r_z, ...) and ends, and
    (where the elastic model provides them) the section forces and peak fibre stresses along it (``forces``: the
    state's Resultants, shared with the other writers)."""
    from ..post.resultants import json_entry
    return {b.name: {"elements": b.elements, "length": b.length,
                     "nodes": model.beam_state(q, b).reshape(b.nodes, -1),
                     "start": model.position(q, b, "start"), "end": model.position(q, b, "end"),
                     **(json_entry(model, q, b, units=units, load_factor=load_factor, forces=forces) or {})}
            for b in model.beams}


# ---- progress ----------------------------------------------------------------------------------
class Progress:
    """A file-like sink for the solvers' step lines (``verbose``), labelled by the analysis, nothing when quiet;
    ``bar`` is where the solvers' progress bars go (``progress.Bar``: shown on a terminal only)."""

    def __init__(self, stream, quiet: bool = False, verbose: bool = False, label: str = "", bar=False) -> None:
        self.stream, self.quiet, self.verbose, self.label = stream, quiet, verbose, label
        self.bar = bar
        self._buffer, self.lines = "", 0

    @property
    def active(self) -> bool:
        return not self.quiet

    def write(self, text: str) -> int:
        # solvers end a step's line with a newline, or start it with a carriage return (in-place lines)
        self._buffer += text.replace("\r", "\n")
        while "\n" in self._buffer:
            line, self._buffer = self._buffer.split("\n", 1)
            if line.strip():
                self.step(line.strip())
        return len(text)

    def flush(self) -> None:
        if not self.quiet:
            self.stream.flush()

    def step(self, line: str) -> None:
        self.lines += 1
        if self.quiet:
            return
        self.stream.write((f"[{self.label}] {line}" if self.label else line) + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self._buffer.strip():
            self.step(self._buffer.strip())
        self._buffer = ""

    def note(self, text: str) -> None:
        """A block of text (a table) on lines of its own."""
        if not self.quiet:
            self.done()
            self.stream.write(text.rstrip("\n") + "\n")
            self.stream.flush()

    def residuals(self, history: list[dict]) -> None:
        """Every Newton residual norm of every step (--verbose)."""
        if self.quiet or not history:
            return
        for h in history:
            norms = " ".join(f"{r:.3e}" for r in h.get("residuals", []))
            self.stream.write(f"  load {h.get('load_factor', float('nan')):9.5f}  "
                              f"{'ok ' if h.get('converged') else 'cut'}  |r|: {norms}\n")
        self.stream.flush()


# ---- the analyses ------------------------------------------------------------------------------
@dataclass
class _Outcome:
    """What one analysis produced: the solver's result, the state to show and its part of result.json."""

    result: Any
    state: np.ndarray
    data: dict
    history: list = field(default_factory=list)
    writer: Any = None
    _forces: Resultants | None = field(default=None, repr=False)
    summary: Any = None        # () -> more of result.json, computed after the analysis' time is taken
    after: Any = None          # () -> None: messages printed after the analysis' time is taken

    def forces(self, model: Model) -> Resultants:
        """The shown state's section forces, each computed once for every writer (VTK, PNGs, result.json)."""
        if self._forces is None:
            self._forces = Resultants(model, self.state)
        return self._forces

    def write(self, scene: Scene, model: Model, directory: Path) -> dict[str, Path]:
        return self.writer(scene, model, directory, self.forces(model))


def _convergence(history: list[dict]) -> dict:
    done = [h for h in history if h.get("converged")]
    per_step = [int(h.get("iterations", 0)) for h in done]
    # a step that failed from its predicted start is solved again from the converged state (not a cut-back)
    retried = sum(1 for h in history if not h.get("converged") and h.get("predictor"))
    return {"steps": len(done), "attempts": len(history), "retried": retried, "iterations": int(sum(per_step)),
            "iterations_per_step": per_step, "history": history}


def _state_files(scene: Scene, model: Model, shown: StateSamples, directory: Path, title: str,
                 note: str | None = None, load_factor: float = 1.0) -> dict[str, Path]:
    """The shown state's tubes and picture, from its samples ``shown`` (taken once for both)."""
    out, files, q = scene.output, {}, shown.q
    if out.vtk:
        for k, p in write_state(model, q, directory, out.stem, per_element=out.per_element, shown=shown).items():
            files[k] = p
    if out.png:
        files["png"] = pictures.state_picture(model, q, directory / f"{out.stem}.png", title=title, note=note,
                                              load_factor=load_factor, per_element=out.per_element,
                                              units=scene.units, shown=shown)
    return files


def _path_files(scene: Scene, model: Model, res, directory: Path, title: str,
                shown: StateSamples | None = None) -> dict[str, Path]:
    """A static path: its .pvd series (its last frame from the shown state's samples) and its load-displacement
    plot (beam ends and load points)."""
    out, files = scene.output, {}
    if out.vtk and res.states:
        files["path"] = write_path(model, res.states, res.load_factors, directory, f"{out.stem}_path",
                                   per_element=out.per_element, shown=shown)
    if out.png and res.states:
        points = [(f"load {i + 1} point", ld.beam, ld.at) for i, ld in enumerate(scene.loads) if ld.at is not None]
        files["load_path_png"] = pictures.load_path_plot(model, res.states, res.load_factors,
                                                         directory / f"{out.stem}_load_path.png", title=title,
                                                         points=points, units=scene.units)
    return files


def _static_solve(scene: Scene, model: Model, params: dict, progress: Progress, load_steps: int | None = None):
    return solve_static(model, load_steps=load_steps or params["load_steps"], tol=params.get("tol", 1e-8),
                        max_iter=params.get("max_iter", 30), verbose=progress.verbose, stream=progress,
                        progress=progress.bar)


def _run_static(scene: Scene, model: Model, *, params: dict, progress: Progress) -> _Outcome:
    res = _static_solve(scene, model, params, progress)
    data = {"convergence": _convergence(res.history), "load_factors": list(res.load_factors)}
    title = scene.title or "static"

    def write(s: Scene, m: Model, d: Path, forces: Resultants) -> dict[str, Path]:
        # the nodal values balance the loads at the factor the solve ended on (1 up to the round-off of the summed
        # steps), the factor result.json's nodal values use too: one computation for both
        lam = res.load_factors[-1] if res.load_factors else 1.0
        shown = StateSamples(m, res.state, forces)
        files = _section_forces_png(s, m, res.state, d, title, lam,
                                    _state_files(s, m, shown, d, title, note="load factor 1"), forces)
        return {**files, **_path_files(s, m, res, d, title, shown)}

    return _Outcome(res, res.state, data, res.history, write)


def _section_forces_png(scene: Scene, model: Model, q: np.ndarray, directory: Path, title: str,
                        load_factor: float, files: dict[str, Path], forces: Resultants | None = None) -> dict[str, Path]:
    """Add the PNG of the section forces against s (static analyses, ``output.png``)."""
    if scene.output.png:
        files["section_forces_png"] = pictures.section_forces_plot(
            model, q, directory / f"{scene.output.stem}_section_forces.png", title=title, units=scene.units,
            load_factor=load_factor, forces=forces)
    return files


def _equilibrium_factor(scene: Scene, outcome) -> float | None:
    """The load factor at which the shown state is in equilibrium (None: no static equilibrium, as in
    dynamics or a modal analysis about the unloaded reference)."""
    factors = outcome.data.get("load_factors")
    if factors:
        return float(factors[-1])
    if scene.analysis.kind in ("modal", "buckling") and scene.analysis.parameters().get("prestressed"):
        return 1.0
    return None


def _run_arclength(scene: Scene, model: Model, *, params: dict, progress: Progress) -> _Outcome:
    res = solve_arclength(model, arc_length=params["arc_length"], max_steps=params["max_steps"],
                          lam_max=params["lam_max"], tol=params["tol"], max_iter=params["max_iter"],
                          verbose=progress.verbose, stream=progress, progress=progress.bar)
    # the path of every beam end and every load point, against the load factor
    path = {"ends": {b.name: {w: [model.position(q, b, w) for q in res.states] for w in ("start", "end")}
                     for b in model.beams},
            "load_points": [[model.position(q, ld.beam, ld.at) for q in res.states]
                            for ld in scene.loads if ld.at is not None]}
    data = {"convergence": _convergence(res.history), "load_factors": list(res.load_factors), "path": path}

    def write(s: Scene, m: Model, d: Path, forces: Resultants) -> dict[str, Path]:
        last = f"load factor {res.load_factors[-1]:.4g}" if res.load_factors else None
        lam = res.load_factors[-1] if res.load_factors else 0.0
        shown = StateSamples(m, res.state, forces)
        files = _section_forces_png(s, m, res.state, d, s.title or "arc length", lam,
                                    _state_files(s, m, shown, d, s.title or "arc length", note=last,
                                                 load_factor=lam), forces)
        return {**files, **_path_files(s, m, res, d, s.title or "arc length", shown)}

    return _Outcome(res, res.state, data, res.history, write)


def _prestress(scene: Scene, model: Model, params: dict, progress: Progress):
    if not params["prestressed"]:
        return None
    return _static_solve(scene, model, params, progress, params["load_steps"])


def _scaled(model: Model, q: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """q plus the shape scaled so that its largest nodal displacement is 10 % of the reference extent."""
    x = np.concatenate([b.reference[:, :3] for b in model.beams])
    return pictures.scaled_mode(model, q, shape, float(np.linalg.norm(x.max(axis=0) - x.min(axis=0))) or 1.0)


def _run_modal(scene: Scene, model: Model, *, params: dict, progress: Progress) -> _Outcome:
    pre = _prestress(scene, model, params, progress)
    res = solve_modes(model, k=params["k"], state=pre)
    q = pre.state if pre is not None else model.reference_state()
    S = pictures.mode_columns(res.shapes, model.n)
    data = {"convergence": _convergence(pre.history)} if pre is not None else {}

    def kinds() -> list[str]:
        # the modes' names are computed when first read (Modes.kind): not part of the analysis' time when quiet
        return list(getattr(res, "kind", [""] * S.shape[1]))

    def summary() -> dict:
        return {"modes": {"frequency_hz": np.asarray(res.frequency_hz), "omega": np.asarray(res.omega),
                          "kind": kinds()}}

    def after() -> None:
        # the table reads the modes' names: printed after the analysis' time is taken, quiet or not
        if hasattr(res, "table") and progress.active:
            progress.note(res.table())

    def write(s: Scene, m: Model, d: Path, forces: Resultants) -> dict[str, Path]:
        files: dict[str, Path] = {}
        if s.output.vtk:
            if hasattr(res, "write_vtk"):
                for i, p in enumerate(res.write_vtk(d, f"{s.output.stem}_mode")):
                    files[f"mode_{i + 1:02d}"] = Path(p)
            else:
                files["modes"] = write_series(m, [_scaled(m, q, S[:, i]) for i in range(S.shape[1])],
                                                 range(1, S.shape[1] + 1), d, f"{s.output.stem}_modes",
                                                 per_element=s.output.per_element)
        if s.output.png:
            f = np.asarray(res.frequency_hz, dtype=float)
            names = kinds()
            files["png"] = pictures.modes_picture(m, q, S, [f"mode {i + 1}: {f[i]:.4g} Hz ({names[i]})"
                                                            for i in range(S.shape[1])],
                                                  d / f"{s.output.stem}.png")
        return files

    return _Outcome(res, q, data, pre.history if pre is not None else [], write, summary=summary, after=after)


def _run_buckling(scene: Scene, model: Model, *, params: dict, progress: Progress) -> _Outcome:
    pre = _prestress(scene, model, params, progress)
    res = solve_buckling(model, k=params["k"], state=pre)
    q = pre.state if pre is not None else model.reference_state()
    factors = np.asarray(res.load_factors, dtype=float)
    data = {"buckling": {"load_factors": factors}}
    if pre is not None:
        data["convergence"] = _convergence(pre.history)
    if hasattr(res, "table"):
        progress.note(res.table())
    S = pictures.mode_columns(res.shapes, model.n) if getattr(res, "shapes", None) is not None else None

    def write(s: Scene, m: Model, d: Path, forces: Resultants) -> dict[str, Path]:
        files: dict[str, Path] = {}
        if S is None or not S.shape[1]:
            return files
        if s.output.vtk:
            files["buckling_modes"] = write_series(m, [_scaled(m, q, S[:, i]) for i in range(S.shape[1])],
                                                      range(1, S.shape[1] + 1), d, f"{s.output.stem}_buckling",
                                                      per_element=s.output.per_element)
        if s.output.png:
            files["png"] = pictures.modes_picture(m, q, S, [f"buckling mode {i + 1}: load factor {lf:.5g}"
                                                            for i, lf in enumerate(factors)],
                                                  d / f"{s.output.stem}.png")
        return files

    return _Outcome(res, q, data, pre.history if pre is not None else [], write)


def _run_dynamic(scene: Scene, model: Model, *, params: dict, progress: Progress) -> _Outcome:
    res = solve_dynamic(model, t_end=params["t_end"], dt=params["dt"], integrator=params["integrator"],
                        rho_inf=params["rho_inf"], verbose=progress.verbose, stream=progress, progress=progress.bar)
    times = np.asarray(res.time, dtype=float)
    states = list(res.states)
    energy = {k: np.asarray(v, dtype=float) for k, v in dict(getattr(res, "energy", {}) or {}).items()}

    def summary() -> dict:
        # the end points over the history: bookkeeping of result.json, outside the analysis' time
        ends = {b.name: {"start": [model.position(q, b, "start") for q in states],
                         "end": [model.position(q, b, "end") for q in states]} for b in model.beams}
        return {"dynamic": {"time": times, "energy": energy, "end_points": ends, "steps": len(states) - 1}}

    def write(s: Scene, m: Model, d: Path, forces: Resultants) -> dict[str, Path]:
        files: dict[str, Path] = {}
        keep = sorted(set(range(0, len(states), s.output.every)) | {len(states) - 1})
        shown = StateSamples(m, states[-1], forces)          # the series' last frame and the picture
        if s.output.vtk:
            files["series"] = write_series(m, [states[i] for i in keep], times[keep], d, s.output.stem,
                                              per_element=s.output.per_element, shown=shown)
        if s.output.png:
            files["png"] = pictures.state_picture(m, states[-1], d / f"{s.output.stem}.png", title=s.title,
                                                  note=f"t = {times[-1]:.4g} s", per_element=s.output.per_element,
                                                  units=s.units, shown=shown)
            files["motion_png"] = pictures.motion_plot(m, times, states, energy, d / f"{s.output.stem}_motion.png",
                                                       title=s.title, units=s.units)
            gif = pictures.animation_gif(m, states, times, d / f"{s.output.stem}.gif", title=s.title, units=s.units)
            if gif is not None:
                files["gif"] = gif
        return files

    return _Outcome(res, states[-1], {}, [], write, summary=summary)


#: the runner of each analysis kind: (scene, model, *, params, progress) -> _Outcome; each calls its solver
_RUNNERS = {"static": _run_static, "arclength": _run_arclength, "modal": _run_modal,
            "buckling": _run_buckling, "dynamic": _run_dynamic}


@dataclass
class SceneRun:
    """A finished run: the scene, its model, the solver's result, the data of result.json and the files."""

    scene: Scene
    model: Model
    result: Any
    state: np.ndarray                  # the final state (static, dynamic) or the state linearized about
    data: dict
    files: dict[str, Path]
    directory: Path

    def position(self, beam: str, where: Where) -> np.ndarray:
        """Position of a centre-line point in the final (or shown) state."""
        return np.asarray(self.data["beams"][beam][where]) if where in ("start", "end") else \
            self.model.position(self.state, beam, where)
