"""The polynomial view of the element family (paper eqs. 1-2, section 8): the coefficients a, b, c of eq. 1 with n = 7 and
their exact conversion to and from the 24 nodal coordinates.

Per element, in the element coordinate x from 0 to l (the reference arc length from the element's first node),

    r_1 = a0 + a1 x + a2 y + a3 z + a4 xy + a5 xz + a6 x^2 + a7 x^3        (eq. 1 with n = 7)

and likewise r_2 with b, r_3 with c. Coefficient k of the three components is row k of a (..., 8, 3) array
C = [a | b | c]; the functions below take and return a, b, c separately, as the paper lists them.

The element of ``ancf_fem.fe.element`` is exactly this polynomial: r0 cubic Hermite in x, r_y and r_z linear, so

    r0(x) = a0 + a1 x + a6 x^2 + a7 x^3,   r_y(x) = a2 + a4 x,   r_z(x) = a3 + a5 x

(a, b, c stacked per term). The quintic member of the family (``Beam(..., order=5)``) is eq. 1 with n = 9 plus the
x^2 y, x^3 y, x^2 z, x^3 z terms of its cubic section gradients: ``QUINTIC_TERMS`` and the ``quintic_*`` functions
at the end convert it by a solve of its 14 x 14 nodal map.

Both directions are closed forms (no linear solve), obtained from the Hermite and linear shape functions:

    nodal -> coefficients:  a0 = r_A, a1 = r_xA, a2 = r_yA, a3 = r_zA, a4 = (r_yB - r_yA)/l, a5 = (r_zB - r_zA)/l,
                            a6 = (3 D - l d)/l^2, a7 = (l d - 2 D)/l^3   with D = r_B - r_A - l r_xA, d = r_xB - r_xA;
    coefficients -> nodal:  r_A = a0, r_xA = a1, r_yA = a2, r_zA = a3, r_B = a0 + a1 l + a6 l^2 + a7 l^3,
                            r_xB = a1 + 2 a6 l + 3 a7 l^2, r_yB = a2 + a4 l, r_zB = a3 + a5 l.

The equivalent 24 x 24 map (evaluate the polynomial and its x-derivative at the nodes) is ``nodal_map``; the
tests check the closed forms against a solve with it.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .kinematics import section_triad

#: the terms of eq. 1 with n = 7, in coefficient order
TERMS = ("1", "x", "y", "z", "xy", "xz", "x^2", "x^3")


class PolynomialField(NamedTuple):
    """r and its gradients at points (x, y, z) of an element, each (..., 3)."""

    r: np.ndarray
    r_x: np.ndarray
    r_y: np.ndarray
    r_z: np.ndarray


def _length(l) -> np.ndarray:
    l = np.asarray(l, dtype=float)
    if not np.all(np.isfinite(l)) or np.any(l == 0.0):
        raise ValueError(f"element length l must be finite and nonzero, got {l!r}")
    return l


def _stack(a, b, c) -> np.ndarray:
    """[a | b | c] as (..., 8, 3)."""
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    if a.shape[-1:] != (8,):
        raise ValueError(f"coefficient vectors must have 8 entries (eq. 1 with n = 7), got shape {a.shape}")
    return np.stack([a, b, c], axis=-1)


def coefficients_from_nodal(e, l) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients (a, b, c), each (..., 8), of eq. 1 from the 24 nodal coordinates e (..., 24) of elements of
    length l (broadcast with e's leading shape). e is node-major: r, r_x, r_y, r_z at x = 0, then at x = l."""
    e = np.asarray(e, dtype=float)
    if e.shape[-1:] != (24,):
        raise ValueError(f"e must hold 24 nodal coordinates per element, got shape {e.shape}")
    l = _length(l)[..., None]                              # against the component axis
    v = e.reshape(e.shape[:-1] + (2, 4, 3))                # (..., node, vector, component)
    rA, rxA, ryA, rzA = (v[..., 0, k, :] for k in range(4))
    rB, rxB, ryB, rzB = (v[..., 1, k, :] for k in range(4))
    D = rB - rA - l * rxA
    d = rxB - rxA
    C = np.stack(np.broadcast_arrays(rA, rxA, ryA, rzA, (ryB - ryA) / l, (rzB - rzA) / l,
                                     (3.0 * D - l * d) / l**2, (l * d - 2.0 * D) / l**3), axis=-2)
    return C[..., 0], C[..., 1], C[..., 2]


