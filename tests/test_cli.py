"""The ``ancf`` command: the demo writes its results, the self-checks pass on it, the example scenes run."""
import json
from pathlib import Path

import meshio
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app import selfcheck
from ancf_fem.app.cli import main
from ancf_fem.app.scene import Scene

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "scenes"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    assert main(["demo", "--out", str(out), "--quiet"]) == 0
    return out


def test_demo_writes_result_json_with_the_fields(demo):
    data = json.loads((demo / "result.json").read_text())
    assert data["status"] == "converged"
    assert data["analysis"]["kind"] == "static" and data["analysis"]["parameters"]["load_steps"] == 8
    assert data["element"] == "ANCF3243 (Shabana-Yakoub)"
    assert data["n_coordinates"] == 17 * 12
    assert data["elastic"] == "continuum" and data["effects"]["poisson"] and data["effects"]["loads"] == ["force",
                                                                                                      "moment"]
    history = data["convergence"]["history"]
    assert len(history) == 8 and all(h["converged"] and h["residuals"] for h in history)
    assert data["wall_time_s"]["total"] >= data["wall_time_s"]["solve"] > 0
    nodes = np.asarray(data["beams"]["arm"]["nodes"])
    assert nodes.shape == (17, 12)
    assert np.allclose(nodes[-1, :3], data["beams"]["arm"]["end"])
    assert data["beams"]["arm"]["start"] == [0.0, 0.0, 0.0]
    assert np.allclose(data["beams"]["arm"]["end"], data["reference"]["tip"], atol=2e-3)   # 16 elements: ~0.1 %
    assert data["mass_matrix_assembled"] is False
    assert Scene.from_dict(data["scene"]).to_dict() == data["scene"]


def test_demo_writes_vtu_files_meshio_reads(demo):
    tube = meshio.read(demo / "cantilever_tube.vtu")
    line = meshio.read(demo / "cantilever_line.vtu")
    for mesh in (tube, line):
        assert {"s", "displacement", "section_triad", "shear_measure", "axial_stretch", "curvature",
                "twist_rate"} <= set(mesh.point_data)
    assert line.points.shape[0] == 16 * 8 + 1
    tip = line.points[np.argmax(line.point_data["s"])]
    data = json.loads((demo / "result.json").read_text())
    assert np.allclose(tip, data["beams"]["arm"]["end"])


