"""Scenes: every field of the format reaches the model, bad input fails before any work naming the key and
the value, and each effect assembles its form or nothing."""
import copy
import io
import json
from pathlib import Path

import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app.reference import elastica_tip
from ancf_fem.app import scene as scene_module
from ancf_fem.app.scene import Load, Progress, Scene, SceneError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenes"

BASE = {
    "title": "test cantilever",
    "materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
    "sections": {"bar": {"kind": "rectangle", "width": 0.02, "height": 0.01}},
    "beams": [{"name": "arm", "kind": "straight", "start": [0, 0, 0], "end": [1, 0, 0], "elements": 4,
               "section": "bar", "material": "steel"}],
    "supports": [{"kind": "clamp", "beam": "arm", "at": "start"}],
    "loads": [{"kind": "force", "beam": "arm", "at": "end", "vector": [0, 0, -10.0]}],
    "effects": {"elastic": "continuum"},
    "analysis": {"kind": "static", "load_steps": 2},
    "output": {"directory": "out/test", "vtk": False, "png": False},
}


def scene_dict(**changes) -> dict:
    """BASE with top-level tables changed: a dict is merged into the table (replacing it when it names
    another analysis kind), a list replaces it."""
    d = copy.deepcopy(BASE)
    for key, value in changes.items():
        if key == "analysis" and value.get("kind", "static") != "static":
            d[key] = dict(value)
        elif isinstance(value, dict) and isinstance(d.get(key), dict):
            d[key].update(value)
        else:
            d[key] = value
    return d


def model_of(**changes) -> af.Model:
    return Scene.from_dict(scene_dict(**changes)).build_model()


# ---- round trip: a test per section of the format ------------------------------------------
def test_materials_reach_the_model():
    m = model_of(materials={"steel": {"E": 7.0e10, "G": 2.6e10, "rho": 2700.0}})
    mat = m.beams[0].material
    assert (mat.E, mat.G, mat.rho) == (7.0e10, 2.6e10, 2700.0)
    assert mat.nu == pytest.approx(7.0e10 / (2 * 2.6e10) - 1)
    assert model_of().beams[0].material.nu == 0.3


def test_sections_reach_the_model():
    sections = {"bar": {"kind": "rectangle", "width": 0.03, "height": 0.02},
                "rod": {"kind": "circle", "diameter": 0.01},
                "tee": {"kind": "general", "area": 1e-3, "Iy": 2e-7, "Iz": 1e-7, "J": 5e-9, "shear_factor": 0.5}}
    beams = [{**BASE["beams"][0], "name": n, "section": n, "start": [0, i, 0], "end": [1, i, 0]}
             for i, n in enumerate(sections)]
    m = model_of(sections=sections, beams=beams, supports=[], loads=[])
    bar, rod, tee = (m.beam(n).section for n in sections)
    assert (bar.width, bar.height) == (0.03, 0.02)
    assert rod.diameter == 0.01
    assert (tee.area, tee.Iy, tee.Iz, tee.torsion_constant, tee.shear_factor(0.3)) == (1e-3, 2e-7, 1e-7, 5e-9, 0.5)


def test_beams_reach_the_model():
    beams = [
        {"name": "s", "kind": "straight", "start": [1, 2, 3], "end": [1, 2, 5], "elements": 3, "section": "bar",
         "material": "steel", "y_axis": [1, 0, 0], "nodes": [0, 0.5, 0.75, 1]},
        {"name": "a", "kind": "arc", "center": [0, 0, 0], "radius": 2.0, "start_angle_deg": 0.0, "angle_deg": 90.0,
         "normal": [0, 0, 1], "elements": 5, "section": "bar", "material": "steel"},
        {"name": "h", "kind": "helix", "center": [0, 0, 0], "radius": 0.5, "pitch": 0.2, "turns": 2.0,
         "axis": [0, 0, 1], "elements": 7, "section": "bar", "material": "steel"},
    ]
    m = model_of(beams=beams, supports=[], loads=[])
    s, a, h = (m.beam(n) for n in "sah")
    assert s.elements == 3 and np.allclose(s.s_nodes, [0, 1, 1.5, 2])
    assert np.allclose(s.reference[0, :3], [1, 2, 3]) and np.allclose(s.reference[-1, :3], [1, 2, 5])
    assert np.allclose(s.reference[0, 6:9], [1, 0, 0])          # the section y axis
    assert a.elements == 5 and a.length == pytest.approx(np.pi)
    assert np.allclose(a.reference[0, :3], [2, 0, 0]) and np.allclose(a.reference[-1, :3], [0, 2, 0])
    assert h.elements == 7 and h.length == pytest.approx(2 * 2 * np.pi * np.hypot(0.5, 0.2 / (2 * np.pi)))
    assert np.allclose(h.reference[-1, :3], [0.5, 0, 0.4])


