"""Structural energy density of eq. 27 in objective strains and curvatures, with exact gradient and Hessian."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Iterator, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# Order of the five vectors in X (..., 5, 3).
RX, RY, RZ, RYX, RZX = range(5)


@dataclass(frozen=True)
class StructuralStiffness:
    """Section stiffnesses of eq. 27 per unit length, plus the stiff section-deformation term (section 4).

    EIy acts on K2 (bending about n_s, E ∫z² dA), EIz on K3 (bending about b_s, E ∫y² dA), GAy on the
    shear Γ2 along n_s, GAz on Γ3 along b_s, GJ on the twist rate K1; EA_sec on e_yy, e_zz and GA_sec on
    g_yz. Each value is a float or an array broadcastable to the leading shape of X.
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
    """Switches of the energy terms; a term that is off is neither computed nor differentiated."""

    axial: bool = True      # EA Γ1²
    shear: bool = True      # GAy Γ2² + GAz Γ3²
    bending: bool = True    # EIy K2² + EIz K3²
    torsion: bool = True    # GJ K1²
    section: bool = True    # EA_sec (e_yy² + e_zz²) + GA_sec g_yz²


# Every measure is a rational function of ten rotation-invariant polynomials of X (dot products and
# triple products), so objectivity holds by construction and the chain rule splits into a small dense
# part (invariants -> measures) and a fixed sparse part (X -> invariants). With c = r_y × r_z:
#   kind "dot": X[i]·X[j];   kind "det": c·X[k] = det[r_y, r_z, X[k]].
_INVARIANTS: dict[str, tuple[str, int, int]] = {
    "yy": ("dot", RY, RY),
    "zz": ("dot", RZ, RZ),
    "yz": ("dot", RY, RZ),
    "x.y": ("dot", RX, RY),
    "x.z": ("dot", RX, RZ),
    "yx.y": ("dot", RYX, RY),
    "yx.z": ("dot", RYX, RZ),
    "c.x": ("det", RX, RX),
    "c.yx": ("det", RYX, RYX),
    "c.zx": ("det", RZX, RZX),
}
_ORDER = tuple(_INVARIANTS)
_METRIC = ("yy", "zz", "yz")  # the only invariants that enter nonlinearly; always the first three


class _Measure(NamedTuple):
    switch: str            # field of StructuralTerms
    stiffness: str         # field of StructuralStiffness
    slot: int              # 0-2: Γ1..Γ3, 3-5: K1..K3
    # terms (linear invariant, sign, times yz?, power of yy, power of Q): m = Σ sign ℓ [yz] yy^α Q^β
    terms: tuple[tuple[str, float, bool, float, float], ...]


# Q = yy zz − yz² = |r_y × r_z|², h = yz/yy (eq. 6), |r_y| = yy^½, |r_z − h r_y| = (Q/yy)^½, and
# t_s = c/|c|, n_s = r_y/|r_y|, b_s = (r_z − h r_y)/|r_z − h r_y| (eqs. 5-7). Then
#   Γ1 = t_s·r_x,  Γ2 = n_s·r_x,  Γ3 = b_s·r_x,
#   K1 = b_s·n_s' = b_s·r_yx/|r_y|,  K3 = n_s·t_s' = −t_s·r_yx/|r_y|   (n_s' ⊥ n_s, t_s·n_s = 0),
#   K2 = t_s·b_s' = t_s·(r_zx − h r_yx)/|r_z − h r_y|                   (t_s·r_y = 0),
# which written in the invariants gives the table below.
_MEASURES: tuple[_Measure, ...] = (
    _Measure("axial", "EA", 0, (("c.x", 1.0, False, 0.0, -0.5),)),
    _Measure("shear", "GAy", 1, (("x.y", 1.0, False, -0.5, 0.0),)),
    _Measure("shear", "GAz", 2, (("x.z", 1.0, False, 0.5, -0.5), ("x.y", -1.0, True, -0.5, -0.5))),
    _Measure("torsion", "GJ", 3, (("yx.z", 1.0, False, 0.0, -0.5), ("yx.y", -1.0, True, -1.0, -0.5))),
    _Measure("bending", "EIy", 4, (("c.zx", 1.0, False, 0.5, -1.0), ("c.yx", -1.0, True, -0.5, -1.0))),
    _Measure("bending", "EIz", 5, (("c.yx", -1.0, False, -0.5, -0.5),)),
)

# Hessian of Q with respect to (yy, zz, yz).
_Q_HESS = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -2.0]])


