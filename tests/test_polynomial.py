"""Tests of the polynomial view of eq. 1 (n = 7): exact conversion between coefficients and nodal coordinates, the
Fig. 7 listings, agreement with the element's field and the coefficients of a rigid motion."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.post.polynomial import (beam_coefficients, coefficients_from_nodal, evaluate_polynomial,
                                 nodal_from_coefficients, nodal_map, polynomial_triad)
from ancf_fem.fe.rotations import from_axis_angle

DEGREE = np.array([0, 1, 0, 0, 1, 1, 2, 3])          # power of x in each term of eq. 1
FIGURE7 = {
    "7a": ([1, 1, 0, 0, 0, 0, -0.27, 0.018], [1, 1, 0, 0, 0, 0, -0.04, -0.004], [0, 1, 0, 0, 0, 0, -0.11, 0.004]),
    # a2 read with one zero restored among the section terms (the listing has seven entries)
    "7b": ([1, -3, 0, 0, 0, 0, 0.77, 0.048], [1, -2, 0, 0, 0, 0, -0.02, 0.018], [0, 1, 0, 0, 0, 0, -0.13, 0.002]),
}


def random_elements(rng, m=500):
    """Element lengths (m,) over three decades, both signs, and nodal coordinates (m, 24) of matching scale."""
    l = rng.choice([-1.0, 1.0], m) * 10.0 ** rng.uniform(-1.5, 1.5, m)
    v = rng.standard_normal((m, 2, 4, 3))
    v[:, :, 0] *= np.abs(l)[:, None, None]            # positions scale with the length, gradients are O(1)
    return v.reshape(m, 24), l


def test_nodal_to_coefficients_to_nodal_round_trip_is_exact():
    rng = np.random.default_rng(11)
    e, l = random_elements(rng)
    back = nodal_from_coefficients(*coefficients_from_nodal(e, l), l)
    scale = np.abs(e).max(axis=1, keepdims=True)
    assert (np.abs(back - e) / scale).max() <= 1e-14


def test_coefficients_to_nodal_to_coefficients_round_trip_is_exact():
    rng = np.random.default_rng(12)
    m = 500
    l = rng.choice([-1.0, 1.0], m) * 10.0 ** rng.uniform(-1.5, 1.5, m)
    # term k contributes C_k x^deg_k of order one over the element
    scaled = rng.standard_normal((m, 8, 3))
    C = scaled / np.abs(l)[:, None, None] ** DEGREE[None, :, None]
    back = np.stack(coefficients_from_nodal(nodal_from_coefficients(C[..., 0], C[..., 1], C[..., 2], l), l), -1)
    err = np.abs(back - C) * np.abs(l)[:, None, None] ** DEGREE[None, :, None]
    assert err.max() <= 1e-14 * np.abs(scaled).max()


def test_closed_forms_equal_the_solve_of_the_nodal_map():
    rng = np.random.default_rng(13)
    e, l = random_elements(rng, 20)
    for ei, li in zip(e, l):
        C = np.linalg.solve(nodal_map(li), ei.reshape(8, 3))
        closed = np.stack(coefficients_from_nodal(ei, li), -1)
        assert np.abs(closed - C).max() <= 1e-12 * np.abs(C).max()
        assert np.abs(nodal_map(li) @ closed - ei.reshape(8, 3)).max() <= 1e-13 * np.abs(ei).max()


@pytest.mark.parametrize("name", sorted(FIGURE7))
def test_figure7_listings_round_trip_to_round_off(name):
    a, b, c = (np.array(v, dtype=float) for v in FIGURE7[name])
    e = nodal_from_coefficients(a, b, c, 1.0)
    nodes = e.reshape(2, 4, 3)
    assert np.array_equal(nodes[:, 2:], np.zeros((2, 2, 3)))           # centre line only: r_y = r_z = 0
    assert np.allclose(nodes[0, 0], [a[0], b[0], c[0]]) and np.allclose(nodes[0, 1], [a[1], b[1], c[1]])
    for given, back in zip((a, b, c), coefficients_from_nodal(e, 1.0)):
        assert np.abs(back - given).max() <= 1e-14


def test_figure7a_end_point_and_slope():
    e = nodal_from_coefficients(*FIGURE7["7a"], 1.0).reshape(8, 3)
    assert np.allclose(e[4], [1.748, 1.956, 0.894], atol=1e-15)        # r(l) = a0 + a1 + a6 + a7
    assert np.allclose(e[5], [0.514, 0.908, 0.792], atol=1e-15)        # r_x(l) = a1 + 2 a6 + 3 a7


def test_eq1_beyond_the_cubic_element_is_refused():
    with pytest.raises(ValueError, match="8 entries"):
        nodal_from_coefficients(np.zeros(9), np.zeros(9), np.zeros(9), 1.0)


def curved_model_state(rng):
    beam = af.Beam.helix((0, 0, 0), 0.4, 0.3, 0.8, 5, af.Rectangle(0.03, 0.02), af.Material(E=1e7, nu=0.3, rho=1e3),
                         nodes=[0.0, 0.15, 0.35, 0.6, 0.8, 1.0])
    model = af.Model([beam])
    q = model.reference_state() + 0.05 * rng.standard_normal(model.n)
    return model, beam, q


def test_evaluate_polynomial_equals_the_element_field():
    rng = np.random.default_rng(14)
    model, beam, q = curved_model_state(rng)
    a, b, c = beam_coefficients(model, q, beam)
    s = rng.uniform(0.0, beam.length, 200)
    e, xi, l = beam.locate(s)
    y, z = rng.uniform(-0.01, 0.01, (2, s.size))
    f = evaluate_polynomial(a[e], b[e], c[e], xi * l, y, z)
    qb = model.beam_state(q, beam)
    g0, g1 = beam.field(qb, s, 0), beam.field(qb, s, 1)
    scale = np.abs(q).max()
    assert np.abs(f.r - (g0["r"] + y[:, None] * g0["r_y"] + z[:, None] * g0["r_z"])).max() <= 1e-14 * scale
    assert np.abs(f.r_x - (g1["r"] + y[:, None] * g1["r_y"] + z[:, None] * g1["r_z"])).max() <= 1e-13 * scale
    assert np.abs(f.r_y - g0["r_y"]).max() <= 1e-14 * scale
    assert np.abs(f.r_z - g0["r_z"]).max() <= 1e-14 * scale
    for k in (0, 40, 199):                                             # and the model's own material point
        assert np.allclose(f.r[k], model.position(q, beam, s[k], y[k], z[k]), rtol=0, atol=1e-14 * scale)


def test_coefficients_of_a_rigid_rotation_are_the_rotated_axes():
    rng = np.random.default_rng(15)
    beam = af.Beam.straight((0, 0, 0), (2.0, 0, 0), 4, af.Rectangle(0.03, 0.02), af.Material(E=1e7, nu=0.3, rho=1e3))
    model = af.Model([beam])
    R = from_axis_angle(rng.standard_normal(3), 2.1)
    q, _ = af.rigid_state(model, position=(0.3, -1.0, 2.0), rotation=R)
    a, b, c = beam_coefficients(model, q, beam)
    C = np.stack([a, b, c], -1)                                        # (n_elem, 8, 3)
    starts = np.array([model.position(q, beam, s) for s in beam.s_nodes[:-1]])
    assert np.allclose(C[:, 0], starts, atol=1e-14)
    for k in (1, 2, 3):                                                # a1, a2, a3 (with b, c): r_x, r_y, r_z = R e_k
        assert np.abs(C[:, k] - R[:, k - 1]).max() <= 1e-14
    assert np.abs(C[:, 4:]).max() <= 1e-14                             # no xy, xz, x^2, x^3 terms
    t_s, n_s, b_s = polynomial_triad(a[:, None, :], b[:, None, :], c[:, None, :], rng.uniform(0, 0.5, (4, 7)))
    for v, col in zip((t_s, n_s, b_s), R.T):
        assert np.abs(v - col).max() <= 1e-14


def test_quintic_polynomial_view_round_trips_and_equals_the_element_field():
    # the quintic member: eq. 1 with n = 9 plus the x^2, x^3 section terms of its cubic section gradients
    from ancf_fem.post.polynomial import (QUINTIC_TERMS, beam_coefficients as coefficients, evaluate_quintic,
                                     quintic_coefficients_from_nodal, quintic_nodal_from_coefficients)
    rng = np.random.default_rng(11)
    e, l = rng.standard_normal((6, 42)), rng.uniform(0.05, 5.0, 6)
    C = quintic_coefficients_from_nodal(e, l)
    assert C.shape == (6, len(QUINTIC_TERMS), 3)
    assert np.abs(quintic_nodal_from_coefficients(C, l) - e).max() < 1e-12
    mat = af.Material(E=1e9, nu=0.3, rho=1000.0)
    beam = af.Beam.arc((0, 0, 0), 1.0, 0.0, 1.0, 3, af.Rectangle(width=0.02, height=0.01), mat, order=5)
    model = af.Model([beam])
    q = model.reference_state() + 1e-2 * rng.standard_normal(model.n)
    C = np.stack(coefficients(model, q, beam), axis=-1)
    s = rng.uniform(0, beam.length, 9)
    el, xi, le = beam.locate(s)
    f = evaluate_quintic(C[el], xi * le, 0.003, -0.002)
    f0, f1 = (beam.field(model.beam_state(q, beam), s, k) for k in (0, 1))
    assert np.abs(f.r - (f0["r"] + 0.003 * f0["r_y"] - 0.002 * f0["r_z"])).max() < 1e-13
    assert np.abs(f.r_x - (f1["r"] + 0.003 * f1["r_y"] - 0.002 * f1["r_z"])).max() < 1e-12
    assert np.abs(f.r_z - f0["r_z"]).max() < 1e-13
