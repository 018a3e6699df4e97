"""Pointwise measures of the structural model (forms/structural.py): the polar section frame and the
exact derivatives of the interior and nodal measures, and the jet arithmetic behind them."""
import numpy as np
import pytest

from forms.jet import Jet
from forms.structural import interior_measures, nodal_measures, section_frame


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def rot(axis, angle):
    K = skew(np.asarray(axis, float) / np.linalg.norm(axis))
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def points(rng, n=7):
    """Random sheared, stretched and curved points X (n, 6, 3) = (r_x, r_y, r_z, r_yx, r_zx, r_xx)."""
    X = np.empty((n, 6, 3))
    for i in range(n):
        R = rot(rng.normal(size=3), rng.uniform(0, np.pi))
        F = np.eye(3) + 0.1 * rng.normal(size=(3, 3))
        X[i, :3] = (R @ F).T
        X[i, 3:] = 0.5 * rng.normal(size=(3, 3))
    return X


def test_jet_derivatives_equal_central_differences():
    rng = np.random.default_rng(0)
    x = rng.uniform(0.5, 2.0, (5, 3))

    def f(seeds):
        a, b, c = seeds
        return (a * b - c / (a + 2.0)).sqrt() * b + 3.0 - c * c

    J = f(Jet.seeds(x))
    h = 1e-5
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        gp, gm = f(Jet.seeds(x + e)), f(Jet.seeds(x - e))
        np.testing.assert_allclose(J.g[:, k], (gp.v - gm.v) / (2 * h), rtol=1e-8)
        np.testing.assert_allclose(J.h[:, k], (gp.g - gm.g) / (2 * h), rtol=1e-7, atol=1e-9)


def test_polar_frame_is_orthonormal_right_handed_and_symmetric_in_r_y_r_z():
    rng = np.random.default_rng(1)
    X = points(rng)
    A = section_frame(X[:, 1], X[:, 2])
    np.testing.assert_allclose(np.swapaxes(A, 1, 2) @ A, np.broadcast_to(np.eye(3), A.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(A), 1.0, atol=1e-14)
    # closest orthonormal pair: the orthogonal factor of the SVD of D = [r_y r_z]
    for i in range(X.shape[0]):
        U, _, Vt = np.linalg.svd(X[i, 1:3].T, full_matrices=False)
        np.testing.assert_allclose(A[i][:, 1:], U @ Vt, atol=1e-13)
    # swapping r_y and r_z (with a sign, to stay right-handed) swaps e_y and e_z
    B = section_frame(X[:, 2], -X[:, 1])
    np.testing.assert_allclose(B[:, :, 1], A[:, :, 2], atol=1e-14)
    np.testing.assert_allclose(B[:, :, 2], -A[:, :, 1], atol=1e-14)
    # an orthonormal pair is its own frame (eqs. 5-7)
    R = rot((1, 2, 3), 0.7)
    np.testing.assert_allclose(section_frame(R[:, 1], R[:, 2]), R, atol=1e-15)


@pytest.mark.parametrize("roll", [0.3, 1.1, 2.0, -2.7])
def test_measures_are_objective_and_turn_with_the_roll_of_the_section_pair(roll):
    rng = np.random.default_rng(2)
    X = points(rng)
    P, N = interior_measures(X, 0).values, nodal_measures(X[:, :3], 0).values
    R = rot(rng.normal(size=3), 2.0)
    np.testing.assert_allclose(interior_measures(X @ R.T, 0).values, P, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(nodal_measures(X[:, :3] @ R.T, 0).values, N, rtol=1e-12, atol=1e-12)
    c, s = np.cos(roll), np.sin(roll)
    Y = X.copy()
    Y[:, 1], Y[:, 2] = c * X[:, 1] + s * X[:, 2], -s * X[:, 1] + c * X[:, 2]
    Y[:, 3], Y[:, 4] = c * X[:, 3] + s * X[:, 4], -s * X[:, 3] + c * X[:, 4]
    Pr, Nr = interior_measures(Y, 0).values, nodal_measures(Y[:, :3], 0).values
    T = np.array([[c, s], [-s, c]])
    np.testing.assert_allclose(Pr[:, [0, 3]], P[:, [0, 3]], rtol=1e-12, atol=1e-12)      # K1 and |r_x|^2
    np.testing.assert_allclose(Pr[:, 1:3], P[:, 1:3] @ T.T, rtol=1e-12, atol=1e-12)      # (K2, K3) turn
    np.testing.assert_allclose(Nr[:, 0], N[:, 0], rtol=1e-12)
    np.testing.assert_allclose(Nr[:, 1:3], N[:, 1:3] @ T.T, rtol=1e-12, atol=1e-12)      # (Γ2, Γ3) turn


def test_measures_are_frame_components_and_tangent_rotation_rate():
    rng = np.random.default_rng(3)
    X = points(rng)
    A = section_frame(X[:, 1], X[:, 2])
    h = 1e-6
    dA = (section_frame(X[:, 1] + h * X[:, 3], X[:, 2] + h * X[:, 4])
          - section_frame(X[:, 1] - h * X[:, 3], X[:, 2] - h * X[:, 4])) / (2 * h)
    W = np.swapaxes(A, 1, 2) @ dA
    kappa = np.cross(X[:, 0], X[:, 5]) / np.sum(X[:, 0] ** 2, -1)[:, None]
    m = interior_measures(X, 0).values
    np.testing.assert_allclose(m[:, 0], W[:, 2, 1], atol=1e-8)                            # K1 = e_z . e_y'
    np.testing.assert_allclose(m[:, 1], np.einsum("ni,ni->n", kappa, A[:, :, 1]), atol=1e-13)
    np.testing.assert_allclose(m[:, 2], np.einsum("ni,ni->n", kappa, A[:, :, 2]), atol=1e-13)
    n = nodal_measures(X[:, :3], 0).values
    np.testing.assert_allclose(n[:, :3], np.einsum("nji,nj->ni", A, X[:, 0]), atol=1e-13)  # Γ = Aᵀ r_x


@pytest.mark.parametrize("kind", ["interior", "nodal"])
def test_measure_gradients_and_hessians_equal_central_differences(kind):
    rng = np.random.default_rng(4)
    X = points(rng, 4)
    if kind == "nodal":
        X = X[:, :3].copy()
    f = interior_measures if kind == "interior" else nodal_measures
    P = f(X, 2)
    nm = P.values.shape[1]
    G = P.gradient()
    c = rng.normal(size=(X.shape[0], nm))
    H = P.hessian(c)
    h = 1e-6
    for v in range(X.shape[1]):
        for k in range(3):
            d = np.zeros_like(X)
            d[:, v, k] = h
            Pp, Pm = f(X + d, 2), f(X - d, 2)
            np.testing.assert_allclose(G[:, :, v, k], (Pp.values - Pm.values) / (2 * h), rtol=1e-6, atol=1e-7)
            fd = np.einsum("nm,nmwj->nwj", c, Pp.gradient() - Pm.gradient()) / (2 * h)
            np.testing.assert_allclose(H[:, v, k], fd, rtol=1e-6, atol=1e-6)


def test_degenerate_section_is_refused():
    X = np.zeros((1, 3, 3))
    X[0, 0] = (1, 0, 0)
    X[0, 1] = X[0, 2] = (0, 1, 0)
    with pytest.raises(ValueError, match="degenerate section"):
        nodal_measures(X)