def _flatten(X: ArrayLike) -> tuple[Array, tuple[int, ...]]:
    X = np.asarray(X, dtype=np.float64)
    if X.ndim < 2 or X.shape[-2:] != (5, 3):
        raise ValueError(f"X must have shape (..., 5, 3) = (r_x, r_y, r_z, r_yx, r_zx), got {X.shape}")
    lead = X.shape[:-2]
    return X.reshape(-1, 5, 3), lead


def _per_point(value: ArrayLike, lead: tuple[int, ...], tail: tuple[int, ...] = ()) -> Array:
    """value broadcast to lead + tail and flattened over lead (copy only when needed)."""
    return np.broadcast_to(np.asarray(value, dtype=np.float64), lead + tail).reshape((-1,) + tail)


def _dot(a: Array, b: Array) -> Array:
    return np.einsum("ni,ni->n", a, b)


def _invariants(X: Array, names: tuple[str, ...]) -> tuple[dict[str, Array], Array | None]:
    """Values of the named invariants and c = r_y × r_z (None when no triple product is needed)."""
    c = np.cross(X[:, RY], X[:, RZ]) if any(_INVARIANTS[k][0] == "det" for k in names) else None
    values = {}
    for name in names:
        kind, i, j = _INVARIANTS[name]
        values[name] = _dot(X[:, i], X[:, j]) if kind == "dot" else _dot(c, X[:, i])
    return values, c


# (coefficient c (n,), times yz?, α, β): one weighted coefficient function c [yz] yy^α Q^β.
_Weighted = tuple[Array, bool, float, float]


class _Metric:
    """The coefficient functions f = [yz] yy^α Q^β of the measures (Q = yy zz − yz² = |r_y × r_z|²) and
    weighted sums Σ c_f ∇f, Σ c_f ∇²f of their derivatives with respect to (yy, zz, yz), in closed form.

    With ln P = α ln yy + β ln Q and q = ∇Q/Q = (zz, yy, −2 yz)/Q:
        ∇P  = P (α/yy e1 + β q),
        ∇²P = P [(α² − α)/yy² e1e1ᵀ + αβ/yy (e1qᵀ + qe1ᵀ) + (β² − β) qqᵀ + β ∇²Q/Q],
    and the factor yz (zero for an orthogonal section, so kept out of the logarithm) by the product rule
        ∇(yz P) = yz ∇P + P e3,   ∇²(yz P) = yz ∇²P + e3∇Pᵀ + ∇Pe3ᵀ.
    Summing the scalar coefficients first leaves six (n, 3, 3) updates per Hessian, whatever the
    number of terms.
    """

    def __init__(self, yy: Array, zz: Array, yz: Array, order: int):
        self.yy, self.yz = yy, yz
        self.Q = yy * zz - yz * yz
        if np.any(~(self.Q > 0.0)):
            raise ValueError("degenerate section: r_y and r_z must be finite and not parallel (r_y × r_z ≠ 0)")
        self._powers: dict[tuple[float, float], Array] = {}
        if order >= 1:
            self.q = np.stack([zz, yy, -2.0 * yz], axis=1) / self.Q[:, None]

    def power(self, alpha: float, beta: float) -> Array:
        """yy^α Q^β, cached (several measures share a factor)."""
        key = (alpha, beta)
        if key not in self._powers:
            P = np.ones_like(self.yy)
            if alpha:
                P = P * self.yy**alpha
            if beta:
                P = P * self.Q**beta
            self._powers[key] = P
        return self._powers[key]

    def value(self, with_yz: bool, alpha: float, beta: float) -> Array:
        P = self.power(alpha, beta)
        return self.yz * P if with_yz else P

    def _sums(self, weighted: list[_Weighted]) -> Iterator[tuple[Array, Array, bool, float, float]]:
        """(c P, c yz^δ P, δ, α, β) for each (c, δ, α, β) in weighted."""
        for c, with_yz, alpha, beta in weighted:
            cP = c * self.power(alpha, beta)
            yield cP, (cP * self.yz if with_yz else cP), with_yz, alpha, beta

    def grad(self, weighted: list[_Weighted]) -> Array:
        """Σ c ∇f, (n, 3)."""
        A, B, C = (np.zeros_like(self.yy) for _ in range(3))
        for cP, cyP, with_yz, alpha, beta in self._sums(weighted):
            A += beta * cyP
            B += alpha * cyP
            if with_yz:
                C += cP
        g = A[:, None] * self.q
        g[:, 0] += B / self.yy
        g[:, 2] += C
        return g

    def hess(self, weighted: list[_Weighted]) -> Array:
        """Σ c ∇²f, (n, 3, 3)."""
        a1, a2, a3, a4, b1, b2 = (np.zeros_like(self.yy) for _ in range(6))
        for cP, cyP, with_yz, alpha, beta in self._sums(weighted):
            a1 += (beta * beta - beta) * cyP
            a2 += beta * cyP
            a3 += alpha * beta * cyP
            a4 += (alpha * alpha - alpha) * cyP
            if with_yz:
                b1 += beta * cP
                b2 += alpha * cP
        q, yy = self.q, self.yy
        H = a1[:, None, None] * (q[:, :, None] * q[:, None, :])
        H += (a2 / self.Q)[:, None, None] * _Q_HESS
        # rank-two updates e1qᵀ + qe1ᵀ (weight a3/yy) and e3qᵀ + qe3ᵀ (weight b1)
        r1 = (a3 / yy)[:, None] * q
        r3 = b1[:, None] * q
        H[:, 0, :] += r1
        H[:, :, 0] += r1
        H[:, 2, :] += r3
        H[:, :, 2] += r3
        H[:, 0, 0] += a4 / yy**2
        H[:, 0, 2] += b2 / yy
        H[:, 2, 0] += b2 / yy
        return H


