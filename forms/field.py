"""Pointwise kinematics shared by the forms: the field's gradient at a section point and the
reference section frame (paper eqs. 3-7)."""
from __future__ import annotations

import numpy as np


def position(u, y: float, z: float) -> np.ndarray:
    """r(x, y, z) = r0 + y r_y + z r_z (eq. 3) of a field or basis function u with value [r0 | r_y | r_z];
    shape (3, ...)."""
    return u[:, 0] + y * u[:, 1] + z * u[:, 2]


def gradient(u, y: float, z: float) -> np.ndarray:
    """J = dr/d(x, y, z) at section point (y, z), shape (3, 3, ...): columns r0' + y r_y' + z r_z', r_y, r_z."""
    du = u.grad[:, :, 0]
    return np.stack([du[:, 0] + y * du[:, 1] + z * du[:, 2], u[:, 1], u[:, 2]], axis=1)


def section_triad(r_y: np.ndarray, r_z: np.ndarray) -> np.ndarray:
    """Gram-Schmidt section triad A = [t_s | n_s | b_s] (eqs. 5-7) from r_y, r_z of shape (3, ...);
    returns (3, 3, ...)."""
    n = r_y / np.linalg.norm(r_y, axis=0)
    b = r_z - np.sum(r_z * n, axis=0) * n
    b = b / np.linalg.norm(b, axis=0)
    t = np.cross(n, b, axis=0)
    return np.stack([t, n, b], axis=1)


def inverse3(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse and determinant of 3x3 matrices stored as (3, 3, ...)."""
    Jm = np.moveaxis(J, (0, 1), (-2, -1))
    det = np.linalg.det(Jm)
    return np.moveaxis(np.linalg.inv(Jm), (-2, -1), (0, 1)), det
