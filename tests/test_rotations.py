"""Tests of the rotation parametrizations and the section-8 vector ϑ."""
import numpy as np
import pytest

from ancf_fem.fe import rotations as rot

RNG_SEED = 20000


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(RNG_SEED)


def _is_rotation(R: np.ndarray, tol: float = 1e-12) -> bool:
    eye = np.eye(3)
    ortho = np.abs(np.swapaxes(R, -1, -2) @ R - eye).max() < tol
    return bool(ortho and np.all(np.abs(np.linalg.det(R) - 1.0) < tol))


def _near_half_turns(rng: np.random.Generator, n: int = 50) -> np.ndarray:
    axes = rng.standard_normal((n, 3))
    angles = np.pi - np.logspace(-14, -2, n)
    angles[0] = np.pi
    return rot.from_axis_angle(axes, angles)


def _near_identity(rng: np.random.Generator, n: int = 50) -> np.ndarray:
    axes = rng.standard_normal((n, 3))
    angles = np.logspace(-16, -2, n)
    angles[0] = 0.0
    return rot.from_axis_angle(axes, angles)


def test_random_rotation_is_proper_orthogonal_and_batched(rng):
    R = rot.random_rotation(rng, (4, 5))
    assert R.shape == (4, 5, 3, 3)
    assert _is_rotation(R)


