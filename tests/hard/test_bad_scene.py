"""Hard cases: bad input through the scene file. TOML text written to tmp_path and read by ``Scene.from_toml`` or run
by ``ancf run`` (``ancf_fem.app.cli.main``): NaN and infinity in every number of the format (TOML spells them nan, +inf,
-inf), zero-length beams, duplicated nodes, non-positive moduli, densities and section sizes, Poisson ratios outside
(-1, 0.5), a ``units`` key, loads and supports on beams that do not exist, an unsupported static scene, and a Newton
failure at a load step. Bad input must stop the run before anything is assembled, with a SceneError (exit code 2)
whose message starts with the key path and the value; a solver failure must exit 1 and leave a result.json that says
what happened.

The reader has no ``units`` key and no plausibility check: a steel E given in MPa (2.1e5) next to rho in kg/m^3 and
lengths in m is accepted without a word. All it does is refuse ``units`` as an unknown key, naming the keys it knows.
"""
import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app.cli import main
from ancf_fem.app.scene import Scene, SceneError

BASE = """\
title = "bad-scene base"

[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0

[sections.bar]
kind = "rectangle"
width = 0.02
height = 0.01

[sections.tee]
kind = "general"
area = 3.0e-4
Iy = 7.0e-9
Iz = 5.0e-9
Iyz = 1.0e-10
J = 2.0e-9
shear_factor = 0.8

[[beams]]
name = "arm"
kind = "straight"
start = [0.0, 0.0, 0.0]
end = [1.0, 0.0, 0.0]
y_axis = [0.0, 1.0, 0.0]
elements = 3
nodes = [0.0, 0.25, 0.6, 1.0]
section = "bar"
material = "steel"

[[beams]]
name = "bow"
kind = "arc"
center = [0.0, 2.0, 0.0]
radius = 0.5
angle_deg = 60.0
start_angle_deg = 10.0
normal = [0.0, 0.0, 1.0]
elements = 2
section = "tee"
material = "steel"

[[beams]]
name = "coil"
kind = "helix"
center = [0.0, -2.0, 0.0]
radius = 0.3
pitch = 0.1
turns = 1.5
axis = [0.0, 0.0, 1.0]
elements = 4
section = "bar"
material = "steel"

[[supports]]
kind = "clamp"
beam = "arm"
at = "start"

[[supports]]
kind = "clamp"
beam = "bow"
at = "start"

[[supports]]
kind = "prescribe"
beam = "coil"
at = "start"
vector = "r"
value = [0.3, -2.0, 0.0]

[[supports]]
kind = "clamp"
beam = "coil"
at = 0.0

[[loads]]
kind = "force"
beam = "arm"
at = "end"
y = 0.005
z = -0.0025
vector = [0.0, 0.0, -10.0]

[[loads]]
kind = "moment"
beam = "bow"
at = "end"
vector = [0.0, 0.0, 1.5]

[[loads]]
kind = "line_load"
beam = "coil"
vector = [0.0, 0.0, -2.5]

[effects]
gravity = [0.0, 0.0, -9.81]

[analysis]
kind = "static"
load_steps = 2
tol = 1e-8

[output]
vtk = false
png = false
"""

DYNAMIC = '[analysis]\nkind = "dynamic"\nt_end = 0.01\ndt = 0.005\nintegrator = "hht"\nrho_inf = 0.7\n'
ARCLENGTH = '[analysis]\nkind = "arclength"\narc_length = 0.01\nlam_max = 1.0\ntol = 1e-8\n'
STATIC = '[analysis]\nkind = "static"\nload_steps = 2\ntol = 1e-8\n'
PRESCRIBE = '[[supports]]\nkind = "prescribe"\nbeam = "coil"\nat = "start"\nvector = "r"\nvalue = [0.3, -2.0, 0.0]\n'


