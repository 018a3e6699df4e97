"""The scene format as typed models (ancf_fem/io/scene_schema.py): the JSON Schema that ``ancf schema`` prints is
the committed docs/scene.schema.json and validates every example scene; the models round-trip every example;
misspellings get a "did you mean"; the Python objects of a scene have exactly the keys of the format."""
import contextlib
import copy
import io
import json
import tomllib
from dataclasses import fields
from pathlib import Path

import jsonschema
import pytest

from ancf_fem.app import scene as scene_module
from ancf_fem.io import scene_schema as schema
from ancf_fem.app.cli import main, schema_text
from ancf_fem.app.scene import Scene, SceneError, Straight

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples" / "scenes").glob("*.toml"))
SCHEMA_FILE = ROOT / "docs" / "scene.schema.json"
DIRECTIVE = "#:schema ../../docs/scene.schema.json"


def _data(path: Path) -> dict:
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def _printed_schema() -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["schema"]) == 0
    return json.loads(out.getvalue())


@pytest.fixture(scope="module")
def validator():
    printed = _printed_schema()
    jsonschema.Draft202012Validator.check_schema(printed)
    return jsonschema.Draft202012Validator(printed)


def test_the_committed_schema_is_the_generated_one():
    assert SCHEMA_FILE.read_text() == schema_text(), "regenerate it: ancf schema > docs/scene.schema.json"
    assert _printed_schema() == json.loads(SCHEMA_FILE.read_text())


def test_example_scenes_point_their_editor_at_the_schema():
    assert len(EXAMPLES) >= 5
    for path in EXAMPLES:
        assert path.read_text().splitlines()[0] == DIRECTIVE, path.name
        assert (path.parent / DIRECTIVE.split()[1]).resolve() == SCHEMA_FILE


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_the_printed_schema_validates_every_example_scene(validator, path):
    errors = [e.message for e in validator.iter_errors(_data(path))]
    assert errors == []


@pytest.mark.parametrize("edit, where", [
    (lambda d: d["beams"][0].update(elemnts=d["beams"][0].pop("elements")), "elemnts"),
    (lambda d: d["materials"]["steel"].update(nu=0.7), "0.7"),
    (lambda d: d["beams"][0].update(kind="spiral"), "spiral"),
    (lambda d: d["analysis"].update(kind="statics"), "statics"),
    (lambda d: d["output"].update(vtk="yes"), "yes"),
], ids=["misspelled-key", "nu-out-of-range", "beam-kind", "analysis-kind", "flag-type"])
def test_the_schema_refuses_what_the_reader_refuses(validator, edit, where):
    data = _data(ROOT / "examples" / "scenes" / "frame_static.toml")
    edit(data)
    assert list(validator.iter_errors(data)), "the JSON Schema accepted a bad scene"
    with pytest.raises(SceneError, match=where):
        schema.parse(data)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_the_models_round_trip_every_example_scene(path):
    table = schema.parse(_data(path))
    dumped = table.model_dump()
    again = schema.parse(dumped)
    assert again == table and again.model_dump() == dumped
    given = schema.parse(table.model_dump(exclude_unset=True))       # the keys as written, defaults left out
    assert given == table
    scene = Scene.from_table(table)
    assert Scene.from_dict(scene.to_dict()) == scene == Scene.from_toml(path)


@pytest.mark.parametrize("edit, message", [
    (("beams", 0, "elemnts", 16), "beams[0].elemnts = 16: unknown key; did you mean 'elements'? (known keys here: "
                                  "kind, name, elements, section, material, nodes, order, element, start, end, y_axis)"),
    (("analysis", None, "load_step", 3), "analysis.load_step = 3: unknown key; did you mean 'load_steps'? (known keys "
                                         "here: kind, load_steps, tol, max_iter)"),
    (("supports", 0, "kind", "clmap"), "supports[0].kind = 'clmap': must be one of 'clamp', 'pin', 'fix_all', "
                                       "'prescribe', 'connect'; did you mean 'clamp'?"),
    (("loads", 0, "beam", "ram"), "loads[0].beam = 'ram': no such beam (beams: arm); did you mean 'arm'?"),
    (("beams", 0, "section", "bars"), "beams[0].section = 'bars': no such section (sections: bar); did you mean "
                                      "'bar'?"),
    (("beams", 0, "material", "stel"), "beams[0].material = 'stel': no such material (materials: steel); did you "
                                       "mean 'steel'?"),
    (("effects", None, "elastic", "structurel"), "effects.elastic = 'structurel': must be one of 'continuum', "
                                                 "'structural'; did you mean 'structural'?"),
    (("analysis", None, "integrator", "newmarc"), None),
    (("beams", 0, "element", "cabel"), "beams[0].element = 'cabel': must be 'beam' (the element of order), 'cable' "
                                       "(r, r_x: axial strain and bending only) or 'auto' (the cable where the scene "
                                       "calls for neither shear, torsion nor section deformation); did you mean "
                                       "'cable'?"),
    (("", None, "effect", {}), "effect = {}: unknown key; did you mean 'effects'? (known keys here: title, units, "
                               "materials, sections, beams, supports, loads, effects, analysis, output)"),
])
def test_did_you_mean_hints(edit, message):
    d = {"materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
         "sections": {"bar": {"kind": "rectangle", "width": 0.02, "height": 0.01}},
         "beams": [{"kind": "straight", "name": "arm", "start": [0, 0, 0], "end": [1, 0, 0], "elements": 4,
                    "section": "bar", "material": "steel"}],
         "supports": [{"kind": "clamp", "beam": "arm", "at": "start"}],
         "loads": [{"kind": "force", "beam": "arm", "at": "end", "vector": [0, 0, -1.0]}],
         "analysis": {"kind": "static"}}
    table, index, key, value = edit
    if key == "integrator":
        d["analysis"] = {"kind": "dynamic", "t_end": 1.0, "dt": 0.1}
        message = ("analysis.integrator = 'newmarc': must be one of 'generalized-alpha', 'hht', 'newmark', "
                   "'explicit', 'energy-momentum'; did you mean 'newmark'?")
    target = d if not table else d.setdefault(table, {}) if index is None else d[table][index]
    if key == "elemnts":
        del target["elements"]
    target[key] = value
    with pytest.raises(SceneError) as err:
        Scene.from_dict(copy.deepcopy(d))
    assert str(err.value) == message