def _measure_value(m: _Measure, inv: dict[str, Array], metric: _Metric) -> Array:
    return sum(s * inv[lin] * metric.value(d, a, b) for lin, s, d, a, b in m.terms)


def structural_strains(X: ArrayLike) -> tuple[Array, Array, Array]:
    """Raw structural measures at points X (..., 5, 3) ordered (r_x, r_y, r_z, r_yx, r_zx).

    Returns Gamma = Aᵀ r_x (..., 3), K = axial(Aᵀ ∂A/∂x) (..., 3) with axial(W) = (W32, W13, W21), and
    s = (r_y·r_y/2, r_z·r_z/2, r_y·r_z) (..., 3); A = [t_s, n_s, b_s] is the Gram-Schmidt section triad
    of eqs. 5-7. Evaluated at the reference state this tuple is the `reference` of structural_density.
    """
    Xf, lead = _flatten(X)
    inv, _ = _invariants(Xf, _ORDER)
    metric = _Metric(inv["yy"], inv["zz"], inv["yz"], order=0)
    measures = np.stack([_measure_value(m, inv, metric) for m in _MEASURES], axis=-1)
    s = np.stack([0.5 * inv["yy"], 0.5 * inv["zz"], inv["yz"]], axis=-1)
    return (measures[:, :3].reshape(lead + (3,)), measures[:, 3:].reshape(lead + (3,)),
            s.reshape(lead + (3,)))


# Levi-Civita symbol: ∂²det[u1, u2, u3]/∂u_a∂u_b = ε_ijk (u_c)_k for (a, b, c) cyclic.
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


def _dets(names: tuple[str, ...]) -> list[int]:
    """Third vectors w of the triple products det[r_y, r_z, w] among the invariants."""
    return [_INVARIANTS[k][1] for k in names if _INVARIANTS[k][0] == "det"]


@lru_cache(maxsize=None)
def _derivative_maps(names: tuple[str, ...]) -> tuple[Array, Array]:
    """Constant matrices of the invariants' derivatives, so that per point
        ∂I/∂X            = Fj @ Mj   (Fj = [X (15), z × w and w × y per triple product, c]),
        Σ_k w_k ∂²I_k/∂X² = Fc @ Mc   (Fc = [w_k per dot product, w_k (r_y, r_z, w) per triple product]);
    the sparse structure costs one dense matrix product instead of many strided writes."""
    nI, ws = len(names), _dets(names)
    Mj = np.zeros((15 + 6 * len(ws) + 3 * bool(ws), nI, 5, 3))
    Mc = np.zeros((nI - len(ws) + 9 * len(ws), 5, 3, 5, 3))
    fc, d = 0, 0
    for k, name in enumerate(names):
        kind, i, j = _INVARIANTS[name]
        if kind == "dot":
            for a in range(3):
                Mj[3 * j + a, k, i, a] += 1.0       # ∂(X_i·X_j)/∂X_i = X_j
                Mj[3 * i + a, k, j, a] += 1.0
                Mc[fc, i, a, j, a] += 1.0
                Mc[fc, j, a, i, a] += 1.0
            fc += 1
            continue
        # det[y, z, w]: gradients (z × w, w × y, c = y × z); Hessian blocks E(y) at (z, w), E(z) at
        # (w, y), E(w) at (y, z) with E(v)_ab = ε_abc v_c, and their transposes.
        for a in range(3):
            Mj[15 + 6 * d + a, k, RY, a] = 1.0
            Mj[15 + 6 * d + 3 + a, k, RZ, a] = 1.0
            Mj[15 + 6 * len(ws) + a, k, i, a] = 1.0
        for feature, (p, q) in enumerate(((RZ, i), (i, RY), (RY, RZ))):
            block = np.moveaxis(_EPS, 2, 0)       # block[c, a, b] = ε_abc
            Mc[fc + 3 * feature: fc + 3 * feature + 3, p, :, q, :] += block
            Mc[fc + 3 * feature: fc + 3 * feature + 3, q, :, p, :] += block.transpose(0, 2, 1)
        fc += 9
        d += 1
    return Mj.reshape(Mj.shape[0], nI * 15), Mc.reshape(Mc.shape[0], 225)