def test_supports_reach_the_model():
    beams = [BASE["beams"][0], {**BASE["beams"][0], "name": "ext", "start": [1, 0, 0], "end": [2, 0, 0]},
             {**BASE["beams"][0], "name": "side", "start": [0, 1, 0], "end": [1, 1, 0]}]
    supports = [{"kind": "clamp", "beam": "arm", "at": "start"},
                {"kind": "connect", "beam": "arm", "at": "end", "to": "ext", "to_at": "start"},
                {"kind": "pin", "beam": "side", "at": 0.0},
                {"kind": "prescribe", "beam": "side", "at": 0.5, "vector": "r", "value": [0.5, 1.1, 0.0]},
                {"kind": "fix_all", "beam": "ext", "at": "end"},
                {"kind": "connect", "beam": "side", "at": "end", "to": "ext", "to_at": 0.5, "vectors": ["r_z"]}]
    m = model_of(beams=beams, supports=supports, loads=[])
    cond = m.condensation()
    free = set(cond.free.tolist())
    d = m.dofs("arm", "start")
    assert not free & set(np.concatenate([d["r"], d["r_y"], d["r_z"]]).tolist()) and set(d["r_x"]) <= free
    assert not free & set(m.dofs("side", "start")["r"].tolist())
    assert set(m.dofs("side", "start")["r_x"]) <= free
    mid = m.dofs("side", 0.5)["r"]
    assert np.allclose(cond.target[mid], [0.5, 1.1, 0.0])
    assert not free & set(np.concatenate(list(m.dofs("ext", "end").values())).tolist())
    q = cond.expand(np.random.default_rng(0).normal(size=cond.free.size), 1.0)
    a, b = m.dofs("arm", "end"), m.dofs("ext", "start")
    assert all(np.allclose(q[a[v]], q[b[v]]) for v in af.NODAL_VECTORS)
    assert np.allclose(q[m.dofs("side", "end")["r_z"]], q[m.dofs("ext", 0.5)["r_z"]])
    assert not np.allclose(q[m.dofs("side", "end")["r"]], q[m.dofs("ext", 0.5)["r"]])


def test_a_joint_at_an_angle_keeps_its_angle():
    scene = Scene.from_toml(EXAMPLES / "frame_static.toml")
    m = scene.build_model()
    q, q0 = af.solve_static(m, load_steps=4).state, m.reference_state()
    a, b = m.dofs("post", "end"), m.dofs("arm", "start")

    def frame(x, d):
        return np.column_stack([x[d[v]] for v in ("r_x", "r_y", "r_z")])

    C = np.linalg.solve(frame(q0, a), frame(q0, b))
    assert np.allclose(frame(q, b), frame(q, a) @ C, atol=1e-12)            # F_arm = F_post C, exactly
    turned = np.arccos(np.clip(q[a["r_y"]] @ q0[a["r_y"]] / np.linalg.norm(q[a["r_y"]]), -1, 1))
    assert turned > 0.01                                                    # the joint turned
    tx_post, tx_arm = q[a["r_x"]], q[b["r_x"]]
    cos = tx_post @ tx_arm / np.linalg.norm(tx_post) / np.linalg.norm(tx_arm)
    assert abs(cos) < 5e-3                                                  # at a right angle up to strain


