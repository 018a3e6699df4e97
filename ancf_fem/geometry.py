"""Beam geometry: straight, arc, helix and general curved beams, their reference nodal coordinates
and the lookup of material points."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import skfem

from .element import scalar_shape
from .material import Material


def _vector(name: str, value, n: int = 3) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of {n} finite numbers, got {value!r}") from None
    if v.size != n or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be a sequence of {n} finite numbers, got {value!r}")
    return v


def _unit(name: str, value) -> np.ndarray:
    v = _vector(name, value)
    n = np.linalg.norm(v)
    if n == 0.0:
        raise ValueError(f"{name} must be a nonzero vector, got {value!r}")
    return v / n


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


def _perpendicular(t: np.ndarray, hint: np.ndarray | None) -> np.ndarray:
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


def _plane_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-plane unit vectors (u, v) with u x v = normal."""
    u = np.array([1.0, 0.0, 0.0]) - normal[0] * normal
    if np.linalg.norm(u) < 1e-8:
        u = np.array([0.0, 1.0, 0.0]) - normal[1] * normal
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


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

    def __post_init__(self) -> None:
        if not isinstance(self.material, Material):
            raise ValueError(f"material must be an ancf_fem.Material, got {self.material!r}")
        if not hasattr(self.section, "rule"):
            raise ValueError(f"section must be a section object (Rectangle, Circle, GeneralSection), got {self.section!r}")
        self.s_nodes = np.asarray(self.s_nodes, dtype=float)
        self.reference = np.asarray(self.reference, dtype=float)
        if self.reference.size != 12 * self.s_nodes.size:
            raise ValueError(f"beam {self.name!r}: reference must hold 12 coordinates per node "
                             f"({self.s_nodes.size} nodes), got shape {self.reference.shape}")
        self.reference = self.reference.reshape(self.s_nodes.size, 12)
        if not np.all(np.isfinite(self.reference)):
            raise ValueError(f"reference coordinates of beam {self.name!r} must be finite")
        if self.s_nodes.ndim != 1 or self.s_nodes.size < 2 or not np.all(np.isfinite(self.s_nodes)):
            raise ValueError(f"beam {self.name!r}: nodes (arc lengths) must be at least 2 finite numbers, got {self.s_nodes.tolist()}")
        if np.any(np.diff(self.s_nodes) <= 0.0):
            raise ValueError(f"beam {self.name!r}: nodes must be distinct and ordered along the beam")
        # the nodal frames [r_x, r_y, r_z] of the reference must be right-handed and non-degenerate
        F = self.reference.reshape(-1, 4, 3)[:, 1:, :]
        det = np.linalg.det(F)
        scale = np.prod(np.linalg.norm(F, axis=2), axis=1)
        bad = np.flatnonzero(~(det > 1e-9 * scale))
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"reference of beam {self.name!r}: node {i} has a degenerate or left-handed frame "
                             f"[r_x, r_y, r_z] (det = {det[i]:.3g}); r_y and r_z must span the section and "
                             "r_x leave it on the right-handed side")

    # ---- construction -----------------------------------------------------------------------
    @classmethod
    def straight(cls, start, end, elements: int, section, material: Material, name: str = "beam",
                 y_axis=None, nodes: Sequence[float] | None = None) -> "Beam":
        """A straight beam from ``start`` to ``end``; the section y axis is ``y_axis`` projected on the
        normal plane (default: Z x t, so a beam along +X has y = +Y and z = +Z)."""
        a, b = _vector("start", start), _vector("end", end)
        L = float(np.linalg.norm(b - a))
        if not L > 0.0:
            raise ValueError(f"end must differ from start (zero-length beam), got start={a.tolist()}, end={b.tolist()}")
        n = _elements(elements)
        f = _node_fractions(n, nodes)
        t = (b - a) / L
        y = _perpendicular(t, None if y_axis is None else _unit("y_axis", y_axis))
        z = np.cross(t, y)
        ref = np.zeros((n + 1, 12))
        ref[:, 0:3] = a + np.outer(f * L, t)
        ref[:, 3:6], ref[:, 6:9], ref[:, 9:12] = t, y, z
        return cls(name, f * L, ref, section, material, {"kind": "straight"})

    @classmethod
    def curve(cls, position: Callable, frame: Callable, length: float, elements: int, section,
              material: Material, name: str = "beam", nodes: Sequence[float] | None = None,
              meta: dict | None = None) -> "Beam":
        """A curved beam from a centre line ``position(s)`` and a section frame ``frame(s) -> (r_x, r_y, r_z)``
        given in arc length s in [0, ``length``]; nodal values are sampled and the element interpolates
        them isoparametrically."""
        L = float(length)
        if not (math.isfinite(L) and L > 0.0):
            raise ValueError(f"length must be a finite positive number, got {length!r}")
        n = _elements(elements)
        s = _node_fractions(n, nodes) * L
        ref = np.zeros((n + 1, 12))
        for i, si in enumerate(s):
            ref[i, 0:3] = position(si)
            ref[i, 3:6], ref[i, 6:9], ref[i, 9:12] = (np.asarray(v, dtype=float) for v in frame(si))
        return cls(name, s, ref, section, material, meta or {"kind": "curve"})

    @classmethod
    def arc(cls, center, radius: float, start_angle: float, angle: float, elements: int, section,
            material: Material, normal=(0.0, 0.0, 1.0), name: str = "arc",
            nodes: Sequence[float] | None = None) -> "Beam":
        """A circular arc in the plane normal to ``normal``, from ``start_angle`` through ``angle`` (rad,
        signed). The section z axis is the plane normal and y = z x t (towards the centre for angle > 0)."""
        c, nrm = _vector("center", center), _unit("normal", normal)
        R = float(radius)
        if not (math.isfinite(R) and R > 0.0):
            raise ValueError(f"radius must be a finite positive number, got {radius!r}")
        th0, dth = float(start_angle), float(angle)
        if not (math.isfinite(dth) and dth != 0.0 and math.isfinite(th0)):
            raise ValueError(f"angle must be a finite nonzero number, got {angle!r}")
        u, v = _plane_basis(nrm)
        sign = math.copysign(1.0, dth)

        def position(s):
            th = th0 + sign * s / R
            return c + R * (math.cos(th) * u + math.sin(th) * v)

        def frame(s):
            th = th0 + sign * s / R
            t = sign * (-math.sin(th) * u + math.cos(th) * v)
            return t, np.cross(nrm, t), nrm

        meta = {"kind": "arc", "center": c, "radius": R, "normal": nrm}
        return cls.curve(position, frame, R * abs(dth), elements, section, material, name, nodes, meta)

    @classmethod
    def helix(cls, center, radius: float, pitch: float, turns: float, elements: int, section,
              material: Material, axis=(0.0, 0.0, 1.0), name: str = "helix",
              nodes: Sequence[float] | None = None) -> "Beam":
        """A helix about ``axis`` through ``center``: rise ``pitch`` per turn, ``turns`` turns. The section
        frame is the Frenet frame: y along the principal normal (towards the axis), z the binormal."""
        c, ax = _vector("center", center), _unit("axis", axis)
        R, p, nt = float(radius), float(pitch), float(turns)
        if not (math.isfinite(R) and R > 0.0):
            raise ValueError(f"radius must be a finite positive number, got {radius!r}")
        if not math.isfinite(p):
            raise ValueError(f"pitch must be a finite number, got {pitch!r}")
        if not (math.isfinite(nt) and nt > 0.0):
            raise ValueError(f"turns must be a finite positive number, got {turns!r}")
        u, v = _plane_basis(ax)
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

        meta = {"kind": "helix", "radius": R, "pitch": p}
        return cls.curve(position, frame, 2.0 * math.pi * nt * cc, elements, section, material, name, nodes, meta)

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
        return 12 * self.nodes

    def mesh(self) -> skfem.MeshLine1:
        """The 1-D scikit-fem mesh in the reference arc length."""
        t = np.vstack([np.arange(self.elements), np.arange(1, self.nodes)])
        return skfem.MeshLine1(self.s_nodes[None, :].copy(), t)

    def reference_state(self) -> np.ndarray:
        """Reference nodal coordinates of this beam, flat (12 * nodes,)."""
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
        """Element DOF indices (m, 24) within the beam and scalar shape values (m, 8) at arc lengths s."""
        e, xi, l = self.locate(s)
        N = scalar_shape(xi, l, order).T
        dofs = 12 * e[:, None] + np.arange(24)[None, :]
        return dofs, N

    def field(self, q_beam: np.ndarray, s, order: int = 0) -> dict[str, np.ndarray]:
        """The field's vectors at arc lengths ``s`` (m,): ``order``-th x-derivatives of r0, r_y, r_z, each (m, 3)."""
        dofs, N = self.shape_at(s, order)
        qe = np.asarray(q_beam)[dofs].reshape(-1, 8, 3)
        cols = np.array([0, 0, 1, 2] * 2)
        out = {}
        for name, c in (("r", 0), ("r_y", 1), ("r_z", 2)):
            mask = cols == c
            out[name] = np.einsum("ms,msc->mc", N[:, mask], qe[:, mask, :])
        return out

    def __repr__(self) -> str:
        return (f"Beam({self.name!r}, {self.meta.get('kind', 'curve')}, L={self.length:g}, elements={self.elements}, "
                f"section={self.section!r})")