def _edit(old: str, new: str, text: str = BASE) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def _scene_file(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def _refusal(tmp_path: Path, text: str) -> str:
    with pytest.raises(SceneError) as info:
        Scene.from_toml(_scene_file(tmp_path, text)).build_model()
    return str(info.value)


def _ancf_run(tmp_path: Path, text: str, *flags: str) -> tuple[int, str, str, Path]:
    path = _scene_file(tmp_path, text)
    out_dir = tmp_path / "out"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["run", str(path), "--out", str(out_dir), *flags])
    return code, out.getvalue(), err.getvalue(), out_dir


def _with(analysis: str) -> str:
    """BASE with another analysis table (arclength refuses prescribed motion: the coil is pinned instead)."""
    text = _edit(STATIC, analysis)
    if analysis == ARCLENGTH:
        text = _edit(PRESCRIBE, '[[supports]]\nkind = "pin"\nbeam = "coil"\nat = "end"\n', text)
    return text


def test_the_base_scenes_are_good(tmp_path):
    for analysis in (STATIC, DYNAMIC, ARCLENGTH):
        model = Scene.from_toml(_scene_file(tmp_path, _with(analysis))).build_model()
        assert [b.name for b in model.beams] == ["arm", "bow", "coil"] and model.n == 144


# ---- NaN and infinity anywhere ---------------------------------------------------------------------------------------
# every floating-point line of the base scene (and of the dynamic and arclength analysis tables) and its key path
FLOAT_LINES = [
    ("E = 2.1e11", "materials.steel.E"), ("nu = 0.3", "materials.steel.nu"), ("rho = 7850.0", "materials.steel.rho"),
    ("width = 0.02", "sections.bar.width"), ("height = 0.01", "sections.bar.height"),
    ("area = 3.0e-4", "sections.tee.area"), ("Iy = 7.0e-9", "sections.tee.Iy"), ("Iz = 5.0e-9", "sections.tee.Iz"),
    ("Iyz = 1.0e-10", "sections.tee.Iyz"), ("J = 2.0e-9", "sections.tee.J"),
    ("shear_factor = 0.8", "sections.tee.shear_factor"),
    ("start = [0.0, 0.0, 0.0]", "beams[0].start"), ("end = [1.0, 0.0, 0.0]", "beams[0].end"),
    ("y_axis = [0.0, 1.0, 0.0]", "beams[0].y_axis"), ("nodes = [0.0, 0.25, 0.6, 1.0]", "beams[0].nodes"),
    ("center = [0.0, 2.0, 0.0]", "beams[1].center"), ("radius = 0.5", "beams[1].radius"),
    ("angle_deg = 60.0", "beams[1].angle_deg"), ("start_angle_deg = 10.0", "beams[1].start_angle_deg"),
    ("normal = [0.0, 0.0, 1.0]", "beams[1].normal"),
    ("center = [0.0, -2.0, 0.0]", "beams[2].center"), ("radius = 0.3", "beams[2].radius"),
    ("pitch = 0.1", "beams[2].pitch"), ("turns = 1.5", "beams[2].turns"), ("axis = [0.0, 0.0, 1.0]", "beams[2].axis"),
    ("value = [0.3, -2.0, 0.0]", "supports[2].value"), ("at = 0.0", "supports[3].at"),
    ("y = 0.005", "loads[0].y"), ("z = -0.0025", "loads[0].z"), ("vector = [0.0, 0.0, -10.0]", "loads[0].vector"),
    ("vector = [0.0, 0.0, 1.5]", "loads[1].vector"), ("vector = [0.0, 0.0, -2.5]", "loads[2].vector"),
    ("gravity = [0.0, 0.0, -9.81]", "effects.gravity"), ("tol = 1e-8", "analysis.tol"),
    ("t_end = 0.01", "analysis.t_end"), ("dt = 0.005", "analysis.dt"), ("rho_inf = 0.7", "analysis.rho_inf"),
    ("arc_length = 0.01", "analysis.arc_length"), ("lam_max = 1.0", "analysis.lam_max"),
]
NON_FINITE = {"nan": "nan", "+inf": "inf", "-inf": "-inf", "-nan": "nan"}     # TOML spelling -> Python repr


