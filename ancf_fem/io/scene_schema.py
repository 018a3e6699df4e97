"""The scene format: the TOML layout of a scene (docs/scene.md) as typed models of pydantic v2.

The models check every value and every key before anything is built, and give the JSON Schema that TOML
editors use (``ancf schema``, docs/scene.schema.json). Every refusal is a ``SceneError`` whose message starts
with the dotted key path and the value as given, then says what is allowed:

    beams[0].elemnts = 16: unknown key; did you mean 'elements'? (known keys here: ...)
    materials.steel.nu = 0.7: must lie in (-1, 0.5)

How: each field type carries a "before" validator that does the check and raises a ``PydanticCustomError``
of type "scene" with the problem (pydantic's own messages never reach the user); checks across fields of
one table, or across tables, raise the same error with the key they concern. ``parse`` turns pydantic's
ValidationError into a SceneError, writing the error location as a key path (union tags skipped).
The runner (``ancf_fem.app.scene``) reads a parsed ``SceneTable`` into its Python objects, whose fields are the
keys of these tables (``scene_object``): the tables are the one definition of a scene's keys.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Annotated, Any, ClassVar, Literal, NoReturn, Union

import numpy as np
from annotated_types import Ge, Gt, Le, Lt, MinLen
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, TypeAdapter, ValidationError, model_validator
from pydantic.json_schema import GenerateJsonSchema
from pydantic_core import PydanticCustomError

from ..fe.element import NODAL_VECTORS
from ..errors import SceneError
from ..fe.material import Material
from ..fe.section import Circle, GeneralSection, Rectangle


# ---- messages ----------------------------------------------------------------------------------
def show(value) -> str:
    """A value as the messages show it (tuples as lists, as they are written in TOML)."""
    if isinstance(value, tuple):
        value = list(value)
    return repr(value)


def refuse(path: str, value, problem: str) -> NoReturn:
    """Raise the SceneError ``path = value: problem`` (for checks made while building the model)."""
    raise SceneError(f"{path} = {show(value)}: {problem}")


def did_you_mean(value, options) -> str:
    close = difflib.get_close_matches(str(value), [str(o) for o in options], n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


_NOTHING = object()


def _problem(problem: str, *, key: str | None = None, value: Any = _NOTHING,
             bare: bool = False) -> PydanticCustomError:
    """The error of a check: ``problem`` about the value being validated, or about ``key`` (a key of the table
    being validated, "" for the table itself, or a key path from the top for checks across tables) and its
    ``value``; ``bare``: the message shows no value (``path: problem``)."""
    ctx: dict[str, Any] = {"problem": problem, "bare": bare}
    if key is not None:
        ctx["key"] = key
    if value is not _NOTHING:
        ctx["value"] = value
    return PydanticCustomError("scene", "{problem}", ctx)


def _join(path: str, key: str) -> str:
    if not key:
        return path
    if not path:
        return key
    return f"{path}{key}" if key.startswith("[") else f"{path}.{key}"


def _message(error: dict, data) -> str:
    """One pydantic error as ``key.path = value: problem``. The location is walked through the input data:
    a location part that is not in the data is the tag of a kind-tagged union (or the key a "missing" is about)."""
    path, node, tag, loc = "", data, None, error["loc"]
    for i, part in enumerate(loc):
        if isinstance(part, int) and isinstance(node, (list, tuple)) and 0 <= part < len(node):
            path, node = f"{path}[{part}]", node[part]
        elif isinstance(node, dict) and part in node:
            path, node = _join(path, str(part)), node[part]
        elif isinstance(node, dict) and not (error["type"] == "missing" and i == len(loc) - 1):
            tag = part                                         # the kind of this table, not a key
        else:
            path, node = _join(path, str(part)), _NOTHING
    ctx = error.get("ctx") or {}
    if error["type"] == "missing":
        why = f" (required for kind {tag!r})" if tag is not None and loc[-2:-1] == (tag,) else ""
        return f"{path}: missing{why}"
    if error["type"] != "scene":                              # not reached by a check of this module
        return f"{path or 'scene'} = {show(error.get('input'))}: {error['msg']}"
    if "key" in ctx:
        path = _join(path, ctx["key"])
    if ctx.get("bare"):
        return f"{path or 'scene'}: {ctx['problem']}"
    value = ctx["value"] if "value" in ctx else error.get("input")
    return f"{path or 'scene'} = {show(value)}: {ctx['problem']}"


def scene_error(exc: ValidationError, data, prefix: tuple = ()) -> SceneError:
    """The SceneError of a ValidationError of ``data``: the first problem as its message, all in ``problems``
    (``prefix``: the location of the validated part in ``data``)."""
    problems = [_message({**e, "loc": prefix + tuple(e["loc"])}, data) for e in exc.errors(include_url=False)]
    err = SceneError(problems[0])
    err.problems = problems
    return err


# ---- checked values ----------------------------------------------------------------------------
def _is_number(value) -> bool:
    return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))


def _number(value, lo: float | None = None, hi: float | None = None, *, open_lo: bool = True,
            open_hi: bool = True, positive: bool = False, nonnegative: bool = False) -> float:
    if not _is_number(value):
        raise _problem("must be a number")
    x = float(value)
    if not math.isfinite(x):
        raise _problem("must be finite")
    if positive and not x > 0.0:
        raise _problem("must be positive")
    if nonnegative and x < 0.0:
        raise _problem("must not be negative")
    if lo is not None and hi is not None and ((x <= lo if open_lo else x < lo) or (x >= hi if open_hi else x > hi)):
        raise _problem(f"must lie in {'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}")
    return x


def _integer(value, minimum: int = 1) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise _problem(f"must be an integer >= {minimum}")
    return int(value)


def _boolean(value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise _problem("must be true or false")
    return bool(value)


def _text(value) -> str:
    if not isinstance(value, str) or not value.strip():
        raise _problem("must be a non-empty string")
    return value


def _choice(options):
    def check(value):
        if not isinstance(value, str) or value not in options:
            raise _problem(f"must be one of {', '.join(map(repr, options))}{did_you_mean(value, options)}")
        return value
    return check


def _three(value):
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) != 3:
        raise _problem("must be a list of 3 numbers")
    return tuple(value)


def _nonzero(value):
    v = _three(value)
    if all(_is_number(c) and math.isfinite(float(c)) for c in v) and not any(v):
        raise _problem("must be a nonzero vector")
    return v


def _where(value):
    """'start', 'end' or a reference arc length (a number, never a node index)."""
    if isinstance(value, str):
        return _choice(("start", "end"))(value)
    if not _is_number(value):
        raise _problem("must be 'start', 'end' or an arc length from the start of the beam")
    return _number(value, nonnegative=True)


def _array(what: str):
    def check(value):
        if isinstance(value, (str, bytes, dict)) or not isinstance(value, (list, tuple)):
            raise _problem(f"must be {what}")
        return value
    return check


def _vectors(value):
    if isinstance(value, (str, bytes, dict)) or not isinstance(value, (list, tuple)) or not value:
        raise _problem(f"must be a non-empty list of {', '.join(NODAL_VECTORS)}")
    return value


def _instance(kind: type, what: str):
    """The check that a value is a ``kind`` (no conversion), refusing anything else as "must be ``what``"."""
    def check(value):
        if not isinstance(value, kind):
            raise _problem(f"must be {what}")
        return value
    return check


_table = _instance(dict, "a table (key = value pairs)")


def _number_type(*constraints, **check):
    # the constraints first: on the float itself they become JSON Schema keywords (minimum, exclusiveMinimum, ...)
    return Annotated[float, *constraints, BeforeValidator(lambda v: _number(v, **check))]


#: the value types of the format: each checks its value in a "before" validator (the project's messages);
#: the annotated constraints go into the JSON Schema
Number = _number_type()
Positive = _number_type(Gt(0), positive=True)
NonNegative = _number_type(Ge(0), nonnegative=True)
Count = Annotated[int, Ge(1), BeforeValidator(_integer)]
Flag = Annotated[bool, BeforeValidator(_boolean)]
Text = Annotated[str, MinLen(1), BeforeValidator(_text)]
Vector = Annotated[tuple[Number, Number, Number], BeforeValidator(_three)]
Direction = Annotated[tuple[Number, Number, Number], BeforeValidator(_nonzero)]
Where = Annotated[Union[Literal["start", "end"], NonNegative], BeforeValidator(_where)]


def OneOf(*options: str):  # noqa: N802  (a type)
    return Annotated[Literal[options], BeforeValidator(_choice(options))]


# ---- tables ------------------------------------------------------------------------------------
class Table(BaseModel):
    """A table of the format: refuses unknown keys before any value is read, so that a misspelling is reported
    as such and not as the missing key it was meant to be; a key of another kind of the same group (a
    ``diameter`` on a rectangle) is told so, with the keys of this kind."""

    model_config = ConfigDict(extra="forbid", validate_default=False, use_attribute_docstrings=True)
    #: the other kinds of a kind-tagged table, and what one of its keys is called in messages
    group: ClassVar[tuple[type["Table"], ...]] = ()
    key_word: ClassVar[str] = "field"

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data):
        if not isinstance(data, dict):
            raise _problem("must be a table (key = value pairs)")
        known = list(cls.model_fields)
        for key, value in data.items():
            if key in known:
                continue
            if any(key in other.model_fields for other in cls.group):      # a key of another kind
                own = [k for k in known if k != "kind"] if cls.key_word == "parameter" else known
                raise _problem(f"is not a {cls.key_word} of kind {data['kind']!r} (its {cls.key_word}s: "
                               f"{', '.join(own)})", key=key, value=value)
            raise _problem(f"unknown key{did_you_mean(key, known)} (known keys here: {', '.join(known)})",
                           key=key, value=value)
        return data


def _tagged(kinds: tuple[str, ...], default: str | None = None, refusals: dict[str, str] | None = None):
    """The check of a kind-tagged table before pydantic picks its model: a table with a known ``kind``."""
    def check(data):
        data = _table(data)
        if "kind" not in data:
            if default is None:
                raise _problem("missing", key="kind", bare=True)
            data = {"kind": default, **data}
        kind = data["kind"]
        if refusals and isinstance(kind, str) and kind in refusals:
            raise _problem(refusals[kind], key="kind", value=kind)
        if not isinstance(kind, str) or kind not in kinds:
            raise _problem(f"must be one of {', '.join(map(repr, kinds))}{did_you_mean(kind, kinds)}", key="kind",
                           value=kind)
        return data
    return check


def _group(*classes: type[Table]) -> None:
    for cls in classes:
        cls.group = tuple(c for c in classes if c is not cls)


def _union(*classes: type[Table], default: str | None = None, refusals: dict[str, str] | None = None):
    """The kind-tagged union of ``classes`` (each with a literal ``kind``)."""
    _group(*classes)
    kinds = tuple(c.model_fields["kind"].annotation.__args__[0] for c in classes)
    return Annotated[Union[classes], Field(discriminator="kind"), BeforeValidator(_tagged(kinds, default, refusals))]


# ---- materials and sections --------------------------------------------------------------------
class MaterialTable(Table):
    """An isotropic linear-elastic material: E, nu or G (both only if consistent), rho."""

    E: Positive
    """Young's modulus (> 0) [force/area: Pa in SI, MPa in mm-N-t-s]"""
    nu: _number_type(Gt(-1), Lt(0.5), lo=-1.0, hi=0.5) | None = None
    """Poisson's ratio, in (-1, 0.5); give nu or G"""
    G: Positive | None = None
    """shear modulus (> 0) [force/area]; default E / (2 (1 + nu))"""
    rho: Positive
    """mass density (> 0) [mass/volume: kg/m^3 in SI, t/mm^3 in mm-N-t-s]"""

    @model_validator(mode="after")
    def _consistent(self):
        if self.nu is None and self.G is None:
            raise _problem("missing (give nu or G)", key="nu", bare=True)
        if self.nu is None and not -1.0 < self.E / (2.0 * self.G) - 1.0 < 0.5:
            raise _problem(f"gives nu = E / (2 G) - 1 = {self.E / (2.0 * self.G) - 1.0:.6g}, outside (-1, 0.5)",
                           key="G", value=self.G)
        try:
            self.build()
        except ValueError as exc:
            raise _problem(str(exc), key="", bare=True) from None
        return self

    def build(self) -> Material:
        return Material(E=self.E, nu=self.nu, G=self.G, rho=self.rho)