def test_loads_reach_the_model():
    loads = [{"kind": "force", "beam": "arm", "at": "end", "vector": [1.0, 2.0, 3.0], "y": 0.004, "z": -0.002},
             {"kind": "line_load", "beam": "arm", "vector": [0.0, 0.0, -5.0]},
             {"kind": "moment", "beam": "arm", "at": 0.5, "vector": [0.0, 7.0, 0.0]}]
    m = model_of(loads=loads)
    f = m.dead_load()
    tip = m.dofs("arm", "end")
    r_total = f.reshape(-1, 4, 3)[:, 0, :].sum(axis=0)
    assert np.allclose(r_total, [1.0, 2.0, 3.0 - 5.0 * 1.0])
    assert np.allclose(f[tip["r_y"]], 0.004 * np.array([1.0, 2.0, 3.0]))
    assert np.allclose(f[tip["r_z"]], -0.002 * np.array([1.0, 2.0, 3.0]))
    assert m.has_moments
    Q = m.external_force(m.reference_state()) - f
    assert np.any(Q[m.dofs("arm", 0.5)["r_z"]])                              # M_y acts through r_z


def test_effects_reach_the_model():
    m = model_of(effects={"elastic": "continuum", "poisson": False, "shear": False, "rotary_inertia": False})
    assert (m.elastic, m.poisson_remedy, m.shear_correction, m.rotary_inertia) == ("continuum", False, False, False)
    assert model_of().poisson_remedy and model_of().shear_correction and model_of().rotary_inertia
    m = model_of(effects={"elastic": "structural", "axial": True, "shear": False, "bending": True,
                          "torsion": False, "section_deformation": False})
    t = m.structural_terms
    assert m.elastic == "structural" and (t.axial, t.shear, t.bending, t.torsion, t.section) == (
        True, False, True, False, False)
    m = model_of(effects={"gravity": [0.0, 0.0, -9.81]}, loads=[])
    weight = m.dead_load().reshape(-1, 4, 3)[:, 0, 2].sum()
    assert weight == pytest.approx(-9.81 * 7850.0 * 0.02 * 0.01 * 1.0)


def test_analysis_reaches_the_solver(monkeypatch, tmp_path):
    seen = {}
    real = af.solve_static

    def spy(model, **kw):
        seen.update(kw)
        return real(model, **kw)

    monkeypatch.setattr(scene_module, "solve_static", spy)
    run = Scene.from_dict(scene_dict(analysis={"load_steps": 3, "tol": 1e-9, "max_iter": 12})).run(
        out=tmp_path, quiet=True)
    assert (seen["load_steps"], seen["tol"], seen["max_iter"]) == (3, 1e-9, 12)
    assert run.data["load_factors"] == pytest.approx([1 / 3, 2 / 3, 1.0])
    assert run.data["analysis"] == {"kind": "static", "parameters": {"load_steps": 3, "tol": 1e-9, "max_iter": 12}}

    seen.clear()

    def arclength(model, arc_length=None, **kw):
        seen.update(kw, arc_length=arc_length)
        return real(model, load_steps=1)

    monkeypatch.setattr(scene_module, "solve_arclength", arclength)
    Scene.from_dict(scene_dict(analysis={"kind": "arclength", "arc_length": 0.01, "max_steps": 7, "lam_max": 0.5,
                                         "tol": 1e-7, "max_iter": 9})).run(out=tmp_path, quiet=True)
    assert {k: seen[k] for k in ("arc_length", "max_steps", "lam_max", "tol", "max_iter")} == {
        "arc_length": 0.01, "max_steps": 7, "lam_max": 0.5, "tol": 1e-7, "max_iter": 9}


class _FakeDynamic:
    def __init__(self, model, t_end, dt):
        self.time = np.arange(0.0, t_end + 0.5 * dt, dt)
        self.states = np.tile(model.reference_state(), (self.time.size, 1))
        self.energy = {"kinetic": np.zeros(self.time.size), "total": np.ones(self.time.size)}


def test_dynamic_parameters_reach_the_solver(monkeypatch, tmp_path):
    seen = {}

    def solve_dynamic(model, *, t_end, dt, integrator, rho_inf, verbose, stream, progress):
        seen.update(t_end=t_end, dt=dt, integrator=integrator, rho_inf=rho_inf)
        return _FakeDynamic(model, t_end, dt)

    monkeypatch.setattr(scene_module, "solve_dynamic", solve_dynamic)
    d = scene_dict(analysis={"kind": "dynamic", "t_end": 0.1, "dt": 0.01, "integrator": "hht", "rho_inf": 0.6},
                   output={"vtk": True, "every": 3})
    run = Scene.from_dict(d).run(out=tmp_path, quiet=True)
    assert seen == {"t_end": 0.1, "dt": 0.01, "integrator": "hht", "rho_inf": 0.6}
    dyn = json.loads((tmp_path / "result.json").read_text())["dynamic"]
    assert len(dyn["time"]) == 11 and dyn["energy"]["total"] == [1.0] * 11
    assert len(dyn["end_points"]["arm"]["end"]) == 11
    frames = (tmp_path / "model.pvd").read_text().count("<DataSet")
    assert frames == len(range(0, 11, 3)) + 1                          # every 3rd step and the last
    assert not run.model.mass_assembled                                     # the fake never asked for it