def _base_for(line: str) -> str:
    if line.startswith(("t_end", "dt =", "rho_inf")):
        return _with(DYNAMIC)
    if line.startswith(("arc_length", "lam_max")):
        return _with(ARCLENGTH)
    return BASE


@pytest.mark.parametrize("line, path", FLOAT_LINES, ids=[p for _, p in FLOAT_LINES])
def test_nan_or_infinity_in_any_number_is_refused_naming_the_key_path_and_the_value(tmp_path, line, path):
    base = _base_for(line)
    Scene.from_toml(_scene_file(tmp_path, base)).build_model()          # the unedited scene is good
    key, value = (s.strip() for s in line.split("=", 1))
    items = value.strip("[]").split(",") if value.startswith("[") else [value]
    for i in range(len(items)):
        for toml, shown in NON_FINITE.items():
            bad = [toml if j == i else v.strip() for j, v in enumerate(items)]
            text = _edit(line, f"{key} = [{', '.join(bad)}]" if value.startswith("[") else f"{key} = {toml}", base)
            where = f"{path}[{i}]" if value.startswith("[") else path
            assert _refusal(tmp_path, text) == f"{where} = {shown}: must be finite"


@pytest.mark.parametrize("line, path, problem", [
    ("elements = 3", "beams[0].elements", "must be an integer >= 1"),
    ("load_steps = 2", "analysis.load_steps", "must be an integer >= 1"),
    ("vtk = false", "output.vtk", "must be true or false"),
])
def test_nan_or_infinity_where_an_integer_or_boolean_belongs_is_refused(tmp_path, line, path, problem):
    key = line.split("=")[0].strip()
    for toml, shown in NON_FINITE.items():
        assert _refusal(tmp_path, _edit(line, f"{key} = {toml}")) == f"{path} = {shown}: {problem}"


def test_ancf_run_refuses_a_nan_with_exit_code_2_before_writing_anything(tmp_path):
    code, out, err, out_dir = _ancf_run(tmp_path, _edit("rho = 7850.0", "rho = nan"))
    assert code == 2
    assert err == "ancf: error in the scene: materials.steel.rho = nan: must be finite\n"
    assert out == "" and not out_dir.exists()


# ---- geometry: zero length, duplicated nodes -----------------------------------------------------------------------
@pytest.mark.parametrize("old, new, message", [
    ("end = [1.0, 0.0, 0.0]", "end = [0.0, 0.0, 0.0]",
     "beams[0].end = [0.0, 0.0, 0.0]: must differ from start (a beam of zero length)"),
    ("start = [0.0, 0.0, 0.0]", "start = [1.0, 0.0, 0.0]",
     "beams[0].end = [1.0, 0.0, 0.0]: must differ from start (a beam of zero length)"),
    ("radius = 0.5", "radius = 0.0", "beams[1].radius = 0.0: must be positive"),
    ("angle_deg = 60.0", "angle_deg = 0.0", "beams[1].angle_deg = 0.0: must be nonzero"),
    ("radius = 0.3", "radius = 0.0", "beams[2].radius = 0.0: must be positive"),
    ("turns = 1.5", "turns = 0.0", "beams[2].turns = 0.0: must be positive"),
    ("turns = 1.5", "turns = -1.5", "beams[2].turns = -1.5: must be positive"),
    ("elements = 3", "elements = 0", "beams[0].elements = 0: must be an integer >= 1"),
], ids=["straight-end", "straight-start", "arc-radius", "arc-angle", "helix-radius", "helix-turns",
        "helix-negative-turns", "no-elements"])
def test_zero_length_beams_are_refused_naming_the_key(tmp_path, old, new, message):
    assert _refusal(tmp_path, _edit(old, new)) == message


@pytest.mark.xfail(strict=True, reason="only an exactly zero length is refused: an arc of radius 1e-300 passes the "
                   "reader and fails in the element (l**2 underflows: divide-by-zero warnings, then 'reference "
                   "configuration is inverted (det J0 <= 0)' without a key); a straight beam of length 1e-300 with a "
                   "y_axis is refused as 'beams[0].y_axis ... must not be parallel to the beam axis'")
