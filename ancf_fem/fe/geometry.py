"""Beam geometry: straight, arc, helix and general curved beams, their reference nodal coordinates
and the lookup of material points."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import skfem

from .element import Family, family as element_family, scalar_shape
from .material import Material
from ..validate import finite_vector, unit_vector


def _elements(value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"elements must be an integer >= 1, got {value!r}")
    return int(value)


def _node_fractions(elements: int, nodes: Sequence[float] | None) -> np.ndarray:
    """Node positions as fractions of the length: uniform, or given (strictly increasing from 0 to 1)."""
    if nodes is None:
        return np.linspace(0.0, 1.0, elements + 1)
    f = np.asarray(nodes, dtype=float)
    if f.ndim != 1 or f.size != elements + 1 or not np.all(np.isfinite(f)):
        raise ValueError(f"nodes must hold elements + 1 = {elements + 1} finite fractions, got {nodes!r}")
    if abs(f[0]) > 1e-14 or abs(f[-1] - 1.0) > 1e-14 or np.any(np.diff(f) <= 0.0):
        raise ValueError(f"nodes must increase strictly from 0 to 1 (duplicated or reversed nodes), got {nodes!r}")
    return f


def perpendicular(t: np.ndarray, hint: np.ndarray | None = None) -> np.ndarray:
    """Unit vector perpendicular to t: the hint projected, or the default section y axis."""
    if hint is None:
        for cand in (np.array([0.0, 0.0, 1.0]), np.array([0.0, -1.0, 0.0])):
            y = np.cross(cand, t)  # beam along +x gives y = +Y, z = +Z
            if np.linalg.norm(y) > 1e-8:
                return y / np.linalg.norm(y)
    y = hint - (hint @ t) * t
    if np.linalg.norm(y) < 1e-8 * np.linalg.norm(hint):
        raise ValueError(f"y_axis must not be parallel to the beam axis, got {hint.tolist()}")
    return y / np.linalg.norm(y)


def plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-plane unit vectors (u, v) with u x v = normal."""
    u = np.array([1.0, 0.0, 0.0]) - normal[0] * normal
    if np.linalg.norm(u) < 1e-8:
        u = np.array([0.0, 1.0, 0.0]) - normal[1] * normal
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


def _finite_derivatives(position: Callable, frame: Callable, s: float, h: float):
    """r_xx, r_yx, r_zx at s by fourth-order central differences of the given callables."""
    c1 = ((-2, 1.0 / 12), (-1, -8.0 / 12), (1, 8.0 / 12), (2, -1.0 / 12))
    c2 = ((-2, -1.0 / 12), (-1, 16.0 / 12), (0, -30.0 / 12), (1, 16.0 / 12), (2, -1.0 / 12))
    r_xx = sum(w * np.asarray(position(s + k * h), dtype=float) for k, w in c2) / h**2
    fr = {k: [np.asarray(v, dtype=float) for v in frame(s + k * h)] for k, _ in c1}
    r_yx = sum(w * fr[k][1] for k, w in c1) / h
    r_zx = sum(w * fr[k][2] for k, w in c1) / h
    return r_xx, r_yx, r_zx


def _member(order, element) -> Family:
    """The family member from ``order`` (3, 5, 'cubic', 'quintic') and/or ``element`` ('cubic', 'quintic', 'cable')."""
    if element is None:
        return element_family(order)
    if not isinstance(element, str) or element not in ("cubic", "quintic", "cable"):
        raise ValueError(f"element must be 'cubic', 'quintic' or 'cable', got {element!r}")
    fam = element_family(element)
    if order not in (3, fam.order, fam.name):          # 3 is the default of every constructor
        raise ValueError(f"order = {order!r} contradicts element = {element!r} (order {fam.order})")
    return fam