class RectangleTable(Table):
    """A solid rectangle: width along the section y axis, height along z."""

    kind: Literal["rectangle"]
    width: Positive
    """extent along the section y axis (> 0) [length]"""
    height: Positive
    """extent along the section z axis (> 0) [length]"""

    def build(self, name: str = ""):
        return Rectangle(width=self.width, height=self.height)


class CircleTable(Table):
    """A solid circle."""

    kind: Literal["circle"]
    diameter: Positive
    """diameter (> 0) [length]"""

    def build(self, name: str = ""):
        return Circle(diameter=self.diameter)


class GeneralTable(Table):
    """A section given by its integrals."""

    kind: Literal["general"]
    area: Positive
    """area (> 0) [length^2]"""
    Iy: Positive
    """second moment int z^2 dA (> 0) [length^4]"""
    Iz: Positive
    """second moment int y^2 dA (> 0) [length^4]"""
    Iyz: Number | None = None
    """product moment int y z dA (may be negative; Iy Iz > Iyz^2) [length^4]; default 0"""
    J: Positive | None = None
    """St. Venant torsion constant (> 0) [length^4]; default Iy + Iz"""
    shear_factor: Positive | None = None
    """Timoshenko shear correction factor (> 0); default 5/6"""

    @model_validator(mode="after")
    def _definite(self):
        try:
            self.build()
        except ValueError as exc:
            raise _problem(str(exc), key="", bare=True) from None
        return self

    def build(self, name: str = ""):
        args = {k: getattr(self, k) for k in ("Iyz", "J", "shear_factor") if getattr(self, k) is not None}
        return GeneralSection(area=self.area, Iy=self.Iy, Iz=self.Iz, **args, name=name)


