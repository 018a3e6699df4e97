"""Pictures, load paths and progress: supports and loads read off the model, the load path series written
over the load factor (or the step number where it falls), the plots' files, the progress bar on a terminal
and silence elsewhere."""
import io
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.io import pictures
from ancf_fem.io import progress
from ancf_fem.io.output import write_path


def cantilever(elements: int = 2, clamp: bool = True, element: str | None = None):
    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    section = af.Circle(diameter=0.02) if element == "cable" else af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.straight(start=(0, 0, 0), end=(1, 0, 0), elements=elements, section=section, material=mat,
                            name="arm", element=element)
    model = af.Model([beam])
    (model.clamp if clamp else model.pin)(beam, "start")
    model.force(beam, "end", (0.0, 0.0, -10.0))
    model.moment(beam, "end", (0.0, 2.0, 0.0))
    return model, beam


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_supports_and_loads_are_read_off_the_model():
    model, _ = cantilever()
    q = model.reference_state()
    assert [(k, list(x), list(t)) for k, x, t in pictures.supports(model, q)] == [("clamp", [0, 0, 0], [1, 0, 0])]
    loads = pictures.point_loads(model, q)
    assert [k for k, _, _ in loads] == ["force", "moment"]
    assert np.allclose(loads[0][1], [1, 0, 0]) and np.allclose(loads[0][2], [0, 0, -10.0])
    assert np.allclose(loads[1][2], [0, 2.0, 0])
    pinned, _ = cantilever(clamp=False)
    assert [k for k, _, _ in pictures.supports(pinned, q)] == ["pin"]
    for clamp, kind in ((True, "clamp"), (False, "pin")):     # a cable's clamp holds the direction of r_x
        cable, _ = cantilever(clamp=clamp, element="cable")
        assert [k for k, _, _ in pictures.supports(cable, cable.reference_state())] == [kind]


def test_default_field_prefers_stresses_and_moments_then_displacement():
    assert pictures.default_field({"displacement": 0, "curvature": 0}) == "displacement"
    assert pictures.default_field({"displacement": 0, "bending_moment": 0}) == "bending_moment"
    assert pictures.default_field({"von_mises": 0, "bending_moment": 0, "displacement": 0}) == "von_mises"


def test_labels_carry_the_declared_units_scaled_to_the_values():
    assert pictures._label("von_mises", np.array([0.0, 2.5e8]), False, "SI") == ("von Mises stress (MPa)", 1e-6)
    assert pictures._label("displacement", np.array([0.3]), True, "SI") == ("displacement magnitude (m)", 1.0)
    assert pictures._label("bending_moment", np.array([4.0e3]), True, "SI")[0] == "bending moment magnitude (kN m)"
    assert pictures._label("von_mises", np.array([250.0]), False, "mm-N-t-s") == ("von Mises stress (MPa)", 1.0)
    assert pictures._label("displacement", np.array([3.0]), True, "mm-N-t-s")[0] == "displacement magnitude (mm)"
    assert pictures._label("von_mises", np.array([2.5e8]), False, None) == ("von Mises stress", 1.0)   # no unit claimed


def _states(model, lam):
    """Fake path states: the reference plus lam times a fixed tip deflection shape (no solve needed)."""
    q0 = model.reference_state()
    shape = np.zeros_like(q0)
    shape[2::12] = np.linspace(0.0, -0.1, model.n // 12)
    return [q0 + f * shape for f in lam]


@pytest.mark.parametrize("lam,times", [([0.25, 0.5, 1.0], [0.0, 0.25, 0.5, 1.0]),
                                       ([0.3, 0.5, 0.4, 0.7], [0.0, 1.0, 2.0, 3.0, 4.0])])
def test_a_load_path_is_a_series_over_the_load_factor_or_the_step_number(tmp_path, lam, times):
    model, _ = cantilever()
    pvd = write_path(model, _states(model, lam), lam, tmp_path, "path", per_element=2)
    frames = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    assert [float(ds.get("timestep")) for ds in frames] == times      # ParaView sorts frames by time
    for ds, f in zip(frames, [0.0] + lam):
        mesh = meshio.read(tmp_path / ds.get("file"))
        assert np.all(mesh.point_data["load_factor"] == f) and "displacement" in mesh.point_data
    with pytest.raises(ValueError, match="2 states but 3 load factors"):
        write_path(model, _states(model, lam)[:2], [0.1, 0.2, 0.3], tmp_path, "bad")


def test_a_static_result_writes_its_path(tmp_path):
    model, _ = cantilever()
    res = af.solve_static(model, load_steps=2)
    pvd = res.write_path(tmp_path, "p", per_element=2)
    times = [float(ds.get("timestep")) for ds in ET.parse(pvd).getroot().findall("./Collection/DataSet")]
    assert times == [0.0, 0.5, 1.0]


def test_load_path_and_motion_plots_are_pngs(tmp_path):
    model, beam = cantilever()
    lam = [0.5, 1.0]
    png = pictures.load_path_plot(model, _states(model, lam), lam, tmp_path / "lp.png", points=[("tip", beam, "end")])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    t = np.linspace(0.0, 1.0, 3)
    png = pictures.motion_plot(model, t, _states(model, t), {"kinetic": t, "total": 1 + 0 * t}, tmp_path / "m.png")
    assert png.stat().st_size > 1000 and not list(tmp_path.glob(".*"))   # no temporary files left


def test_state_picture_refuses_a_field_the_tubes_lack(tmp_path):
    model, _ = cantilever()
    with pytest.raises(ValueError, match="'nope'"):
        pictures.state_picture(model, model.reference_state(), tmp_path / "x.png", field="nope")
    assert not (tmp_path / "x.png").exists()


def test_a_bar_with_rate_and_estimate_on_a_terminal_and_nothing_elsewhere(monkeypatch):
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    model, _ = cantilever()
    term = _Terminal()
    af.solve_static(model, load_steps=2, progress=term)
    text = term.getvalue()
    assert "static:" in text and "/1 load [00:00<" in text and "load/s" in text      # elapsed<estimate, rate
    plain = io.StringIO()
    af.solve_static(model, load_steps=2, progress=plain, verbose=True, stream=plain)
    assert plain.getvalue().count("  load ") == 2 and "%|" not in plain.getvalue()    # the lines, no bar
    quiet = _Terminal()
    af.solve_static(model, load_steps=2, progress=False, stream=quiet)
    assert quiet.getvalue() == ""


def test_dynamics_shows_its_bar_over_simulated_time_and_its_lines_under_verbose(monkeypatch):
    monkeypatch.setattr(progress, "DELAY_S", 0.0)
    model, _ = cantilever()
    term = _Terminal()
    af.solve_dynamic(model, t_end=0.003, dt=0.001, progress=term)
    assert "dynamic:" in term.getvalue() and "/0.003 sim s [" in term.getvalue()
    lines = io.StringIO()
    af.solve_dynamic(model, t_end=0.003, dt=0.001, verbose=True, stream=lines)
    assert lines.getvalue().count("  t = ") == 3 and "\r" not in lines.getvalue()   # one line per step


def test_the_animation_is_skipped_cleanly_without_pillow(tmp_path, monkeypatch):
    import sys
    monkeypatch.setitem(sys.modules, "PIL", None)          # import PIL now raises ImportError
    model, _ = cantilever()
    assert pictures.animation_gif(model, [model.reference_state()], [0.0], tmp_path / "a.gif") is None
    assert not list(tmp_path.iterdir())