@pytest.mark.filterwarnings("ignore::RuntimeWarning")
@pytest.mark.parametrize("old, new, key", [("radius = 0.5", "radius = 1e-300", "beams[1].radius"),
                                           ("end = [1.0, 0.0, 0.0]", "end = [1e-300, 0.0, 0.0]", "beams[0].end")],
                         ids=["arc-radius-1e-300", "straight-length-1e-300"])
def test_a_beam_whose_length_underflows_is_refused_as_zero_length_naming_its_key(tmp_path, old, new, key):
    message = _refusal(tmp_path, _edit(old, new))            # fails for the arc: accepted by build_model
    assert message.startswith(key) and "zero length" in message


@pytest.mark.parametrize("nodes", ["[0.0, 0.5, 0.5, 1.0]", "[0.0, 0.0, 0.5, 1.0]", "[0.0, 0.5, 1.0, 1.0]",
                                   "[0.0, 0.6, 0.25, 1.0]", "[0.1, 0.25, 0.6, 1.0]", "[0.0, 0.25, 0.6, 1.1]"])
def test_duplicated_reversed_or_out_of_range_nodes_are_refused(tmp_path, nodes):
    assert _refusal(tmp_path, _edit("nodes = [0.0, 0.25, 0.6, 1.0]", f"nodes = {nodes}")) == \
        f"beams[0].nodes = {nodes}: must increase strictly from 0 to 1"


def test_a_node_list_of_the_wrong_length_is_refused(tmp_path):
    assert _refusal(tmp_path, _edit("nodes = [0.0, 0.25, 0.6, 1.0]", "nodes = [0.0, 0.5, 0.5, 0.75, 1.0]")) == \
        "beams[0].nodes = [0.0, 0.5, 0.5, 0.75, 1.0]: must hold elements + 1 = 4 fractions"


# ---- material and section values -----------------------------------------------------------------------------------
POSITIVE_LINES = [
    ("E = 2.1e11", "materials.steel.E"), ("rho = 7850.0", "materials.steel.rho"),
    ("width = 0.02", "sections.bar.width"), ("height = 0.01", "sections.bar.height"),
    ("area = 3.0e-4", "sections.tee.area"), ("Iy = 7.0e-9", "sections.tee.Iy"), ("Iz = 5.0e-9", "sections.tee.Iz"),
    ("J = 2.0e-9", "sections.tee.J"), ("shear_factor = 0.8", "sections.tee.shear_factor"),
]


@pytest.mark.parametrize("line, path", POSITIVE_LINES, ids=[p for _, p in POSITIVE_LINES])
def test_zero_or_negative_moduli_densities_and_section_sizes_are_refused(tmp_path, line, path):
    key, value = (s.strip() for s in line.split("=", 1))
    for bad in ("0.0", "-0.0", f"-{value}"):
        assert _refusal(tmp_path, _edit(line, f"{key} = {bad}")) == f"{path} = {float(bad)!r}: must be positive"


def test_a_circle_of_zero_diameter_is_refused(tmp_path):
    text = _edit('kind = "rectangle"\nwidth = 0.02\nheight = 0.01', 'kind = "circle"\ndiameter = 0.0')
    assert _refusal(tmp_path, text) == "sections.bar.diameter = 0.0: must be positive"


def test_a_product_moment_that_makes_the_section_indefinite_is_refused(tmp_path):
    assert _refusal(tmp_path, _edit("Iyz = 1.0e-10", "Iyz = 1.0e-8")).startswith("sections.tee: Iyz must be finite "
                                                                                 "with Iy*Iz > Iyz**2")


@pytest.mark.parametrize("nu", ["-1.0", "0.5", "0.7", "-1.5", "1.0", "-3.0"])
def test_poisson_ratio_outside_minus_one_to_one_half_is_refused(tmp_path, nu):
    assert _refusal(tmp_path, _edit("nu = 0.3", f"nu = {nu}")) == f"materials.steel.nu = {float(nu)!r}: " \
                                                                   "must lie in (-1, 0.5)"