Section = _union(RectangleTable, CircleTable, GeneralTable)


# ---- beams -------------------------------------------------------------------------------------
def _order(value) -> int:
    if _integer(value, 3) not in (3, 5):
        raise _problem("must be 3 (cubic element) or 5 (quintic element)")
    return int(value)


ELEMENTS = ("beam", "cable", "auto")


def _element(value) -> str:
    if not isinstance(value, str) or value not in ELEMENTS:
        raise _problem("must be 'beam' (the element of order), 'cable' (r, r_x: axial strain and bending only) or "
                       "'auto' (the cable where the scene calls for neither shear, torsion nor section deformation)"
                       f"{did_you_mean(value, ELEMENTS)}")
    return value


class BeamTable(Table):
    """What every beam has: a unique name, its element count, its section and material by name."""

    kind: str
    name: Text
    """the beam's name, unique in the scene"""
    elements: Count
    """number of elements (>= 1)"""
    section: Text
    """name of a table of [sections]"""
    material: Text
    """name of a table of [materials]"""
    nodes: Annotated[list[Number], BeforeValidator(_array("a list of fractions of the length"))] | None = None
    """elements + 1 fractions of the length, increasing strictly from 0 to 1 (a graded mesh); default uniform"""
    order: Annotated[Literal[3, 5], BeforeValidator(_order)] = 3
    """3: the paper's 24-coordinate cubic element; 5: the quintic member (docs/quintic.md)"""
    element: Annotated[Literal[ELEMENTS], BeforeValidator(_element)] = "beam"
    """'beam': the element of order; 'cable': the 12-coordinate ANCF cable; 'auto': the cable where the scene calls
    for neither shear, torsion nor section deformation (ancf_fem/app/element_choice.py, docs/scene.md)"""

    @model_validator(mode="wrap")
    @classmethod
    def _mesh(cls, data, handler):
        beam = handler(data)
        if beam.nodes is not None:
            f = beam.nodes
            if len(f) != beam.elements + 1:
                raise _problem(f"must hold elements + 1 = {beam.elements + 1} fractions", key="nodes",
                               value=data["nodes"])
            if f[0] != 0.0 or f[-1] != 1.0 or any(b <= a for a, b in zip(f, f[1:])):
                raise _problem("must increase strictly from 0 to 1", key="nodes", value=data["nodes"])
        if beam.element == "cable" and beam.order != 3:
            raise _problem("the cable is a cubic element: order must be 3 (or left out)", key="element",
                           value=data["element"])
        beam.check_geometry(data)
        return beam

    def check_geometry(self, data: dict) -> None:
        """Checks across the kind's own keys (``data``: the table as given, for the messages)."""