def nodal_from_coefficients(a, b, c, l) -> np.ndarray:
    """The 24 nodal coordinates e (..., 24) of elements of length l from the coefficients a, b, c (..., 8)."""
    C = _stack(a, b, c)
    l = _length(l)[..., None]
    a0, a1, a2, a3, a4, a5, a6, a7 = (C[..., k, :] for k in range(8))
    node_a = (a0, a1, a2, a3)
    node_b = (a0 + l * (a1 + l * (a6 + l * a7)), a1 + l * (2.0 * a6 + 3.0 * l * a7), a2 + l * a4, a3 + l * a5)
    v = np.stack(np.broadcast_arrays(*node_a, *node_b), axis=-2)   # (..., 8 nodal vectors, 3)
    return v.reshape(v.shape[:-2] + (24,))


def nodal_map(l: float) -> np.ndarray:
    """The 8 x 8 scalar map from the coefficients of one component to the nodal values (r, r_x, r_y, r_z at
    x = 0 and x = l of that component): the polynomial and its x-derivative evaluated at the nodes. Its inverse is
    the closed form of ``coefficients_from_nodal``."""
    l = float(_length(l))
    B = np.zeros((8, 8))
    for a, x in enumerate((0.0, l)):
        B[4 * a + 0, [0, 1, 6, 7]] = [1.0, x, x**2, x**3]       # r0(x)
        B[4 * a + 1, [1, 6, 7]] = [1.0, 2.0 * x, 3.0 * x**2]    # r0'(x)
        B[4 * a + 2, [2, 4]] = [1.0, x]                         # r_y(x)
        B[4 * a + 3, [3, 5]] = [1.0, x]                         # r_z(x)
    return B


def evaluate_polynomial(a, b, c, x, y=0.0, z=0.0) -> PolynomialField:
    """r of eq. 1 and its gradients r_x, r_y, r_z at (x, y, z); a, b, c (..., 8) broadcast against x, y, z.
    Each output is broadcast shape + (3,)."""
    C = _stack(a, b, c)
    x, y, z = (np.asarray(v, dtype=float)[..., None] for v in (x, y, z))
    k = [C[..., i, :] for i in range(8)]
    r = k[0] + k[1] * x + k[2] * y + k[3] * z + k[4] * x * y + k[5] * x * z + k[6] * x**2 + k[7] * x**3
    r_x = k[1] + k[4] * y + k[5] * z + 2.0 * k[6] * x + 3.0 * k[7] * x**2
    r_y = k[2] + k[4] * x
    r_z = k[3] + k[5] * x
    r, r_x, r_y, r_z = np.broadcast_arrays(r, r_x, r_y, r_z)
    return PolynomialField(r, r_x, r_y, r_z)


