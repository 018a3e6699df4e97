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


def _vectors(name: str, a) -> np.ndarray:
    """``a`` as a float array of 3-vectors (..., 3); a ValueError naming it where it is not one or not finite."""
    a = np.asarray(a, dtype=float)
    if a.shape[-1:] != (3,):
        raise ValueError(f"{name} must have shape (..., 3), got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {a[~np.isfinite(a)][0]}")
    return a


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("...i,...i->...", a, b)


# r_z counts as parallel to r_y when its part normal to r_y is below this fraction of |r_z| (round-off of a
# unit-size difference, far below any section a beam can have).
PARALLEL_TOL = 1e-12


def gram_schmidt(r_y, r_z) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """n_s = r_y/|r_y|, b_s = w/|w| with w = r_z - h r_y, h = r_z.r_y / r_y.r_y (eqs. 5-6), and |r_y|, w, |w|;
    vectors (..., 3). A ValueError naming the vector where r_y, r_z are not finite 3-vectors, r_y is zero or
    r_z is parallel to r_y (a degenerate section)."""
    r_y, r_z = _vectors("r_y", r_y), _vectors("r_z", r_z)
    ny = np.sqrt(_dot(r_y, r_y))
    if np.any(ny == 0.0):
        raise ValueError("r_y must be a non-zero vector, got (0, 0, 0)")
    w = r_z - (_dot(r_z, r_y) / ny**2)[..., None] * r_y
    nw = np.sqrt(_dot(w, w))
    if np.any(nw <= PARALLEL_TOL * np.sqrt(_dot(r_z, r_z))):
        raise ValueError("r_z must not be parallel to r_y: the cross section is degenerate")
    return r_y / ny[..., None], w / nw[..., None], ny, w, nw


def section_triad(r_y, r_z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal cross-section triad (t_s, n_s, b_s) by Gram-Schmidt (eqs. 5-7), each (..., 3) from r_y, r_z
    (..., 3): n_s = r_y/|r_y|, b_s = (r_z - h r_y)/|r_z - h r_y| and t_s = n_s x b_s, right-handed
    (``gram_schmidt`` for the checks)."""
    n_s, b_s, *_ = gram_schmidt(r_y, r_z)
    return np.cross(n_s, b_s), n_s, b_s


def section_frame(r_y, r_z) -> np.ndarray:
    """The section triad as a matrix A = [t_s | n_s | b_s] (..., 3, 3) of r_y, r_z (..., 3): A[..., i, j] is
    component i of the j-th vector (``section_triad``)."""
    return np.stack(section_triad(r_y, r_z), axis=-1)


def reference_map(q0, y: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """T = J0^-1 R0 (3, 3, ...) and det J0 at section point (y, z) of the reference field q0 ([r0 | r_y | r_z],
    (3, 3, ...)): R0 = [t_s | n_s | b_s] the reference section triad (eqs. 5-7), so F = J T is the deformation
    gradient in the section frame."""
    J0inv, det = inverse3(gradient(q0, y, z))
    R0 = section_frame(np.moveaxis(q0[:, 1], 0, -1), np.moveaxis(q0[:, 2], 0, -1))
    return np.einsum("ik...,kj...->ij...", J0inv, np.moveaxis(R0, (-2, -1), (0, 1))), det


def inverse3(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse and determinant of 3x3 matrices stored as (3, 3, ...)."""
    Jm = np.moveaxis(J, (0, 1), (-2, -1))
    det = np.linalg.det(Jm)
    return np.moveaxis(np.linalg.inv(Jm), (-2, -1), (0, 1)), det