def test_a_python_scene_goes_through_the_same_models():
    scene = Scene.from_dict({"materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
                             "sections": {"bar": {"kind": "circle", "diameter": 0.01}},
                             "beams": [{"kind": "straight", "name": "arm", "start": [0, 0, 0], "end": [1, 0, 0],
                                        "elements": 2, "section": "bar", "material": "steel"}]})
    scene.beams.append(Straight(name="arm2", start=(0, 1, 0), end=(0, 1, 0), elements=2, section="bar",
                                material="steel"))
    with pytest.raises(SceneError, match=r"^beams\[1\]\.end = \[0, 1, 0\]: must differ from start"):
        scene.build_model()
    scene.beams[1].end = (1, 1, 0)
    scene.validate()
    assert scene.beams[1].end == (1.0, 1.0, 0.0) and all(isinstance(x, float) for x in scene.beams[1].end)
    scene.analysis.kind = "modal"
    scene.analysis.load_steps = 4
    with pytest.raises(SceneError, match=r"^analysis\.load_steps = 4: is only used with prestressed = true$"):
        scene.validate()


def _kinds(union) -> list:
    return list(union.__origin__.__args__) if hasattr(union, "__origin__") else list(union.__args__)


def test_the_python_objects_have_exactly_the_keys_of_the_format():
    """The objects take their fields from the tables (scene_schema.scene_object): to_dict writes the objects'
    fields and the models check them, so the two hold the same keys."""
    beams = {"straight": schema.StraightTable, "arc": schema.ArcTable, "helix": schema.HelixTable}
    for kind, cls in scene_module.BEAM_KINDS.items():
        assert ["kind"] + [f.name for f in fields(cls)] == list(beams[kind].model_fields), kind
    groups = [(scene_module.Support, (schema.ClampTable, schema.PinTable, schema.FixAllTable, schema.PrescribeTable,
                                      schema.ConnectTable)),
              (scene_module.Load, (schema.ForceTable, schema.MomentTable, schema.LineLoadTable)),
              (scene_module.Analysis, schema.ANALYSIS_KINDS),
              (scene_module.Effects, (schema.EffectsTable,)), (scene_module.Output, (schema.OutputTable,))]
    for obj, tables in groups:
        assert {f.name for f in fields(obj)} == set().union(*(t.model_fields for t in tables)), obj.__name__


def _leaves(d, path=()):
    """Key paths of the values of a scene (tables and arrays of tables walked into)."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(d, list) and d and isinstance(d[0], dict):
        for i, v in enumerate(d):
            yield from _leaves(v, path + (i,))
    else:
        yield path


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_every_refused_value_of_an_example_is_named_by_its_key_path(path):
    """Each value of an example replaced by a wrong one (of another type, negative, NaN, empty): the refusal
    starts with that key path (a renamed beam: with the key that refers to the old name), and no pydantic
    wording leaks through."""
    base = _data(path)
    refused = 0
    for where in _leaves(base):
        key = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in where).lstrip(".")
        for bad in ("x", -1, [], {}, float("nan"), True):
            d = copy.deepcopy(base)
            table = d
            for p in where[:-1]:
                table = table[p]
            table[where[-1]] = bad
            try:
                schema.parse(d)
            except SceneError as err:
                refused += 1
                message = str(err)
                if where[0] == "beams" and where[-1] == "name" and bad == "x":
                    assert "no such beam" in message, message
                else:
                    assert message.startswith(f"{key} = ") or message.startswith(f"{key}."), message
                assert "Input should" not in message and "validation error" not in message, message
    assert refused > 100


def test_the_python_objects_require_what_every_kind_requires_and_default_to_the_format():
    """One table: its required keys and defaults; the kinds of a group: required where every kind requires the
    key, else None (the kind's default applies when the scene is checked)."""
    with pytest.raises(TypeError, match="start"):
        Straight(name="a", end=(1, 0, 0), elements=2, section="s", material="m")
    assert scene_module.Arc(name="a", center=(0, 0, 0), radius=1.0, angle_deg=90.0, elements=2, section="s",
                            material="m").normal == schema.ArcTable.model_fields["normal"].default
    out = scene_module.Output()
    assert {f.name: getattr(out, f.name) for f in fields(out)} == schema.OutputTable().model_dump()
    with pytest.raises(TypeError, match="vector"):
        scene_module.Load(kind="force", beam="a", at="end")
    line = scene_module.Load(kind="line_load", beam="a", vector=(0, 0, -1))
    assert line.at is None and line.y is None
    with pytest.raises(TypeError, match="at"):
        scene_module.Support(kind="clamp", beam="a")
    analysis = scene_module.Analysis()
    assert analysis.kind == "static" and analysis.load_steps is None
    assert analysis.parameters() == {"load_steps": 10, "tol": 1e-8, "max_iter": 30}