class StraightTable(BeamTable):
    """A straight beam from start to end."""

    kind: Literal["straight"]
    start: Vector
    """start point [x, y, z] [length]"""
    end: Vector
    """end point [x, y, z] [length]"""
    y_axis: Direction | None = None
    """section y axis (projected on the normal plane); default Z x axis"""

    def check_geometry(self, data: dict) -> None:
        if self.start == self.end:
            raise _problem("must differ from start (a beam of zero length)", key="end", value=data["end"])
        if self.y_axis is not None:
            t = np.subtract(self.end, self.start)
            if np.linalg.norm(np.cross(t, self.y_axis)) <= 1e-8 * np.linalg.norm(t) * np.linalg.norm(self.y_axis):
                raise _problem("must not be parallel to the beam axis", key="y_axis", value=data["y_axis"])


class ArcTable(BeamTable):
    """A circular arc about center in the plane normal to normal, from start_angle_deg through angle_deg."""

    kind: Literal["arc"]
    center: Vector
    """centre of the circle [x, y, z] [length]"""
    radius: Positive
    """radius (> 0) [length]"""
    angle_deg: Number
    """angle swept, signed, nonzero [degrees]"""
    start_angle_deg: Number = 0.0
    """angle of the start point in the plane of the arc [degrees]"""
    normal: Direction = (0.0, 0.0, 1.0)
    """normal of the plane of the arc"""

    def check_geometry(self, data: dict) -> None:
        if self.angle_deg == 0.0:
            raise _problem("must be nonzero", key="angle_deg", value=data["angle_deg"])


