"""Fibre stresses on the surface of a beam from its section forces (elementary beam theory).

At a point (y, z) of the section outline (section axes n_s, b_s, centroidal):

* axial normal stress (Navier), with the section's second moments Iy = int z^2, Iz = int y^2, Iyz = int y z:
      sigma = N/A + a z + b y,   [Iy Iyz; Iyz Iz] [a; b] = [M2; -M3]
  (int z sigma = M2 and int -y sigma = M3 reproduce the moments); for Iyz = 0 this is
  sigma = N/A + M2 z/Iy - M3 y/Iz;
* shear stress: the vector sum, tangent to the outline, of
  - St. Venant torsion, tau = T/J |grad Phi| with Prandtl's stress function Phi of the section (J = 2 int Phi):
    a circle tau = T R/J everywhere on the rim; a rectangle (half sides a >= c, a along the long side) the
    series solution (Timoshenko & Goodier, Theory of Elasticity, 3rd ed., torsion of rectangular bars),
        long side:  tau = T/J 2c [1 - 8/pi^2 sum_n odd cosh(n pi u/2c) / (n^2 cosh(n pi a/2c))],
        short side: tau = T/J 16c/pi^2 sum_n odd (-1)^((n-1)/2) tanh(n pi a/2c) cos(n pi v/2c) / n^2,
    with u, v the coordinates along the long and the short side; its maximum, at the middle of the long side,
    is the textbook T/(k2 b h^2) (k2 = 0.208 for a square);
  - transverse shear by Jourawski's formula: a rectangle tau_xy = 3 Q2/(2A) (1 - (2y/width)^2) and
    tau_xz = 3 Q3/(2A) (1 - (2z/height)^2) (tangent to the outline where they do not vanish), a circle
    4/(3A) (Q . e_theta) e_theta on the rim (maximum 4Q/3A, at the neutral axis);
* von Mises: sqrt(sigma^2 + 3 tau^2) (the surface carries one normal and one shear stress component).

A ``GeneralSection`` uses its equivalent rectangle (principal axes, the radii of gyration) with the
rectangle's own J for the shear stresses, so these are estimates there; any other section type gets
tau = T rho/Ip + |Q|/A (exact only for the torsion of a circle).

Limits: the resultants are those of ``ancf_fem.post.resultants`` (force per reference area: nominal stresses);
the formulas assume small strains, a prismatic section and St. Venant conditions: they do not hold near
supports, point loads and joints (St. Venant's principle, about one section depth), ignore warping
restraint and the stresses of section deformation, and Jourawski's formula is exact only for thin walls
and the rectangle's mean over the width. For the von Mises criterion the two shear parts add as vectors at
each point, so their maxima, which lie at different points for a rectangle, are not simply summed."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fe.section import Circle, GeneralSection, Rectangle

UNITS = {"s": "length", "y": "length", "z": "length", "axial": "stress", "shear": "stress",
         "von_mises": "stress"}
_ODD = np.arange(1, 80, 2, dtype=float)


@dataclass
class FibreStresses:
    """Stresses at stations ``s`` (m,) and outline points ``y``, ``z`` (k,): ``axial``, ``shear`` (magnitude)
    and ``von_mises``, each (m, k); ``*_max`` the largest magnitude over the outline at each station."""

    beam: str
    s: np.ndarray
    y: np.ndarray
    z: np.ndarray
    axial: np.ndarray
    shear: np.ndarray
    von_mises: np.ndarray

    @property
    def units(self) -> dict[str, str]:
        return dict(UNITS)

    @property
    def axial_max(self) -> np.ndarray:
        return np.max(np.abs(self.axial), axis=1)

    @property
    def shear_max(self) -> np.ndarray:
        return np.max(self.shear, axis=1)

    @property
    def von_mises_max(self) -> np.ndarray:
        return np.max(self.von_mises, axis=1)


def normal_stress(section, N, M2, M3, y, z) -> np.ndarray:
    """Navier's axial stress (m, k) for resultants (m,) at section points (k,)."""
    Iy, Iz, Iyz = section.Iy, section.Iz, section.Iyz
    det = Iy * Iz - Iyz * Iyz
    a = (Iz * M2 + Iyz * M3) / det            # [Iy Iyz; Iyz Iz]^-1 [M2; -M3]
    b = (-Iyz * M2 - Iy * M3) / det
    return (np.asarray(N)[:, None] / section.area + np.asarray(a)[:, None] * np.asarray(z)[None, :]
            + np.asarray(b)[:, None] * np.asarray(y)[None, :])