def _jacobian(X: Array, names: tuple[str, ...], c: Array | None) -> Array:
    """∂I/∂X of the invariants, (n, len(names), 15)."""
    Mj, _ = _derivative_maps(names)
    ws = _dets(names)
    parts = [X.reshape(-1, 15)]
    if ws:
        w = X[:, ws]
        rates = np.concatenate([np.cross(X[:, None, RZ], w), np.cross(w, X[:, None, RY])], axis=2)
        parts += [rates.reshape(-1, 6 * len(ws)), c]
    Fj = np.concatenate(parts, axis=1) if len(parts) > 1 else parts[0]
    return (Fj @ Mj).reshape(X.shape[0], len(names), 15)


def _gradient(X: Array, names: tuple[str, ...], c: Array | None, gW: Array) -> Array:
    """Σ_k ∂W/∂I_k ∂I_k/∂X (n, 5, 3) without forming ∂I/∂X (the order=1 path)."""
    g = np.zeros_like(X)
    for k, name in enumerate(names):
        kind, i, j = _INVARIANTS[name]
        w = gW[:, k, None]
        if kind == "dot":
            g[:, i] += w * X[:, j]
            g[:, j] += w * X[:, i]
        else:
            g[:, RY] += w * np.cross(X[:, RZ], X[:, i])
            g[:, RZ] += w * np.cross(X[:, i], X[:, RY])
            g[:, i] += w * c
    return g


def _invariant_curvature(X: Array, names: tuple[str, ...], gW: Array) -> Array:
    """Σ_k ∂W/∂I_k ∂²I_k/∂X² (n, 225): constant for dot products, linear in X for triple products."""
    _, Mc = _derivative_maps(names)
    dots = [k for k, name in enumerate(names) if _INVARIANTS[name][0] == "dot"]
    parts = [gW[:, dots]]
    for k, name in enumerate(names):
        if _INVARIANTS[name][0] == "det":
            parts.append((gW[:, k, None, None] * X[:, [RY, RZ, _INVARIANTS[name][1]]]).reshape(-1, 9))
    return np.concatenate(parts, axis=1) @ Mc