class HelixTable(BeamTable):
    """A helix about axis through center: turns turns rising pitch per turn."""

    kind: Literal["helix"]
    center: Vector
    """a point of the helix axis [x, y, z] [length]"""
    radius: Positive
    """radius (> 0) [length]"""
    pitch: Number
    """rise per turn along the axis [length]"""
    turns: Positive
    """number of turns (> 0)"""
    axis: Direction = (0.0, 0.0, 1.0)
    """direction of the helix axis"""


Beam = _union(StraightTable, ArcTable, HelixTable)


# ---- supports and loads ------------------------------------------------------------------------
class SupportTable(Table):
    kind: str
    beam: Text
    """name of the beam"""
    at: Where
    """'start', 'end' or an arc length from the start of the beam (a node) [length]"""


class ClampTable(SupportTable):
    """r, r_y, r_z fixed at their reference values (r_x free: no spurious axial and shear constraint)."""

    kind: Literal["clamp"]


class PinTable(SupportTable):
    """r fixed."""

    kind: Literal["pin"]


class FixAllTable(SupportTable):
    """All 12 nodal coordinates fixed, r_x too."""

    kind: Literal["fix_all"]


class PrescribeTable(SupportTable):
    """A nodal vector set to a value, ramped with the load factor."""

    kind: Literal["prescribe"]
    vector: OneOf(*NODAL_VECTORS)
    """which nodal vector: r, r_x, r_y or r_z"""
    value: Vector
    """its prescribed value [x, y, z]"""


class ConnectTable(SupportTable):
    """Joins node at of beam to node to_at of beam to (a rigid joint keeps the reference angle)."""

    kind: Literal["connect"]
    to: Text
    """name of the other beam"""
    to_at: Where
    """node of the other beam: 'start', 'end' or an arc length [length]"""
    vectors: Annotated[tuple[OneOf(*NODAL_VECTORS), ...],
                       MinLen(1), BeforeValidator(_vectors)] | None = None
    """nodal vectors joined (default all four; ["r"] is a spherical joint)"""

    @model_validator(mode="wrap")
    @classmethod
    def _distinct(cls, data, handler):
        support = handler(data)
        if support.vectors is not None and len(set(support.vectors)) != len(support.vectors):
            raise _problem("must not repeat a vector", key="vectors", value=data["vectors"])
        return support


SUPPORT_KINDS = (ClampTable, PinTable, FixAllTable, PrescribeTable, ConnectTable)
Support = _union(*SUPPORT_KINDS)


class LoadTable(Table):
    kind: str
    beam: Text
    """name of the beam"""


class PointLoadTable(LoadTable):
    at: Where
    """'start', 'end' or an arc length from the start [length]"""


class ForceTable(PointLoadTable):
    """A dead force at the material point (at, y, z) of the beam, in global axes."""

    kind: Literal["force"]
    vector: Vector
    """the force [x, y, z] in global axes [force]"""
    y: Number | None = None
    """section coordinate y of the material point [length]; default 0"""
    z: Number | None = None
    """section coordinate z of the material point [length]; default 0"""


class MomentTable(PointLoadTable):
    """A dead moment at a centre-line point, acting through the current section gradients."""

    kind: Literal["moment"]
    vector: Vector
    """the moment [x, y, z] in global axes [force length]"""


class LineLoadTable(LoadTable):
    """A dead force per unit reference length along the whole beam."""

    kind: Literal["line_load"]
    vector: Vector
    """force per reference length [x, y, z] [force/length]"""


LOAD_KINDS = (ForceTable, MomentTable, LineLoadTable)
Load = _union(*LOAD_KINDS, refusals={
    "gravity": "gravity is an effect, not a load: write gravity = [gx, gy, gz] in [effects]"})


# ---- effects, analysis, output ------------------------------------------------------------------
#: effect switches that only the structural energy (eq. 27) has, and those only the continuum energy has
STRUCTURAL_EFFECTS = ("axial", "bending", "torsion", "section_deformation")
CONTINUUM_EFFECTS = ("poisson",)
OWN_EFFECTS = {"structural": ("axial", "shear", "bending", "torsion", "section_deformation"),
               "continuum": ("poisson", "shear")}


