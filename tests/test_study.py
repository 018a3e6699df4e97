"""Convergence studies (ancf study): the family, the table, the files, the --vary parser, the CLI, the Dask path."""
import csv
import subprocess
import sys

import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app import study
from ancf_fem.app.cli import main

E, B, L = 2.1e11, 0.01, 1.0
I = B**4 / 12


def cantilever(elements: int = 2, P: float = 0.01, kind: str = "static") -> dict:
    """A steel cantilever, 10 mm square, under a small tip force (PL^2/EI = 6e-5: the linear closed form holds)."""
    d = {"title": "small-load cantilever",
         "materials": {"steel": {"E": E, "nu": 0.3, "rho": 7850.0}},
         "sections": {"bar": {"kind": "rectangle", "width": B, "height": B}},
         "beams": [{"name": "arm", "kind": "straight", "start": [0, 0, 0], "end": [L, 0, 0], "elements": elements,
                    "section": "bar", "material": "steel"}],
         "supports": [{"kind": "clamp", "beam": "arm", "at": "start"}],
         "loads": [{"kind": "force", "beam": "arm", "at": "end", "vector": [0.0, 0.0, -P]}],
         "analysis": {"kind": "static", "load_steps": 1}}
    if kind == "modal":
        d["loads"] = []
        d["analysis"] = {"kind": "modal"}
    return d


