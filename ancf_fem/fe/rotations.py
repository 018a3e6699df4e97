"""Rotation parametrizations of a rigid cross section and the slope vector ϑ (paper section 8)."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# Below this rotation-vector magnitude |θ| (= sin(φ/2)) the ratio φ/sin(φ/2) is
# taken from its series: atan2 would still work, but the series avoids 0/0.
_SMALL_SIN_HALF = 1e-4


def as_finite(name: str, value: ArrayLike, last: tuple[int, ...] = ()) -> Array:
    """Return ``value`` as a float array ending in shape ``last``; raise a ValueError naming it otherwise."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric array, got {value!r}") from None
    if arr.ndim < len(last) or arr.shape[arr.ndim - len(last):] != last:
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, last))}), got {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"{name} must be finite, got {float(arr[idx])} at index {idx}")
    return arr


def skew(v: ArrayLike) -> Array:
    """Skew-symmetric matrix ṽ with ṽ a = v × a, shape (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    o = np.zeros_like(x)
    return np.stack(
        [np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], -2
    )


def from_euler_parameters(theta: ArrayLike) -> Array:
    """R = (2θ0² − 1) I + 2 (θ θᵀ + θ0 θ̃) from Euler parameters (θ0, θ1, θ2, θ3), (..., 4) -> (..., 3, 3).

    The parameters are normalized first, so any non-zero multiple gives the same R.
    """
    q = as_finite("theta", theta, (4,))
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm == 0.0):
        raise ValueError("theta must be a non-zero Euler parameter vector, got (0, 0, 0, 0)")
    q = q / norm
    t0, t = q[..., 0], q[..., 1:]
    eye = np.broadcast_to(np.eye(3), t.shape[:-1] + (3, 3))
    return (2.0 * t0**2 - 1.0)[..., None, None] * eye + 2.0 * (
        t[..., :, None] * t[..., None, :] + t0[..., None, None] * skew(t)
    )


def from_rodrigues(gamma: ArrayLike) -> Array:
    """R from Rodrigues parameters γ = v tan(φ/2), (..., 3) -> (..., 3, 3).

    This is the convention of section 8 for which ϑ = 4γ / (1 + γ²); it equals the
    Euler parameters (1, γ) / sqrt(1 + γ²).
    """
    g = as_finite("gamma", gamma, (3,))
    return from_euler_parameters(np.concatenate([np.ones_like(g[..., :1]), g], axis=-1))


def from_rotation_vector(phi_vec: ArrayLike) -> Array:
    """R = exp(φ̃) from the rotation vector φ v (axis times angle), (..., 3) -> (..., 3, 3).

    Goes through θ0 = cos(φ/2), θ = φ v sin(φ/2)/φ; np.sinc makes that exact at φ = 0.
    """
    p = as_finite("phi_vec", phi_vec, (3,))
    phi = np.linalg.norm(p, axis=-1)
    # sin(φ/2)/φ = ½ sinc(φ / 2π) with numpy's normalized sinc, which is 1 at 0.
    t = 0.5 * np.sinc(phi / (2.0 * np.pi))[..., None] * p
    return from_euler_parameters(np.concatenate([np.cos(0.5 * phi)[..., None], t], axis=-1))


def from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> Array:
    """R for a rotation by ``angle`` (radians, right-hand rule) about ``axis`` (normalized inside).

    Shapes (..., 3) and (...) broadcast; returns (..., 3, 3).
    """
    a = as_finite("axis", axis, (3,))
    ang = as_finite("angle", angle)
    norm = np.linalg.norm(a, axis=-1, keepdims=True)
    if np.any(norm == 0.0):
        raise ValueError("axis must be a non-zero vector, got (0, 0, 0)")
    return from_rotation_vector(a / norm * ang[..., None])


def to_euler_parameters(R: ArrayLike) -> Array:
    """Euler parameters (θ0, θ1, θ2, θ3) of a rotation matrix, θ0 >= 0, (..., 3, 3) -> (..., 4).

    Shepperd's method: all ten products 4 θi θj are linear in R, and the column of the
    largest diagonal 4 θk² is divided by 2|θk|, which never loses precision.
    """
    R = as_finite("R", R, (3, 3))
    tr = np.trace(R, axis1=-2, axis2=-1)
    r = lambda i, j: R[..., i, j]  # noqa: E731
    q00, q11 = 1.0 + tr, 1.0 + 2.0 * r(0, 0) - tr
    q22, q33 = 1.0 + 2.0 * r(1, 1) - tr, 1.0 + 2.0 * r(2, 2) - tr
    q01, q02, q03 = r(2, 1) - r(1, 2), r(0, 2) - r(2, 0), r(1, 0) - r(0, 1)
    q12, q13, q23 = r(0, 1) + r(1, 0), r(0, 2) + r(2, 0), r(1, 2) + r(2, 1)
    Q = np.stack(
        [
            np.stack([q00, q01, q02, q03], -1),
            np.stack([q01, q11, q12, q13], -1),
            np.stack([q02, q12, q22, q23], -1),
            np.stack([q03, q13, q23, q33], -1),
        ],
        -2,
    )
    k = np.argmax(np.stack([q00, q11, q22, q33], -1), axis=-1)
    col = np.take_along_axis(Q, k[..., None, None], axis=-1)[..., 0]
    qkk = np.take_along_axis(col, k[..., None], axis=-1)
    q = col / (2.0 * np.sqrt(qkk))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)  # absorb a slightly non-orthogonal R
    return np.where(q[..., :1] < 0.0, -q, q)


def to_rotation_vector(R: ArrayLike) -> Array:
    """Rotation vector φ v with 0 <= φ <= π of a rotation matrix, (..., 3, 3) -> (..., 3).

    From the Euler parameters: φ = 2 atan2(|θ|, θ0), φ v = θ φ/|θ|; the ratio uses its
    series near φ = 0, and Shepperd's method keeps the axis accurate near φ = π.
    """
    q = to_euler_parameters(R)
    c, t = q[..., 0], q[..., 1:]
    s = np.linalg.norm(t, axis=-1)
    small = s < _SMALL_SIN_HALF
    # φ/|θ| = 2 atan(s/c)/s = (2/c)(1 − s²/(3c²) + ...); c ~ 1 where s is small.
    c_safe = np.where(small, c, 1.0)  # c = 0 at a half-turn, where the series is unused
    series = 2.0 / c_safe * (1.0 - s**2 / (3.0 * c_safe**2))
    exact = 2.0 * np.arctan2(s, c) / np.where(small, 1.0, s)
    return np.where(small, series, exact)[..., None] * t


def to_rodrigues(R: ArrayLike) -> Array:
    """Rodrigues parameters γ = v tan(φ/2) of a rotation matrix, (..., 3, 3) -> (..., 3).

    γ = θ/θ0 grows without bound as φ → π; an exact half-turn (θ0 = 0) raises a ValueError.
    """
    q = to_euler_parameters(R)
    if np.any(q[..., 0] == 0.0):
        raise ValueError("R is a half-turn (angle π), where Rodrigues parameters are infinite")
    return q[..., 1:] / q[..., :1]


def random_rotation(rng: np.random.Generator, size: int | tuple[int, ...] = ()) -> Array:
    """Uniformly distributed rotation(s) of shape size + (3, 3), from a normalized 4-D gaussian."""
    shape = (size,) if isinstance(size, int) else tuple(size)
    q = rng.standard_normal(shape + (4,))
    # A gaussian is never exactly zero in practice; redraw would only matter at measure zero.
    return from_euler_parameters(q)


def vartheta(F: ArrayLike) -> Array:
    """ϑ of section 8 from F = [r_x | r_y | r_z] (columns), (..., 3, 3) -> (..., 3).

    ϑ_x = ∂r3/∂y − ∂r2/∂z, ϑ_y = ∂r1/∂z − ∂r3/∂x, ϑ_z = ∂r2/∂x − ∂r1/∂y, i.e. the axial
    vector of F − Fᵀ. For F = R it is 4 θ0 (θ1, θ2, θ3) = 2 v sin φ = 4γ / (1 + γ²).
    """
    F = as_finite("F", F, (3, 3))
    return np.stack(
        [F[..., 2, 1] - F[..., 1, 2], F[..., 0, 2] - F[..., 2, 0], F[..., 1, 0] - F[..., 0, 1]], -1
    )


def slopes_from_rotation(R: ArrayLike) -> tuple[Array, Array, Array]:
    """Nodal slopes (r_x, r_y, r_z) of a rigid orientation R: its columns (eq. 8), each (..., 3)."""
    R = as_finite("R", R, (3, 3))
    return R[..., :, 0].copy(), R[..., :, 1].copy(), R[..., :, 2].copy()
