"""Tests of static solutions against small-deflection closed forms (REFERENCE.md section 1), and of supports."""
import numpy as np
import pytest

import ancf_fem as af

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
E, G, NU = MAT.E, MAT.G, MAT.nu
RECT = af.Rectangle(width=0.02, height=0.01)
SQUARE = af.Rectangle(width=0.01, height=0.01)
L = 1.0


def _cantilever(section=RECT, elements=20):
    beam = af.Beam.straight(start=(0, 0, 0), end=(L, 0, 0), elements=elements, section=section, material=MAT,
                            name="arm")
    model = af.Model([beam], elastic="continuum")
    model.clamp(beam, "start")
    return beam, model


def _tip_displacement(res, beam):
    return res.position(beam, "end") - np.array([L, 0.0, 0.0])


def test_tip_force_in_z_gives_bending_plus_timoshenko_shear_deflection():
    beam, model = _cantilever()
    P = 1.0
    model.force(beam, "end", (0, 0, -P))
    res = af.solve_static(model, load_steps=1)
    k = RECT.shear_factor(NU)
    expected = P * L**3 / (3 * E * RECT.Iy) + P * L / (k * G * RECT.area)
    d = _tip_displacement(res, beam)
    assert -d[2] == pytest.approx(expected, rel=0.01)
    assert abs(d[1]) < 1e-6 * abs(d[2])


def test_tip_force_in_y_bends_about_the_stiff_axis():
    beam, model = _cantilever()
    P = 2.0
    model.force(beam, "end", (0, P, 0))
    res = af.solve_static(model, load_steps=1)
    k = RECT.shear_factor(NU)
    expected = P * L**3 / (3 * E * RECT.Iz) + P * L / (k * G * RECT.area)
    d = _tip_displacement(res, beam)
    assert d[1] == pytest.approx(expected, rel=0.01)
    assert abs(d[2]) < 1e-6 * abs(d[1])


def test_axial_tip_force_stretches_by_PL_over_EA():
    beam, model = _cantilever()
    N = 1000.0
    model.force(beam, "end", (N, 0, 0))
    res = af.solve_static(model, load_steps=1)
    d = _tip_displacement(res, beam)
    assert d[0] == pytest.approx(N * L / (E * RECT.area), rel=0.01)
    assert np.abs(d[1:]).max() < 1e-6 * d[0]


def test_gravity_deflection_is_qL4_over_8EI_plus_shear_term():
    beam, model = _cantilever()
    g = 9.81
    model.gravity((0, 0, -g))
    res = af.solve_static(model, load_steps=1)
    q = MAT.rho * RECT.area * g
    k = RECT.shear_factor(NU)
    expected = q * L**4 / (8 * E * RECT.Iy) + q * L**2 / (2 * k * G * RECT.area)
    assert -_tip_displacement(res, beam)[2] == pytest.approx(expected, rel=0.01)


def test_line_load_deflection_equals_gravity_of_the_same_intensity():
    beam, model = _cantilever()
    q = MAT.rho * RECT.area * 9.81
    model.line_load(beam, (0, 0, -q))
    a = _tip_displacement(af.solve_static(model, load_steps=1), beam)
    beam2, model2 = _cantilever()
    model2.gravity((0, 0, -9.81))
    b = _tip_displacement(af.solve_static(model2, load_steps=1), beam2)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())


def test_tip_moment_gives_ML2_over_2EI_and_tip_rotation_ML_over_EI():
    beam, model = _cantilever()
    Mm = 0.5
    model.moment(beam, "end", (0, -Mm, 0))        # about -y: bends the tip towards +z
    res = af.solve_static(model, load_steps=1)
    assert _tip_displacement(res, beam)[2] == pytest.approx(Mm * L**2 / (2 * E * RECT.Iy), rel=0.01)
    r_x = res.state[model.dofs(beam, "end")["r_x"]]
    assert np.arctan2(r_x[2], r_x[0]) == pytest.approx(Mm * L / (E * RECT.Iy), rel=0.01)


def test_tip_torque_twists_a_square_section_by_TL_over_GJ():
    beam, model = _cantilever(SQUARE)
    T = 0.5
    model.moment(beam, "end", (T, 0, 0))
    res = af.solve_static(model, load_steps=1)
    d = model.dofs(beam, "end")
    r_y, r_z = res.state[d["r_y"]], res.state[d["r_z"]]
    phi_y = np.arctan2(r_y[2], r_y[1])
    phi_z = np.arctan2(-r_z[1], r_z[2])
    expected = T * L / (G * SQUARE.torsion_constant)
    assert phi_y == pytest.approx(expected, rel=0.01)
    assert phi_z == pytest.approx(expected, rel=0.01)
    # the twist grows linearly along the beam
    mid = res.state[model.dofs(beam, 0.5)["r_y"]]
    assert np.arctan2(mid[2], mid[1]) == pytest.approx(0.5 * phi_y, rel=1e-3)


def test_solver_raises_solver_error_with_history_when_newton_cannot_converge():
    beam, model = _cantilever(elements=4)
    model.force(beam, "end", (0, 0, -1e4))
    with pytest.raises(af.SolverError) as err:
        af.solve_static(model, load_steps=1, max_iter=1)
    h = err.value.history
    assert len(h) > 0
    assert not any(step["converged"] for step in h)
    assert all(len(step["residuals"]) >= 1 for step in h)
    assert err.value.state is not None and err.value.state.shape == (model.n,)


