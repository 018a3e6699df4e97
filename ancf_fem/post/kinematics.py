"""Cross-section and centre-line kinematics from the gradient vectors of the ANCF field (paper sections 3-5, 7)."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from forms.field import gram_schmidt, section_triad  # section_triad: the one definition, re-exported here

from ..fe.rotations import as_finite

Array = NDArray[np.float64]


def _dot(a: Array, b: Array) -> Array:
    return np.einsum("...i,...i->...", a, b)


def _norm(a: Array) -> Array:
    return np.sqrt(_dot(a, a))


def _nonzero_norm(name: str, a: Array) -> Array:
    n = _norm(a)
    if np.any(n == 0.0):
        raise ValueError(f"{name} must be a non-zero vector, got (0, 0, 0)")
    return n


def section_h(r_y: ArrayLike, r_z: ArrayLike) -> Array:
    """h = r_z·r_y / r_y·r_y of eq. 6, zero under any rigid motion, (..., 3) -> (...)."""
    r_y, r_z = as_finite("r_y", r_y, (3,)), as_finite("r_z", r_z, (3,))
    return _dot(r_z, r_y) / _nonzero_norm("r_y", r_y) ** 2


class FrenetFrame(NamedTuple):
    """Serret-Frenet triad, curvature and signed torsion of the centre line at a point."""

    t: Array
    n: Array
    b: Array
    curvature: Array
    torsion: Array


def frenet_frame(
    r_x: ArrayLike, r_xx: ArrayLike, r_xxx: ArrayLike, tol: float = 1e-10
) -> FrenetFrame:
    """Serret-Frenet frame of the centre line from r_x, r_xx, r_xxx (eqs. 9-17), any parametrization x.

    t = r_x/|r_x| (eq. 11), n = (r_xx − h_f r_x) / (κ r_x·r_x) with h_f of eq. 14 (eq. 13),
    b = t × n (eq. 16), κ = |r_x × r_xx| / |r_x|³ (= eq. 15). The torsion is the signed
    τ = (r_x × r_xx)·r_xxx / |r_x × r_xx|², with db/ds = −τ n, so eq. 17 is |τ|; a
    right-handed helix has τ > 0.
    Where the line is straight (|r_x × r_xx| <= tol |r_x| |r_xx|, or r_xx = 0) the
    normal is undefined: κ = 0 and n, b, τ are NaN there (no error is raised).
    """
    r_x = as_finite("r_x", r_x, (3,))
    r_xx = as_finite("r_xx", r_xx, (3,))
    r_xxx = as_finite("r_xxx", r_xxx, (3,))
    nx = _nonzero_norm("r_x", r_x)
    c = np.cross(r_x, r_xx)
    nc = _norm(c)
    straight = nc <= tol * nx * _norm(r_xx)
    safe_nc = np.where(straight, 1.0, nc)  # avoid 0/0 warnings; masked below
    kappa = np.where(straight, 0.0, nc / nx**3)
    h_f = _dot(r_xx, r_x) / nx**2
    # κ r_x·r_x = nc / |r_x|, so eq. 13 becomes (r_xx − h_f r_x) |r_x| / nc.
    n = (r_xx - h_f[..., None] * r_x) * (nx / safe_nc)[..., None]
    t = r_x / nx[..., None]
    b = np.cross(t, n)
    tau = _dot(c, r_xxx) / safe_nc**2
    n = np.where(straight[..., None], np.nan, n)
    b = np.where(straight[..., None], np.nan, b)
    tau = np.where(straight, np.nan, tau)
    return FrenetFrame(t, n, b, kappa, tau)


def shear_measure(r_x: ArrayLike, r_y: ArrayLike, r_z: ArrayLike) -> Array:
    """v = t·t_s of eq. 18 with t = r_x/|r_x|: 1 without shear, (..., 3) -> (...)."""
    r_x = as_finite("r_x", r_x, (3,))
    t_s, _, _ = section_triad(r_y, r_z)
    return _dot(r_x, t_s) / _nonzero_norm("r_x", r_x)


def shear_angles(r_x: ArrayLike, r_y: ArrayLike, r_z: ArrayLike) -> tuple[Array, Array]:
    """Shear angles β_y = asin(b_s·t) (eq. 34) and β_z = asin(−n_s·t) (eq. 35), each (...).

    Sign: β_y > 0 when r_x leans toward +b_s (≈ +r_z), β_z > 0 when it leans toward −n_s;
    for a shear in one plane t_s is t rotated by β_y about n_s (resp. β_z about b_s).
    """
    r_x = as_finite("r_x", r_x, (3,))
    _, n_s, b_s = section_triad(r_y, r_z)
    t = r_x / _nonzero_norm("r_x", r_x)[..., None]
    # Round-off can push |dot| a hair above 1 for unit vectors.
    beta_y = np.arcsin(np.clip(_dot(b_s, t), -1.0, 1.0))
    beta_z = np.arcsin(np.clip(-_dot(n_s, t), -1.0, 1.0))
    return beta_y, beta_z


def torsion_angle(r_y: ArrayLike, r_z: ArrayLike, r_yA: ArrayLike, r_zA: ArrayLike) -> Array:
    """Signed twist β_x of the section against the reference section A (eqs. 19, 32), (...).

    β_x = atan2(n_s·b_sA, n_s·n_sA) in (−π, π]: positive for a right-hand rotation of
    n_s toward b_sA, i.e. about t_sA.
    """
    _, n_s, _ = section_triad(r_y, r_z)
    _, n_sA, b_sA = section_triad(r_yA, r_zA)
    return np.arctan2(_dot(n_s, b_sA), _dot(n_s, n_sA))


def _triad_rate(
    r_y: ArrayLike, r_z: ArrayLike, r_yx: ArrayLike, r_zx: ArrayLike
) -> tuple[tuple[Array, Array, Array], tuple[Array, Array, Array]]:
    """(t_s, n_s, b_s) and their x-derivatives by the chain rule of eqs. 5-7."""
    r_y, r_z = as_finite("r_y", r_y, (3,)), as_finite("r_z", r_z, (3,))
    r_yx, r_zx = as_finite("r_yx", r_yx, (3,)), as_finite("r_zx", r_zx, (3,))
    n_s, b_s, ny, w, nw = gram_schmidt(r_y, r_z)
    # d(a/|a|) = (a' − u (u·a')) / |a|: the derivative of a unit vector is normal to it.
    dn = (r_yx - n_s * _dot(n_s, r_yx)[..., None]) / ny[..., None]
    yy = ny**2
    dh = (_dot(r_zx, r_y) + _dot(r_z, r_yx)) / yy - _dot(r_z, r_y) * 2.0 * _dot(r_y, r_yx) / yy**2
    h = _dot(r_z, r_y) / yy
    dw = r_zx - dh[..., None] * r_y - h[..., None] * r_yx
    db = (dw - b_s * _dot(b_s, dw)[..., None]) / nw[..., None]
    t_s = np.cross(n_s, b_s)
    dt = np.cross(dn, b_s) + np.cross(n_s, db)
    return (t_s, n_s, b_s), (dt, dn, db)


def curvature_vector(r_y: ArrayLike, r_z: ArrayLike, r_yx: ArrayLike, r_zx: ArrayLike) -> Array:
    """Axial vector k of Aᵀ dA/dx, A = [t_s, n_s, b_s]: (k1, k2, k3), (..., 3).

    k1 = b_s·n_s' is the twist rate (about t_s), k2 = t_s·b_s' the bending rate about n_s,
    k3 = n_s·t_s' the bending rate about b_s; per unit x, not per unit arc length.
    dA/dx comes from the chain rule of eqs. 5-7, with r_yx = ∂r_y/∂x and r_zx = ∂r_z/∂x.
    """
    (t_s, n_s, b_s), (dt, dn, db) = _triad_rate(r_y, r_z, r_yx, r_zx)
    return np.stack([_dot(b_s, dn), _dot(t_s, db), _dot(n_s, dt)], -1)


def torsion_rate(r_y: ArrayLike, r_z: ArrayLike, r_yx: ArrayLike, r_zx: ArrayLike) -> Array:
    """Objective twist rate ∂β_x/∂x (cf. eq. 33): (dn_s/dx)·b_s = k1 of curvature_vector, (...).

    Same sign as torsion_angle; its square equals eq. 33 where the section coincides with A.
    """
    return curvature_vector(r_y, r_z, r_yx, r_zx)[..., 0]


def at(model, q, beam, s, s_ref=None) -> dict[str, Array]:
    """All section-kinematics quantities of a model state at arc lengths ``s`` of a beam (vectorized):
    the field vectors r, r_x, r_xx, r_y, r_z, the section triad (eqs. 5-7), the Frenet frame with
    curvature and torsion (eqs. 9-17), the shear measure v (eq. 18), the shear angles (eqs. 34-35),
    the torsion angle relative to the section at ``s_ref`` (eqs. 19, 32; default: the same point in the
    reference state) and the curvature vector of the section triad (its first component the twist
    rate, eq. 33)."""
    b = model.beam(beam)
    s_arr = np.atleast_1d(np.asarray([b.arc_length(v, "s") for v in np.atleast_1d(s)], dtype=float))
    qb = model.beam_state(q, b)
    f = [b.field(qb, s_arr, k) for k in range(4)]
    r_x, r_xx, r_xxx = f[1]["r"], f[2]["r"], f[3]["r"]
    r_y, r_z = f[0]["r_y"], f[0]["r_z"]
    if s_ref is None:
        g = b.field(b.reference_state(), s_arr, 0)
    else:
        g = b.field(qb, np.full_like(s_arr, b.arc_length(s_ref, "s_ref")), 0)
    t_s, n_s, b_s = section_triad(r_y, r_z)
    beta_y, beta_z = shear_angles(r_x, r_y, r_z)
    return {
        "s": s_arr, "r": f[0]["r"], "r_x": r_x, "r_xx": r_xx, "r_y": r_y, "r_z": r_z,
        "h": section_h(r_y, r_z), "t_s": t_s, "n_s": n_s, "b_s": b_s,
        "frenet": frenet_frame(r_x, r_xx, r_xxx),
        "shear_measure": shear_measure(r_x, r_y, r_z), "beta_y": beta_y, "beta_z": beta_z,
        "beta_x": torsion_angle(r_y, r_z, g["r_y"], g["r_z"]),
        "curvature_vector": curvature_vector(r_y, r_z, f[1]["r_y"], f[1]["r_z"]),
    }
