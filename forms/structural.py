"""Structural energy density of eq. 27 in objective strains and curvatures, with exact gradient and Hessian.

Points are given as X (..., 6, 3) = (r_x, r_y, r_z, r_yx, r_zx, r_xx) on the centre line, with
r_yx = ∂r_y/∂x, r_zx = ∂r_z/∂x and r_xx = ∂²r/∂x². The bending curvatures K2, K3 are measured either

* on the centre line (``bending="centreline"``, the default, as in eq. 27 where bending is ∂²u/∂x²):
  κ = (r_x × r_xx)/(r_x·r_x) is the rotation rate of the unit tangent t = r_x/|r_x| per unit reference
  length (t' = κ × t, κ ⊥ t), and K2 = κ·n_s, K3 = κ·b_s; or
* from the section triad (``bending="section"``): K = axial(Aᵀ A'), A = [t_s, n_s, b_s], which reads
  r_yx, r_zx instead of r_xx. X may then also be (..., 5, 3) without r_xx (the former layout).

The twist K1, the strains Γ = Aᵀ r_x and the section metric s are the same in both.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Iterator, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# Order of the vectors in X (..., 6, 3); "section" bending also accepts the first five only.
RX, RY, RZ, RYX, RZX, RXX = range(6)
BENDING = ("centreline", "section")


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


class StructuralMeasures(tuple):
    """(Gamma, K, s) from structural_strains, remembering which bending measure K holds, so that
    structural_density can refuse a reference of the other kind. A plain 3-tuple is accepted too."""

    bending: str

    def __new__(cls, Gamma: Array, K: Array, s: Array, bending: str):
        self = super().__new__(cls, (Gamma, K, s))
        self.bending = bending
        return self

    def __getnewargs__(self):
        return (*self, self.bending)


class _Invariant(NamedTuple):
    kind: str   # "dot": X[a]·X[b];  "det": det[X[a], X[b], X[w]] = (X[a] × X[b])·X[w]
    a: int
    b: int
    w: int = -1


# Every measure is a rational function of rotation-invariant polynomials of X (dot and triple products),
# so objectivity holds by construction and the chain rule splits into a small dense part (invariants ->
# measures) and a fixed sparse part (X -> invariants). With c = r_y × r_z and k = r_x × r_xx:
_INVARIANTS: dict[str, _Invariant] = {
    "yy": _Invariant("dot", RY, RY),
    "zz": _Invariant("dot", RZ, RZ),
    "yz": _Invariant("dot", RY, RZ),
    "xx": _Invariant("dot", RX, RX),
    "x.y": _Invariant("dot", RX, RY),
    "x.z": _Invariant("dot", RX, RZ),
    "yx.y": _Invariant("dot", RYX, RY),
    "yx.z": _Invariant("dot", RYX, RZ),
    "c.x": _Invariant("det", RY, RZ, RX),
    "c.yx": _Invariant("det", RY, RZ, RYX),
    "c.zx": _Invariant("det", RY, RZ, RZX),
    "k.y": _Invariant("det", RX, RXX, RY),
    "k.z": _Invariant("det", RX, RXX, RZ),
}
_ORDER = tuple(_INVARIANTS)
# The invariants that enter nonlinearly (through yy^α Q^β xx^γ and the factor yz); all others enter
# linearly. The first three are always formed, "xx" only when a centre-line curvature is active.
_METRIC = ("yy", "zz", "yz")


class _Measure(NamedTuple):
    switch: str            # field of StructuralTerms
    stiffness: str         # field of StructuralStiffness
    slot: int              # 0-2: Γ1..Γ3, 3-5: K1..K3
    # terms (linear invariant ℓ, sign, times yz?, α, β, γ): m = Σ sign ℓ [yz] yy^α Q^β xx^γ
    terms: tuple[tuple[str, float, bool, float, float, float], ...]


# Q = yy zz − yz² = |r_y × r_z|², h = yz/yy (eq. 6), |r_y| = yy^½, |r_z − h r_y| = (Q/yy)^½, and
# t_s = c/|c|, n_s = r_y/|r_y|, b_s = (r_z − h r_y)/|r_z − h r_y| (eqs. 5-7). Then
#   Γ1 = t_s·r_x,  Γ2 = n_s·r_x,  Γ3 = b_s·r_x,
#   K1 = b_s·n_s' = b_s·r_yx/|r_y|,
# section:     K2 = t_s·b_s' = t_s·(r_zx − h r_yx)/|r_z − h r_y|,  K3 = n_s·t_s' = −t_s·r_yx/|r_y|,
# centre line: K2 = κ·n_s = k·r_y/(|r_y| xx),  K3 = κ·b_s = k·(r_z − h r_y)/(|r_z − h r_y| xx),
# which written in the invariants gives the tables below.
_COMMON: tuple[_Measure, ...] = (
    _Measure("axial", "EA", 0, (("c.x", 1.0, False, 0.0, -0.5, 0.0),)),
    _Measure("shear", "GAy", 1, (("x.y", 1.0, False, -0.5, 0.0, 0.0),)),
    _Measure("shear", "GAz", 2, (("x.z", 1.0, False, 0.5, -0.5, 0.0), ("x.y", -1.0, True, -0.5, -0.5, 0.0))),
    _Measure("torsion", "GJ", 3, (("yx.z", 1.0, False, 0.0, -0.5, 0.0), ("yx.y", -1.0, True, -1.0, -0.5, 0.0))),
)
_MEASURES: dict[str, tuple[_Measure, ...]] = {
    "section": _COMMON + (
        _Measure("bending", "EIy", 4, (("c.zx", 1.0, False, 0.5, -1.0, 0.0), ("c.yx", -1.0, True, -0.5, -1.0, 0.0))),
        _Measure("bending", "EIz", 5, (("c.yx", -1.0, False, -0.5, -0.5, 0.0),)),
    ),
    "centreline": _COMMON + (
        _Measure("bending", "EIy", 4, (("k.y", 1.0, False, -0.5, 0.0, -1.0),)),
        _Measure("bending", "EIz", 5, (("k.z", 1.0, False, 0.5, -0.5, -1.0), ("k.y", -1.0, True, -0.5, -0.5, -1.0))),
    ),
}

# Hessian of Q with respect to (yy, zz, yz).
_Q_HESS = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -2.0]])


def _check_bending(bending: str) -> None:
    if bending not in BENDING:
        raise ValueError(f"bending must be one of {BENDING}, got {bending!r}")


def _flatten(X: ArrayLike, bending: str) -> tuple[Array, tuple[int, ...]]:
    X = np.asarray(X, dtype=np.float64)
    shapes = ((6, 3),) if bending == "centreline" else ((6, 3), (5, 3))
    if X.ndim < 2 or X.shape[-2:] not in shapes:
        raise ValueError(
            f"X must have shape (..., 6, 3) = (r_x, r_y, r_z, r_yx, r_zx, r_xx)"
            + (" (or (..., 5, 3) without r_xx)" if bending == "section" else
               "; only bending='section' accepts (..., 5, 3) without r_xx")
            + f", got {X.shape}")
    lead = X.shape[:-2]
    return X.reshape((-1,) + X.shape[-2:]), lead


def _per_point(value: ArrayLike, lead: tuple[int, ...], tail: tuple[int, ...] = ()) -> Array:
    """value broadcast to lead + tail and flattened over lead (copy only when needed)."""
    return np.broadcast_to(np.asarray(value, dtype=np.float64), lead + tail).reshape((-1,) + tail)


def _dot(a: Array, b: Array) -> Array:
    return np.einsum("ni,ni->n", a, b)


def _invariants(X: Array, names: tuple[str, ...]) -> tuple[dict[str, Array], dict[tuple[int, int], Array]]:
    """Values of the named invariants and the cross products X[a] × X[b] of their triple products."""
    crosses: dict[tuple[int, int], Array] = {}
    values = {}
    for name in names:
        inv = _INVARIANTS[name]
        if inv.kind == "dot":
            values[name] = _dot(X[:, inv.a], X[:, inv.b])
            continue
        pair = (inv.a, inv.b)
        if pair not in crosses:
            crosses[pair] = np.cross(X[:, inv.a], X[:, inv.b])
        values[name] = _dot(crosses[pair], X[:, inv.w])
    return values, crosses


# (coefficient c (n,), times yz?, α, β, γ): one weighted coefficient function c [yz] yy^α Q^β xx^γ.
_Weighted = tuple[Array, bool, float, float, float]


class _Metric:
    """The coefficient functions f = [yz] yy^α Q^β xx^γ of the measures (Q = yy zz − yz² = |r_y × r_z|²)
    and weighted sums Σ c_f ∇f, Σ c_f ∇²f of their derivatives with respect to (yy, zz, yz[, xx]).

    With ln P = α ln yy + β ln Q + γ ln xx, q = ∇Q/Q = (zz, yy, −2 yz, 0)/Q and v = ∇ ln P =
    α/yy e1 + β q + γ/xx e4:
        ∇P  = P v,
        ∇²P = P [v vᵀ − α/yy² e1e1ᵀ − γ/xx² e4e4ᵀ + β (∇²Q/Q − qqᵀ)],
    and the factor yz (zero for an orthogonal section, so kept out of the logarithm) by the product rule
        ∇(yz P) = yz ∇P + P e3,   ∇²(yz P) = yz ∇²P + e3∇Pᵀ + ∇Pe3ᵀ.
    Summing the scalar coefficients first leaves a fixed number of (n, m, m) updates per Hessian,
    whatever the number of terms. xx is a variable (m = 4) only when given.
    """

    def __init__(self, yy: Array, zz: Array, yz: Array, xx: Array | None, order: int):
        self.yy, self.yz, self.xx = yy, yz, xx
        self.Q = yy * zz - yz * yz
        if np.any(~(self.Q > 0.0)):
            raise ValueError("degenerate section: r_y and r_z must be finite and not parallel (r_y × r_z ≠ 0)")
        if xx is not None and np.any(~(xx > 0.0)):
            raise ValueError("degenerate centre line: r_x must be finite and nonzero")
        self.m = 3 if xx is None else 4
        self._powers: dict[tuple[float, float, float], Array] = {}
        if order >= 1:
            self.q = np.zeros((yy.shape[0], self.m))
            self.q[:, 0], self.q[:, 1], self.q[:, 2] = zz, yy, -2.0 * yz
            self.q /= self.Q[:, None]

    def power(self, alpha: float, beta: float, gamma: float) -> Array:
        """yy^α Q^β xx^γ, cached (several measures share a factor)."""
        key = (alpha, beta, gamma)
        if key not in self._powers:
            P = np.ones_like(self.yy)
            if alpha:
                P = P * self.yy**alpha
            if beta:
                P = P * self.Q**beta
            if gamma:
                P = P * self.xx**gamma
            self._powers[key] = P
        return self._powers[key]

    def value(self, with_yz: bool, alpha: float, beta: float, gamma: float) -> Array:
        P = self.power(alpha, beta, gamma)
        return self.yz * P if with_yz else P

    def _sums(self, weighted: list[_Weighted]) -> Iterator[tuple[Array, Array, bool, float, float, float]]:
        """(c P, c yz^δ P, δ, α, β, γ) for each (c, δ, α, β, γ) in weighted."""
        for c, with_yz, alpha, beta, gamma in weighted:
            cP = c * self.power(alpha, beta, gamma)
            yield cP, (cP * self.yz if with_yz else cP), with_yz, alpha, beta, gamma

    def grad(self, weighted: list[_Weighted]) -> Array:
        """Σ c ∇f, (n, m)."""
        A, B, C, D = (np.zeros_like(self.yy) for _ in range(4))
        for cP, cyP, with_yz, alpha, beta, gamma in self._sums(weighted):
            A += beta * cyP
            B += alpha * cyP
            C += gamma * cyP
            if with_yz:
                D += cP
        g = A[:, None] * self.q
        g[:, 0] += B / self.yy
        g[:, 2] += D
        if self.m == 4:
            g[:, 3] += C / self.xx
        return g

    def hess(self, weighted: list[_Weighted]) -> Array:
        """Σ c ∇²f, (n, m, m)."""
        z = np.zeros_like(self.yy)
        qq, qh, q1, q4, e11, e44, e14, b3q, b31, b34 = (z.copy() for _ in range(10))
        for cP, cyP, with_yz, alpha, beta, gamma in self._sums(weighted):
            qq += (beta * beta - beta) * cyP
            qh += beta * cyP
            q1 += alpha * beta * cyP
            e11 += (alpha * alpha - alpha) * cyP
            if self.m == 4:
                q4 += gamma * beta * cyP
                e44 += (gamma * gamma - gamma) * cyP
                e14 += alpha * gamma * cyP
            if with_yz:
                b3q += beta * cP
                b31 += alpha * cP
                b34 += gamma * cP
        q, yy, xx = self.q, self.yy, self.xx
        H = qq[:, None, None] * (q[:, :, None] * q[:, None, :])
        H[:, :3, :3] += (qh / self.Q)[:, None, None] * _Q_HESS
        # rank-two updates e_i wᵀ + w e_iᵀ
        for i, w in ((0, (q1 / yy)[:, None] * q), (2, b3q[:, None] * q)):
            H[:, i, :] += w
            H[:, :, i] += w
        H[:, 0, 0] += e11 / yy**2
        H[:, 0, 2] += b31 / yy
        H[:, 2, 0] += b31 / yy
        if self.m == 4:
            w = (q4 / xx)[:, None] * q
            H[:, 3, :] += w
            H[:, :, 3] += w
            H[:, 3, 3] += e44 / xx**2
            H[:, 0, 3] += e14 / (yy * xx)
            H[:, 3, 0] += e14 / (yy * xx)
            H[:, 2, 3] += b34 / xx
            H[:, 3, 2] += b34 / xx
        return H


def _needs_xx(measures: tuple[_Measure, ...] | list[_Measure]) -> bool:
    return any(t[5] for m in measures for t in m.terms)


def _names_of(measures) -> set[str]:
    needed = set(_METRIC) | {t[0] for m in measures for t in m.terms}
    if _needs_xx(measures):
        needed.add("xx")
    return needed


def _measure_value(m: _Measure, inv: dict[str, Array], metric: _Metric) -> Array:
    return sum(s * inv[lin] * metric.value(d, a, b, c) for lin, s, d, a, b, c in m.terms)


def structural_strains(X: ArrayLike, bending: str = "centreline") -> StructuralMeasures:
    """Raw structural measures at points X (..., 6, 3) ordered (r_x, r_y, r_z, r_yx, r_zx, r_xx)
    ((..., 5, 3) without r_xx is accepted for bending="section").

    Returns (Gamma, K, s), each (..., 3): Gamma = Aᵀ r_x with A = [t_s, n_s, b_s] the Gram-Schmidt section
    triad of eqs. 5-7; s = (r_y·r_y/2, r_z·r_z/2, r_y·r_z); K = (K1, K2, K3) with the twist K1 = b_s·n_s'
    and the bending curvatures K2 (about n_s), K3 (about b_s), for bending="centreline" the components
    κ·n_s, κ·b_s of κ = (r_x × r_xx)/(r_x·r_x), for bending="section" those of axial(Aᵀ A'). All are per
    unit reference length x. Evaluated at the reference state this is the `reference` of
    structural_density (with the same `bending`).
    """
    _check_bending(bending)
    Xf, lead = _flatten(X, bending)
    measures = _MEASURES[bending]
    inv, _ = _invariants(Xf, tuple(k for k in _ORDER if k in _names_of(measures)))
    metric = _Metric(inv["yy"], inv["zz"], inv["yz"], inv.get("xx"), order=0)
    values = np.stack([_measure_value(m, inv, metric) for m in measures], axis=-1)
    s = np.stack([0.5 * inv["yy"], 0.5 * inv["zz"], inv["yz"]], axis=-1)
    return StructuralMeasures(values[:, :3].reshape(lead + (3,)), values[:, 3:].reshape(lead + (3,)),
                              s.reshape(lead + (3,)), bending)


# Levi-Civita symbol: ∂²det[u1, u2, u3]/∂u_a∂u_b = ε_ijk (u_c)_k for (a, b, c) cyclic.
_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


def _split(names: tuple[str, ...]) -> tuple[list[int], list[int], list[tuple[int, int]]]:
    """Positions of the dot and of the triple products among names, and the distinct pairs (a, b)."""
    dots = [k for k, n in enumerate(names) if _INVARIANTS[n].kind == "dot"]
    dets = [k for k, n in enumerate(names) if _INVARIANTS[n].kind == "det"]
    pairs = list(dict.fromkeys((_INVARIANTS[names[k]].a, _INVARIANTS[names[k]].b) for k in dets))
    return dots, dets, pairs


@lru_cache(maxsize=None)
def _derivative_maps(names: tuple[str, ...], nvec: int) -> tuple[Array, Array]:
    """Constant matrices of the invariants' derivatives, so that per point
        ∂I/∂X             = Fj @ Mj   (Fj = [X, (X_b × X_w, X_w × X_a) per triple product, X_a × X_b per pair]),
        Σ_k w_k ∂²I_k/∂X² = Fc @ Mc   (Fc = [w_k per dot product, w_k (X_a, X_b, X_w) per triple product]);
    the sparse structure costs one dense matrix product instead of many strided writes."""
    nI, nX = len(names), 3 * nvec
    dots, dets, pairs = _split(names)
    Mj = np.zeros((nX + 6 * len(dets) + 3 * len(pairs), nI, nvec, 3))
    Mc = np.zeros((len(dots) + 9 * len(dets), nvec, 3, nvec, 3))
    for fc, k in enumerate(dots):
        inv = _INVARIANTS[names[k]]
        for a in range(3):
            Mj[3 * inv.b + a, k, inv.a, a] += 1.0        # ∂(X_a·X_b)/∂X_a = X_b
            Mj[3 * inv.a + a, k, inv.b, a] += 1.0
            Mc[fc, inv.a, a, inv.b, a] += 1.0
            Mc[fc, inv.b, a, inv.a, a] += 1.0
    block = np.moveaxis(_EPS, 2, 0)                      # block[c, a, b] = ε_abc
    for d, k in enumerate(dets):
        inv = _INVARIANTS[names[k]]
        p = pairs.index((inv.a, inv.b))
        # det[u_a, u_b, u_w]: gradients (u_b × u_w, u_w × u_a, u_a × u_b); Hessian blocks E(u_a) at
        # (b, w), E(u_b) at (w, a), E(u_w) at (a, b) with E(v)_ij = ε_ijc v_c, and their transposes.
        for a in range(3):
            Mj[nX + 6 * d + a, k, inv.a, a] = 1.0
            Mj[nX + 6 * d + 3 + a, k, inv.b, a] = 1.0
            Mj[nX + 6 * len(dets) + 3 * p + a, k, inv.w, a] = 1.0
        f0 = len(dots) + 9 * d
        for feature, (i, j) in enumerate(((inv.b, inv.w), (inv.w, inv.a), (inv.a, inv.b))):
            Mc[f0 + 3 * feature: f0 + 3 * feature + 3, i, :, j, :] += block
            Mc[f0 + 3 * feature: f0 + 3 * feature + 3, j, :, i, :] += block.transpose(0, 2, 1)
    return Mj.reshape(Mj.shape[0], nI * nX), Mc.reshape(Mc.shape[0], nX * nX)


def _jacobian(X: Array, names: tuple[str, ...], crosses: dict[tuple[int, int], Array]) -> Array:
    """∂I/∂X of the invariants, (n, len(names), 3 nvec)."""
    n, nvec = X.shape[:2]
    Mj, _ = _derivative_maps(names, nvec)
    _, dets, pairs = _split(names)
    parts = [X.reshape(n, -1)]
    if dets:
        A = X[:, [_INVARIANTS[names[k]].a for k in dets]]
        B = X[:, [_INVARIANTS[names[k]].b for k in dets]]
        W = X[:, [_INVARIANTS[names[k]].w for k in dets]]
        rates = np.concatenate([np.cross(B, W), np.cross(W, A)], axis=2)
        parts += [rates.reshape(n, -1)] + [crosses[p] for p in pairs]
    Fj = np.concatenate(parts, axis=1) if len(parts) > 1 else parts[0]
    return (Fj @ Mj).reshape(n, len(names), 3 * nvec)


def _gradient(X: Array, names: tuple[str, ...], crosses: dict[tuple[int, int], Array], gW: Array) -> Array:
    """Σ_k ∂W/∂I_k ∂I_k/∂X (n, nvec, 3) without forming ∂I/∂X (the order=1 path)."""
    g = np.zeros_like(X)
    for k, name in enumerate(names):
        inv = _INVARIANTS[name]
        w = gW[:, k, None]
        if inv.kind == "dot":
            g[:, inv.a] += w * X[:, inv.b]
            g[:, inv.b] += w * X[:, inv.a]
        else:
            g[:, inv.a] += w * np.cross(X[:, inv.b], X[:, inv.w])
            g[:, inv.b] += w * np.cross(X[:, inv.w], X[:, inv.a])
            g[:, inv.w] += w * crosses[(inv.a, inv.b)]
    return g


def _invariant_curvature(X: Array, names: tuple[str, ...], gW: Array) -> Array:
    """Σ_k ∂W/∂I_k ∂²I_k/∂X² (n, (3 nvec)²): constant for dot products, linear in X for triple products."""
    n, nvec = X.shape[:2]
    _, Mc = _derivative_maps(names, nvec)
    dots, dets, _ = _split(names)
    parts = [gW[:, dots]]
    for k in dets:
        inv = _INVARIANTS[names[k]]
        parts.append((gW[:, k, None, None] * X[:, [inv.a, inv.b, inv.w]]).reshape(n, 9))
    return np.concatenate(parts, axis=1) @ Mc


def structural_density(
    X: ArrayLike,
    reference: tuple[ArrayLike, ArrayLike, ArrayLike],
    stiffness: StructuralStiffness,
    terms: StructuralTerms = StructuralTerms(),
    order: int = 2,
    bending: str = "centreline",
) -> Array | tuple[Array, Array] | tuple[Array, Array, Array]:
    """Structural energy per unit reference length (eq. 27 in objective large-rotation measures).

    W = 1/2 [EA Γ1² + GAy Γ2² + GAz Γ3² + GJ K1² + EIy K2² + EIz K3²]
      + 1/2 [EA_sec (e_yy² + e_zz²) + GA_sec g_yz²],
    with Γ, K, s from structural_strains(X, bending) minus `reference` = structural_strains(X0, bending),
    and e_yy = s1 − s1₀, e_zz = s2 − s2₀, g_yz = s3 − s3₀ (the section-4 assumption h ≈ 0 as an energy).

    X has shape (..., 6, 3) in the order (r_x, r_y, r_z, r_yx, r_zx, r_xx); bending="section" also
    accepts (..., 5, 3). `bending` selects the curvature measure of K2, K3 (see structural_strains); a
    reference returned by structural_strains must have been computed with the same one. Returns W (...)
    for order=0, (W, g) for order=1 and (W, g, H) for order=2, with g = ∂W/∂X shaped like X and the
    exactly symmetric H = ∂²W/∂X² (..., nvec, 3, nvec, 3), both exact.
    """
    if order not in (0, 1, 2):
        raise ValueError(f"order must be 0, 1 or 2, got {order}")
    _check_bending(bending)
    tag = getattr(reference, "bending", bending)
    if tag != bending:
        raise ValueError(f"reference holds {tag!r} curvatures but bending={bending!r}")
    Xf, lead = _flatten(X, bending)
    n, nvec = Xf.shape[:2]
    measures = [m for m in _MEASURES[bending] if getattr(terms, m.switch)]
    W = np.zeros(n)
    if not measures and not terms.section:
        out = [W.reshape(lead), np.zeros(lead + (nvec, 3)), np.zeros(lead + (nvec, 3, nvec, 3))]
        return out[0] if order == 0 else tuple(out[: order + 1])

    # Only the invariants that an active term reads are formed (a switched-off term costs nothing).
    names = tuple(k for k in _ORDER if k in _names_of(measures))
    index = {k: i for i, k in enumerate(names)}
    inv, crosses = _invariants(Xf, names)
    nI = len(names)
    gW = np.zeros((n, nI)) if order >= 1 else None        # ∂W/∂I
    HW = np.zeros((n, nI, nI)) if order >= 2 else None    # ∂²W/∂I²

    if measures:
        metric = _Metric(inv["yy"], inv["zz"], inv["yz"], inv.get("xx"), order)
        nm = metric.m                                      # the nonlinear invariants are names[:nm]
        Gamma0, K0, _ = reference
        ref = np.concatenate([_per_point(Gamma0, lead, (3,)), _per_point(K0, lead, (3,))], axis=1)
        ref = ref[:, [m.slot for m in measures]]
        stiff = np.stack([_per_point(getattr(stiffness, m.stiffness), lead) for m in measures], axis=1)
        delta = np.stack([_measure_value(m, inv, metric) for m in measures], axis=1) - ref
        W += 0.5 * np.einsum("nm,nm->n", stiff, delta * delta)
    if measures and order >= 1:
        # m = Σ sign ℓ f(yy, zz, yz, xx) is linear in each ℓ: ∂m/∂ℓ = sign f, ∂m/∂(metric) = Σ sign ℓ ∇f.
        G = np.zeros((n, len(measures), nI))
        for row, m in enumerate(measures):
            G[:, row, :nm] = metric.grad([(s * inv[lin], d, a, b, c) for lin, s, d, a, b, c in m.terms])
            for lin, s, d, a, b, c in m.terms:
                G[:, row, index[lin]] += s * metric.value(d, a, b, c)
        kd = stiff * delta
        gW += np.einsum("nm,nmi->ni", kd, G)
    if measures and order >= 2:
        # 1/2 k δ² has Hessian k ∇m ∇mᵀ + k δ ∇²m; ∇²m has only the (metric, metric) block
        # Σ sign ℓ ∇²f and the (metric, ℓ) blocks sign ∇f, since m is linear in ℓ.
        HW += np.matmul(G.transpose(0, 2, 1) * stiff[:, None, :], G)
        flat = [(row, t) for row, m in enumerate(measures) for t in m.terms]
        HW[:, :nm, :nm] += metric.hess([(kd[:, row] * s * inv[lin], d, a, b, c)
                                        for row, (lin, s, d, a, b, c) in flat])
        for lin in dict.fromkeys(t[0] for _, t in flat):
            mixed = metric.grad([(kd[:, row] * s, d, a, b, c)
                                 for row, (other, s, d, a, b, c) in flat if other == lin])
            HW[:, :nm, index[lin]] += mixed
            HW[:, index[lin], :nm] += mixed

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
        return W.reshape(lead), _gradient(Xf, names, crosses, gW).reshape(lead + (nvec, 3))
    J = _jacobian(Xf, names, crosses)
    g = np.einsum("nk,nkx->nx", gW, J)
    # H = Jᵀ (∂²W/∂I²) J + Σ_k ∂W/∂I_k ∂²I_k/∂X². The products are symmetric only up to round-off
    # and Newton solvers want it exact: form half of it (halving is exact) and add its transpose.
    HW *= 0.5
    nX = 3 * nvec
    P = np.matmul(J.transpose(0, 2, 1), np.matmul(HW, J))
    P += _invariant_curvature(Xf, names, 0.5 * gW).reshape(n, nX, nX)
    H = P + P.transpose(0, 2, 1)
    return W.reshape(lead), g.reshape(lead + (nvec, 3)), H.reshape(lead + (nvec, 3, nvec, 3))
