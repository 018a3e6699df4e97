"""The mode shapes written for ParaView and drawn in the mode grid are scaled on every element of the family."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app.scene import _scaled
from ancf_fem.io.pictures import mode_columns


@pytest.mark.parametrize("kw", [{}, {"element": "cable"}, {"order": 5}], ids=["cubic", "cable", "quintic"])
def test_the_largest_nodal_displacement_of_a_shown_mode_is_a_tenth_of_the_model(kw):
    # three elements: 4 nodes, so a reshape by 12 values per node fits neither the cable (6) nor the quintic (21)
    beam = af.Beam.straight((0, 0, 0), (2, 0, 0), 3, af.Rectangle(0.01, 0.01),
                            af.Material(E=2e11, nu=0.3, rho=7850.0), **kw)
    model = af.Model([beam])
    model.clamp(beam, "start")
    S = mode_columns(af.solve_modes(model, k=2).shapes, model.n)
    q0 = model.reference_state()
    for i in range(S.shape[1]):
        d = (_scaled(model, q0, S[:, i]) - q0).reshape(beam.nodes, -1)[:, :3]
        assert np.linalg.norm(d, axis=1).max() == pytest.approx(0.2, rel=1e-12)    # 10 % of the 2 m extent