class EffectsTable(Table):
    """Named switches, each mapped to one form; only the forms of the named effects are assembled."""

    elastic: OneOf("continuum", "structural") = "continuum"
    """the elastic energy: "continuum" (St. Venant-Kirchhoff over the section) or "structural" (paper eq. 27)"""
    axial: Flag | None = None
    """structural: the EA term of eq. 27 [default true]"""
    bending: Flag | None = None
    """structural: the EI terms of eq. 27 [default true]"""
    shear: Flag | None = None
    """structural: the kGA terms of eq. 27; continuum: the shear correction factor [default true]"""
    torsion: Flag | None = None
    """structural: the GJ term of eq. 27 [default true]"""
    section_deformation: Flag | None = None
    """structural: the stiff term that keeps the section nearly rigid [default true]"""
    poisson: Flag | None = None
    """continuum: the Poisson-locking remedy (Poisson coupling on the centre line only) [default true]"""
    rotary_inertia: Flag | None = None
    """modal, dynamic: the section terms of the mass matrix (eq. 26) [default true]"""
    gravity: Vector | None = None
    """body force rho g: [gx, gy, gz] [length/time^2; m/s^2 in SI]; default none"""

    @model_validator(mode="after")
    def _own_switches(self):
        foreign = CONTINUUM_EFFECTS if self.elastic == "structural" else STRUCTURAL_EFFECTS
        for name in foreign:
            if getattr(self, name) is not None:
                raise _problem(f"has no form in the {self.elastic} energy (elastic = {self.elastic!r}; its switches: "
                               f"{', '.join(OWN_EFFECTS[self.elastic])})", key=name, value=getattr(self, name))
        return self


class AnalysisTable(Table):
    key_word: ClassVar[str] = "parameter"


class StaticAnalysis(AnalysisTable):
    """Newton with load stepping and cut-backs."""

    kind: Literal["static"] = "static"
    load_steps: Count = 10
    """number of load steps (>= 1)"""
    tol: Positive = 1e-8
    """residual tolerance (> 0)"""
    max_iter: Count = 30
    """Newton iterations per step (>= 1)"""


class ArclengthAnalysis(AnalysisTable):
    """Crisfield's cylindrical arc length, through limit points."""

    kind: Literal["arclength"]
    arc_length: Positive | None = None
    """step length in the free coordinates (> 0); default automatic"""
    max_steps: Count = 100
    """number of steps at most (>= 1)"""
    lam_max: Positive = 1.0
    """stop at this load factor (> 0)"""
    tol: Positive = 1e-8
    """residual tolerance (> 0)"""
    max_iter: Count = 25
    """corrector iterations per step (>= 1)"""


#: load steps to the prestressed state of a modal or buckling analysis, unless given
PRESTRESS_STEPS = 10


class _Prestressable(AnalysisTable):
    @model_validator(mode="after")
    def _prestress_steps(self):
        if self.load_steps is not None and not self.prestressed:
            raise _problem("is only used with prestressed = true", key="load_steps", value=self.load_steps)
        if self.prestressed and self.load_steps is None:
            self.load_steps = PRESTRESS_STEPS
        return self


class ModalAnalysis(_Prestressable):
    """Natural frequencies and modes, about the reference or the static state under the loads."""

    kind: Literal["modal"]
    k: Count = 10
    """number of modes (>= 1)"""
    prestressed: Flag = False
    """about the static state under the loads instead of the unloaded reference"""
    load_steps: Count | None = None
    """load steps to the prestressed state (only with prestressed = true) [default 10]"""


class BucklingAnalysis(_Prestressable):
    """Critical factors of the loads (linear buckling)."""

    kind: Literal["buckling"]
    k: Count = 3
    """number of buckling modes (>= 1)"""
    prestressed: Flag = False
    """about the static state under the loads instead of the unloaded reference"""
    load_steps: Count | None = None
    """load steps to the prestressed state (only with prestressed = true) [default 10]"""


INTEGRATORS = ("generalized-alpha", "hht", "newmark", "explicit", "energy-momentum")


class DynamicAnalysis(AnalysisTable):
    """Time integration from the reference state at rest."""

    kind: Literal["dynamic"]
    t_end: Positive
    """end time (> 0) [time]"""
    dt: Positive
    """time step (> 0, at most t_end) [time]"""
    integrator: OneOf(*INTEGRATORS) = "generalized-alpha"
    """the time integrator"""
    rho_inf: _number_type(Ge(0), Le(1), lo=0.0, hi=1.0, open_lo=False, open_hi=False) = 0.8
    """spectral radius at infinite frequency, in [0, 1] ([0.5, 1] for hht): the numerical damping"""

    @model_validator(mode="after")
    def _steps(self):
        if self.integrator == "hht" and "rho_inf" in self.model_fields_set and self.rho_inf < 0.5:
            raise _problem("must lie in [0.5, 1] for the HHT integrator", key="rho_inf", value=self.rho_inf)
        if self.dt > self.t_end:
            raise _problem(f"must not exceed t_end = {self.t_end!r}", key="dt", value=self.dt)
        return self


