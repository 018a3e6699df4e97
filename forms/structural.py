"""Pointwise measures of the structural energy (paper eq. 27): the polar section frame, the nodal shear
and the centre-line curvatures, as exact functions of the nodal/interpolated vectors with exact first
and second derivatives. The element energy that combines them (the linked Timoshenko interpolation)
is ``ancf_fem.energy.structural``.

Section frame (refines eqs. 5-7). Eqs. 5-7 build the triad by Gram-Schmidt with r_y first, so the
frame depends on which section vector is taken first and on the roll of the reference pair as soon as
the section is sheared or unequally stretched (between nodes interpolated vectors are neither unit nor
orthogonal): results then change with the roll of an isotropic section. Here the pair D = [r_y r_z]
(3x2) is replaced by its closest orthonormal pair, the orthogonal factor of its polar decomposition
(Löwdin's symmetric orthogonalization; Fan & Hoffman 1955, Higham 1986):

    S = Dᵀ D = [[a, c], [c, b]],  a = r_y·r_y,  b = r_z·r_z,  c = r_y·r_z,
    [e_y e_z] = D S^-1/2,  e_x = e_y × e_z = r_y × r_z / √det S,
    S^1/2 = (S + s I) / t,  s = √det S,  t = √(tr S + 2 s),  so  S^-1/2 = [[b + s, -c], [-c, a + s]] / (s t).

For any in-plane change of the pair D -> D T with T in O(2) the factor turns the same way, Q(D T) = Q(D) T:
the frame is symmetric in r_y and r_z and a rolled reference pair gives the rolled frame, so every
measure below transforms as a 2-vector in the section plane and the energy of a section with
EIy = EIz and GAy = GAz does not depend on the roll (to round-off). With an orthonormal pair it equals
eqs. 5-7 (then S = I). All measures are written in rotation invariants (dot and triple products), so
they are objective by construction.

Measures at a point X = (r_x, r_y, r_z, r_yx, r_zx, r_xx) (``interior``), per unit reference length:
- K1 = e_z·e_y' (the torsion component of axial(Aᵀ A'), A = [e_x e_y e_z], differentiated exactly
  through the polar factor: K1 = f² [β' c s + β (α z·r_yx − c y·r_yx) − c' s β − c (α z·r_zx − c y·r_zx)]
  with f = 1/(s t), α = a + s, β = b + s and ' = d/dx);
- K2cl = κ·e_y, K3cl = κ·e_z with κ = r_x × r_xx / (r_x·r_x), the rotation rate of the unit tangent
  (bending measured on the cubic centre line, eq. 27's second derivatives);
- xx = r_x·r_x (the axial strain is built from it and the shear, see ancf_fem.energy.structural).
At a node X = (r_x, r_y, r_z) (``nodal``): Γ = Aᵀ r_x = (r_x·e_x, r_x·e_y, r_x·e_z) and the section metric
(a, b, c) of the section-4 assumption (the section keeps its shape, h ≈ 0).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .jet import Jet

Array = NDArray[np.float64]


@dataclass(frozen=True)
class StructuralStiffness:
    """Section stiffnesses of eq. 27 per unit length, plus the stiff section-deformation term (section 4).

    EIy acts on K2 (bending about e_y, E ∫z² dA), EIz on K3 (bending about e_z, E ∫y² dA), GAy on the
    shear Γ2 along e_y, GAz on Γ3 along e_z, GJ on the twist rate K1; EA_sec and GA_sec are the plane
    stiffnesses of the section's own (isotropic) deformation law. Floats or per-element arrays.
    """

    EA: float
    GAy: float
    GAz: float
    GJ: float
    EIy: float
    EIz: float
    EA_sec: float
    GA_sec: float


@dataclass(frozen=True)
class StructuralTerms:
    """Switches of the energy terms; a term that is off is neither computed nor differentiated.

    ``shear`` False selects the Euler-Bernoulli variant: the centre line takes no shear deformation
    (bending on the centre line without the linked shear correction, axial strain |r_x| - |r_x0|)
    and the section stays tied to the tangent at the nodes by the nodal shear energy (ancf_fem.energy.structural)."""

    axial: bool = True      # EA Γ1²
    shear: bool = True      # GAy Γ2² + GAz Γ3² (Timoshenko); off: Euler-Bernoulli
    bending: bool = True    # EIy K2² + EIz K3²
    torsion: bool = True    # GJ K1²
    section: bool = True    # section deformation (h ≈ 0)
    #: the axial strain measure (a material law, docs/elastic_models.md): "stretch" (eq. 27: Γ1 - Γ1,0, the
    #: Biot strain of the centre line) or "green" (½ (Γ1² - Γ1,0²) / Γ1,0², the Green-Lagrange strain of the
    #: continuum model's St. Venant-Kirchhoff law); they differ at second order in the strain
    axial_strain: str = "stretch"

    def __post_init__(self) -> None:
        if self.axial_strain not in ("stretch", "green"):
            raise ValueError(f"axial_strain must be 'stretch' or 'green', got {self.axial_strain!r}")


# ---- rotation invariants of a point's vectors and their derivatives ------------------------------
# ("dot", i, j): X_i·X_j;  ("det", i, j, k): (X_i × X_j)·X_k
INTERIOR = (("dot", 1, 1), ("dot", 2, 2), ("dot", 1, 2), ("dot", 0, 0), ("det", 0, 5, 1), ("det", 0, 5, 2),
            ("dot", 1, 3), ("dot", 2, 3), ("dot", 1, 4), ("dot", 2, 4))
NODAL = (("dot", 1, 1), ("dot", 2, 2), ("dot", 1, 2), ("dot", 0, 1), ("dot", 0, 2), ("det", 1, 2, 0))

_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


def _dot(u, v):
    return np.einsum("ni,ni->n", u, v)


def invariants(X: Array, spec, order: int) -> tuple[Array, Array | None]:
    """Values (n, nI) and, for order >= 1, the Jacobian (n, nI, nv, 3) of the invariants of X (n, nv, 3)."""
    n, nv = X.shape[:2]
    vals = np.empty((n, len(spec)))
    J = np.zeros((n, len(spec), nv, 3)) if order >= 1 else None
    for k, s in enumerate(spec):
        if s[0] == "dot":
            _, i, j = s
            vals[:, k] = _dot(X[:, i], X[:, j])
            if J is not None:
                J[:, k, i] += X[:, j]
                J[:, k, j] += X[:, i]
        else:
            _, i, j, w = s
            c = np.cross(X[:, i], X[:, j])
            vals[:, k] = _dot(c, X[:, w])
            if J is not None:
                J[:, k, i] += np.cross(X[:, j], X[:, w])
                J[:, k, j] += np.cross(X[:, w], X[:, i])
                J[:, k, w] += c
    return vals, J


def invariant_curvature(X: Array, spec, w: Array) -> Array:
    """Σ_k w_k ∂²I_k/∂X² (n, nv, 3, nv, 3): constant blocks for dot products, linear in X for triple
    products (∂²[u, v, z]/∂u∂v = E(z), ∂v∂z: E(u), ∂u∂z: -E(v), E(a)_pq = ε_pqr a_r)."""
    n, nv = X.shape[:2]
    H = np.zeros((n, nv, 3, nv, 3))
    eye = np.eye(3)
    for k, s in enumerate(spec):
        wk = w[:, k]
        if s[0] == "dot":
            _, i, j = s
            blk = wk[:, None, None] * eye
            H[:, i, :, j, :] += blk
            H[:, j, :, i, :] += blk
        else:
            _, i, j, z = s
            for (p, q), vec, sign in (((i, j), z, 1.0), ((j, z), i, 1.0), ((i, z), j, -1.0)):
                E = sign * np.einsum("pqr,nr->npq", _EPS, wk[:, None] * X[:, vec])
                H[:, p, :, q, :] += E
                H[:, q, :, p, :] += E.transpose(0, 2, 1)
    return H


class PointMeasures(NamedTuple):
    """Measures at n points: values (n, nm); for order >= 1 their derivatives dI (n, nm, nI) with
    respect to the invariants and the invariants' Jacobian J (n, nI, nv, 3); for order 2 the jets
    (their Hessians over the invariants each jet depends on)."""

    values: Array
    dI: Array | None
    jets: list | None
    J: Array | None
    X: Array
    spec: tuple

    def gradient(self) -> Array:
        """∂m/∂X (n, nm, nv, 3)."""
        n, nI, nv, _ = self.J.shape
        return np.matmul(self.dI, self.J.reshape(n, nI, nv * 3)).reshape(n, -1, nv, 3)

    def hessian_parts(self, c: Array) -> tuple[Array, Array]:
        """(Σ_m c_m ∂²m/∂I² (n, nI, nI), Σ_m c_m ∂m/∂I (n, nI)): with the invariants' Jacobian and curvature
        they make the Hessian over X (``hessian``; ancf_fem.energy.structural_kernel fuses the rest)."""
        n, nI = self.J.shape[:2]
        M = np.zeros((n, nI, nI))
        for k, jet in enumerate(self.jets):
            if jet.h is not None:
                p = np.array(jet.idx, dtype=int)
                M[:, p[:, None], p[None, :]] += c[:, k, None, None] * jet.h
        return M, np.einsum("nm,nmi->ni", c, self.dI)

    def hessian(self, c: Array) -> Array:
        """Σ_m c_m ∂²m/∂X² (n, nv, 3, nv, 3) for weights c (n, nm)."""
        n, nI, nv, _ = self.J.shape
        Jf = self.J.reshape(n, nI, nv * 3)
        M, w = self.hessian_parts(c)
        H = np.matmul(Jf.transpose(0, 2, 1), np.matmul(M, Jf)).reshape(n, nv, 3, nv, 3)
        return H + invariant_curvature(self.X, self.spec, w)


def frame_scalars(a, b, c):
    """The polar frame's scalars of the section Gram entries a = r_y.r_y, b = r_z.r_z, c = r_y.r_z (jets):
    s = sqrt(a b - c^2), t = sqrt(a + b + 2 s) and 1 / (s t) (shared with forms.loads' section moment)."""
    s = (a * b - c * c).sqrt()
    t = (a + b + 2.0 * s).sqrt()
    return s, t, (s * t).reciprocal()


def pack_measures(X, spec, measures_of, order) -> PointMeasures:
    """The measures ``measures_of`` (jets of the invariants ``spec`` of the points X) with their first and second
    derivatives in X, to ``order``, as PointMeasures (shared with forms.loads' moment potential)."""
    vals, J = invariants(X, spec, order)
    jets = measures_of(Jet.seeds(vals, order) if order >= 1 else [Jet(v, order=0) for v in vals.T])
    nI = len(spec)
    values = np.stack([m.v for m in jets], axis=1)
    dI = None
    if order >= 1:
        dI = np.zeros((vals.shape[0], len(jets), nI))
        for k, m in enumerate(jets):
            if m.g is not None:
                dI[:, k, list(m.idx)] = m.g
    return PointMeasures(values, dI, jets if order >= 2 else None, J, X, spec)


def _interior(inv):
    a, b, c, xx, ky, kz, yyx, zyx, yzx, zzx = inv
    s, t, f = frame_scalars(a, b, c)
    alpha, beta = a + s, b + s
    fx = f / xx
    K2 = fx * (beta * ky - c * kz)
    K3 = fx * (alpha * kz - c * ky)
    da, db, dc = 2.0 * yyx, 2.0 * zzx, zyx + yzx
    ds = (da * b + a * db - 2.0 * c * dc) / (2.0 * s)
    dbeta = db + ds
    K1 = (f * f) * (dbeta * c * s + beta * (alpha * zyx - c * yyx) - dc * s * beta - c * (alpha * zzx - c * yzx))
    return [K1, K2, K3, xx]


def _nodal(inv):
    a, b, c, xy, xz, xyz = inv
    s, t, f = frame_scalars(a, b, c)
    return [xyz / s, f * ((b + s) * xy - c * xz), f * ((a + s) * xz - c * xy), a, b, c]


def _check_section(X: Array) -> None:
    # det S = |r_y × r_z|² = ab - c²: the frame needs it well above round-off of ab
    a, b = np.einsum("ni,ni->n", X[:, 1], X[:, 1]), np.einsum("ni,ni->n", X[:, 2], X[:, 2])
    c = np.einsum("ni,ni->n", X[:, 1], X[:, 2])
    bad = np.flatnonzero(~(a * b - c * c > 1e-12 * a * b))
    if bad.size:
        raise ValueError(f"degenerate section at point {bad[0]}: r_y = {X[bad[0], 1].tolist()} and "
                         f"r_z = {X[bad[0], 2].tolist()} are (nearly) parallel or zero")


def interior_measures(X: Array, order: int = 2) -> PointMeasures:
    """(K1, K2cl, K3cl, r_x·r_x) at points X (n, 6, 3) = (r_x, r_y, r_z, r_yx, r_zx, r_xx)."""
    _check_section(X)
    xx = np.einsum("ni,ni->n", X[:, 0], X[:, 0])
    bad = np.flatnonzero(~(xx > 1e-24 * (np.einsum("ni,ni->n", X[:, 1], X[:, 1]) + 1e-300)))
    if bad.size:
        raise ValueError(f"degenerate centre line at point {bad[0]}: the slope r_x = {X[bad[0], 0].tolist()} is zero")
    return pack_measures(X, INTERIOR, _interior, order)


def nodal_measures(X: Array, order: int = 2) -> PointMeasures:
    """(Γ1, Γ2, Γ3, a, b, c) at points X (n, 3, 3) = (r_x, r_y, r_z): Γ = Aᵀ r_x in the polar frame and the
    section metric a = r_y·r_y, b = r_z·r_z, c = r_y·r_z."""
    _check_section(X)
    return pack_measures(X, NODAL, _nodal, order)


def section_frame(r_y: Array, r_z: Array) -> Array:
    """Polar section frame (..., 3, 3) with columns (e_x, e_y, e_z) of the pair (r_y, r_z) (..., 3)."""
    r_y, r_z = np.asarray(r_y, dtype=float), np.asarray(r_z, dtype=float)
    a = np.sum(r_y * r_y, -1)[..., None]
    b = np.sum(r_z * r_z, -1)[..., None]
    c = np.sum(r_y * r_z, -1)[..., None]
    s = np.sqrt(a * b - c * c)
    t = np.sqrt(a + b + 2.0 * s)
    e_y = ((b + s) * r_y - c * r_z) / (s * t)
    e_z = ((a + s) * r_z - c * r_y) / (s * t)
    return np.stack([np.cross(e_y, e_z), e_y, e_z], axis=-1)