def _rectangle_torsion(width: float, height: float, y, z) -> tuple[np.ndarray, np.ndarray]:
    """Prandtl stress-function gradient magnitude |grad Phi| (Phi for unit G theta, del^2 Phi = -2) at outline
    points of a width x height rectangle, and the rectangle's J = 2 int Phi; (k,) and float."""
    from ..fe.section import rect_torsion

    long_y = width >= height
    a, c = (0.5 * width, 0.5 * height) if long_y else (0.5 * height, 0.5 * width)
    u, v = (np.abs(y), np.abs(z)) if long_y else (np.abs(z), np.abs(y))   # along the long / the short side
    n = _ODD[:, None]
    k = n * np.pi / (2.0 * c)
    # cosh ratios as exponentials (no overflow): cosh(k u)/cosh(k a)
    ratio = (np.exp(k * (u - a)) + np.exp(-k * (u + a))) / (1.0 + np.exp(-2.0 * k * a))
    on_long = 2.0 * c * (1.0 - 8.0 / np.pi**2 * np.sum(ratio / n**2, axis=0))
    sign = np.where(((n - 1) // 2) % 2 == 0, 1.0, -1.0)
    on_short = 16.0 * c / np.pi**2 * np.sum(sign * np.tanh(k * a) * np.cos(k * v) / n**2, axis=0)
    tol = 1e-9 * max(a, c)
    short_side = np.abs(u - a) <= tol                       # u = a: the short side (length 2c)
    g = np.where(short_side, on_short, on_long)
    return np.clip(g, 0.0, None), rect_torsion(width, height)


def _tangent(y, z, section) -> np.ndarray:
    """Counter-clockwise unit tangent (k, 2) of the outline at its points (rectangle sides or circle rim)."""
    if isinstance(section, Circle):
        t = np.stack([-z, y], axis=-1)
        return t / np.linalg.norm(t, axis=-1, keepdims=True)
    a, c = 0.5 * section.width, 0.5 * section.height
    tol = 1e-9 * max(a, c)
    t = np.zeros((np.size(y), 2))
    t[np.abs(y - a) <= tol] = (0.0, 1.0)
    t[np.abs(y + a) <= tol] = (0.0, -1.0)
    t[np.abs(z - c) <= tol] = (-1.0, 0.0)
    t[np.abs(z + c) <= tol] = (1.0, 0.0)
    return t


def shear_stress(section, Q2, Q3, T, y, z) -> np.ndarray:
    """Shear stress vectors (m, k, 2) in section axes at outline points (k,) for resultants (m,)."""
    y, z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    if isinstance(section, GeneralSection):
        rect = section.equivalent_rectangle
        c, s = np.cos(section.principal_angle), np.sin(section.principal_angle)
        Q2, Q3 = np.asarray(Q2, dtype=float), np.asarray(Q3, dtype=float)
        u, v = c * y + s * z, -s * y + c * z                   # principal coordinates of the points
        tau = shear_stress(_Scaled(rect, section.area), c * Q2 + s * Q3, -s * Q2 + c * Q3, T, u, v)
        return np.stack([c * tau[..., 0] - s * tau[..., 1], s * tau[..., 0] + c * tau[..., 1]], axis=-1)
    Q2, Q3, T = (np.asarray(x, dtype=float)[:, None] for x in (Q2, Q3, T))
    if isinstance(section, (Rectangle, _Scaled)):
        base = section.rect if isinstance(section, _Scaled) else section
        g, J = _rectangle_torsion(base.width, base.height, y, z)
        t = _tangent(y, z, base)
        A = section.area
        tau = (T / J * g)[..., None] * t[None]
        tau[..., 0] += 1.5 * Q2 / A * (1.0 - (2.0 * y / base.width) ** 2)
        tau[..., 1] += 1.5 * Q3 / A * (1.0 - (2.0 * z / base.height) ** 2)
        return tau
    if isinstance(section, Circle):
        t = _tangent(y, z, section)
        Qt = Q2 * t[None, :, 0] + Q3 * t[None, :, 1]
        mag = T * section.radius / section.torsion_constant + 4.0 / (3.0 * section.area) * Qt
        return mag[..., None] * t[None]
    rho = np.hypot(y, z)
    t = np.stack([-z, y], axis=-1) / np.maximum(rho, 1e-300)[:, None]
    tau = (T * rho[None] / section.Ip)[..., None] * t[None]
    tau[..., 0] += Q2 / section.area
    tau[..., 1] += Q3 / section.area
    return tau


@dataclass(frozen=True)
class _Scaled:
    """A rectangle that carries the area of another section (a GeneralSection's equivalent rectangle)."""

    rect: Rectangle
    area: float


def fibre_stresses(forces, section, points: int = 32) -> FibreStresses:
    """Axial, shear and von Mises stresses at ``points`` outline points of the section (``section.outline``)
    for section forces ``forces`` (``ancf_fem.post.resultants.SectionForces``)."""
    yz = section.outline(points)
    y, z = yz[:, 0], yz[:, 1]
    sigma = normal_stress(section, forces.N, forces.M2, forces.M3, y, z)
    tau = np.linalg.norm(shear_stress(section, forces.Q2, forces.Q3, forces.T, y, z), axis=-1)
    return FibreStresses(forces.beam, forces.s, y, z, sigma, tau, np.sqrt(sigma**2 + 3.0 * tau**2))