def test_demo_writes_a_png(demo):
    png = (demo / "cantilever.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000


def test_demo_png_shows_the_ghost_the_coloured_field_with_its_scale_and_the_axes(demo):
    from PIL import Image

    from ancf_fem.io.pictures import default_field

    tube = meshio.read(demo / "cantilever_tube.vtu")
    field = default_field(tube.point_data)                  # the colour field is one the tube file carries
    assert field in ("von_mises", "bending_moment", "displacement") and np.ptp(tube.point_data[field]) > 0
    p = np.asarray(Image.open(demo / "cantilever.png").convert("RGB")).astype(int)
    h, w, _ = p.shape
    packed = (p[..., 0] << 16) | (p[..., 1] << 8) | p[..., 2]
    assert len(np.unique(packed)) > 100                     # not blank, not one colour
    spread = np.ptp(p, axis=2)
    body = (slice(int(0.12 * h), int(0.84 * h)), slice(int(0.22 * w), w))   # below the title, above the bar
    grey = p[body]
    ghost = (np.ptp(grey, axis=2) <= 6) & (grey[..., 0] > 170) & (grey[..., 0] < 230)
    assert ghost.sum() > 3000                               # the faint grey reference shape
    assert (spread[body] > 60).sum() > 3000                 # the tube in colour
    bar = packed[int(0.88 * h):int(0.96 * h), int(0.3 * w):int(0.7 * w)]
    assert len(np.unique(bar)) > 100                        # the scalar bar along the bottom: a colour ramp
    r, g, b = (p[int(0.7 * h):, :int(0.22 * w), k] for k in range(3))   # the axes triad, lower left
    assert ((r > 200) & (g < 150) & (b < 120)).sum() > 20 and ((g > r + 40) & (g > b + 20)).sum() > 20
    assert ((b > 150) & (r < 100) & (g < 100)).sum() > 20


def test_demo_writes_its_load_path_for_paraview_and_as_a_plot(demo):
    import xml.etree.ElementTree as ET

    data = json.loads((demo / "result.json").read_text())
    frames = ET.parse(demo / "cantilever_path.pvd").getroot().findall("./Collection/DataSet")
    assert [float(ds.get("timestep")) for ds in frames] == [0.0] + data["load_factors"]
    assert len(frames) == 9 and (demo / "cantilever_load_path.png").stat().st_size > 1000


def test_demo_prints_a_summary_against_the_elastica(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "elastica" in out and "iterations" in out and "wall time" in out
    assert "[static] load" not in out                       # step lines are for --verbose (or a terminal's bar)
    assert "per step" in out and "(mean " in out            # iterations per load step (issue 13)


def test_check_passes_on_the_demo(capsys):
    assert main(["check"]) == 0
    out = capsys.readouterr().out
    assert out.count(" pass ") == 4 and "all checks passed" in out


def test_check_fails_with_a_nonzero_exit_code(monkeypatch, capsys):
    monkeypatch.setattr(selfcheck, "TANGENT_LIMIT", 0.0)
    assert main(["check"]) == 1
    assert "FAILED: tangent vs central differences" in capsys.readouterr().out


def test_check_runs_on_a_scene_file(capsys):
    assert main(["check", str(EXAMPLES / "frame_static.toml")]) == 0
    assert "all checks passed" in capsys.readouterr().out


def test_check_skips_the_eigenvalue_test_when_terms_are_off(tmp_path, capsys):
    text = (EXAMPLES / "column_buckling.toml").read_text().replace(
        'elastic = "continuum"', 'elastic = "structural"\ntorsion = false')
    (tmp_path / "s.toml").write_text(text)
    assert main(["check", str(tmp_path / "s.toml")]) == 0
    assert "skip" in capsys.readouterr().out


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_example_scene_runs(path, tmp_path):
    kind = Scene.from_toml(path).analysis.kind
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 0
    data = json.loads((tmp_path / "result.json").read_text())
    assert data["status"] == "converged" and data["analysis"]["kind"] == kind
    assert list(tmp_path.glob("*.png"))
    assert list(tmp_path.glob("*.vtu"))
    if kind == "modal":
        assert len(data["modes"]["frequency_hz"]) == 6 and data["mass_matrix_assembled"]
    if kind == "buckling":
        assert data["buckling"]["load_factors"][0] == pytest.approx(np.pi**2 * 2.1e11 * 0.02 * 0.01**3 / 12 / 4 / 1000,
                                                                    rel=0.01)
    if kind == "dynamic":
        assert list(tmp_path.glob("*.pvd")) and data["dynamic"]["energy"]
        assert list(tmp_path.glob("*_motion.png")) and list(tmp_path.glob("*.gif"))   # Pillow comes with matplotlib
    if kind in ("static", "arclength"):
        assert list(tmp_path.glob("*_path.pvd")) and list(tmp_path.glob("*_load_path.png"))
    if kind == "static":
        assert data["mass_matrix_assembled"] is False
    if kind == "arclength":
        assert np.any(np.diff(data["load_factors"]) < 0)          # the arch snapped through a limit point


def test_run_refuses_a_bad_scene_naming_key_and_value(tmp_path, capsys):
    text = (EXAMPLES / "frame_static.toml").read_text().replace("elements = 8", "elements = 0", 1)
    (tmp_path / "bad.toml").write_text(text)
    assert main(["run", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "out")]) == 2
    assert "beams[0].elements = 0" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_run_names_an_unavailable_analysis_with_exit_code_3(tmp_path, monkeypatch, capsys):
    from ancf_fem.app import scene as scene_module

    def unavailable(model, **kw):
        raise af.errors.AnalysisUnavailable("solve_dynamic is not available here")

    monkeypatch.setattr(scene_module, "solve_dynamic", unavailable)
    assert main(["run", str(EXAMPLES / "pendulum_dynamic.toml"), "--out", str(tmp_path)]) == 3
    assert "solve_dynamic is not available here" in capsys.readouterr().err


def test_run_verbose_prints_residual_norms(tmp_path, capsys):
    assert main(["run", str(EXAMPLES / "frame_static.toml"), "--out", str(tmp_path), "--verbose"]) == 0
    assert "|r|: " in capsys.readouterr().out


def test_quiet_prints_nothing(tmp_path, capsys):
    assert main(["run", str(EXAMPLES / "frame_static.toml"), "--out", str(tmp_path), "--quiet"]) == 0
    assert capsys.readouterr().out == ""


def test_the_python_example_builds_the_same_scene_and_runs(tmp_path, monkeypatch, capsys):
    import runpy
    import sys
    monkeypatch.setattr(sys, "argv", ["run_scene.py", str(tmp_path)])
    runpy.run_path(str(EXAMPLES.parent / "run_scene.py"), run_name="__main__")
    assert "arm tip:" in capsys.readouterr().out
    assert json.loads((tmp_path / "result.json").read_text())["status"] == "converged"