def structural_density(
    X: ArrayLike,
    reference: tuple[ArrayLike, ArrayLike, ArrayLike],
    stiffness: StructuralStiffness,
    terms: StructuralTerms = StructuralTerms(),
    order: int = 2,
) -> Array | tuple[Array, Array] | tuple[Array, Array, Array]:
    """Structural energy per unit reference length (eq. 27 in objective large-rotation measures).

    W = 1/2 [EA Γ1² + GAy Γ2² + GAz Γ3² + GJ K1² + EIy K2² + EIz K3²]
      + 1/2 [EA_sec (e_yy² + e_zz²) + GA_sec g_yz²],
    with Γ, K, s from structural_strains(X) minus `reference` = structural_strains(X0), and
    e_yy = s1 − s1₀, e_zz = s2 − s2₀, g_yz = s3 − s3₀ (the section-4 assumption h ≈ 0 as an energy).

    X has shape (..., 5, 3) in the order (r_x, r_y, r_z, r_yx, r_zx). Returns W (...) for order=0,
    (W, g) for order=1 and (W, g, H) for order=2, with g = ∂W/∂X (..., 5, 3) and the symmetric
    H = ∂²W/∂X² (..., 5, 3, 5, 3), both exact.
    """
    if order not in (0, 1, 2):
        raise ValueError(f"order must be 0, 1 or 2, got {order}")
    Xf, lead = _flatten(X)
    n = Xf.shape[0]
    measures = [m for m in _MEASURES if getattr(terms, m.switch)]
    W = np.zeros(n)
    if not measures and not terms.section:
        out = [W.reshape(lead), np.zeros(lead + (5, 3)), np.zeros(lead + (5, 3, 5, 3))]
        return out[0] if order == 0 else tuple(out[: order + 1])

    # Only the invariants that an active term reads are formed (a switched-off term costs nothing).
    needed = set(_METRIC) | {t[0] for m in measures for t in m.terms}
    names = tuple(k for k in _ORDER if k in needed)
    index = {k: i for i, k in enumerate(names)}
    inv, c = _invariants(Xf, names)
    nI = len(names)
    gW = np.zeros((n, nI)) if order >= 1 else None        # ∂W/∂I
    HW = np.zeros((n, nI, nI)) if order >= 2 else None    # ∂²W/∂I²

    if measures:
        metric = _Metric(inv["yy"], inv["zz"], inv["yz"], order)
        Gamma0, K0, _ = reference
        ref = np.concatenate([_per_point(Gamma0, lead, (3,)), _per_point(K0, lead, (3,))], axis=1)
        ref = ref[:, [m.slot for m in measures]]
        stiff = np.stack([_per_point(getattr(stiffness, m.stiffness), lead) for m in measures], axis=1)
        delta = np.stack([_measure_value(m, inv, metric) for m in measures], axis=1) - ref
        W += 0.5 * np.einsum("nm,nm->n", stiff, delta * delta)
    if measures and order >= 1:
        # m = Σ sign ℓ f(yy, zz, yz) is linear in each ℓ: ∂m/∂ℓ = sign f, ∂m/∂(yy, zz, yz) = Σ sign ℓ ∇f.
        G = np.zeros((n, len(measures), nI))
        for row, m in enumerate(measures):
            G[:, row, :3] = metric.grad([(s * inv[lin], d, a, b) for lin, s, d, a, b in m.terms])
            for lin, s, d, a, b in m.terms:
                G[:, row, index[lin]] += s * metric.value(d, a, b)
        kd = stiff * delta
        gW += np.einsum("nm,nmi->ni", kd, G)
    if measures and order >= 2:
        # 1/2 k δ² has Hessian k ∇m ∇mᵀ + k δ ∇²m; ∇²m has only the (metric, metric) block
        # Σ sign ℓ ∇²f and the (metric, ℓ) blocks sign ∇f, since m is linear in ℓ.
        HW += np.matmul(G.transpose(0, 2, 1) * stiff[:, None, :], G)
        flat = [(row, t) for row, m in enumerate(measures) for t in m.terms]
        HW[:, :3, :3] += metric.hess([(kd[:, row] * s * inv[lin], d, a, b) for row, (lin, s, d, a, b) in flat])
        for lin in dict.fromkeys(t[0] for _, t in flat):
            mixed = metric.grad([(kd[:, row] * s, d, a, b) for row, (other, s, d, a, b) in flat if other == lin])
            HW[:, :3, index[lin]] += mixed
            HW[:, index[lin], :3] += mixed

    if terms.section:
        s0 = _per_point(reference[2], lead, (3,))
        e_yy = 0.5 * inv["yy"] - s0[:, 0]
        e_zz = 0.5 * inv["zz"] - s0[:, 1]
        g_yz = inv["yz"] - s0[:, 2]
        EA_sec = _per_point(stiffness.EA_sec, lead)
        GA_sec = _per_point(stiffness.GA_sec, lead)
        W += 0.5 * (EA_sec * (e_yy**2 + e_zz**2) + GA_sec * g_yz**2)
        if order >= 1:
            gW[:, 0] += 0.5 * EA_sec * e_yy
            gW[:, 1] += 0.5 * EA_sec * e_zz
            gW[:, 2] += GA_sec * g_yz
        if order >= 2:
            HW[:, 0, 0] += 0.25 * EA_sec
            HW[:, 1, 1] += 0.25 * EA_sec
            HW[:, 2, 2] += GA_sec

    if order == 0:
        return W.reshape(lead)
    if order == 1:
        return W.reshape(lead), _gradient(Xf, names, c, gW).reshape(lead + (5, 3))
    J = _jacobian(Xf, names, c)
    g = np.einsum("nk,nkx->nx", gW, J)
    # H = Jᵀ (∂²W/∂I²) J + Σ_k ∂W/∂I_k ∂²I_k/∂X². The products are symmetric only up to round-off
    # and Newton solvers want it exact: form half of it (halving is exact) and add its transpose.
    HW *= 0.5
    P = np.matmul(J.transpose(0, 2, 1), np.matmul(HW, J))
    P += _invariant_curvature(Xf, names, 0.5 * gW).reshape(n, 15, 15)
    H = P + P.transpose(0, 2, 1)
    return W.reshape(lead), g.reshape(lead + (5, 3)), H.reshape(lead + (5, 3, 5, 3))
