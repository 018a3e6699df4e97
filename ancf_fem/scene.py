"""Scenes: one run described whole (materials to output), read from TOML, built into a Model, solved and written."""
from __future__ import annotations

import difflib
import importlib
import inspect
import math
import sys
import time
import tomllib
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from forms.structural import StructuralTerms

from .element import NODAL_VECTORS
from .geometry import Beam
from .material import Material
from .model import Model
from . import pictures
from .output import write_json, write_path, write_series, write_state
from .reference import elastica_tip
from .section import Circle, GeneralSection, Rectangle
from .static import SolverError

ELEMENT_NAME = "ANCF3243 (Shabana-Yakoub)"
INTEGRATORS = ("generalized-alpha", "hht", "newmark", "explicit", "energy-momentum")
#: the function of ``ancf_fem`` that runs each analysis; modal, buckling and dynamic may be absent
SOLVERS = {"static": "solve_static", "arclength": "solve_arclength", "modal": "solve_modes",
           "buckling": "solve_buckling", "dynamic": "solve_dynamic"}
_REQUIRED = object()
#: parameters of each analysis kind and their defaults (_REQUIRED: no default)
ANALYSIS_PARAMETERS: dict[str, dict[str, Any]] = {
    "static": {"load_steps": 10, "tol": 1e-8, "max_iter": 30},
    "arclength": {"arc_length": None, "max_steps": 100, "lam_max": 1.0, "tol": 1e-8, "max_iter": 25},
    "modal": {"k": 10, "prestressed": False, "load_steps": 10},
    "buckling": {"k": 3, "prestressed": False, "load_steps": 10},
    "dynamic": {"t_end": _REQUIRED, "dt": _REQUIRED, "integrator": "generalized-alpha", "rho_inf": 0.8},
}
#: effect switches that only the structural energy (eq. 27) has, and those only the continuum energy has
STRUCTURAL_EFFECTS = ("axial", "bending", "torsion", "section_deformation")
CONTINUUM_EFFECTS = ("poisson",)

Vector = tuple[float, float, float]
Where = str | float


class SceneError(ValueError):
    """A scene that cannot be run; the message names the key path and the offending value."""


class AnalysisUnavailable(RuntimeError):
    """The scene asks for an analysis that this installation of ancf_fem does not provide."""


# ---- checked values: each names its key path and the value ----------------------------------
def _show(value) -> str:
    if isinstance(value, tuple):
        value = list(value)
    return repr(value)


def _fail(path: str, value, problem: str):
    raise SceneError(f"{path} = {_show(value)}: {problem}")