@pytest.mark.parametrize("G, nu", [("5.0e10", 1.1), ("6.0e10", 0.75)])
def test_a_shear_modulus_implying_nu_outside_the_range_is_refused(tmp_path, G, nu):
    message = _refusal(tmp_path, _edit("nu = 0.3", f"G = {G}"))
    assert message.startswith(f"materials.steel.G = {float(G)!r}: gives nu = E / (2 G) - 1 = {nu:.6g}")
    assert message.endswith("outside (-1, 0.5)")


def test_poisson_ratios_just_inside_the_range_are_accepted(tmp_path):
    for nu in (-0.999, 0.4999):
        model = Scene.from_toml(_scene_file(tmp_path, _edit("nu = 0.3", f"nu = {nu}"))).build_model()
        assert model.beams[0].material.nu == nu


# ---- units ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("anchor, path, known", [
    ("rho = 7850.0", "materials.steel.units", "E, nu, G, rho"),
    ("height = 0.01", "sections.bar.units", "kind, width, height"),
    ("gravity = [0.0, 0.0, -9.81]", "effects.units", "elastic, axial, bending, shear, torsion, section_deformation, "
                                                     "poisson, rotary_inertia, gravity"),
    ("png = false", "output.units", "directory, vtk, png, per_element, every, stem"),
])
def test_a_units_key_below_the_top_level_is_refused_as_unknown_naming_the_known_keys(tmp_path, anchor, path, known):
    text = _edit(anchor, f'{anchor}\nunits = "SI"')
    assert _refusal(tmp_path, text) == f"{path} = 'SI': unknown key (known keys here: {known})"


def test_ancf_run_refuses_an_unknown_unit_system_with_exit_code_2(tmp_path):
    code, out, err, out_dir = _ancf_run(tmp_path, _edit('title = "bad-scene base"',
                                                        'title = "bad-scene base"\nunits = "MPa-mm-t"'))
    assert code == 2 and "units = 'MPa-mm-t': must be one of ['SI', 'mm-N-t-s']" in err and not out_dir.exists()


@pytest.mark.parametrize("units, anchor, edit, key", [
    ("SI", "rho = 7850.0", "rho = 7.85e-9", "materials.steel.rho"),             # a density in t/mm^3
    ("mm-N-t-s", "E = 2.1e11", "E = 2.1e11", "materials.steel.E"),               # a modulus in Pa
    ("mm-N-t-s", "E = 2.1e11", "E = 2.1e5", "materials.steel.rho"),         # MPa right, density in kg/m^3
])
def test_material_values_inconsistent_with_the_declared_units_are_refused(tmp_path, units, anchor, edit, key):
    text = _edit(anchor, edit)
    text = _edit('title = "bad-scene base"', f'title = "bad-scene base"\nunits = "{units}"', text)
    message = _refusal(tmp_path, text)
    assert message.startswith(f"{key} = ") and f"implausible for units = {units!r}" in message


def test_consistent_declared_units_pass(tmp_path):
    text = _edit('title = "bad-scene base"', 'title = "bad-scene base"\nunits = "SI"')
    Scene.from_toml(_scene_file(tmp_path, text)).build_model()


# ---- loads and supports on missing beams -----------------------------------------------------------------------------
@pytest.mark.parametrize("old, new, message", [
    ('kind = "force"\nbeam = "arm"', 'kind = "force"\nbeam = "nosuch"',
     "loads[0].beam = 'nosuch': no such beam (beams: arm, bow, coil)"),
    ('kind = "moment"\nbeam = "bow"', 'kind = "moment"\nbeam = "bowl"',
     "loads[1].beam = 'bowl': no such beam (beams: arm, bow, coil); did you mean 'bow'?"),
    ('kind = "line_load"\nbeam = "coil"', 'kind = "line_load"\nbeam = "Coil"',
     "loads[2].beam = 'Coil': no such beam (beams: arm, bow, coil); did you mean 'coil'?"),
    ('kind = "clamp"\nbeam = "arm"', 'kind = "clamp"\nbeam = "ram"',
     "supports[0].beam = 'ram': no such beam (beams: arm, bow, coil); did you mean 'arm'?"),
    ('kind = "clamp"\nbeam = "bow"\nat = "start"', 'kind = "connect"\nbeam = "bow"\nat = "start"\nto = "ghost"\n'
     'to_at = "end"', "supports[1].to = 'ghost': no such beam (beams: arm, bow, coil)"),
], ids=["force", "moment", "line_load", "clamp", "connect-to"])
def test_loads_and_supports_on_missing_beams_are_refused_by_name(tmp_path, old, new, message):
    assert _refusal(tmp_path, _edit(old, new)) == message