@dataclass
class Beam:
    """One beam: a MeshLine1 in the reference arc length s in [0, L], its section and material, and
    the reference nodal coordinates (nnodes, 12) = r, r_x, r_y, r_z per node (stress-free by
    definition, whatever the shape)."""

    name: str
    s_nodes: np.ndarray
    reference: np.ndarray
    section: object
    material: Material
    meta: dict = field(default_factory=dict)
    order: int = 3                      # element family member: 3 (the paper's element) or 5 (quintic)
    element: str | None = None          # the member by name: 'cubic', 'quintic' or 'cable' (None: from order)

    def __post_init__(self) -> None:
        self.family: Family = _member(self.order, self.element)
        self.order, self.element = self.family.order, self.family.name
        per = self.family.per_node
        if not isinstance(self.material, Material):
            raise ValueError(f"material must be an ancf_fem.Material, got {self.material!r}")
        if not hasattr(self.section, "rule"):
            raise ValueError(f"section must be a section object (Rectangle, Circle, GeneralSection), got {self.section!r}")
        self.s_nodes = np.asarray(self.s_nodes, dtype=float)
        self.reference = np.asarray(self.reference, dtype=float)
        if self.reference.size != per * self.s_nodes.size:
            raise ValueError(f"beam {self.name!r}: reference must hold {per} coordinates per node "
                             f"({self.s_nodes.size} nodes), got shape {self.reference.shape}")
        self.reference = self.reference.reshape(self.s_nodes.size, per)
        if not np.all(np.isfinite(self.reference)):
            raise ValueError(f"reference coordinates of beam {self.name!r} must be finite")
        if self.s_nodes.ndim != 1 or self.s_nodes.size < 2 or not np.all(np.isfinite(self.s_nodes)):
            raise ValueError(f"beam {self.name!r}: nodes (arc lengths) must be at least 2 finite numbers, got {self.s_nodes.tolist()}")
        if np.any(np.diff(self.s_nodes) <= 0.0):
            raise ValueError(f"beam {self.name!r}: nodes must be distinct and ordered along the beam")
        if not self.family.has_section:
            self._check_cable()
            return
        # the nodal frames [r_x, r_y, r_z] of the reference must be right-handed and non-degenerate
        F = self.reference.reshape(-1, self.family.nvec, 3)[:, [self.family.index(v) for v in ("r_x", "r_y", "r_z")], :]
        det = np.linalg.det(F)
        scale = np.prod(np.linalg.norm(F, axis=2), axis=1)
        bad = np.flatnonzero(~(det > 1e-9 * scale))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"reference of beam {self.name!r}: node {i} has a degenerate or left-handed frame "
                             f"[r_x, r_y, r_z] (det = {det[i]:.3g}); r_y and r_z must span the section and "
                             "r_x leave it on the right-handed side")

    def _check_cable(self) -> None:
        """The cable's own conditions: an isotropic section (one bending stiffness: the cable has no section frame
        to tell two bending planes apart), a straight stress-free reference (its curvature vector cannot be
        compared with a curved reference's without a material frame) and nonzero slopes."""
        sec = self.section
        if abs(sec.Iy - sec.Iz) > 1e-9 * max(sec.Iy, sec.Iz):
            raise ValueError(f"beam {self.name!r}: the cable element needs an isotropic section bending stiffness "
                             f"(I_y == I_z), got I_y = {sec.Iy:.6g}, I_z = {sec.Iz:.6g} ({sec!r}); it has no section "
                             "frame to carry two bending planes: use the beam element (order 3 or 5)")
        r, rx = self.reference[:, 0:3], self.reference[:, 3:6]
        L = float(np.linalg.norm(r[-1] - r[0]))
        t = (r[-1] - r[0]) / L if L > 0.0 else np.zeros(3)
        off = np.linalg.norm((r - r[0]) - np.outer((r - r[0]) @ t, t), axis=1).max() if L > 0.0 else np.inf
        if not (off <= 1e-9 * max(L, 1e-300) and np.allclose(rx, t, atol=1e-9)):
            raise ValueError(f"beam {self.name!r}: the cable element takes a straight reference only (nodes on one "
                             "line, r_x the unit axis); curved cables need a section frame for their reference "
                             "curvature: use the beam element (order 3 or 5)")

    # ---- construction -----------------------------------------------------------------------
    @classmethod
    def straight(cls, start, end, elements: int, section, material: Material, name: str = "beam",
                 y_axis=None, nodes: Sequence[float] | None = None, order=3, element: str | None = None) -> "Beam":
        """A straight beam from ``start`` to ``end``; the section y axis is ``y_axis`` projected on the
        normal plane (default: Z x t, so a beam along +X has y = +Y and z = +Z). ``order`` 3 (the paper's
        element) or 5 / 'quintic' (r_xx, r_yx, r_zx are zero on a straight beam); ``element`` 'cable': the
        gradient-deficient cable (r, r_x per node; isotropic sections only), whose section y axis only orients
        the tubes of the output (``meta['y_axis']``)."""
        fam = _member(order, element)
        a, b = finite_vector("start", start), finite_vector("end", end)
        L = float(np.linalg.norm(b - a))
        if not L > 0.0:
            raise ValueError(f"end must differ from start (zero-length beam), got start={a.tolist()}, end={b.tolist()}")
        n = _elements(elements)
        f = _node_fractions(n, nodes)
        t = (b - a) / L
        y = perpendicular(t, None if y_axis is None else unit_vector("y_axis", y_axis))
        z = np.cross(t, y)
        ref = np.zeros((n + 1, fam.nvec, 3))
        ref[:, fam.index("r")] = a + np.outer(f * L, t)
        ref[:, fam.index("r_x")] = t
        if fam.has_section:
            ref[:, fam.index("r_y")], ref[:, fam.index("r_z")] = y, z
        return cls(name, f * L, ref.reshape(n + 1, -1), section, material, {"kind": "straight", "y_axis": y},
                   fam.order, fam.name)

    @classmethod
    def curve(cls, position: Callable, frame: Callable, length: float, elements: int, section,
              material: Material, name: str = "beam", nodes: Sequence[float] | None = None,
              meta: dict | None = None, order=3, derivatives: Callable | None = None) -> "Beam":
        """A curved beam from a centre line ``position(s)`` and a section frame ``frame(s) -> (r_x, r_y, r_z)``
        given in arc length s in [0, ``length``]; nodal values are sampled and the element interpolates
        them isoparametrically.

        The quintic element (``order`` 5) also needs r_xx, r_yx, r_zx at the nodes: ``derivatives(s) ->
        (r_xx, r_yx, r_zx)`` if given, else fourth-order central differences of ``position`` (second
        derivative) and ``frame`` (first derivative) with step h = 1e-3 L (truncation about h^4, round-off
        about 1e-16 / h^2 relative): the callables are then evaluated up to 2 h beyond both ends."""
        L = float(length)
        if not (math.isfinite(L) and L > 0.0):
            raise ValueError(f"length must be a finite positive number, got {length!r}")
        n = _elements(elements)
        s = _node_fractions(n, nodes) * L
        fam = element_family(order)
        if not fam.has_section:
            raise ValueError("the cable element takes a straight reference only (Beam.straight): a curved cable "
                             "needs a section frame for its reference curvature; use order 3 or 5")
        ix = [fam.index(v) for v in ("r", "r_x", "r_y", "r_z")]
        ref = np.zeros((n + 1, fam.nvec, 3))
        for i, si in enumerate(s):
            ref[i, ix[0]] = position(si)
            ref[i, ix[1]], ref[i, ix[2]], ref[i, ix[3]] = (np.asarray(v, dtype=float) for v in frame(si))
            if fam.curvature_vectors:           # r_xx, r_yx, r_zx of the quintic member
                if derivatives is not None:
                    d = [np.asarray(v, dtype=float) for v in derivatives(si)]
                else:
                    d = _finite_derivatives(position, frame, si, 1e-3 * L)
                for v, dv in zip(("r_xx", "r_yx", "r_zx"), d, strict=True):
                    ref[i, fam.index(v)] = dv
        return cls(name, s, ref.reshape(n + 1, -1), section, material, meta or {"kind": "curve"}, fam.order)

    @classmethod
    def arc(cls, center, radius: float, start_angle: float, angle: float, elements: int, section,
            material: Material, normal=(0.0, 0.0, 1.0), name: str = "arc",
            nodes: Sequence[float] | None = None, order=3) -> "Beam":
        """A circular arc in the plane normal to ``normal``, from ``start_angle`` through ``angle`` (rad,
        signed). The section z axis is the plane normal and y = z x t (towards the centre for angle > 0)."""
        c, nrm = finite_vector("center", center), unit_vector("normal", normal)
        R = float(radius)
        if not (math.isfinite(R) and R > 0.0):
            raise ValueError(f"radius must be a finite positive number, got {radius!r}")
        th0, dth = float(start_angle), float(angle)
        if not (math.isfinite(dth) and dth != 0.0 and math.isfinite(th0)):
            raise ValueError(f"angle must be a finite nonzero number, got {angle!r}")
        u, v = plane_basis(nrm)
        sign = math.copysign(1.0, dth)

        def position(s):
            th = th0 + sign * s / R
            return c + R * (math.cos(th) * u + math.sin(th) * v)

        def frame(s):
            th = th0 + sign * s / R
            t = sign * (-math.sin(th) * u + math.cos(th) * v)
            return t, np.cross(nrm, t), nrm

        def derivatives(s):
            th = th0 + sign * s / R
            t_x = -(math.cos(th) * u + math.sin(th) * v) / R          # r_xx: curvature 1/R towards the centre
            return t_x, np.cross(nrm, t_x), np.zeros(3)

        meta = {"kind": "arc", "center": c, "radius": R, "normal": nrm}
        return cls.curve(position, frame, R * abs(dth), elements, section, material, name, nodes, meta,
                         order, derivatives)

    @classmethod
    def helix(cls, center, radius: float, pitch: float, turns: float, elements: int, section,
              material: Material, axis=(0.0, 0.0, 1.0), name: str = "helix",
              nodes: Sequence[float] | None = None, order=3) -> "Beam":
        """A helix about ``axis`` through ``center``: rise ``pitch`` per turn, ``turns`` turns. The section
        frame is the Frenet frame: y along the principal normal (towards the axis), z the binormal."""
        c, ax = finite_vector("center", center), unit_vector("axis", axis)
        R, p, nt = float(radius), float(pitch), float(turns)
        if not (math.isfinite(R) and R > 0.0):
            raise ValueError(f"radius must be a finite positive number, got {radius!r}")
        if not math.isfinite(p):
            raise ValueError(f"pitch must be a finite number, got {pitch!r}")
        if not (math.isfinite(nt) and nt > 0.0):
            raise ValueError(f"turns must be a finite positive number, got {turns!r}")
        u, v = plane_basis(ax)
        b = p / (2.0 * math.pi)
        cc = math.hypot(R, b)

        def position(s):
            th = s / cc
            return c + R * (math.cos(th) * u + math.sin(th) * v) + b * th * ax

        def frame(s):
            th = s / cc
            t = (R * (-math.sin(th) * u + math.cos(th) * v) + b * ax) / cc
            nvec = -(math.cos(th) * u + math.sin(th) * v)
            return t, nvec, np.cross(t, nvec)

        def derivatives(s):
            th = s / cc
            t, nvec, _ = frame(s)
            t_x = -R * (math.cos(th) * u + math.sin(th) * v) / cc**2
            n_x = (math.sin(th) * u - math.cos(th) * v) / cc
            return t_x, n_x, np.cross(t_x, nvec) + np.cross(t, n_x)

        meta = {"kind": "helix", "radius": R, "pitch": p}
        return cls.curve(position, frame, 2.0 * math.pi * nt * cc, elements, section, material, name, nodes, meta,
                         order, derivatives)

    # ---- discretization ---------------------------------------------------------------------
    @property
    def elements(self) -> int:
        return self.s_nodes.size - 1

    @property
    def nodes(self) -> int:
        return self.s_nodes.size

    @property
    def length(self) -> float:
        return float(self.s_nodes[-1] - self.s_nodes[0])

    @property
    def ndofs(self) -> int:
        return self.family.per_node * self.nodes

    def mesh(self) -> skfem.MeshLine1:
        """The 1-D scikit-fem mesh in the reference arc length."""
        t = np.vstack([np.arange(self.elements), np.arange(1, self.nodes)])
        return skfem.MeshLine1(self.s_nodes[None, :].copy(), t)

    def reference_state(self) -> np.ndarray:
        """Reference nodal coordinates of this beam, flat (per-node coordinates * nodes,)."""
        return self.reference.reshape(-1).copy()

    # ---- material points --------------------------------------------------------------------
    def arc_length(self, where, name: str = "where") -> float:
        """Reference arc length of ``where``: 'start', 'end' or a number in [0, L]."""
        if isinstance(where, str):
            if where == "start":
                return float(self.s_nodes[0])
            if where == "end":
                return float(self.s_nodes[-1])
            raise ValueError(f"{name} must be 'start', 'end' or an arc length in [0, {self.length:g}], got {where!r}")
        try:
            s = float(where)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be 'start', 'end' or an arc length in [0, {self.length:g}], got {where!r}") from None
        tol = 1e-12 * self.length
        if not math.isfinite(s) or s < self.s_nodes[0] - tol or s > self.s_nodes[-1] + tol:
            raise ValueError(f"{name} = {where!r} lies outside beam {self.name!r} (arc length 0 to {self.length:g})")
        return min(max(s, float(self.s_nodes[0])), float(self.s_nodes[-1]))

    def node_at(self, where, name: str = "where") -> int:
        """Index of the node at ``where``; raises if no node lies there."""
        s = self.arc_length(where, name)
        i = int(np.argmin(np.abs(self.s_nodes - s)))
        if abs(self.s_nodes[i] - s) > 1e-9 * self.length:
            raise ValueError(f"{name} = {where!r} is not a node of beam {self.name!r} (nodes at s = {self.s_nodes.round(6).tolist()})")
        return i

    def locate(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element index, reference coordinate xi in [0, 1] and element length for arc lengths ``s``."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        e = np.clip(np.searchsorted(self.s_nodes, s, side="right") - 1, 0, self.elements - 1)
        l = self.s_nodes[e + 1] - self.s_nodes[e]
        return e, (s - self.s_nodes[e]) / l, l

    def shape_at(self, s, order: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Element DOF indices (m, 24) within the beam and scalar shape values (m, 8) at arc lengths s
        (quintic element: (m, 42) and (m, 14))."""
        e, xi, l = self.locate(s)
        fam = self.family
        N = fam.scalar_shape(xi, l, order).T
        dofs = fam.per_node * e[:, None] + np.arange(fam.element_dofs)[None, :]
        return dofs, N

    def field(self, q_beam: np.ndarray, s, order: int = 0) -> dict[str, np.ndarray]:
        """The field's vectors at arc lengths ``s`` (m,): ``order``-th x-derivatives of r0, r_y, r_z, each (m, 3)."""
        dofs, N = self.shape_at(s, order)
        qe = np.asarray(q_beam)[dofs].reshape(-1, self.family.ns, 3)
        cols = self.family.scalar_columns()
        out = {}
        for name, c in (("r", 0), ("r_y", 1), ("r_z", 2)):
            mask = cols == c
            out[name] = np.einsum("ms,msc->mc", N[:, mask], qe[:, mask, :])
        return out

    def __repr__(self) -> str:
        if self.element == "cable":
            return (f"Beam({self.name!r}, {self.meta.get('kind', 'curve')}, L={self.length:g}, elements={self.elements}, "
                    f"section={self.section!r}, element='cable')")
        if self.order != 3:
            return (f"Beam({self.name!r}, {self.meta.get('kind', 'curve')}, L={self.length:g}, elements={self.elements}, "
                    f"section={self.section!r}, order={self.order})")
        return (f"Beam({self.name!r}, {self.meta.get('kind', 'curve')}, L={self.length:g}, elements={self.elements}, "
                f"section={self.section!r})")