def _number(path: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        _fail(path, value, "must be a number")
    x = float(value)
    if not math.isfinite(x):
        _fail(path, value, "must be finite")
    if positive and not x > 0.0:
        _fail(path, value, "must be positive")
    if nonnegative and x < 0.0:
        _fail(path, value, "must not be negative")
    return x


def _integer(path: str, value, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        _fail(path, value, f"must be an integer >= {minimum}")
    if value < minimum:
        _fail(path, value, f"must be an integer >= {minimum}")
    return int(value)


def _boolean(path: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        _fail(path, value, "must be true or false")
    return bool(value)


def _text(path: str, value) -> str:
    if not isinstance(value, str) or not value.strip():
        _fail(path, value, "must be a non-empty string")
    return value


def _choice(path: str, value, options) -> str:
    if not isinstance(value, str) or value not in options:
        _fail(path, value, f"must be one of {', '.join(map(repr, options))}{_did_you_mean(value, options)}")
    return value


def _vector(path: str, value, nonzero: bool = False) -> Vector:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        _fail(path, value, "must be a list of 3 numbers")
    v = tuple(_number(f"{path}[{i}]", c) for i, c in enumerate(value))
    if nonzero and not any(v):
        _fail(path, value, "must be a nonzero vector")
    return v  # type: ignore[return-value]


def _where(path: str, value) -> Where:
    """'start', 'end' or a reference arc length (a number, never a node index)."""
    if isinstance(value, str):
        return _choice(path, value, ("start", "end"))
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        _fail(path, value, "must be 'start', 'end' or an arc length from the start of the beam")
    return _number(path, value, nonnegative=True)


def _did_you_mean(value, options) -> str:
    close = difflib.get_close_matches(str(value), list(options), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


class _Table:
    """One table of the input, with its key path; refuses unknown keys before any value is read, so a
    misspelling is reported as such and not as the missing key it was meant to be."""

    def __init__(self, data, path: str) -> None:
        if not isinstance(data, dict):
            _fail(path or "scene", data, "must be a table (key = value pairs)")
        self.data, self.path = data, path

    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def has(self, name: str) -> bool:
        return name in self.data

    def get(self, name: str, default=None):
        return self.data.get(name, default)

    def require(self, name: str, why: str = ""):
        if name not in self.data:
            raise SceneError(f"{self.key(name)}: missing{why}")
        return self.get(name)

    def only(self, known) -> None:
        known = list(known)
        for k in self.data:
            if k not in known:
                raise SceneError(f"{self.key(k)} = {_show(self.data[k])}: unknown key{_did_you_mean(k, known)} "
                                 f"(known keys here: {', '.join(known)})")


# ---- the parts of a scene --------------------------------------------------------------------
@dataclass(kw_only=True)
class BeamSpec:
    """What every beam has: a unique name, its element count, and its section and material by name.
    ``nodes`` optionally grades the mesh (elements + 1 fractions of the length from 0 to 1)."""

    name: str
    elements: int
    section: str
    material: str
    nodes: list[float] | None = None
    order: int = 3                      # 3: the cubic 24-coordinate element; 5: the quintic family
    kind: ClassVar[str] = ""

    def validate(self, path: str) -> None:
        self.name = _text(f"{path}.name", self.name)
        self.elements = _integer(f"{path}.elements", self.elements, 1)
        self.order = _integer(f"{path}.order", self.order, 3)
        if self.order not in (3, 5):
            _fail(f"{path}.order", self.order, "must be 3 (cubic element) or 5 (quintic element)")
        self.section = _text(f"{path}.section", self.section)
        self.material = _text(f"{path}.material", self.material)
        if self.nodes is not None:
            if isinstance(self.nodes, (str, bytes)) or not hasattr(self.nodes, "__len__") \
                    or len(self.nodes) != self.elements + 1:
                _fail(f"{path}.nodes", self.nodes, f"must hold elements + 1 = {self.elements + 1} fractions")
            f = [_number(f"{path}.nodes[{i}]", x) for i, x in enumerate(self.nodes)]
            if f[0] != 0.0 or f[-1] != 1.0 or any(b <= a for a, b in zip(f, f[1:])):
                _fail(f"{path}.nodes", self.nodes, "must increase strictly from 0 to 1")
            self.nodes = f

    def build(self, section, material: Material) -> Beam:
        raise NotImplementedError

    def geometry(self) -> dict:
        """The kind-specific fields, as written in a scene file."""
        common = {f.name for f in fields(BeamSpec)}
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name not in common and getattr(self, f.name) is not None}


@dataclass(kw_only=True)
class Straight(BeamSpec):
    """Straight beam from ``start`` to ``end``; ``y_axis`` orients the section (default: Z x axis)."""

    start: Vector
    end: Vector
    y_axis: Vector | None = None
    kind: ClassVar[str] = "straight"

    def validate(self, path: str) -> None:
        super().validate(path)
        raw_end, raw_y = self.end, self.y_axis  # shown as given in the messages
        self.start = _vector(f"{path}.start", self.start)
        self.end = _vector(f"{path}.end", self.end)
        if self.start == self.end:
            _fail(f"{path}.end", raw_end, "must differ from start (a beam of zero length)")
        if self.y_axis is not None:
            self.y_axis = _vector(f"{path}.y_axis", self.y_axis, nonzero=True)
            t = np.subtract(self.end, self.start)
            if np.linalg.norm(np.cross(t, self.y_axis)) <= 1e-8 * np.linalg.norm(t) * np.linalg.norm(self.y_axis):
                _fail(f"{path}.y_axis", raw_y, "must not be parallel to the beam axis")

    def build(self, section, material: Material) -> Beam:
        return Beam.straight(self.start, self.end, self.elements, section, material, self.name,
                             y_axis=self.y_axis, nodes=self.nodes, order=self.order)


@dataclass(kw_only=True)
class Arc(BeamSpec):
    """Circular arc about ``center`` in the plane normal to ``normal``, from ``start_angle_deg``
    through ``angle_deg`` (degrees, signed)."""

    center: Vector
    radius: float
    angle_deg: float
    start_angle_deg: float = 0.0
    normal: Vector = (0.0, 0.0, 1.0)
    kind: ClassVar[str] = "arc"

    def validate(self, path: str) -> None:
        super().validate(path)
        self.center = _vector(f"{path}.center", self.center)
        self.radius = _number(f"{path}.radius", self.radius, positive=True)
        self.angle_deg = _number(f"{path}.angle_deg", self.angle_deg)
        if self.angle_deg == 0.0:
            _fail(f"{path}.angle_deg", self.angle_deg, "must be nonzero")
        self.start_angle_deg = _number(f"{path}.start_angle_deg", self.start_angle_deg)
        self.normal = _vector(f"{path}.normal", self.normal, nonzero=True)

    def build(self, section, material: Material) -> Beam:
        return Beam.arc(self.center, self.radius, math.radians(self.start_angle_deg), math.radians(self.angle_deg),
                        self.elements, section, material, normal=self.normal, name=self.name, nodes=self.nodes,
                        order=self.order)


@dataclass(kw_only=True)
class Helix(BeamSpec):
    """Helix about ``axis`` through ``center``: ``turns`` turns rising ``pitch`` per turn."""

    center: Vector
    radius: float
    pitch: float
    turns: float
    axis: Vector = (0.0, 0.0, 1.0)
    kind: ClassVar[str] = "helix"

    def validate(self, path: str) -> None:
        super().validate(path)
        self.center = _vector(f"{path}.center", self.center)
        self.radius = _number(f"{path}.radius", self.radius, positive=True)
        self.pitch = _number(f"{path}.pitch", self.pitch)
        self.turns = _number(f"{path}.turns", self.turns, positive=True)
        self.axis = _vector(f"{path}.axis", self.axis, nonzero=True)

    def build(self, section, material: Material) -> Beam:
        return Beam.helix(self.center, self.radius, self.pitch, self.turns, self.elements, section, material,
                          axis=self.axis, name=self.name, nodes=self.nodes, order=self.order)


#: declared unit systems and the range of material values that solids have in them (a units hint).
#: Densities separate the systems by eight orders of magnitude; moduli overlap between 1e4 and 1e7
#: (a soft rubber in Pa, a metal in MPa), so E is caught only outside the overlap.
UNIT_SYSTEMS: dict[str, dict[str, tuple[float, float, str]]] = {
    "SI": {"E": (1e4, 1e13, "Pa"), "rho": (1.0, 1e5, "kg/m^3")},
    "mm-N-t-s": {"E": (1e-2, 1e7, "MPa"), "rho": (1e-12, 1e-7, "t/mm^3")},
}

BEAM_KINDS: dict[str, type[BeamSpec]] = {"straight": Straight, "arc": Arc, "helix": Helix}

#: fields of each support kind: (required, optional)
SUPPORT_FIELDS = {
    "clamp": (("beam", "at"), ()),
    "pin": (("beam", "at"), ()),
    "fix_all": (("beam", "at"), ()),
    "prescribe": (("beam", "at", "vector", "value"), ()),
    "connect": (("beam", "at", "to", "to_at"), ("vectors",)),
}


@dataclass(kw_only=True)
class Support:
    """A support at a node ``at`` of ``beam``: clamp (r, r_y, r_z fixed), pin (r fixed), fix_all (all 12),
    prescribe (nodal ``vector`` set to ``value``, ramped with the load factor), or connect (equal nodal
    ``vectors``, default all four, with node ``to_at`` of beam ``to``)."""

    kind: str
    beam: str
    at: Where
    vector: str | None = None
    value: Vector | None = None
    to: str | None = None
    to_at: Where | None = None
    vectors: tuple[str, ...] | None = None

    def validate(self, path: str) -> None:
        self.kind = _choice(f"{path}.kind", self.kind, tuple(SUPPORT_FIELDS))
        _only_fields(self, path, SUPPORT_FIELDS[self.kind])
        self.beam = _text(f"{path}.beam", self.beam)
        self.at = _where(f"{path}.at", self.at)
        if self.kind == "prescribe":
            self.vector = _choice(f"{path}.vector", self.vector, NODAL_VECTORS)
            self.value = _vector(f"{path}.value", self.value)
        if self.kind == "connect":
            self.to = _text(f"{path}.to", self.to)
            self.to_at = _where(f"{path}.to_at", self.to_at)
            if self.vectors is not None:
                if isinstance(self.vectors, str) or not hasattr(self.vectors, "__len__") or not self.vectors:
                    _fail(f"{path}.vectors", self.vectors, f"must be a non-empty list of {', '.join(NODAL_VECTORS)}")
                v = tuple(_choice(f"{path}.vectors[{i}]", x, NODAL_VECTORS) for i, x in enumerate(self.vectors))
                if len(set(v)) != len(v):
                    _fail(f"{path}.vectors", self.vectors, "must not repeat a vector")
                self.vectors = v


LOAD_FIELDS = {
    "force": (("beam", "at", "vector"), ("y", "z")),
    "moment": (("beam", "at", "vector"), ()),
    "line_load": (("beam", "vector"), ()),
}


@dataclass(kw_only=True)
class Load:
    """A dead load in global axes: ``force`` at the material point (at, y, z), ``moment`` at a centre-line
    point, or ``line_load`` (force per reference length) along the whole beam."""

    kind: str
    beam: str
    vector: Vector
    at: Where | None = None
    y: float | None = None
    z: float | None = None

    def validate(self, path: str) -> None:
        self.kind = _choice(f"{path}.kind", self.kind, tuple(LOAD_FIELDS))
        _only_fields(self, path, LOAD_FIELDS[self.kind])
        self.beam = _text(f"{path}.beam", self.beam)
        self.vector = _vector(f"{path}.vector", self.vector)
        if self.at is not None:
            self.at = _where(f"{path}.at", self.at)
        for name in ("y", "z"):
            if getattr(self, name) is not None:
                setattr(self, name, _number(f"{path}.{name}", getattr(self, name)))


def _only_fields(obj, path: str, spec: tuple[tuple[str, ...], tuple[str, ...]]) -> None:
    """Fields of another kind must stay unset; fields of this kind that are required must be set."""
    required, optional = spec
    for f in fields(obj):
        if f.name == "kind":
            continue
        value = getattr(obj, f.name)
        if f.name in required and value is None:
            raise SceneError(f"{path}.{f.name}: missing (required for kind {obj.kind!r})")
        if f.name not in required + optional and value is not None:
            _fail(f"{path}.{f.name}", value, f"is not a field of kind {obj.kind!r} "
                  f"(its fields: {', '.join(('kind',) + required + optional)})")


@dataclass(kw_only=True)
class Effects:
    """Named switches, each mapped to the form it assembles (None: the default, on). ``elastic`` picks
    the energy: "continuum" (``poisson``: Poisson-locking remedy, ``shear``: shear correction factor)
    or "structural" (paper eq. 27: ``axial``, ``shear``, ``bending``, ``torsion``, ``section_deformation``).
    ``rotary_inertia``: the section terms of the mass matrix (eq. 26); ``gravity``: the body force."""

    elastic: str = "continuum"
    axial: bool | None = None
    bending: bool | None = None
    shear: bool | None = None
    torsion: bool | None = None
    section_deformation: bool | None = None
    poisson: bool | None = None
    rotary_inertia: bool | None = None
    gravity: Vector | None = None

    def validate(self, path: str = "effects") -> None:
        self.elastic = _choice(f"{path}.elastic", self.elastic, ("continuum", "structural"))
        foreign = CONTINUUM_EFFECTS if self.elastic == "structural" else STRUCTURAL_EFFECTS
        for name in ("axial", "bending", "shear", "torsion", "section_deformation", "poisson", "rotary_inertia"):
            value = getattr(self, name)
            if value is None:
                continue
            setattr(self, name, _boolean(f"{path}.{name}", value))
            if name in foreign:
                _fail(f"{path}.{name}", value, f"has no form in the {self.elastic} energy (elastic = {self.elastic!r}; "
                      f"its switches: {', '.join(self._own())})")
        if self.gravity is not None:
            self.gravity = _vector(f"{path}.gravity", self.gravity)

    def _own(self) -> tuple[str, ...]:
        return (("axial", "shear", "bending", "torsion", "section_deformation") if self.elastic == "structural"
                else ("poisson", "shear"))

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


@dataclass(kw_only=True)
class Analysis:
    """What to solve and how; each kind takes only its own parameters (``ANALYSIS_PARAMETERS``), the
    rest stay None. ``prestressed`` (modal, buckling): about the static state under the loads,
    reached in ``load_steps``; otherwise about the unloaded reference."""

    kind: str = "static"
    load_steps: int | None = None
    tol: float | None = None
    max_iter: int | None = None
    arc_length: float | None = None
    max_steps: int | None = None
    lam_max: float | None = None
    k: int | None = None
    prestressed: bool | None = None
    t_end: float | None = None
    dt: float | None = None
    integrator: str | None = None
    rho_inf: float | None = None

    def validate(self, path: str = "analysis") -> None:
        self.kind = _choice(f"{path}.kind", self.kind, tuple(ANALYSIS_PARAMETERS))
        own = ANALYSIS_PARAMETERS[self.kind]
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "kind":
                continue
            if f.name not in own:
                if value is not None:
                    _fail(f"{path}.{f.name}", value, f"is not a parameter of kind {self.kind!r} "
                          f"(its parameters: {', '.join(own)})")
                continue
            if value is None:
                if own[f.name] is _REQUIRED:
                    raise SceneError(f"{path}.{f.name}: missing (required for kind {self.kind!r})")
                continue
            key = f"{path}.{f.name}"
            if f.name in ("load_steps", "max_iter", "max_steps", "k"):
                setattr(self, f.name, _integer(key, value, 1))
            elif f.name in ("tol", "arc_length", "lam_max", "t_end", "dt"):
                setattr(self, f.name, _number(key, value, positive=True))
            elif f.name == "prestressed":
                self.prestressed = _boolean(key, value)
            elif f.name == "integrator":
                self.integrator = _choice(key, value, INTEGRATORS)
            elif f.name == "rho_inf":
                self.rho_inf = _number(key, value)
                if not 0.0 <= self.rho_inf <= 1.0:
                    _fail(key, value, "must lie in [0, 1]")
        if self.kind in ("modal", "buckling") and self.load_steps is not None and not self.prestressed:
            _fail(f"{path}.load_steps", self.load_steps, "is only used with prestressed = true")
        if self.kind == "dynamic" and self.integrator == "hht" and self.rho_inf is not None and self.rho_inf < 0.5:
            _fail(f"{path}.rho_inf", self.rho_inf, "must lie in [0.5, 1] for the HHT integrator")
        if self.kind == "dynamic" and self.dt > self.t_end:
            _fail(f"{path}.dt", self.dt, f"must not exceed t_end = {self.t_end!r}")

    def parameters(self) -> dict[str, Any]:
        """The parameters of this kind with the defaults filled in."""
        own = ANALYSIS_PARAMETERS[self.kind]
        return {name: (getattr(self, name) if getattr(self, name) is not None else default)
                for name, default in own.items()}


@dataclass(kw_only=True)
class Output:
    """Where the results go (a relative directory is taken from the working directory) and which files:
    VTK tubes and centre lines, a PNG snapshot, ``per_element`` samples per element, every
    ``every``-th time step as a VTK frame (dynamic), file names starting with ``stem``."""

    directory: str = "out"
    vtk: bool = True
    png: bool = True
    per_element: int = 8
    every: int = 10
    stem: str = "model"

    def validate(self, path: str = "output") -> None:
        self.directory = _text(f"{path}.directory", str(self.directory) if isinstance(self.directory, Path)
                               else self.directory)
        self.vtk = _boolean(f"{path}.vtk", self.vtk)
        self.png = _boolean(f"{path}.png", self.png)
        self.per_element = _integer(f"{path}.per_element", self.per_element, 1)
        self.every = _integer(f"{path}.every", self.every, 1)
        self.stem = _text(f"{path}.stem", self.stem)
        if any(c in self.stem for c in "/\\"):
            _fail(f"{path}.stem", self.stem, "must be a file name stem, not a path")


# ---- reading -----------------------------------------------------------------------------------
def _read_material(t: _Table) -> Material:
    t.only(("E", "nu", "G", "rho"))
    E = _number(t.key("E"), t.require("E"), positive=True)
    rho = _number(t.key("rho"), t.require("rho"), positive=True)
    nu, G = t.get("nu"), t.get("G")
    if nu is None and G is None:
        raise SceneError(f"{t.key('nu')}: missing (give nu or G)")
    if nu is not None:
        nu = _number(t.key("nu"), nu)
        if not -1.0 < nu < 0.5:
            _fail(t.key("nu"), nu, "must lie in (-1, 0.5)")
    if G is not None:
        G = _number(t.key("G"), G, positive=True)
        if nu is None and not -1.0 < E / (2.0 * G) - 1.0 < 0.5:
            _fail(t.key("G"), G, f"gives nu = E / (2 G) - 1 = {E / (2.0 * G) - 1.0:.6g}, outside (-1, 0.5)")
    try:
        return Material(E=E, nu=nu, G=G, rho=rho)
    except ValueError as exc:
        raise SceneError(f"{t.path}: {exc}") from None


#: keys of each section kind: (required, optional)
SECTION_FIELDS = {"rectangle": (("width", "height"), ()), "circle": (("diameter",), ()),
                  "general": (("area", "Iy", "Iz"), ("Iyz", "J", "shear_factor"))}


def _read_section(t: _Table):
    kind = _choice(t.key("kind"), t.require("kind"), tuple(SECTION_FIELDS))
    required, optional = SECTION_FIELDS[kind]
    t.only(("kind",) + required + optional)
    args = {k: _number(t.key(k), t.require(k, f" (required for kind {kind!r})"), positive=True) for k in required}
    if kind == "rectangle":
        return Rectangle(**args)
    if kind == "circle":
        return Circle(**args)
    if t.has("Iyz"):
        args["Iyz"] = _number(t.key("Iyz"), t.get("Iyz"))   # a product moment may be negative
    for k in ("J", "shear_factor"):
        if t.has(k):
            args[k] = _number(t.key(k), t.get(k), positive=True)
    try:
        return GeneralSection(**args, name=t.path.rsplit(".", 1)[-1])
    except ValueError as exc:
        raise SceneError(f"{t.path}: {exc}") from None


def _read_dataclass(cls, t: _Table):
    """Fill a dataclass from a table whose keys must be its fields; the dataclass validates the values."""
    names = [f.name for f in fields(cls)]
    t.only(names)
    return cls(**{n: t.get(n) for n in names if t.has(n)})


def _read_analysis(t: _Table) -> Analysis:
    """The analysis table: its kind first, so that an unknown key is told the parameters of that kind."""
    kind = _choice(t.key("kind"), t.get("kind", "static"), tuple(ANALYSIS_PARAMETERS))
    own = tuple(ANALYSIS_PARAMETERS[kind])
    others = {f.name for f in fields(Analysis)} - set(own) - {"kind"}
    for k in t.data:
        if k in others:
            _fail(t.key(k), t.data[k], f"is not a parameter of kind {kind!r} (its parameters: {', '.join(own)})")
    t.only(("kind",) + own)
    return Analysis(kind=kind, **{n: t.get(n) for n in own if t.has(n)})


def _read_list(data, path: str) -> list:
    if data is None:
        return []
    if not isinstance(data, list):
        _fail(path, data, f"must be an array of tables ([[{path}]])")
    return data


def _read_beam(t: _Table) -> BeamSpec:
    kind = _choice(t.key("kind"), t.require("kind"), tuple(BEAM_KINDS))
    cls = BEAM_KINDS[kind]
    names = [f.name for f in fields(cls)]
    t.only(["kind"] + names)
    for n in names:
        f = next(f for f in fields(cls) if f.name == n)
        if f.default is MISSING and f.default_factory is MISSING:
            t.require(n, f" (required for kind {kind!r})")
    return cls(**{n: t.get(n) for n in names if t.has(n)})


def _read_tagged(cls, t: _Table, spec: dict) -> Any:
    """A support or a load: its kind decides which keys it has."""
    if cls is Load and t.data.get("kind") == "gravity":
        _fail(t.key("kind"), "gravity", "gravity is an effect, not a load: write gravity = [gx, gy, gz] in [effects]")
    kind = _choice(t.key("kind"), t.require("kind"), tuple(spec))
    required, optional = spec[kind]
    t.only(("kind",) + required + optional)
    for n in required:
        t.require(n, f" (required for kind {kind!r})")
    return cls(kind=kind, **{n: t.get(n) for n in required + optional if t.has(n)})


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

    TOP_KEYS: ClassVar[tuple[str, ...]] = ("title", "units", "materials", "sections", "beams", "supports", "loads",
                                           "effects", "analysis", "output")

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
        path and the value."""
        top = _Table(data, "")
        top.only(cls.TOP_KEYS)
        title = top.get("title", "")
        if not isinstance(title, str):
            _fail("title", title, "must be a string")
        materials_t = _Table(top.get("materials", {}), "materials")
        materials = {name: _read_material(_Table(materials_t.get(name), f"materials.{name}"))
                     for name in list(materials_t.data)}
        sections_t = _Table(top.get("sections", {}), "sections")
        sections = {name: _read_section(_Table(sections_t.get(name), f"sections.{name}"))
                    for name in list(sections_t.data)}
        beams = [_read_beam(_Table(b, f"beams[{i}]")) for i, b in enumerate(_read_list(top.get("beams"), "beams"))]
        supports = [_read_tagged(Support, _Table(s, f"supports[{i}]"), SUPPORT_FIELDS)
                    for i, s in enumerate(_read_list(top.get("supports"), "supports"))]
        loads = [_read_tagged(Load, _Table(s, f"loads[{i}]"), LOAD_FIELDS)
                 for i, s in enumerate(_read_list(top.get("loads"), "loads"))]
        effects = _read_dataclass(Effects, _Table(top.get("effects", {}), "effects"))
        analysis = _read_analysis(_Table(top.get("analysis", {}), "analysis"))
        output = _read_dataclass(Output, _Table(top.get("output", {}), "output"))
        scene = cls(materials=materials, sections=sections, beams=beams, supports=supports, loads=loads,
                    effects=effects, analysis=analysis, output=output, title=title, units=top.get("units"))
        scene.validate()
        return scene

    def to_dict(self) -> dict:
        """The scene in the TOML layout (``from_dict(to_dict())`` gives it back)."""
        def clean(d: dict) -> dict:
            return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items() if v is not None}

        materials = {n: {"E": m.E, "nu": m.nu, "G": m.G, "rho": m.rho} for n, m in self.materials.items()}
        sections = {n: _section_dict(s) for n, s in self.sections.items()}
        beams = [clean({"kind": b.kind, "name": b.name, "elements": b.elements, "section": b.section,
                        "material": b.material, "nodes": b.nodes, **b.geometry()}) for b in self.beams]
        supports = [clean({f.name: getattr(s, f.name) for f in fields(s)}) for s in self.supports]
        loads = [clean({f.name: getattr(s, f.name) for f in fields(s)}) for s in self.loads]
        return {"title": self.title, **({"units": self.units} if self.units else {}), "materials": materials, "sections": sections, "beams": beams,
                "supports": supports, "loads": loads,
                "effects": clean({f.name: getattr(self.effects, f.name) for f in fields(Effects)}),
                "analysis": clean({f.name: getattr(self.analysis, f.name) for f in fields(Analysis)}),
                "output": clean({f.name: getattr(self.output, f.name) for f in fields(Output)})}

    # ---- checking --------------------------------------------------------------------------
    def validate(self) -> None:
        """Check every field (normalizing values), naming the key path and the value of the first bad one."""
        if not isinstance(self.title, str):
            _fail("title", self.title, "must be a string")
        if self.units is not None and self.units not in UNIT_SYSTEMS:
            _fail("units", self.units, f"must be one of {sorted(UNIT_SYSTEMS)}")
        for name, m in self.materials.items():
            if not isinstance(m, Material):
                _fail(f"materials.{name}", m, "must be an ancf_fem.Material")
            if self.units is not None:
                for key, (lo, hi, unit) in UNIT_SYSTEMS[self.units].items():
                    v = getattr(m, key)
                    if not lo <= v <= hi:
                        _fail(f"materials.{name}.{key}", v, f"is implausible for units = {self.units!r} ({key} in "
                              f"{unit}: solids lie between {lo:g} and {hi:g}); is it given in another unit system?")
        for name, s in self.sections.items():
            if not hasattr(s, "rule") or not hasattr(s, "outline"):
                _fail(f"sections.{name}", s, "must be a section (Rectangle, Circle, GeneralSection)")
        if not isinstance(self.beams, list) or not self.beams:
            _fail("beams", self.beams, "must hold at least one beam")
        seen: dict[str, int] = {}
        for i, b in enumerate(self.beams):
            path = f"beams[{i}]"
            if not isinstance(b, BeamSpec):
                _fail(path, b, "must be a Straight, Arc or Helix beam")
            b.validate(path)
            if b.name in seen:
                _fail(f"{path}.name", b.name, f"is already the name of beams[{seen[b.name]}]")
            seen[b.name] = i
            if b.section not in self.sections:
                _fail(f"{path}.section", b.section, f"no such section (sections: {', '.join(self.sections) or 'none'})"
                      f"{_did_you_mean(b.section, self.sections)}")
            if b.material not in self.materials:
                _fail(f"{path}.material", b.material, f"no such material (materials: "
                      f"{', '.join(self.materials) or 'none'}){_did_you_mean(b.material, self.materials)}")
        for group, items, cls in (("supports", self.supports, Support), ("loads", self.loads, Load)):
            for i, s in enumerate(items):
                path = f"{group}[{i}]"
                if not isinstance(s, cls):
                    _fail(path, s, f"must be an ancf_fem.scene.{cls.__name__}")
                s.validate(path)
                for key in ("beam", "to"):
                    name = getattr(s, key, None)
                    if name is not None and name not in seen:
                        _fail(f"{path}.{key}", name, f"no such beam (beams: {', '.join(seen)})"
                              f"{_did_you_mean(name, seen)}")
        for name, obj, cls in (("effects", self.effects, Effects), ("analysis", self.analysis, Analysis),
                               ("output", self.output, Output)):
            if not isinstance(obj, cls):
                _fail(name, obj, f"must be an ancf_fem.scene.{cls.__name__}")
            obj.validate(name)
        if self.analysis.kind == "arclength" and any(s.kind == "prescribe" for s in self.supports):
            i = next(i for i, s in enumerate(self.supports) if s.kind == "prescribe")
            _fail(f"supports[{i}].kind", "prescribe", "arclength follows a load path: prescribed motion is not allowed")
        if self.analysis.kind == "buckling" and not self.loads and self.effects.gravity is None:
            _fail("analysis.kind", "buckling", "needs loads (or gravity) whose critical factor it finds")

    # ---- the model -------------------------------------------------------------------------
    def build_model(self) -> Model:
        """The ``Model``: the beams, the elastic energy and mass of the named effects, the supports and
        the loads; nothing else is assembled (and nothing at all before a solver asks)."""
        self.validate()
        beams = []
        for i, spec in enumerate(self.beams):
            try:
                beams.append(spec.build(self.sections[spec.section], self.materials[spec.material]))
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
        ``output.directory``). Progress goes to ``stream`` (stdout) as one line per step (overwritten
        in place on a terminal); ``verbose`` adds every Newton residual norm, ``quiet`` prints nothing.
        On a terminal a progress bar (``progress.Bar``) goes to ``stream`` (stderr).
        A solver failure still writes result.json (status "failed", with the history) and re-raises."""
        self.validate()
        solver = analysis_function(self.analysis.kind)
        model = self.build_model()
        directory = Path(out) if out is not None else Path(self.output.directory)
        bar = False if quiet else (stream if stream is not None else sys.stderr)
        progress = Progress(stream if stream is not None else sys.stdout, quiet=quiet, verbose=verbose,
                            label=self.analysis.kind, bar=bar)
        params = self.analysis.parameters()
        t0 = time.perf_counter()
        data = self._header(model)
        try:
            outcome = _RUNNERS[self.analysis.kind](self, model, solver, params, progress)
        except SolverError as exc:
            progress.done()
            data.update(status="failed", error=str(exc), convergence=_convergence(exc.history),
                        wall_time_s={"solve": time.perf_counter() - t0, "total": time.perf_counter() - t0})
            if exc.state is not None and np.all(np.isfinite(exc.state)):
                # keep what was computed: the last converged state, its load factor, and its tubes
                data["beams"] = _beam_entries(model, exc.state)
                data["load_factors"] = [h["load_factor"] for h in exc.history if h.get("converged")]
                if self.output.vtk:
                    data["files"] = {k: str(v) for k, v in
                                     write_state(model, exc.state, directory, f"{self.output.stem}_last_converged").items()}
            write_json(directory / "result.json", data)
            raise
        solve_time = time.perf_counter() - t0
        progress.done()
        if verbose:
            progress.residuals(outcome.history)
        files = outcome.write(self, model, directory) if (self.output.vtk or self.output.png) else {}
        data.update(status="converged", **outcome.data)
        data["mass_matrix_assembled"] = model.mass_assembled
        data["beams"] = _beam_entries(model, outcome.state)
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

    def _header(self, model: Model) -> dict:
        effects = {"elastic": model.elastic, **self.effects.switches(),
                   "gravity": None if self.effects.gravity is None else list(self.effects.gravity),
                   "loads": [ld.kind for ld in self.loads]}
        if self.analysis.kind in ("static", "arclength", "buckling"):
            effects.pop("rotary_inertia")  # no mass in these analyses: the switch has nothing to act on
        from . import __version__
        return {"title": self.title, "version": __version__, "element": ELEMENT_NAME,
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
        q0 = beam.reference_state()
        y_axis, z_axis = q0[6:9], q0[9:12]
        mat, sec = beam.material, beam.section
        # bending about e3 must be about a principal axis of the section: (I about y) = int z^2 dA = Iy
        if abs(abs(e3 @ y_axis) - 1.0) < 1e-9 and sec.Iyz == 0.0:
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


def _section_dict(s) -> dict:
    if isinstance(s, Rectangle):
        return {"kind": "rectangle", "width": s.width, "height": s.height}
    if isinstance(s, Circle):
        return {"kind": "circle", "diameter": s.diameter}
    if isinstance(s, GeneralSection):
        d = {"kind": "general", "area": s.area, "Iy": s.Iy, "Iz": s.Iz, "Iyz": s.Iyz, "J": s.J}
        if not callable(getattr(s, "_shear", None)):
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


def _beam_entries(model: Model, q: np.ndarray) -> dict:
    """Per beam: element count, length, the nodal coordinates (per node r, r_x, r_y, r_z, ...) and ends."""
    return {b.name: {"elements": b.elements, "length": b.length,
                     "nodes": model.beam_state(q, b).reshape(b.nodes, -1),
                     "start": model.position(q, b, "start"), "end": model.position(q, b, "end")}
            for b in model.beams}


def analysis_function(kind: str):
    """The function of ancf_fem that runs an analysis kind, or AnalysisUnavailable naming it."""
    name = SOLVERS[kind]
    package = importlib.import_module("ancf_fem")
    fn = getattr(package, name, None)
    if fn is None:
        raise AnalysisUnavailable(f"analysis.kind = {kind!r} needs ancf_fem.{name}, which this installation "
                                  f"does not provide (yet)")
    return fn


def _call(fn, *args, **kwargs):
    """Call an analysis function with the keywords it accepts (progress options are optional extras
    that not every solver takes)."""
    sig = inspect.signature(fn)
    if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values()):
        kwargs = {k: v for k, v in kwargs.items() if k in sig.parameters}
    return fn(*args, **kwargs)


# ---- progress ----------------------------------------------------------------------------------
class Progress:
    """A file-like sink for the solvers' step lines: one progress line overwritten in place on a
    terminal, one line per step otherwise, nothing when quiet."""

    def __init__(self, stream, quiet: bool = False, verbose: bool = False, label: str = "", bar=False) -> None:
        self.stream, self.quiet, self.verbose, self.label = stream, quiet, verbose, label
        self.bar = bar  # the solvers' ``progress``: where their bar goes (shown on a terminal only)
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self._buffer, self._width, self.lines = "", 0, 0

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
        text = f"[{self.label}] {line}" if self.label else line
        if self.tty and not self.verbose:
            self.stream.write("\r" + text.ljust(self._width))
            self._width = len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self._buffer.strip():
            self.step(self._buffer.strip())
        self._buffer = ""
        if self.tty and self._width and not self.quiet:
            self.stream.write("\n")
            self._width = 0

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

    def write(self, scene: Scene, model: Model, directory: Path) -> dict[str, Path]:
        return self.writer(scene, model, directory)


def _convergence(history: list[dict]) -> dict:
    done = [h for h in history if h.get("converged")]
    return {"steps": len(done), "attempts": len(history),
            "iterations": int(sum(h.get("iterations", 0) for h in done)), "history": history}


def _state_files(scene: Scene, model: Model, q: np.ndarray, directory: Path, title: str,
                 note: str | None = None) -> dict[str, Path]:
    out, files = scene.output, {}
    if out.vtk:
        for k, p in write_state(model, q, directory, out.stem, per_element=out.per_element).items():
            files[k] = p
    if out.png:
        files["png"] = pictures.state_picture(model, q, directory / f"{out.stem}.png", title=title, note=note,
                                              per_element=out.per_element)
    return files


def _path_files(scene: Scene, model: Model, res, directory: Path, title: str) -> dict[str, Path]:
    """A static path: its .pvd series and its load-displacement plot (beam ends and load points)."""
    out, files = scene.output, {}
    if out.vtk and res.states:
        files["path"] = write_path(model, res.states, res.load_factors, directory, f"{out.stem}_path",
                                   per_element=out.per_element)
    if out.png and res.states:
        points = [(f"load {i + 1} point", ld.beam, ld.at) for i, ld in enumerate(scene.loads) if ld.at is not None]
        files["load_path_png"] = pictures.load_path_plot(model, res.states, res.load_factors,
                                                         directory / f"{out.stem}_load_path.png", title=title,
                                                         points=points)
    return files


def _static_solve(scene: Scene, model: Model, params: dict, progress: Progress, load_steps: int | None = None):
    from .static import solve_static
    return solve_static(model, load_steps=load_steps or params["load_steps"], tol=params.get("tol", 1e-8),
                        max_iter=params.get("max_iter", 30), verbose=progress.verbose, stream=progress,
                        progress=progress.bar)


def _run_static(scene: Scene, model: Model, solver, params: dict, progress: Progress) -> _Outcome:
    res = _call(solver, model, load_steps=params["load_steps"], tol=params["tol"], max_iter=params["max_iter"],
                verbose=progress.verbose, stream=progress, progress=progress.bar)
    data = {"convergence": _convergence(res.history), "load_factors": list(res.load_factors)}
    title = scene.title or "static"

    def write(s: Scene, m: Model, d: Path) -> dict[str, Path]:
        files = _state_files(s, m, res.state, d, title, note="load factor 1")
        return {**files, **_path_files(s, m, res, d, title)}

    return _Outcome(res, res.state, data, res.history, write)


def _run_arclength(scene: Scene, model: Model, solver, params: dict, progress: Progress) -> _Outcome:
    res = _call(solver, model, params["arc_length"], max_steps=params["max_steps"], lam_max=params["lam_max"],
                tol=params["tol"], max_iter=params["max_iter"], verbose=progress.verbose, stream=progress,
                progress=progress.bar)
    # the path of every beam end and every load point, against the load factor
    path = {"ends": {b.name: {w: [model.position(q, b, w) for q in res.states] for w in ("start", "end")}
                     for b in model.beams},
            "load_points": [[model.position(q, ld.beam, ld.at) for q in res.states]
                            for ld in scene.loads if ld.at is not None]}
    data = {"convergence": _convergence(res.history), "load_factors": list(res.load_factors), "path": path}

    def write(s: Scene, m: Model, d: Path) -> dict[str, Path]:
        last = f"load factor {res.load_factors[-1]:.4g}" if res.load_factors else None
        files = _state_files(s, m, res.state, d, s.title or "arc length", note=last)
        return {**files, **_path_files(s, m, res, d, s.title or "arc length")}

    return _Outcome(res, res.state, data, res.history, write)


def _prestress(scene: Scene, model: Model, params: dict, progress: Progress):
    if not params["prestressed"]:
        return None
    return _static_solve(scene, model, params, progress, params["load_steps"])


def _scaled(model: Model, q: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """q plus the shape scaled so that its largest nodal displacement is 10 % of the model size."""
    r = np.concatenate([model.beam_state(shape, b).reshape(-1, 12)[:, :3] for b in model.beams])
    x = np.concatenate([b.reference[:, :3] for b in model.beams])
    size = float(np.linalg.norm(x.max(axis=0) - x.min(axis=0))) or 1.0
    amp = float(np.max(np.linalg.norm(r, axis=1))) or 1.0
    return q + 0.1 * size / amp * shape


def _shape_columns(shapes, n: int) -> np.ndarray:
    S = np.asarray(shapes, dtype=float)
    return S if S.shape[0] == n else S.T


def _run_modal(scene: Scene, model: Model, solver, params: dict, progress: Progress) -> _Outcome:
    pre = _prestress(scene, model, params, progress)
    res = _call(solver, model, k=params["k"], state=pre)
    q = pre.state if pre is not None else model.reference_state()
    S = _shape_columns(res.shapes, model.n)
    kinds = list(getattr(res, "kind", [""] * S.shape[1]))
    data = {"modes": {"frequency_hz": np.asarray(res.frequency_hz), "omega": np.asarray(res.omega), "kind": kinds}}
    if pre is not None:
        data["convergence"] = _convergence(pre.history)
    if hasattr(res, "table"):
        progress.note(res.table())

    def write(s: Scene, m: Model, d: Path) -> dict[str, Path]:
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
            files["png"] = pictures.modes_picture(m, q, S, [f"mode {i + 1}: {f[i]:.4g} Hz ({kinds[i]})"
                                                            for i in range(S.shape[1])],
                                                  d / f"{s.output.stem}.png")
        return files

    return _Outcome(res, q, data, pre.history if pre is not None else [], write)


def _run_buckling(scene: Scene, model: Model, solver, params: dict, progress: Progress) -> _Outcome:
    pre = _prestress(scene, model, params, progress)
    res = _call(solver, model, k=params["k"], state=pre)
    q = pre.state if pre is not None else model.reference_state()
    factors = np.asarray(res.load_factors, dtype=float)
    data = {"buckling": {"load_factors": factors}}
    if pre is not None:
        data["convergence"] = _convergence(pre.history)
    if hasattr(res, "table"):
        progress.note(res.table())
    S = _shape_columns(res.shapes, model.n) if getattr(res, "shapes", None) is not None else None

    def write(s: Scene, m: Model, d: Path) -> dict[str, Path]:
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


def _run_dynamic(scene: Scene, model: Model, solver, params: dict, progress: Progress) -> _Outcome:
    res = _call(solver, model, params["t_end"], params["dt"], integrator=params["integrator"],
                rho_inf=params["rho_inf"], verbose=progress.verbose, stream=progress, progress=progress.bar)
    times = np.asarray(res.time, dtype=float)
    states = list(res.states)
    ends = {b.name: {"start": [model.position(q, b, "start") for q in states],
                     "end": [model.position(q, b, "end") for q in states]} for b in model.beams}
    energy = {k: np.asarray(v, dtype=float) for k, v in dict(getattr(res, "energy", {}) or {}).items()}
    data = {"dynamic": {"time": times, "energy": energy, "end_points": ends, "steps": len(states) - 1}}

    def write(s: Scene, m: Model, d: Path) -> dict[str, Path]:
        files: dict[str, Path] = {}
        keep = sorted(set(range(0, len(states), s.output.every)) | {len(states) - 1})
        if s.output.vtk:
            files["series"] = write_series(m, [states[i] for i in keep], times[keep], d, s.output.stem,
                                              per_element=s.output.per_element)
        if s.output.png:
            files["png"] = pictures.state_picture(m, states[-1], d / f"{s.output.stem}.png", title=s.title,
                                                  note=f"t = {times[-1]:.4g} s", per_element=s.output.per_element)
            files["motion_png"] = pictures.motion_plot(m, times, states, energy, d / f"{s.output.stem}_motion.png",
                                                       title=s.title)
            gif = pictures.animation_gif(m, states, times, d / f"{s.output.stem}.gif", title=s.title)
            if gif is not None:
                files["gif"] = gif
        return files

    return _Outcome(res, states[-1], data, [], write)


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