def test_ancf_run_refuses_a_load_on_a_missing_beam_before_writing_anything(tmp_path):
    code, out, err, out_dir = _ancf_run(tmp_path, _edit('kind = "force"\nbeam = "arm"',
                                                        'kind = "force"\nbeam = "nosuch"'))
    assert code == 2 and err.startswith("ancf: error in the scene: loads[0].beam = 'nosuch': no such beam")
    assert out == "" and not out_dir.exists()


# ---- an unsupported static scene -------------------------------------------------------------------------------------
CANTILEVER = """\
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0
[sections.bar]
kind = "rectangle"
width = 0.02
height = 0.01
[[beams]]
name = "arm"
kind = "straight"
start = [0.0, 0.0, 0.0]
end = [1.0, 0.0, 0.0]
elements = 2
section = "bar"
material = "steel"
SUPPORTS
[[loads]]
kind = "force"
beam = "arm"
at = "end"
vector = [0.0, 0.0, -10.0]
ANALYSIS
[output]
vtk = false
png = false
"""


def _cantilever(supports: str = "", analysis: str = STATIC) -> str:
    return CANTILEVER.replace("SUPPORTS", supports).replace("ANALYSIS", analysis)


@pytest.mark.parametrize("supports, modes", [
    ("", [f"{kind} {a} of beam 'arm'" for kind in ("translation along", "rotation about") for a in "xyz"]),
    ('[[supports]]\nkind = "pin"\nbeam = "arm"\nat = "start"', [f"rotation about {a} of beam 'arm'" for a in "xyz"]),
], ids=["free", "pinned"])
@pytest.mark.parametrize("analysis", [STATIC, ARCLENGTH], ids=["static", "arclength"])
def test_ancf_run_refuses_an_unsupported_static_scene_naming_the_free_modes_before_solving(tmp_path, supports,
                                                                                          modes, analysis):
    code, out, err, out_dir = _ancf_run(tmp_path, _cantilever(supports, analysis))     # not --quiet
    assert code == 2
    assert err == (f"ancf: error: the model is not supported: {len(modes)} free rigid-body mode(s) make the static "
                   f"system singular: {'; '.join(modes)}. Add supports (clamp, pin, prescribe) or joints.\n")
    assert out == ""                                     # no load step was printed: nothing was solved
    assert not out_dir.exists()                          # and nothing written, not even result.json


def test_the_same_free_beam_runs_as_a_dynamic_scene(tmp_path):
    code, out, err, out_dir = _ancf_run(tmp_path, _cantilever("", DYNAMIC), "--quiet")
    assert code == 0 and err == ""
    data = json.loads((out_dir / "result.json").read_text())
    assert data["status"] == "converged" and data["dynamic"]["steps"] == 2
    assert data["n_free"] == data["n_coordinates"] == 36


# ---- Newton failure at a load step --------------------------------------------------------------------------------
ARCH = """\
title = "shallow arch past its limit point by load control"
[materials.aluminium]
E = 7.0e10
nu = 0.33
rho = 2700.0
[sections.strip]
kind = "rectangle"
width = 0.02
height = 0.005
[[beams]]
name = "arch"
kind = "arc"
center = [0.0, 0.0, 0.0]
radius = 1.0
start_angle_deg = 70.0
angle_deg = 40.0
normal = [0.0, -1.0, 0.0]
elements = 4
section = "strip"
material = "aluminium"
[[supports]]
kind = "clamp"
beam = "arch"
at = "start"
[[supports]]
kind = "clamp"
beam = "arch"
at = "end"
[[loads]]
kind = "force"
beam = "arch"
at = 0.3490658503988659
vector = [0.0, 0.0, -80000.0]
[analysis]
kind = "static"
load_steps = 4
max_iter = 6
[output]
png = false
"""
FAILURE = re.compile(r"static solve failed at load factor ([0-9.e+-]+) \(step ([0-9.e+-]+) after cut-backs\): "
                     r"(\d+) iterations, residual ([0-9.e+-]+)")


