"""The modes' names (``Modes.kind``, ``shares``, ``rigid_share``) are computed on first read, once: an analysis asked
for frequencies does not pay for them (``solve_modes`` and a quiet scene's analysis never call ``modal._classify``),
and the lazy values are those of the eager naming (``_classify`` on the same shapes and mass, the kind by the largest
share unless the rigid share passes ``ModalSettings.rigid_share``)."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app.scene import Scene
from ancf_fem.solvers import modal

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)


def _models():
    sec = af.Rectangle(width=0.05, height=0.08)
    cable = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 6, af.Rectangle(0.01, 0.01), MAT, name="c", element="cable")
    m1 = af.Model([cable])
    m1.clamp(cable, "start")
    free = af.Model([af.Beam.straight((0, 0, 0), (1.0, 0, 0), 4, sec, MAT, name="f")])       # six rigid modes
    arc = af.Beam.arc((0, 0, 0), 1.0, 0.0, 1.5, 4, sec, MAT, name="a")
    m3 = af.Model([arc], elastic="structural")
    m3.clamp(arc, "start")
    return {"cable": m1, "free": free, "arc": m3}


class _Counter:
    def __init__(self, f):
        self.f, self.calls = f, 0

    def __call__(self, *args):
        self.calls += 1
        return self.f(*args)


@pytest.mark.parametrize("name", ["cable", "free", "arc"])
def test_names_are_computed_on_first_read_once_and_equal_the_eager_ones(name, monkeypatch):
    model = _models()[name]
    counter = _Counter(modal._classify)
    monkeypatch.setattr(modal, "_classify", counter)
    modes = af.solve_modes(model, k=8)
    assert counter.calls == 0 and len(modes) == 8 and modes.frequency_hz.shape == (8,)     # frequencies: no names
    kind = modes.kind
    assert counter.calls == 1
    shares, rigid = modes.shares, modes.rigid_share
    modes.select("bending-y"), modes.table()
    assert counter.calls == 1                       # once, for all three and their readers
    eager_shares, eager_rigid = counter.f(model, modes.state, modes.shapes, model.mass_matrix())
    eager_kind = np.where(eager_rigid >= modal.ModalSettings().rigid_share, "rigid",
                          np.asarray(modal.CHANNELS)[np.argmax(eager_shares, axis=1)]).tolist()
    np.testing.assert_array_equal(shares, eager_shares)
    np.testing.assert_array_equal(rigid, eager_rigid)
    assert kind == eager_kind and isinstance(kind, list)
    assert (kind[:6] == ["rigid"] * 6) == (name == "free")


def test_a_quiet_modal_scene_analysis_does_not_name_its_modes(monkeypatch):
    scene = Scene.from_dict({
        "materials": {"steel": {"E": 2.1e11, "nu": 0.3, "rho": 7850.0}},
        "sections": {"bar": {"kind": "rectangle", "width": 0.01, "height": 0.01}},
        "beams": [{"name": "arm", "kind": "straight", "start": [0, 0, 0], "end": [1, 0, 0], "elements": 4,
                   "section": "bar", "material": "steel", "element": "cable"}],
        "supports": [{"kind": "clamp", "beam": "arm", "at": "start"}],
        "analysis": {"kind": "modal", "k": 4}})
    counter = _Counter(modal._classify)
    monkeypatch.setattr(modal, "_classify", counter)
    res, _ = scene.analyse()
    assert counter.calls == 0
    assert res.kind == ["bending-y", "bending-z"] * 2 or res.kind == ["bending-z", "bending-y"] * 2
    assert counter.calls == 1


def test_the_mass_data_is_the_mass_matrix_and_the_hermite_masses_the_scalar_ones():
    from forms.cable import hermite_mass, hermite_masses
    lengths = np.random.default_rng(3).uniform(1e-3, 2.0, 200)
    H = hermite_masses(lengths)
    assert all(np.array_equal(H[i], hermite_mass(l)) for i, l in enumerate(lengths))      # bit for bit
    for model in _models().values():
        M = model.mass_matrix()
        np.testing.assert_array_equal(model.pattern().csr(model.mass_data()).toarray(), M.toarray())
        assert model.mass_data() is model.mass_data()                                          # built once