def test_euler_parameters_round_trip_random(rng):
    q = rng.standard_normal((200, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    R = rot.from_euler_parameters(q)
    assert _is_rotation(R)
    np.testing.assert_allclose(rot.to_euler_parameters(R), q, atol=1e-12)


def test_euler_parameters_are_normalized_inside():
    q = np.array([2.0, 0.0, 0.0, 2.0])
    R = rot.from_euler_parameters(q)
    np.testing.assert_allclose(R, rot.from_axis_angle([0, 0, 1], np.pi / 2), atol=1e-15)


def test_to_euler_parameters_has_nonnegative_theta0(rng):
    q = rot.to_euler_parameters(rot.random_rotation(rng, 300))
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)


def test_euler_parameters_round_trip_near_zero_and_pi(rng):
    for R in (_near_identity(rng), _near_half_turns(rng)):
        np.testing.assert_allclose(rot.from_euler_parameters(rot.to_euler_parameters(R)), R, atol=1e-12)


def test_rotation_vector_round_trip_random(rng):
    axes = rng.standard_normal((200, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angles = rng.uniform(0.0, np.pi - 1e-3, 200)
    p = axes * angles[:, None]
    np.testing.assert_allclose(rot.to_rotation_vector(rot.from_rotation_vector(p)), p, atol=1e-12)


def test_rotation_vector_exact_at_zero_angle():
    np.testing.assert_array_equal(rot.from_rotation_vector(np.zeros(3)), np.eye(3))
    np.testing.assert_array_equal(rot.to_rotation_vector(np.eye(3)), np.zeros(3))


def test_rotation_vector_round_trip_near_zero():
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    for angle in [1e-300, 1e-12, 1e-8, 1e-5, 1e-4, 2e-4, 1e-2]:
        p = axis * angle
        np.testing.assert_allclose(rot.to_rotation_vector(rot.from_rotation_vector(p)), p, rtol=1e-12, atol=0)


def test_rotation_vector_near_pi_gives_angle_and_axis(rng):
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    for eps in [0.0, 1e-12, 1e-8, 1e-4]:
        p = rot.to_rotation_vector(rot.from_axis_angle(axis, np.pi - eps))
        phi = np.linalg.norm(p)
        assert phi == pytest.approx(np.pi - eps, abs=1e-12)
        # At exactly π the axis sign is arbitrary.
        assert abs(np.dot(p / phi, axis)) == pytest.approx(1.0, abs=1e-12)
    R = _near_half_turns(rng)
    np.testing.assert_allclose(rot.from_rotation_vector(rot.to_rotation_vector(R)), R, atol=1e-12)
    exact = np.diag([-1.0, 1.0, -1.0])  # θ0 = 0 exactly
    np.testing.assert_allclose(np.abs(rot.to_rotation_vector(exact)), [0.0, np.pi, 0.0], atol=1e-15)


def test_rodrigues_round_trip_random(rng):
    g = rng.standard_normal((200, 3))
    np.testing.assert_allclose(rot.to_rodrigues(rot.from_rodrigues(g)), g, rtol=1e-12, atol=1e-12)


def test_rodrigues_is_axis_times_tan_half_angle():
    axis = np.array([0.0, 0.6, 0.8])
    angle = 1.1
    np.testing.assert_allclose(
        rot.from_rodrigues(axis * np.tan(angle / 2)), rot.from_axis_angle(axis, angle), atol=1e-15
    )


def test_rodrigues_round_trip_near_zero_and_pi(rng):
    for R in (_near_identity(rng), _near_half_turns(rng)[1:]):
        np.testing.assert_allclose(rot.from_rodrigues(rot.to_rodrigues(R)), R, atol=1e-12)


def test_rodrigues_of_half_turn_raises():
    with pytest.raises(ValueError, match="half-turn"):
        rot.to_rodrigues(np.diag([1.0, -1.0, -1.0]))


def test_axis_angle_right_hand_rule():
    R = rot.from_axis_angle([0.0, 0.0, 5.0], np.pi / 2)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


def test_axis_angle_broadcasts():
    R = rot.from_axis_angle([1.0, 0.0, 0.0], np.linspace(0, 1, 7))
    assert R.shape == (7, 3, 3)


def test_vartheta_equals_four_theta0_theta_for_random_rotations(rng):
    R = rot.random_rotation(rng, 200)
    q = rot.to_euler_parameters(R)
    np.testing.assert_allclose(rot.vartheta(R), 4.0 * q[:, :1] * q[:, 1:], atol=1e-12)


def test_vartheta_equals_two_axis_sin_angle_for_random_rotations(rng):
    axes = rng.standard_normal((200, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angles = rng.uniform(-np.pi, np.pi, 200)
    R = rot.from_axis_angle(axes, angles)
    np.testing.assert_allclose(rot.vartheta(R), 2.0 * axes * np.sin(angles)[:, None], atol=1e-12)


def test_vartheta_equals_rodrigues_formula_for_random_rotations(rng):
    g = rng.standard_normal((200, 3)) * 2.0
    R = rot.from_rodrigues(g)
    expected = 4.0 * g / (1.0 + np.sum(g * g, axis=-1))[:, None]
    np.testing.assert_allclose(rot.vartheta(R), expected, atol=1e-12)


def test_vartheta_uses_gradient_columns():
    F = np.arange(9.0).reshape(3, 3)  # columns r_x, r_y, r_z
    # ϑ_x = ∂r3/∂y − ∂r2/∂z = F[2,1] − F[1,2], etc.
    np.testing.assert_array_equal(rot.vartheta(F), [7.0 - 5.0, 2.0 - 6.0, 3.0 - 1.0])


def test_slopes_from_rotation_are_columns(rng):
    R = rot.random_rotation(rng, 3)
    r_x, r_y, r_z = rot.slopes_from_rotation(R)
    np.testing.assert_array_equal(np.stack([r_x, r_y, r_z], -1), R)


@pytest.mark.parametrize(
    "func, name, bad",
    [
        (rot.from_euler_parameters, "theta", [1.0, np.nan, 0.0, 0.0]),
        (rot.from_rodrigues, "gamma", [np.inf, 0.0, 0.0]),
        (rot.from_rotation_vector, "phi_vec", [0.0, 0.0, -np.inf]),
        (rot.to_euler_parameters, "R", np.full((3, 3), np.nan)),
        (rot.to_rotation_vector, "R", np.full((3, 3), np.nan)),
        (rot.vartheta, "F", np.full((3, 3), np.inf)),
        (rot.slopes_from_rotation, "R", np.full((3, 3), np.nan)),
    ],
)
def test_non_finite_input_raises_naming_argument_and_value(func, name, bad):
    with pytest.raises(ValueError, match=rf"{name} must be finite, got (nan|inf|-inf)"):
        func(bad)


def test_non_finite_angle_raises():
    with pytest.raises(ValueError, match="angle must be finite, got nan"):
        rot.from_axis_angle([1.0, 0.0, 0.0], np.nan)


def test_zero_euler_parameters_raise():
    with pytest.raises(ValueError, match="non-zero"):
        rot.from_euler_parameters(np.zeros(4))
    with pytest.raises(ValueError, match="non-zero"):
        rot.from_axis_angle(np.zeros(3), 1.0)


def test_wrong_shape_raises():
    with pytest.raises(ValueError, match=r"theta must have shape \(\.\.\., 4\)"):
        rot.from_euler_parameters(np.ones(3))
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\)"):
        rot.to_euler_parameters(np.ones(3))
