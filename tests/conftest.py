"""Fixtures shared by the test files: a rigid motion of any state, and the central-difference checks of the
tangent stiffness and of the load Jacobian (the form-level tests of every energy and load)."""
import numpy as np
import pytest


def _rigid_motion(q: np.ndarray, R: np.ndarray, c, nvec: int) -> np.ndarray:
    v = np.asarray(q, dtype=float).reshape(-1, nvec, 3) @ np.asarray(R).T
    v[:, 0] += c
    return v.reshape(-1)


def _tangent_error(model, q: np.ndarray, columns, h: float = 1e-7) -> tuple[np.ndarray, float]:
    K = model.tangent_stiffness(q).toarray()
    worst = 0.0
    for i in columns:
        dq = np.zeros(model.n)
        dq[i] = h
        fd = (model.internal(q + dq, 1)[1] - model.internal(q - dq, 1)[1]) / (2 * h)
        worst = max(worst, float(np.abs(fd - K[:, i]).max()))
    return K, worst / np.abs(K).max()


def _load_jacobian(model, q: np.ndarray, h: float = 1e-7) -> tuple[np.ndarray, np.ndarray]:
    _, J = model.external_force(q, jacobian=True)
    fd = np.stack([(model.external_force(q + h * e) - model.external_force(q - h * e)) / (2 * h)
                   for e in np.eye(model.n)], axis=1)
    return J.toarray(), fd


@pytest.fixture
def rigid_motion():
    """``rigid_motion(q, R, c, nvec)``: every nodal vector of q (``nvec`` per node, the position r first) turned
    by R, the positions moved by c."""
    return _rigid_motion


@pytest.fixture
def tangent_error():
    """``tangent_error(model, q, columns)`` -> (K dense, the largest difference between the columns of K and
    the central differences (h = 1e-7) of the elastic force, relative to max |K|)."""
    return _tangent_error


@pytest.fixture
def load_jacobian():
    """``load_jacobian(model, q)`` -> (dQ_ext/dq dense, its central differences (h = 1e-7), every column)."""
    return _load_jacobian