def test_output_reaches_the_files(tmp_path):
    out = tmp_path / "here"
    d = scene_dict(output={"directory": str(out), "vtk": True, "png": False, "per_element": 3, "stem": "bar"})
    run = Scene.from_dict(d).run(quiet=True)
    assert run.directory == out
    path = [f"bar_path_{i:06d}.vtu" for i in range(len(run.result.states) + 1)]   # the load path from 0
    assert sorted(p.name for p in out.iterdir()) == ["bar_line.vtu", "bar_path.pvd", *path, "bar_tube.vtu",
                                                    "result.json"]
    import meshio
    assert meshio.read(out / "bar_line.vtu").points.shape[0] == 4 * 3 + 1
    d = scene_dict(output={"directory": str(tmp_path / "none"), "vtk": False, "png": False})
    Scene.from_dict(d).run(quiet=True)
    assert [p.name for p in (tmp_path / "none").iterdir()] == ["result.json"]


def test_to_dict_gives_the_scene_back():
    for path in sorted(EXAMPLES.glob("*.toml")):
        scene = Scene.from_toml(path)
        assert Scene.from_dict(scene.to_dict()).to_dict() == scene.to_dict(), path.name
    scene = Scene.from_dict(scene_dict())
    assert Scene.from_dict(scene.to_dict()) == scene


def test_a_scene_file_without_output_directory_writes_to_out_stem(tmp_path):
    text = (EXAMPLES / "column_buckling.toml").read_text().replace('directory = "out/column_buckling"\n', "")
    (tmp_path / "tall.toml").write_text(text)
    assert Scene.from_toml(tmp_path / "tall.toml").output.directory == str(Path("out") / "tall")


# ---- bad input fails before any work, naming the key and the value -------------------------
def _set(d, path, value):
    keys = path.replace("]", "").replace("[", ".").split(".")
    for k in keys[:-1]:
        d = d[int(k)] if k.isdigit() else d[k]
    d[int(keys[-1]) if keys[-1].isdigit() else keys[-1]] = value


BAD = [
    # (key path set, value, expected key path in the message, expected value text)
    ("bemas", [], "bemas", "[]"),
    ("beams[0].elemnts", 4, "beams[0].elemnts", "4"),
    ("materials.steel.EE", 1.0, "materials.steel.EE", "1.0"),
    ("sections.bar.widht", 0.1, "sections.bar.widht", "0.1"),
    ("supports[0].bem", "arm", "supports[0].bem", "'arm'"),
    ("loads[0].vectr", [0, 0, 1], "loads[0].vectr", "[0, 0, 1]"),
    ("effects.torsoin", False, "effects.torsoin", "False"),
    ("effects.magnetism", True, "effects.magnetism", "True"),
    ("effects.torsion", False, "effects.torsion", "False"),                  # a structural switch, continuum run
    ("effects.elastic", "plastic", "effects.elastic", "'plastic'"),
    ("effects.gravity", [0, -9.81], "effects.gravity", "[0, -9.81]"),
    ("analysis.load_step", 3, "analysis.load_step", "3"),
    ("analysis.kind", "statics", "analysis.kind", "'statics'"),
    ("analysis.dt", 0.01, "analysis.dt", "0.01"),                            # not a static parameter
    ("analysis.load_steps", 0, "analysis.load_steps", "0"),
    ("output.direcotry", "x", "output.direcotry", "'x'"),
    ("output.per_element", 0, "output.per_element", "0"),
    ("sections.bar.width", -0.02, "sections.bar.width", "-0.02"),
    ("materials.steel.E", -2.1e11, "materials.steel.E", "-210000000000.0"),
    ("materials.steel.rho", 0.0, "materials.steel.rho", "0.0"),
    ("materials.steel.nu", 0.5, "materials.steel.nu", "0.5"),
    ("materials.steel.nu", -1.2, "materials.steel.nu", "-1.2"),
    ("beams[0].elements", 0, "beams[0].elements", "0"),
    ("beams[0].elements", 2.5, "beams[0].elements", "2.5"),
    ("beams[0].end", [0, 0, 0], "beams[0].end", "[0, 0, 0]"),
    ("beams[0].section", "bars", "beams[0].section", "'bars'"),
    ("beams[0].kind", "spiral", "beams[0].kind", "'spiral'"),
    ("supports[0].beam", "nope", "supports[0].beam", "'nope'"),
    ("supports[0].kind", "weld", "supports[0].kind", "'weld'"),
    ("loads[0].beam", "nope", "loads[0].beam", "'nope'"),
    ("loads[0].kind", "gravity", "loads[0].kind", "'gravity'"),
    ("loads[0].at", 1.5, "loads[0].at", "1.5"),
    ("loads[0].at", "tip", "loads[0].at", "'tip'"),
    ("supports[0].at", 2.0, "supports[0].at", "2.0"),
    ("supports[0].at", 0.3, "supports[0].at", "0.3"),                      # not a node
    ("title", 3, "title", "3"),
]