ANALYSIS_KINDS = (StaticAnalysis, ArclengthAnalysis, ModalAnalysis, BucklingAnalysis, DynamicAnalysis)
Analysis = _union(*ANALYSIS_KINDS, default="static")
_REQUIRED = object()
#: parameters of each analysis kind and their defaults (_REQUIRED: no default)
ANALYSIS_PARAMETERS: dict[str, dict[str, Any]] = {
    cls.model_fields["kind"].annotation.__args__[0]: {
        name: (f.default if not f.is_required() else _REQUIRED) for name, f in cls.model_fields.items() if name != "kind"}
    for cls in ANALYSIS_KINDS}


class OutputTable(Table):
    """Where the results go and which files."""

    directory: Text = "out"
    """where the files go, relative to the working directory; default out/<scene file stem> (--out overrides)"""
    vtk: Flag = True
    """write VTK files"""
    png: Flag = True
    """write a PNG snapshot"""
    per_element: Count = 8
    """samples per element along the tubes and lines (>= 1)"""
    every: Count = 10
    """dynamic: write every n-th time step as a VTK frame (>= 1)"""
    stem: Text = "model"
    """start of the file names (a file name stem, not a path)"""

    @model_validator(mode="after")
    def _stem(self):
        if any(c in self.stem for c in "/\\"):
            raise _problem("must be a file name stem, not a path", key="stem", value=self.stem)
        return self


# ---- the scene ---------------------------------------------------------------------------------
#: declared unit systems and the range of material values that solids have in them (a units hint).
#: Densities separate the systems by eight orders of magnitude; moduli overlap between 1e4 and 1e7
#: (a soft rubber in Pa, a metal in MPa), so E is caught only outside the overlap.
UNIT_SYSTEMS: dict[str, dict[str, tuple[float, float, str]]] = {
    "SI": {"E": (1e4, 1e13, "Pa"), "rho": (1.0, 1e5, "kg/m^3")},
    "mm-N-t-s": {"E": (1e-2, 1e7, "MPa"), "rho": (1e-12, 1e-7, "t/mm^3")},
}


def _units(value):
    if value is not None and value not in UNIT_SYSTEMS:
        raise _problem(f"must be one of {sorted(UNIT_SYSTEMS)}")
    return value


def _beams(value):
    _array("an array of tables ([[beams]])")(value)
    if not value:
        raise _problem("must hold at least one beam")
    return value


class SceneTable(Table):
    """A scene of ancf-fem: everything about one run, from materials to output (docs/scene.md)."""

    model_config = ConfigDict(title="ancf-fem scene")

    title: Annotated[str, BeforeValidator(_instance(str, "a string"))] = ""
    """used in the summary, the PNG and result.json"""
    units: Annotated[Literal[tuple(UNIT_SYSTEMS)], BeforeValidator(_units)] | None = None
    """a declared unit system: every material's rho and E must lie in the range solids have in it"""
    materials: Annotated[dict[str, MaterialTable], BeforeValidator(_table)] = {}
    """[materials.NAME]: E, nu or G, rho"""
    sections: Annotated[dict[str, Section], BeforeValidator(_table)] = {}
    """[sections.NAME]: kind and its sizes"""
    beams: Annotated[list[Beam], MinLen(1), BeforeValidator(_beams)]
    """[[beams]], in order: beams[0], beams[1], ..."""
    supports: Annotated[list[Support], BeforeValidator(_array("an array of tables ([[supports]])"))] = []
    """[[supports]]: kind, beam, at (a node)"""
    loads: Annotated[list[Load], BeforeValidator(_array("an array of tables ([[loads]])"))] = []
    """[[loads]]: dead loads in global axes"""
    effects: EffectsTable = Field(default_factory=EffectsTable)
    """[effects]: named switches, each mapped to one form"""
    analysis: Analysis = Field(default_factory=StaticAnalysis)
    """[analysis]: kind and its own parameters"""
    output: OutputTable = Field(default_factory=OutputTable)
    """[output]: where the results go and which files"""

    @model_validator(mode="after")
    def _references(self):
        if self.units is not None:
            for name, m in self.materials.items():
                for key, (lo, hi, unit) in UNIT_SYSTEMS[self.units].items():
                    v = getattr(m, key)
                    if not lo <= v <= hi:
                        raise _problem(f"is implausible for units = {self.units!r} ({key} in {unit}: solids lie "
                                       f"between {lo:g} and {hi:g}); is it given in another unit system?",
                                       key=f"materials.{name}.{key}", value=v)
        seen: dict[str, int] = {}
        for i, b in enumerate(self.beams):
            path = f"beams[{i}]"
            if b.name in seen:
                raise _problem(f"is already the name of beams[{seen[b.name]}]", key=f"{path}.name", value=b.name)
            seen[b.name] = i
            if b.section not in self.sections:
                raise _problem(f"no such section (sections: {', '.join(self.sections) or 'none'})"
                               f"{did_you_mean(b.section, self.sections)}", key=f"{path}.section", value=b.section)
            if b.material not in self.materials:
                raise _problem(f"no such material (materials: {', '.join(self.materials) or 'none'})"
                               f"{did_you_mean(b.material, self.materials)}", key=f"{path}.material",
                               value=b.material)
        for group, items in (("supports", self.supports), ("loads", self.loads)):
            for i, s in enumerate(items):
                for key in ("beam", "to"):
                    name = getattr(s, key, None)
                    if name is not None and name not in seen:
                        raise _problem(f"no such beam (beams: {', '.join(seen)}){did_you_mean(name, seen)}",
                                       key=f"{group}[{i}].{key}", value=name)
        if self.analysis.kind == "arclength" and any(s.kind == "prescribe" for s in self.supports):
            i = next(i for i, s in enumerate(self.supports) if s.kind == "prescribe")
            raise _problem("arclength follows a load path: prescribed motion is not allowed",
                           key=f"supports[{i}].kind", value="prescribe")
        if self.analysis.kind == "buckling" and not self.loads and self.effects.gravity is None:
            raise _problem("needs loads (or gravity) whose critical factor it finds", key="analysis.kind",
                           value="buckling")
        return self