def polynomial_triad(a, b, c, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Section triad (t_s, n_s, b_s) of eqs. 5-7 at x from the coefficients (raises where r_y, r_z degenerate,
    e.g. for the centre-line-only coefficients of Fig. 7)."""
    f = evaluate_polynomial(a, b, c, x)
    return section_triad(f.r_y, f.r_z)


def beam_coefficients(model, q, beam) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients (a, b, c), each (n_elem, 8) (cubic element) or (n_elem, 14) (quintic element, the terms
    ``QUINTIC_TERMS``), of every element of a beam of a model in state q, with x the reference arc length
    measured from each element's first node (l the element's reference length)."""
    b = model.beam(beam)
    if not b.family.has_section:
        raise ValueError(f"beam {b.name!r} is a cable: the polynomial view (eq. 1) covers the beam elements with "
                         "section terms (order 3 or 5)")
    qb = np.asarray(model.beam_state(q, b), dtype=float)
    m = b.family.per_node
    dofs = m * np.arange(b.elements)[:, None] + np.arange(2 * m)[None, :]
    if b.family.name == "quintic":
        C = quintic_coefficients_from_nodal(qb[dofs], np.diff(b.s_nodes))
        return C[..., 0], C[..., 1], C[..., 2]
    return coefficients_from_nodal(qb[dofs], np.diff(b.s_nodes))


def table(a, b, c, digits: int = 6) -> str:
    """The coefficients as a text table, one row per term of eq. 1."""
    C = _stack(a, b, c)
    if C.ndim != 2:
        raise ValueError(f"table takes the coefficients of one element, got shape {C.shape[:-1]}")
    w = digits + 8
    lines = [f"{'term':>5} {'a':>{w}} {'b':>{w}} {'c':>{w}}"]
    for k, t in enumerate(TERMS):
        lines.append(f"{t:>5} " + " ".join(f"{v:{w}.{digits}g}" for v in C[k]))
    return "\n".join(lines)


# ---- the quintic member of the element family ------------------------------------------------------------------
#: eq. 1 with n = 9 (r0 quintic in x) extended by the x^2 and x^3 section terms that its cubic Hermite section
#: gradients need (eq. 1 keeps r_y, r_z linear in x); coefficient order of the quintic polynomial view
QUINTIC_TERMS = ("1", "x", "y", "z", "xy", "xz", "x^2", "x^3", "x^4", "x^5", "x^2 y", "x^3 y", "x^2 z", "x^3 z")
#: (column of [r0 | r_y | r_z], power of x) of each term
_QUINTIC_TERM_KIND = ((0, 0), (0, 1), (1, 0), (2, 0), (1, 1), (2, 1), (0, 2), (0, 3), (0, 4), (0, 5),
                      (1, 2), (1, 3), (2, 2), (2, 3))


def quintic_nodal_map(l) -> np.ndarray:
    """(..., 14, 14) map from the coefficients of one component (``QUINTIC_TERMS``) to the element's 14 nodal
    scalars of that component (node-major r, r_x, r_xx, r_y, r_yx, r_z, r_zx at x = 0, then at x = l): each
    nodal vector is the derivative of its column's polynomial at the node."""
    from ..fe.element import QUINTIC
    l = _length(l)
    B = np.zeros(l.shape + (14, 14))
    for a in range(2):
        x = 0.0 * l if a == 0 else l
        for k, (col, der) in enumerate(zip(QUINTIC.columns, QUINTIC.derivatives)):
            for j, (tcol, p) in enumerate(_QUINTIC_TERM_KIND):
                if tcol == col and p >= der:
                    B[..., 7 * a + k, j] = float(np.prod(np.arange(p - der + 1, p + 1))) * x ** (p - der)
    return B


def quintic_coefficients_from_nodal(e, l) -> np.ndarray:
    """Coefficients C (..., 14, 3) (rows ``QUINTIC_TERMS``, columns the components) from the 42 nodal
    coordinates e (..., 42) of quintic elements of length l: the solve of ``quintic_nodal_map``."""
    e = np.asarray(e, dtype=float)
    if e.shape[-1:] != (42,):
        raise ValueError(f"e must hold 42 nodal coordinates per quintic element, got shape {e.shape}")
    v = e.reshape(e.shape[:-1] + (14, 3))
    B = np.broadcast_to(quintic_nodal_map(l), v.shape[:-2] + (14, 14))
    return np.linalg.solve(B, v)


def quintic_nodal_from_coefficients(C, l) -> np.ndarray:
    """The 42 nodal coordinates (..., 42) of quintic elements of length l from their coefficients C (..., 14, 3)."""
    C = np.asarray(C, dtype=float)
    if C.shape[-2:] != (14, 3):
        raise ValueError(f"C must have shape (..., 14, 3) (QUINTIC_TERMS x components), got {C.shape}")
    v = quintic_nodal_map(l) @ C
    return v.reshape(v.shape[:-2] + (42,))


def evaluate_quintic(C, x, y=0.0, z=0.0) -> PolynomialField:
    """r and its gradients r_x, r_y, r_z at (x, y, z) from quintic coefficients C (..., 14, 3)."""
    C = np.asarray(C, dtype=float)
    x, y, z = (np.asarray(v, dtype=float)[..., None] for v in (x, y, z))
    weight = {0: 1.0, 1: y, 2: z}
    r = r_x = r_y = r_z = 0.0
    for j, (col, p) in enumerate(_QUINTIC_TERM_KIND):
        cj = C[..., j, :]
        r = r + cj * weight[col] * x**p
        if p:
            r_x = r_x + cj * weight[col] * p * x ** (p - 1)
        if col == 1:
            r_y = r_y + cj * x**p
        if col == 2:
            r_z = r_z + cj * x**p
    r, r_x, r_y, r_z = np.broadcast_arrays(r, r_x, r_y, r_z)
    return PolynomialField(r, r_x, r_y, r_z)