@pytest.mark.parametrize("path,value,key,shown", BAD, ids=[f"{b[0]}={b[1]!r}" for b in BAD])
def test_bad_input_fails_before_any_work_naming_key_and_value(path, value, key, shown, monkeypatch, tmp_path):
    def no_solve(*a, **k):
        raise AssertionError("a solver ran on a bad scene")

    for name in ("solve_static", "solve_arclength", "solve_modes", "solve_buckling", "solve_dynamic"):
        monkeypatch.setattr(scene_module, name, no_solve)
    d = scene_dict(output={"directory": str(tmp_path / "out")})
    _set(d, path, value)
    with pytest.raises(SceneError) as err:
        Scene.from_dict(d).run(quiet=True)
    msg = str(err.value)
    assert key in msg and shown in msg, msg
    assert not (tmp_path / "out").exists()


def test_structural_arc_radius_and_negative_helix_turns_are_refused():
    arc = {"name": "a", "kind": "arc", "center": [0, 0, 0], "radius": -1.0, "angle_deg": 90.0, "elements": 4,
           "section": "bar", "material": "steel"}
    with pytest.raises(SceneError, match=r"beams\[0\]\.radius = -1\.0"):
        Scene.from_dict(scene_dict(beams=[arc], supports=[], loads=[]))
    helix = {"name": "h", "kind": "helix", "center": [0, 0, 0], "radius": 1.0, "pitch": 0.1, "turns": -2,
             "elements": 4, "section": "bar", "material": "steel"}
    with pytest.raises(SceneError, match=r"beams\[0\]\.turns = -2"):
        Scene.from_dict(scene_dict(beams=[helix], supports=[], loads=[]))


def test_a_python_scene_is_checked_the_same_way():
    scene = Scene.from_dict(scene_dict())
    scene.beams[0].elements = 0
    with pytest.raises(SceneError, match=r"beams\[0\]\.elements = 0"):
        scene.build_model()
    scene = Scene.from_dict(scene_dict())
    scene.loads.append(Load(kind="moment", beam="arm", at="end", vector=(0, 1, 0), y=0.1))
    with pytest.raises(SceneError, match=r"loads\[1\]\.y = 0\.1: is not a field of kind 'moment'"):
        scene.build_model()