def test_linear_and_nonlinear_solutions_agree_for_a_tiny_load():
    beam, model = _cantilever(elements=8)
    model.force(beam, "end", (1e-4, 2e-3, -1e-3))
    model.moment(beam, "end", (1e-4, 0.0, 0.0))
    lin = af.solve_linear(model)
    nl = af.solve_static(model, load_steps=1)
    q0 = model.reference_state()
    dl, dn = lin.state - q0, nl.state - q0
    assert np.linalg.norm(dn) > 0.0
    assert np.linalg.norm(dl - dn) <= 1e-4 * np.linalg.norm(dn)


def test_nonlinear_solution_is_in_equilibrium():
    beam, model = _cantilever(elements=8)
    model.force(beam, "end", (0, 50.0, -200.0))
    res = af.solve_static(model, load_steps=4)
    cond = model.condensation()
    r = cond.T.T @ (model.internal(res.state, 1)[1] - model.external_force(res.state))
    assert np.linalg.norm(r) <= 1e-6 * 200.0
    assert res.history and all(h["converged"] for h in res.history)
    # the deflection is large enough to be nonlinear: the tip moves back along x
    assert res.position(beam, "end")[0] < L - 1e-3


def _free_set(model):
    return set(model.condensation().free.tolist())


def test_clamp_fixes_r_r_y_r_z_of_the_node_and_leaves_r_x_free():
    beam, model = _cantilever(elements=3)
    free = _free_set(model)
    d = model.dofs(beam, "start")
    for v in ("r", "r_y", "r_z"):
        assert not free & set(d[v].tolist()), v
    assert set(d["r_x"].tolist()) <= free
    assert len(free) == model.n - 9


def test_fix_all_fixes_all_twelve_coordinates_and_pin_only_r():
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 3, RECT, MAT)
    m1 = af.Model([beam])
    m1.fix_all(beam, "start")
    d = m1.dofs(beam, "start")
    free = _free_set(m1)
    assert len(free) == m1.n - 12
    assert not free & set(np.concatenate(list(d.values())).tolist())
    m2 = af.Model([beam])
    m2.pin(beam, "end")
    d = m2.dofs(beam, "end")
    free = _free_set(m2)
    assert len(free) == m2.n - 3
    assert not free & set(d["r"].tolist())
    for v in ("r_x", "r_y", "r_z"):
        assert set(d[v].tolist()) <= free


def test_fixed_coordinates_keep_their_reference_values_in_the_solution():
    beam, model = _cantilever(elements=4)
    model.force(beam, "end", (0, 0, -10.0))
    res = af.solve_static(model, load_steps=1)
    q0 = model.reference_state()
    d = model.dofs(beam, "start")
    for v in ("r", "r_y", "r_z"):
        np.testing.assert_array_equal(res.state[d[v]], q0[d[v]])
    assert np.abs(res.state[d["r_x"]] - q0[d["r_x"]]).max() > 0.0


def test_prescribed_tip_position_is_reached():
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 8, RECT, MAT)
    model = af.Model([beam])
    model.clamp(beam, "start")
    target = np.array([L, 0.0, -0.01])
    model.prescribe(beam, "end", "r", target)
    res = af.solve_static(model, load_steps=2)
    np.testing.assert_allclose(res.position(beam, "end"), target, atol=1e-14)


def test_connected_collinear_beams_deflect_like_one_beam_of_the_same_length():
    P = 1.0
    one, m1 = _cantilever(elements=20)
    m1.force(one, "end", (0, 0.3 * P, -P))
    tip1 = af.solve_static(m1, load_steps=1).position(one, "end")

    a = af.Beam.straight((0, 0, 0), (0.4 * L, 0, 0), 8, RECT, MAT, name="a")
    b = af.Beam.straight((0.4 * L, 0, 0), (L, 0, 0), 12, RECT, MAT, name="b")
    m2 = af.Model([a, b])
    m2.clamp(a, "start")
    m2.connect(a, "end", b, "start")
    m2.force(b, "end", (0, 0.3 * P, -P))
    res = af.solve_static(m2, load_steps=1)
    tip2 = res.position(b, "end")
    d1, d2 = tip1 - [L, 0, 0], tip2 - [L, 0, 0]
    np.testing.assert_allclose(d2, d1, rtol=0, atol=1e-6 * np.abs(d1).max())
    # the joint coordinates coincide
    da, db = m2.dofs(a, "end"), m2.dofs(b, "start")
    for v in ("r", "r_x", "r_y", "r_z"):
        np.testing.assert_allclose(res.state[da[v]], res.state[db[v]], atol=1e-14)


def test_a_prediction_is_missed_only_when_the_step_reverses_its_direction():
    # the orientation test of a continuation (Allgower & Georg 1990, section 2.1): a step with a positive part along
    # the predicted one continues the path, however far the (overshooting) prediction lies; a reversed one does not
    from ancf_fem.solvers.predictor import Prediction
    z_old = np.zeros(3)
    pred = Prediction(np.array([4.0, 0.0, 0.0]), z_old, np.array([1.0, 0.0, 0.0]), 1.0)
    assert not pred.missed(np.array([0.5, 1.0, 0.0]), z_old)      # farther from the prediction, but along it
    assert pred.missed(np.array([-0.5, 1.0, 0.0]), z_old)         # against it: another branch
    assert pred.missed(np.array([0.0, 1.0, 0.0]), z_old)          # no part along it