@pytest.fixture(scope="module")
def arch_failure(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("arch")
    code, out, err, out_dir = _ancf_run(tmp, ARCH, "--quiet")
    model = Scene.from_toml(tmp / "scene.toml").build_model()
    with pytest.raises(af.SolverError) as info:          # the same solve through the Python API
        af.solve_static(model, load_steps=4, max_iter=6)
    return code, err, out_dir, model, info.value


def test_newton_failure_in_a_scene_exits_1_and_the_message_reports_step_iterations_and_residual(arch_failure):
    code, err, out_dir, model, api = arch_failure
    assert code == 1
    assert err.startswith("ancf: the solver failed: static solve failed at load factor")
    m = FAILURE.search(err)
    last = api.history[-1]
    # each correction evaluated; past the limit the monotonicity test cuts the step before max_iter = 6 (measured 2)
    assert not last["converged"] and len(last["residuals"]) == last["iterations"] + 1
    assert last["iterations"] < 6 and "monotonicity test" in last["reason"]
    assert float(m.group(1)) == pytest.approx(last["load_factor"], rel=1e-5)   # 0.265503: past the limit
    assert 0.2 < float(m.group(1)) < 0.3
    assert float(m.group(2)) < 1e-4                                         # cut back to the minimum step
    assert int(m.group(3)) == last["iterations"]
    assert float(m.group(4)) == pytest.approx(last["residuals"][-1], rel=1e-3)


def test_a_failed_scene_writes_result_json_with_status_failed_and_every_residual(arch_failure):
    code, err, out_dir, model, api = arch_failure
    data = json.loads((out_dir / "result.json").read_text())
    assert data["status"] == "failed"
    assert data["error"] == str(api) and data["error"] in err
    conv = data["convergence"]
    assert conv["history"] == json.loads(json.dumps(api.history))            # every attempt, every residual norm
    assert conv["attempts"] == len(api.history) and conv["steps"] == sum(h["converged"] for h in api.history)
    assert any(not h["converged"] for h in conv["history"][:-1])            # cut-backs before the final failure
    # the last converged state is drawn (and named as such) besides result.json
    assert sorted(p.name for p in out_dir.iterdir()) == ["model_last_converged_line.vtu",
                                                        "model_last_converged_tube.vtu", "result.json"]


def test_the_api_keeps_the_last_converged_state_in_the_solver_error(arch_failure):
    code, err, out_dir, model, api = arch_failure
    converged = [h["load_factor"] for h in api.history if h["converged"]]
    lam = converged[-1]
    assert 0.26 < lam < float(FAILURE.search(err).group(1))
    cond = model.condensation()
    f = model.external_force(api.state)
    r = cond.T.T @ (model.internal(api.state, 1)[1] - lam * f)
    assert np.linalg.norm(r) <= 1e-6 * lam * np.linalg.norm(cond.T.T @ f)   # in equilibrium at that load factor


def test_a_failed_scene_writes_the_last_converged_state_to_result_json(arch_failure):
    code, err, out_dir, model, api = arch_failure
    data = json.loads((out_dir / "result.json").read_text())
    nodes = np.asarray(data["beams"]["arch"]["nodes"])                      # fails: no "beams" key
    assert np.allclose(nodes, model.beam_state(api.state, model.beams[0]).reshape(-1, 12), rtol=0, atol=1e-12)
    assert data["load_factors"][-1] == [h["load_factor"] for h in api.history if h["converged"]][-1]