def test_the_runner_calls_every_solver_directly_with_keywords(monkeypatch, tmp_path):
    """One runner per analysis kind of the format; each calls its solver by name, model first and the rest
    by keyword (no dispatch through importlib or inspect.signature)."""
    from ancf_fem.io.scene_schema import ANALYSIS_PARAMETERS
    assert set(scene_module._RUNNERS) == set(ANALYSIS_PARAMETERS)
    source = Path(scene_module.__file__).read_text()
    assert "importlib" not in source and "inspect" not in source
    calls = []

    def spy(name):
        def solver(model, *args, **kw):
            calls.append((name, args, sorted(kw)))
            raise af.SolverError(f"{name} spied")
        return solver

    for name in ("solve_static", "solve_arclength", "solve_modes", "solve_buckling", "solve_dynamic"):
        monkeypatch.setattr(scene_module, name, spy(name))
    analyses = {"static": {}, "arclength": {"kind": "arclength"}, "modal": {"kind": "modal"},
                "buckling": {"kind": "buckling"}, "dynamic": {"kind": "dynamic", "t_end": 0.1, "dt": 0.01}}
    for kind, analysis in analyses.items():
        with pytest.raises(af.SolverError, match="spied"):
            Scene.from_dict(scene_dict(analysis=analysis)).run(out=tmp_path / kind, quiet=True)
    assert [c[0] for c in calls] == ["solve_static", "solve_arclength", "solve_modes", "solve_buckling",
                                     "solve_dynamic"]
    assert all(args == () for _, args, _ in calls)
    assert calls[4][2] == ["dt", "integrator", "progress", "rho_inf", "stream", "t_end", "verbose"]


# ---- effects: only the forms of named effects are assembled ---------------------------------
def test_leaving_gravity_out_gives_no_sag(tmp_path):
    run = Scene.from_dict(scene_dict(loads=[])).run(out=tmp_path / "a", quiet=True)
    m = run.model
    assert not np.any(m.dead_load())
    assert np.array_equal(run.state, m.reference_state())
    sag = Scene.from_dict(scene_dict(loads=[], effects={"gravity": [0, 0, -9.81]})).run(out=tmp_path / "b", quiet=True)
    assert sag.position("arm", "end")[2] < -1e-4
    assert run.data["effects"]["gravity"] is None and sag.data["effects"]["gravity"] == [0, 0, -9.81]


def _twist_mode(beam, q0: np.ndarray) -> np.ndarray:
    """Infinitesimal twist about the (x) axis growing linearly from 0 to 1 rad along the beam."""
    theta = beam.s_nodes / beam.length
    q = q0.reshape(-1, 12)
    dq = np.zeros_like(q)
    for k in (6, 9):
        dq[:, k:k + 3] = theta[:, None] * np.cross([1.0, 0.0, 0.0], q[:, k:k + 3])
    return dq.ravel()


def test_torsion_off_gives_zero_torsional_stiffness():
    for torsion in (True, False):
        m = model_of(effects={"elastic": "structural", "torsion": torsion})
        b, q0 = m.beams[0], m.reference_state()
        dq = _twist_mode(b, q0)
        energy = dq @ m.tangent_stiffness(q0) @ dq
        GJ_over_L = b.material.G * b.section.torsion_constant / b.length
        if torsion:
            assert energy == pytest.approx(GJ_over_L, rel=1e-9)
        else:
            assert abs(energy) <= 1e-10 * GJ_over_L


def test_rotary_inertia_off_drops_only_the_section_terms_of_the_mass():
    M_on = model_of(effects={"rotary_inertia": True}).mass_matrix().toarray()
    M_off = model_of(effects={"rotary_inertia": False}).mass_matrix().toarray()
    kind = np.tile(np.repeat([0, 1, 2, 3], 3), 5)                  # r, r_x, r_y, r_z per coordinate
    centre, section = kind <= 1, kind >= 2
    assert np.array_equal(M_on[np.ix_(centre, centre)], M_off[np.ix_(centre, centre)])
    assert not np.any(M_off[section]) and not np.any(M_off[:, section])
    v = np.zeros(M_on.shape[0])
    v[kind == 2] = np.tile([0.0, 1.0, 0.0], 5)                     # r_y = e_y everywhere
    rho, Iz = 7850.0, 0.01 * 0.02**3 / 12                           # int y^2 dA over the width
    assert v @ M_on @ v == pytest.approx(rho * Iz * 1.0, rel=1e-12)


