"""Tests of the cross-section triad, Frenet frame, shear and torsion measures."""
import numpy as np
import pytest

from ancf_fem.post import kinematics as kin
from ancf_fem.fe.rotations import from_axis_angle, random_rotation


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(35)


# ---- helix r(s) = (a cos(s/c), a sin(s/c), b s/c), c = sqrt(a² + b²), s the arc length ----

def _helix_derivatives(a: float, b: float, s: np.ndarray):
    """Exact d/ds, d²/ds², d³/ds³ of the arc-length helix, each (len(s), 3)."""
    c = np.hypot(a, b)
    u = s / c
    z = np.zeros_like(s)
    d1 = np.stack([-a * np.sin(u), a * np.cos(u), b + z], -1) / c
    d2 = np.stack([-a * np.cos(u), -a * np.sin(u), z], -1) / c**2
    d3 = np.stack([a * np.sin(u), -a * np.cos(u), z], -1) / c**3
    return d1, d2, d3


@pytest.mark.parametrize("a, b", [(2.0, 0.5), (0.3, 1.7), (1.0, -0.8)])
def test_helix_frenet_curvature_and_torsion(a, b):
    s = np.linspace(-3.0, 5.0, 9)
    c2 = a * a + b * b
    f = kin.frenet_frame(*_helix_derivatives(a, b, s))
    np.testing.assert_allclose(f.curvature, a / c2, rtol=1e-13)
    np.testing.assert_allclose(f.torsion, b / c2, rtol=1e-13)
    # The principal normal of a helix points to its axis.
    u = s / np.sqrt(c2)
    np.testing.assert_allclose(f.n, np.stack([-np.cos(u), -np.sin(u), 0 * u], -1), atol=1e-14)


def test_helix_frenet_is_independent_of_parametrization():
    a, b = 1.5, 0.7
    x = np.linspace(0.1, 2.0, 7)
    # s = p(x), a non-unit, non-uniform parametrization.
    p, p1, p2, p3 = 2 * x + 0.3 * x**3, 2 + 0.9 * x**2, 1.8 * x, 1.8 + 0 * x
    d1, d2, d3 = _helix_derivatives(a, b, p)
    r_x = d1 * p1[:, None]
    r_xx = d2 * p1[:, None] ** 2 + d1 * p2[:, None]
    r_xxx = d3 * p1[:, None] ** 3 + 3 * d2 * (p1 * p2)[:, None] + d1 * p3[:, None]
    f = kin.frenet_frame(r_x, r_xx, r_xxx)
    g = kin.frenet_frame(d1, d2, d3)
    c2 = a * a + b * b
    np.testing.assert_allclose(f.curvature, a / c2, rtol=1e-12)
    np.testing.assert_allclose(f.torsion, b / c2, rtol=1e-12)
    for u, v in zip(f[:3], g[:3]):
        np.testing.assert_allclose(u, v, atol=1e-13)


def test_frenet_frame_is_right_handed_orthonormal():
    f = kin.frenet_frame([1.0, 0.2, -0.3], [0.4, 2.0, 1.0], [0.1, -0.5, 0.3])
    A = np.stack([f.t, f.n, f.b], -1)
    np.testing.assert_allclose(A.T @ A, np.eye(3), atol=1e-14)
    assert np.linalg.det(A) == pytest.approx(1.0)


def test_frenet_straight_line_gives_nan_normal_and_zero_curvature():
    r_x = np.array([[1.0, 2.0, 3.0], [1.0, 0.0, 0.0]])
    r_xx = np.array([[2.0, 4.0, 6.0], [0.0, 0.0, 0.0]])  # parallel to r_x, or zero
    f = kin.frenet_frame(r_x, r_xx, np.ones((2, 3)))
    np.testing.assert_array_equal(f.curvature, [0.0, 0.0])
    assert np.isnan(f.n).all() and np.isnan(f.b).all() and np.isnan(f.torsion).all()
    np.testing.assert_allclose(f.t[1], [1.0, 0.0, 0.0])


def test_frenet_plane_curve_has_zero_torsion():
    f = kin.frenet_frame([1.0, 1.0, 0.0], [0.0, 3.0, 0.0], [5.0, -1.0, 0.0])
    assert f.torsion == 0.0
    np.testing.assert_allclose(f.b, [0.0, 0.0, 1.0])


# ---- rigid motion ----