def scene_object(*tables: type[Table], kind: str | None = None, inherited: type[Table] | None = None):
    """Class decorator: the keyword-only dataclass whose fields are the keys of ``tables``, so that the Python
    object of a scene part (``ancf_fem.app.scene``: ``Straight``, ``Support``, ``Effects``, ...) has no field
    list of its own to drift from the format.

    One table (a beam kind, [effects], [output]): its keys with their defaults, without ``kind`` (the class is
    the kind) and without the keys of ``inherited`` (those of the base class). Several tables (the kinds of
    [[supports]], [[loads]], [analysis]): one flat object with every key of every kind, in the order of first
    appearance; a key is required where every kind requires it, else None ("not given": the kind's default
    applies), and ``kind`` defaults to ``kind``. Nothing is checked on construction: ``Scene.validate`` checks
    the values through the tables (a Python scene can be built, then edited, then checked)."""
    own = set(inherited.model_fields) if inherited is not None else set()
    if len(tables) == 1:
        own.add("kind")
    names = [n for n in dict.fromkeys(n for t in tables for n in t.model_fields) if n not in own]

    def default(name: str):
        infos = [t.model_fields.get(name) for t in tables]
        if name == "kind" and kind is not None:
            return kind
        if all(f is not None and f.is_required() for f in infos):
            return dataclasses.MISSING
        return infos[0].default if len(tables) == 1 else None

    def wrap(cls):
        annotations = dict(cls.__dict__.get("__annotations__", {}))
        for name in names:
            annotations[name] = Any
            value = default(name)
            if value is not dataclasses.MISSING:
                setattr(cls, name, value)
        cls.__annotations__ = annotations
        return dataclasses.dataclass(kw_only=True)(cls)

    return wrap


def parse(data) -> SceneTable:
    """The scene of ``data`` (the TOML layout), checked; a SceneError names the first bad key path and value."""
    try:
        return SceneTable.model_validate(data)
    except ValidationError as exc:
        raise scene_error(exc, data) from None


_ANALYSIS = TypeAdapter(Analysis)


def parse_analysis(data) -> AnalysisTable:
    """The [analysis] table alone, checked (its defaults filled in: ``.model_dump()`` gives the parameters)."""
    try:
        return _ANALYSIS.validate_python(data)
    except ValidationError as exc:
        raise scene_error(exc, {"analysis": data}, prefix=("analysis",)) from None


class _TomlSchema(GenerateJsonSchema):
    """JSON Schema of a TOML layout: TOML has no null, so an optional key is simply absent (no ``null``
    alternative, no ``default: null``)."""

    def nullable_schema(self, schema):
        return self.generate_inner(schema["schema"])

    def default_schema(self, schema):
        if schema.get("default", _NOTHING) is None:
            return self.generate_inner(schema["schema"])
        return super().default_schema(schema)


def json_schema() -> dict:
    """The JSON Schema of the scene format (for editors: Taplo / Even Better TOML read a ``#:schema`` line)."""
    schema = SceneTable.model_json_schema(schema_generator=_TomlSchema)
    return {"$schema": _TomlSchema.schema_dialect, **schema}