TOML = """
title = "small-load cantilever"
[materials.steel]
E = 2.1e11
nu = 0.3
rho = 7850.0
[sections.bar]
kind = "rectangle"
width = 0.01
height = 0.01
[[beams]]
name = "arm"
kind = "straight"
start = [0.0, 0.0, 0.0]
end = [1.0, 0.0, 0.0]
elements = 2
section = "bar"
material = "steel"
[[supports]]
kind = "clamp"
beam = "arm"
at = "start"
[[loads]]
kind = "force"
beam = "arm"
at = "end"
vector = [0.0, 0.0, -0.01]
[analysis]
kind = "static"
load_steps = 1
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    res = study.run_study(cantilever(), ["elements=2,4"], repeats=1, jobs=1)
    out = tmp_path_factory.mktemp("study")
    files = res.write(out)
    return res, files


def test_tiny_study_table_has_the_columns_and_error_falls(tiny):
    res, _ = tiny
    rows = res.table("ours continuum")
    assert [r["value"] for r in rows] == [2, 4]
    for r in rows:
        for c in ("case", "parameter", "value", "coordinates", "quantity", "result", "reference", "reference_source",
                  "error", "wall_time_s", "repeats", "status"):
            assert c in r
        assert r["status"] == "ok" and r["wall_time_s"] > 0 and r["repeats"] == 1
    assert [r["coordinates"] for r in rows] == [36, 60]
    assert "closed form" in rows[0]["reference_source"]
    assert rows[1]["error"] < rows[0]["error"]
    # the reference is PL^3/3EI + PL/(k G A) along the load
    k = 10 * 1.3 / (12 + 11 * 0.3)
    G = E / 2.6
    delta = 0.01 * L**3 / (3 * E * I) + 0.01 * L / (k * G * B * B)
    assert rows[0]["reference"][2] == pytest.approx(-delta, rel=1e-12)


def test_tiny_study_files_exist_and_parse(tiny):
    res, files = tiny
    with open(files["csv"], newline="") as fh:
        table = list(csv.DictReader(fh))
    assert list(table[0]) == list(study.CSV_COLUMNS)
    assert [int(r["coordinates"]) for r in table] == [36, 60]
    assert float(table[1]["error"]) < float(table[0]["error"])
    md = files["markdown"].read_text()
    assert "| series | parameter | value | coordinates |" in md and "observed order" in md
    assert "Wall time: median" in md and "one at a time" in md
    import json
    data = json.loads(files["json"].read_text())
    assert len(data["rows"]) == 2 and data["meta"]["jobs"] == 1
    import matplotlib.image as mpimg
    for name in ("error_vs_coordinates", "error_vs_time", "time_vs_coordinates"):
        img = mpimg.imread(files[name])
        assert img.ndim == 3 and img.shape[0] > 100
    assert not list(files["csv"].parent.glob(".*.tmp"))          # written whole: no temporary files left


def test_vary_parses_sequences():
    assert study.parse_vary("elements=1,2,4,...,256").values == (1, 2, 4, 8, 16, 32, 64, 128, 256)
    assert study.parse_vary("quadrature=3,4,...,6").values == (3, 4, 5, 6)
    dt = study.parse_vary("dt=0.02,0.01,...,0.00125").values
    assert np.allclose(dt, [0.02, 0.01, 0.005, 0.0025, 0.00125])
    assert study.parse_vary("elastic=continuum,structural").values == ("continuum", "structural")
    assert study.parse_vary("element=beam,cable").values == ("beam", "cable")


@pytest.mark.parametrize("text, bad", [
    ("elements=1,x,4", "'x'"),
    ("elemnts=1,2", "'elemnts'"),
    ("elements", "'elements'"),
    ("elements=1,,2", "empty"),
    ("quadrature=0,2", "quadrature = 0"),
    ("dt=0.01,-1", "-1"),
    ("elastic=continuum,plastic", "'plastic'"),
    ("element=beam,rope", "'rope'"),
    ("elements=3,6,...,100", "does not reach 100"),
    ("elements=2,2", "repeats"),
])
def test_vary_errors_name_the_bad_text(text, bad):
    with pytest.raises(study.StudyError) as err:
        study.parse_vary(text)
    assert bad in str(err.value) and text in str(err.value)


def test_study_refuses_two_refinements_and_dt_on_a_static_scene():
    with pytest.raises(study.StudyError, match="one refinement"):
        study.family(cantilever(), ["elements=2,4", "quadrature=3,4"])
    with pytest.raises(study.StudyError, match="dynamic"):
        study.family(cantilever(), ["dt=0.1,0.05"])


def test_cable_rows_run_our_cable_against_the_closed_form_without_shear():
    res = study.run_study(cantilever(), ["elements=2", "element=beam,cable"], repeats=1, jobs=1)
    cable = res.table("ours cable")
    # at equal coordinates with ours: 5 cable elements have as many (36) as 2 of the 24-coordinate element
    assert cable and all(r["status"] == "ok" and r["coordinates"] == 36 for r in cable)
    assert "PL^3/3EI (no shear" in cable[0]["reference_source"]
    assert cable[0]["error"] < 1e-6          # cubic Hermite is exact for the small-load cantilever (measured 2e-9)
    assert res.table("ours continuum")[0]["status"] == "ok"


def test_equal_coordinates_count_the_coordinates_per_node_of_the_element_that_runs():
    # quintic: 21 per node, 2 elements 63 coordinates; the cable (6) matches with 63 / 6 - 1 = 9.5: the nearest
    d = cantilever()
    d["beams"][0]["order"] = 5
    cases = study.family(d, ["elements=2,3"], peers=("exudyn-cable", "exudyn-beam"))
    by = {(c.series, c.value): c for c in cases}
    assert by[("ours continuum", 2)].coordinates == 63 and by[("ours continuum", 3)].coordinates == 84
    assert by[("exudyn-cable", 3)].coordinates == 84 and by[("exudyn-cable", 3)].scene["beams"][0]["elements"] == 13
    assert by[("exudyn-beam", 2)].coordinates == 63 and by[("exudyn-beam", 2)].scene["beams"][0]["elements"] == 6
    assert "nearest" in by[("exudyn-cable", 2)].note
    # a study of our cable alone: it is the reference, and Exudyn's cable runs the same element counts
    cases = study.family(cantilever(), ["elements=4", "element=cable"], peers=("exudyn-cable",))
    assert [(c.series, c.scene["beams"][0]["elements"], c.coordinates) for c in cases] == \
        [("ours cable", 4, 30), ("exudyn-cable", 4, 30)]


def test_quadrature_sets_the_models_axial_points():
    res = study.run_study(cantilever(4), ["quadrature=3,5"], repeats=1, jobs=1)
    three, five = res.table("ours continuum")
    assert three["status"] == five["status"] == "ok"
    assert three["error"] == pytest.approx(five["error"], rel=1e-6)    # 3 points integrate the linear energy exactly


def test_modal_study_compares_with_euler_bernoulli():
    res = study.run_study(cantilever(kind="modal"), ["elements=4,8"], repeats=1, jobs=1, n_modes=2)
    rows = res.table("ours continuum")
    assert "Euler-Bernoulli" in rows[0]["reference_source"]
    assert len(rows[0]["mode_errors"]) == 2 and rows[1]["error"] < rows[0]["error"] and rows[1]["error"] < 0.05


def test_parallel_local_pool_gives_the_same_errors(tiny):
    res, _ = tiny
    par = study.run_study(cantilever(), ["elements=2,4"], repeats=1, jobs=2)
    assert [r["error"] for r in par.rows] == pytest.approx([r["error"] for r in res.rows], rel=1e-12)
    assert par.meta["concurrent"] and "contention" in par.markdown()


def test_cli_study_writes_the_table(tmp_path, capsys):
    scene = tmp_path / "cantilever.toml"
    scene.write_text(TOML)
    out = tmp_path / "out"
    assert main(["study", str(scene), "--vary", "elements=2,4", "--repeats", "1", "--jobs", "1",
                 "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| ours continuum | elements | 2 |" in printed
    for name in ("study.csv", "study.md", "study.json", "study_error_vs_time.png"):
        assert (out / name).is_file()
    assert main(["study", str(scene), "--vary", "elements=2,four", "--out", str(out)]) == 2
    assert "'four'" in capsys.readouterr().err


def test_scheduler_without_dask_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)     # import fails as if not installed
    with pytest.raises(study.StudyError, match=r"ancf-fem\[cluster\]"):
        study.run_study(cantilever(), ["elements=2"], repeats=1, scheduler="tcp://127.0.0.1:1")


def test_dask_scheduler_runs_the_same_sweep(tiny):
    distributed = pytest.importorskip("dask.distributed")
    res, _ = tiny
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        dk = study.run_study(cantilever(), ["elements=2,4"], repeats=1, scheduler=c.scheduler_address)
    assert [r["error"] for r in dk.rows] == pytest.approx([r["error"] for r in res.rows], rel=1e-12)
    assert "Dask cluster" in dk.markdown()


def test_library_does_not_import_the_peers_or_dask():
    code = ("import sys, ancf_fem, ancf_fem.app.study, ancf_fem.app.peers, ancf_fem.app.cli; "
            "bad = [m for m in ('exudyn', 'dask', 'distributed') if m in sys.modules]; print(bad); "
            "sys.exit(1 if bad else 0)")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def test_exudyn_peers_at_equal_coordinates():
    pytest.importorskip("exudyn")
    res = study.run_study(cantilever(), ["elements=2,5"], repeats=1, jobs=1, peers=study.PEERS)
    ours = [r["coordinates"] for r in res.table("ours continuum")]
    assert [r["coordinates"] for r in res.table("exudyn-cable")] == ours == [36, 72]
    assert res.table("exudyn-beam")[0]["coordinates"] == 36
    cable = res.table("exudyn-cable")
    assert all(r["status"] == "ok" and r["error"] < 1e-6 for r in cable)   # cubic Hermite: exact for a tip load
    assert "no shear" in cable[0]["reference_source"]


def test_peer_that_cannot_do_a_case_says_so():
    pytest.importorskip("exudyn")
    d = cantilever()
    d["loads"] = [{"kind": "line_load", "beam": "arm", "vector": [0.0, 0.0, -1.0]}]
    res = study.run_study(d, ["elements=2"], repeats=1, jobs=1, peers=("exudyn-cable",))
    row = res.table("exudyn-cable")[0]
    assert row["status"] == "not available" and "line loads" in row["note"]


def test_scene_object_is_accepted():
    scene = af.Scene.from_dict(cantilever())
    cases = study.family(scene, [study.Vary("elements", (2, 3))])
    assert [c.scene["beams"][0]["elements"] for c in cases] == [2, 3]


def test_quadrature_below_three_points_is_refused_before_any_run():
    # two axial points leave zero-energy modes (a singular tangent): refused with the bad text named
    with pytest.raises(study.StudyError, match="quadrature = 2"):
        study.run_study(cantilever(4), ["quadrature=2,3"], repeats=1, jobs=1)


# ---- the Richardson reference of a dt series ---------------------------------------------------------------------
def _dt_rows(values, x):
    return [{"parameter": "dt", "value": h, "position": list(p), "status": "ok"} for h, p in zip(values, x)]


@pytest.mark.parametrize("third", [0.0, 40.0, -40.0])
def test_richardson_reference_bounds_the_finest_runs_own_error(third):
    # x(h) = x* + C h^2 + D h^3: order 2 with a third-order term that slows (D < 0) or speeds (D > 0) the approach
    x_star, C, D = np.array([1.0, -0.3, 0.2]), np.array([3.0, -2.0, 1.0]), third * np.array([1.0, 1.0, -1.0])
    hs = [0.02, 0.01, 0.005, 0.0025]
    rich = study.richardson_reference(_dt_rows(hs, [x_star + C * h**2 + D * h**3 for h in hs]))
    true = float(np.linalg.norm(np.asarray(rich.row["position"]) - x_star))
    assert rich.row["value"] == 0.0025
    assert rich.observed_order == pytest.approx(2.0, abs=0.25)
    assert true <= rich.error <= 3.0 * true          # a bound, and not a vacuous one
    assert "observed order" in rich.source


def test_richardson_reference_gives_no_bound_outside_the_asymptotic_range_and_none_for_uneven_steps():
    x = [np.array([1.0, 0.0, 0.0]) + 1e-3 * np.array([k % 2, 0.0, 0.0]) for k in range(3)]
    assert study.richardson_reference(_dt_rows([0.01, 0.005, 0.0025], x)).error is None
    # differences shrinking by 14 (observed order 3.8: a cancellation, seen on the soft pendulum) give no bound
    y = [np.array([1.0, 0.0, 0.0]) + np.array([d, 0.0, 0.0]) for d in (0.0, 1.4e-3, 1.5e-3)]
    assert study.richardson_reference(_dt_rows([0.01, 0.005, 0.0025], y)).error is None
    assert study.richardson_reference(_dt_rows([0.01, 0.004, 0.002], x)) is None
    assert study.richardson_reference(_dt_rows([0.01, 0.005], x[:2])) is None


def test_cheapest_settings_test_the_error_bound_not_the_measured_error():
    rows = [{"status": "ok", "parameter": "dt", "value": 0.01, "coordinates": 10, "error": 8e-4, "error_bound": 1.2e-3,
             "wall_time_s": 1.0},
            {"status": "ok", "parameter": "dt", "value": 0.005, "coordinates": 10, "error": 5e-4,
             "error_bound": 9e-4, "wall_time_s": 2.0},
            {"status": "ok", "parameter": "dt", "value": 0.0025, "coordinates": 10, "error": 1e-5,
             "error_bound": None, "wall_time_s": 4.0}]
    best = study.cheapest_settings(rows, (1e-3, 1e-4))
    assert best[1e-3]["value"] == 0.005 and best[1e-4] is None


def test_a_series_estimates_its_next_run_from_its_fastest_step_rate():
    rows = [{"status": "ok", "parameter": "dt", "value": 0.02, "wall_time_s": 9.0, "times": [9.0]},   # compiling
            {"status": "ok", "parameter": "dt", "value": 0.01, "wall_time_s": 0.5, "times": [0.6, 0.4]}]
    case = study.Case(0, "s", "dt", 0.0025, "beam", "continuum", {"beams": []})
    assert study.estimated_time(rows, case) == pytest.approx(0.4 * 4)
    assert study.estimated_time(rows[:1], case) is None
    rows[1]["cpu_per_solve_s"] = 0.3                    # the process' CPU time, where recorded, before wall time
    assert study.estimated_time(rows, case) == pytest.approx(0.3 * 4)


def test_scene_analyse_runs_the_solver_alone_and_gives_the_runs_result(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                         # where a default output directory would appear
    scene = af.Scene.from_dict(cantilever())
    run = scene.run(out=tmp_path / "run", quiet=True)
    res, seconds = scene.analyse()
    assert np.array_equal(res.state, run.result.state) and seconds > 0.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]      # no files of its own


def test_a_dt_series_stops_refining_once_its_richardson_reference_is_established():
    # the soft pendulum, 2 elements, 0.2 s: order 2 from dt = 0.0025 on; the bound falls below 1e-5 at 0.000625
    scene = {"title": "soft pendulum",
             "materials": {"soft": {"E": 0.7e6, "nu": 0.0, "rho": 5540.0}},
             "sections": {"rod": {"kind": "general", "area": 0.0018, "Iy": 1.215e-8, "Iz": 1.215e-8}},
             "beams": [{"name": "rod", "kind": "straight", "start": [0.0, 0.0, 0.0], "end": [1.2, 0.0, 0.0],
                        "elements": 2, "section": "rod", "material": "soft"}],
             "supports": [{"kind": "pin", "beam": "rod", "at": "start"}],
             "effects": {"gravity": [0.0, 0.0, -9.81]},
             "analysis": {"kind": "dynamic", "t_end": 0.2, "dt": 0.01, "integrator": "generalized-alpha"}}
    res = study.run_study(scene, ["dt=0.01,0.005,...,0.00015625"], repeats=1, jobs=1, until_reference=True)
    status = [r["status"] for r in res.rows]
    ref = next(r for r in res.rows if r.get("is_reference"))
    assert status[-1] == "skipped" and "reference is established" in res.rows[-1]["note"]
    assert ref["reference_error"] <= study.REFERENCE_SHARE * min(study.THRESHOLDS)
    assert "observed order" in ref["reference_source"]
    scored = [r for r in res.rows if r["status"] == "ok" and not r.get("is_reference")]
    assert all(r["error_bound"] == pytest.approx(r["error"] + ref["reference_error"]) for r in scored)


def test_the_sequential_rules_refuse_parallel_runs_before_any_work():
    # until_reference and max_case_time read the cases run before in the same series: one at a time
    for kw in ({"until_reference": True}, {"max_case_time": 5.0}):
        with pytest.raises(study.StudyError, match="jobs = 1"):
            study.run_study(cantilever(), ["elements=2,4"], repeats=1, jobs=2, **kw)