def test_a_static_scene_never_builds_a_mass_matrix(tmp_path):
    d = scene_dict(effects={"gravity": [0, 0, -9.81], "rotary_inertia": True},
                   loads=[*BASE["loads"], {"kind": "moment", "beam": "arm", "at": "end", "vector": [0, 5.0, 0]},
                          {"kind": "line_load", "beam": "arm", "vector": [0, 1.0, 0]}],
                   output={"vtk": True, "png": False})
    run = Scene.from_dict(d).run(out=tmp_path, quiet=True)
    assert not run.model.mass_assembled
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["mass_matrix_assembled"] is False and "rotary_inertia" not in data["effects"]
    conv = data["convergence"]                                   # iterations per load step (issue 13)
    assert conv["iterations_per_step"] == [h["iterations"] for h in conv["history"] if h["converged"]]
    assert len(conv["iterations_per_step"]) == conv["steps"] and sum(conv["iterations_per_step"]) == conv["iterations"]
    # every step after the first from its predicted start (ancf_fem.solvers.predictor), none retried here
    assert [h["predictor"] for h in conv["history"]] == [False] + [True] * (conv["steps"] - 1) and conv["retried"] == 0


# ---- the elastica reference and progress --------------------------------------------------
@pytest.mark.parametrize("alpha,u,w,theta", [(1, 0.05643324, 0.3017208, 0.4613519),
                                             (3, 0.2544202, 0.6032534, 0.9860169),
                                             (10, 0.5549956, 0.8106090, 1.430286)])
def test_elastica_matches_the_reference_table(alpha, u, w, theta):
    got = elastica_tip(alpha)
    assert got == pytest.approx((u, w, theta), abs=1e-6)


def test_elastica_of_a_pure_moment_is_an_arc():
    u, w, theta = elastica_tip(0.0, np.pi / 2)
    assert (1 - u, w, theta) == pytest.approx((2 / np.pi, 2 / np.pi, np.pi / 2), abs=1e-12)


def test_the_elastica_reference_applies_only_to_the_planar_cantilever():
    scene = Scene.from_dict(scene_dict())
    ref = scene.elastica_reference()
    EI = 2.1e11 * 0.02 * 0.01**3 / 12
    assert ref["alpha"] == pytest.approx(10.0 / EI) and ref["beta"] == 0.0
    assert ref["tip"][2] < 0.0
    assert Scene.from_dict(scene_dict(effects={"gravity": [0, 0, -1]})).elastica_reference() is None
    axial = scene_dict(loads=[{"kind": "force", "beam": "arm", "at": "end", "vector": [1.0, 0, -10.0]}])
    assert Scene.from_dict(axial).elastica_reference() is None


def test_progress_prints_step_lines_only_when_verbose(tmp_path):
    scene = Scene.from_dict(scene_dict(analysis={"load_steps": 3}))
    text = io.StringIO()
    scene.run(out=tmp_path, stream=text)
    assert text.getvalue() == ""           # not a terminal: no bar, and the step lines are for --verbose
    text = io.StringIO()
    scene.run(out=tmp_path, stream=text, verbose=True)
    assert text.getvalue().count("[static] load") == 3 and "\r" not in text.getvalue()
    assert "|r|: " in text.getvalue()
    text = io.StringIO()
    scene.run(out=tmp_path, stream=text, quiet=True)
    assert text.getvalue() == ""
    p = Progress(io.StringIO(), label="dynamic")
    p.write("\r  t = 0.1 s")
    p.write("\r  t = 0.2 s")
    p.done()
    assert p.stream.getvalue().splitlines() == ["[dynamic] t = 0.1 s", "[dynamic] t = 0.2 s"]


def test_a_failed_solve_writes_its_history_and_raises(tmp_path):
    d = scene_dict(analysis={"load_steps": 1, "max_iter": 1},
                   loads=[{"kind": "force", "beam": "arm", "at": "end", "vector": [0, 0, -5e4]}])
    with pytest.raises(af.SolverError):
        Scene.from_dict(d).run(out=tmp_path, quiet=True)
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["status"] == "failed" and data["convergence"]["history"]


def test_the_format_doc_shows_every_example_file():
    import re
    doc = (EXAMPLES.parents[1] / "docs" / "scene.md").read_text()
    blocks = [b.rstrip("\n") for b in re.findall(r"```toml\n(.*?)```", doc, re.S)]
    for path in sorted(EXAMPLES.glob("*.toml")):
        assert path.read_text().rstrip("\n") in blocks, f"docs/scene.md does not show {path.name} as it is"
    kinds = {Scene.from_toml(p).analysis.kind for p in EXAMPLES.glob("*.toml")}
    assert kinds == {"static", "arclength", "modal", "buckling", "dynamic"}