def test_rigid_rotation_has_no_shear_no_torsion_and_h_zero(rng):
    R = random_rotation(rng, 20)
    r_x, r_y, r_z = R[..., 0], R[..., 1], R[..., 2]
    np.testing.assert_allclose(kin.section_h(r_y, r_z), 0.0, atol=1e-15)
    np.testing.assert_allclose(kin.shear_measure(r_x, r_y, r_z), 1.0, atol=1e-14)
    beta_y, beta_z = kin.shear_angles(r_x, r_y, r_z)
    np.testing.assert_allclose(beta_y, 0.0, atol=1e-14)
    np.testing.assert_allclose(beta_z, 0.0, atol=1e-14)
    np.testing.assert_allclose(kin.torsion_angle(r_y, r_z, r_y, r_z), 0.0, atol=1e-15)


def test_rigid_rotation_section_triad_equals_rotation_columns(rng):
    R = random_rotation(rng, (4, 5))
    t_s, n_s, b_s = kin.section_triad(R[..., 1], R[..., 2])
    np.testing.assert_allclose(np.stack([t_s, n_s, b_s], -1), R, atol=1e-14)


def test_section_triad_is_orthonormal_for_stretched_sheared_section(rng):
    r_y, r_z = rng.standard_normal((2, 30, 3))
    t_s, n_s, b_s = kin.section_triad(r_y, r_z)
    A = np.stack([t_s, n_s, b_s], -1)
    np.testing.assert_allclose(np.swapaxes(A, -1, -2) @ A, np.broadcast_to(np.eye(3), A.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(A), 1.0, atol=1e-14)
    np.testing.assert_allclose(np.cross(r_y, n_s), 0.0, atol=1e-14)  # n_s along r_y (eq. 5)


def test_section_h_is_projection_ratio():
    assert kin.section_h([2.0, 0.0, 0.0], [3.0, 1.0, 0.0]) == pytest.approx(6.0 / 4.0)


# ---- shear ----

@pytest.mark.parametrize("gamma", [0.1, -0.3, 0.7])
def test_r_x_tilted_toward_r_z_gives_positive_beta_y(gamma):
    r_x = [np.cos(gamma), 0.0, np.sin(gamma)]
    beta_y, beta_z = kin.shear_angles(r_x, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    assert beta_y == pytest.approx(gamma, abs=1e-14)
    assert beta_z == pytest.approx(0.0, abs=1e-14)
    assert kin.shear_measure(r_x, [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]) == pytest.approx(np.cos(gamma))


@pytest.mark.parametrize("gamma", [0.2, -0.5])
def test_r_x_tilted_toward_r_y_gives_negative_beta_z(gamma):
    r_x = 3.0 * np.array([np.cos(gamma), np.sin(gamma), 0.0])  # length does not matter
    beta_y, beta_z = kin.shear_angles(r_x, [0.0, 2.0, 0.0], [0.0, 0.0, 0.5])
    assert beta_z == pytest.approx(-gamma, abs=1e-14)
    assert beta_y == pytest.approx(0.0, abs=1e-14)


def test_shear_angles_are_rotation_invariant(rng):
    r_x, r_y, r_z = rng.standard_normal((3, 10, 3))
    Q = random_rotation(rng)
    for u, v in zip(kin.shear_angles(r_x, r_y, r_z), kin.shear_angles(r_x @ Q.T, r_y @ Q.T, r_z @ Q.T)):
        np.testing.assert_allclose(u, v, atol=1e-13)


# ---- torsion angle and rates ----

@pytest.mark.parametrize("alpha", [0.3, -1.2, 2.9, -3.0])
def test_torsion_angle_of_section_rotated_about_its_normal(rng, alpha):
    R = random_rotation(rng)
    # Stretch / shear the reference section; r_z ⟂ r_y is not required.
    r_yA, r_zA = 1.3 * R[:, 1], 0.4 * R[:, 2] + 0.2 * R[:, 1]
    Q = from_axis_angle(R[:, 0], alpha)  # about t_sA
    beta = kin.torsion_angle(Q @ r_yA, Q @ r_zA, r_yA, r_zA)
    assert beta == pytest.approx(alpha, abs=1e-13)


def test_twisted_section_curvature_vector_is_pure_twist():
    w = 0.7
    x = np.linspace(0.0, 4.0, 6)
    c, s, o = np.cos(w * x), np.sin(w * x), 0 * x
    r_y, r_z = np.stack([o, c, s], -1), np.stack([o, -s, c], -1)
    r_yx, r_zx = w * np.stack([o, -s, c], -1), w * np.stack([o, -c, -s], -1)
    k = kin.curvature_vector(r_y, r_z, r_yx, r_zx)
    np.testing.assert_allclose(k, np.broadcast_to([w, 0.0, 0.0], k.shape), atol=1e-14)
    np.testing.assert_allclose(kin.torsion_rate(r_y, r_z, r_yx, r_zx), w, atol=1e-14)
    np.testing.assert_allclose(kin.torsion_angle(r_y, r_z, r_y[0], r_z[0]), w * x, atol=1e-14)


def test_ring_bent_about_b_s_has_k3_equal_inverse_radius():
    R = 2.5
    x = np.linspace(0.0, 6.0, 5)
    c, s, o = np.cos(x / R), np.sin(x / R), 0 * x
    # Ring in the x-y plane: t_s = (c, s, 0), n_s = (−s, c, 0), b_s = e3.
    r_y, r_z = np.stack([-s, c, o], -1), np.stack([o, o, o + 1], -1)
    r_yx, r_zx = np.stack([-c, -s, o], -1) / R, np.zeros_like(r_z)
    k = kin.curvature_vector(r_y, r_z, r_yx, r_zx)
    np.testing.assert_allclose(k, np.broadcast_to([0.0, 0.0, 1.0 / R], k.shape), atol=1e-14)


def _poly_field(rng, x):
    """Quadratic-in-x r_y, r_z (stretched, sheared, twisted, bent) and their x-derivatives."""
    cy, cz = rng.standard_normal((2, 3, 3))
    cy[0] += [0.0, 2.0, 0.0]
    cz[0] += [0.0, 0.0, 2.0]
    powers = np.stack([np.ones_like(x), x, x**2], -1)
    dpowers = np.stack([0 * x, 1 + 0 * x, 2 * x], -1)
    return powers @ cy, powers @ cz, dpowers @ cy, dpowers @ cz


def test_curvature_vector_matches_finite_differences_of_triad():
    x = np.linspace(-0.4, 0.4, 5)
    d = 1e-5
    field = lambda xx: _poly_field(np.random.default_rng(7), xx)  # noqa: E731 (same field each call)
    r_y, r_z, r_yx, r_zx = field(x)
    A = lambda xx: np.stack(kin.section_triad(*field(xx)[:2]), -1)  # noqa: E731
    dA = (A(x + d) - A(x - d)) / (2 * d)
    K = np.swapaxes(A(x), -1, -2) @ dA
    k_fd = np.stack([K[..., 2, 1], K[..., 0, 2], K[..., 1, 0]], -1)
    np.testing.assert_allclose(kin.curvature_vector(r_y, r_z, r_yx, r_zx), k_fd, atol=1e-8)


def test_torsion_rate_is_derivative_of_torsion_angle():
    x0, d = 0.2, 1e-5
    f = lambda xx: _poly_field(np.random.default_rng(11), np.asarray(xx))  # noqa: E731
    r_yA, r_zA = f(x0)[:2]
    rate_fd = (kin.torsion_angle(*f(x0 + d)[:2], r_yA, r_zA) - kin.torsion_angle(*f(x0 - d)[:2], r_yA, r_zA)) / (2 * d)
    assert kin.torsion_rate(*f(x0)) == pytest.approx(rate_fd, abs=1e-8)


# ---- validation ----

def test_degenerate_sections_raise():
    with pytest.raises(ValueError, match="r_y must be a non-zero"):
        kin.section_triad([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="parallel"):
        kin.section_triad([0.0, 1.0, 0.0], [0.0, -2.0, 0.0])
    with pytest.raises(ValueError, match="r_x must be a non-zero"):
        kin.shear_measure([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])


def test_non_finite_input_raises_naming_argument():
    with pytest.raises(ValueError, match="r_z must be finite, got nan"):
        kin.section_triad([0.0, 1.0, 0.0], [0.0, np.nan, 1.0])
    with pytest.raises(ValueError, match="r_xxx must be finite, got inf"):
        kin.frenet_frame([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [np.inf, 0.0, 0.0])
    with pytest.raises(ValueError, match="r_zx must be finite"):
        kin.curvature_vector([0, 1, 0], [0, 0, 1], [0, 0, 0], [0, 0, np.nan])
