"""The element facts on the family and the model's read-only views that the layers above it use (issue 15: no layer
reads another's private attributes)."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.fe.element import CABLE, CUBIC, QUINTIC

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)


def test_family_facts():
    assert QUINTIC.curvature_vectors == ("r_xx", "r_yx", "r_zx")
    assert CUBIC.curvature_vectors == () and CABLE.curvature_vectors == ()
    # the structural energy is derived for the paper's element (the cable brings its own energy)
    assert CUBIC.structural and CABLE.structural and not QUINTIC.structural
    with pytest.raises(ValueError, match=r"elastic='structural'.*\['q'\]"):
        af.Model([af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT, name="q", order=5)], elastic="structural")


def test_model_views():
    a = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, SEC, MAT, name="a")
    b = af.Beam.straight((1, 0, 0), (2, 0, 0), 2, af.Circle(diameter=0.01), MAT, name="b", element="cable")
    model = af.Model([a, b])
    model.force("a", "end", (0, 0, -1.0))
    model.moment("b", "end", (0, 1.0, 0))
    model.line_load(a, (0, 0, -2.0))
    model.gravity((0, 0, -9.81))
    # the discretizations in the order of the beams and of the global coordinates
    assert [d.beam.name for d in model.discretizations] == ["a", "b"]
    assert [d.offset for d in model.discretizations] == [0, a.ndofs]
    assert model.discretization("b") is model.discretizations[1]
    # the evaluator is built once and is the one the assembly uses
    ev = model.evaluator("a")
    assert model.evaluator(a) is ev
    q = model.reference_state() + 1e-4 * np.random.default_rng(0).standard_normal(model.n)
    U = sum(float(np.sum(model.evaluator(d.beam)(q[d.element_dofs], 0)[0])) for d in model.discretizations)
    assert U == pytest.approx(model.strain_energy(q), rel=1e-12)
    # the loads as given, read-only
    assert [(p.beam.name, p.moment) for p in model.point_loads] == [("a", False), ("b", True)]
    assert model.line_loads[0][0] is a and np.allclose(model.line_loads[0][1], (0, 0, -2.0))
    assert np.allclose(model.gravity_acceleration, (0, 0, -9.81))
    assert isinstance(model.point_loads, tuple) and isinstance(model.line_loads, tuple)
