"""Joints for dynamics (spherical and revolute, to ground or between two beams: algebraic constraints with
Lagrange multipliers) and driven nodes (position and orientation prescribed in time, eliminated)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..fe.rotations import as_finite, skew
from ..validate import unit_vector


def _node_vectors(model, beam, where, name: str) -> dict[str, np.ndarray]:
    b = model.beam(beam)
    b.node_at(where, name)                # joints act on nodes: raise early if ``where`` is not one
    return model.dofs(b, where)


def _section_coefficients(r_y: np.ndarray, r_z: np.ndarray, axis: np.ndarray, name: str) -> np.ndarray:
    """(c_y, c_z) with c_y r_y + c_z r_z = axis; the axis must lie in the cross-section plane."""
    S = np.column_stack([r_y, r_z])
    c, *_ = np.linalg.lstsq(S, axis, rcond=None)
    if np.linalg.norm(S @ c - axis) > 1e-8:
        raise ValueError(f"{name} = {np.round(axis, 12).tolist()} must lie in the cross-section plane of the node "
                         f"(spanned by r_y = {np.round(r_y, 12).tolist()}, r_z = {np.round(r_z, 12).tolist()}): "
                         "the revolute axis is expressed through r_y and r_z")
    return c


class BoundJoint:
    """A joint on the coordinates ``idx`` of a model: g(q[idx]) = 0 with m equations. ``linear`` joints have a
    constant Jacobian; the others are polynomials of degree <= 3 (3-point Gauss averages of G are exact)."""

    idx: np.ndarray
    m: int
    linear: bool

    def value(self, ql: np.ndarray) -> np.ndarray: ...
    def jacobian(self, ql: np.ndarray) -> np.ndarray: ...
    def hessian(self, ql: np.ndarray, lam: np.ndarray) -> np.ndarray:
        return np.zeros((self.idx.size, self.idx.size))


class _LinearJoint(BoundJoint):
    def __init__(self, idx: np.ndarray, G: np.ndarray, rhs: np.ndarray) -> None:
        self.idx, self._G, self._rhs = idx, G, rhs
        self.m, self.linear = G.shape[0], True

    def value(self, ql):
        return self._G @ ql - self._rhs

    def jacobian(self, ql):
        return self._G


class _RevoluteBetween(BoundJoint):
    """r_A - r_B = 0, u_A . w_B = 0, u_A . (r_yB x r_zB) = 0 with u_A = c_y r_yA + c_z r_zA (the axis in A's
    section) and w_B = d_y r_yB + d_z r_zB (the in-plane normal to the axis in B's section)."""

    def __init__(self, idx: np.ndarray, c: np.ndarray, d: np.ndarray) -> None:
        self.idx, self.c, self.d = idx, c, d
        self.m, self.linear = 5, False

    def _parts(self, ql):
        rA, yA, zA, rB, yB, zB = ql.reshape(6, 3)
        return rA, yA, zA, rB, yB, zB, self.c[0] * yA + self.c[1] * zA, self.d[0] * yB + self.d[1] * zB

    def value(self, ql):
        rA, yA, zA, rB, yB, zB, u, w = self._parts(ql)
        return np.concatenate([rA - rB, [u @ w, u @ np.cross(yB, zB)]])

    def jacobian(self, ql):
        rA, yA, zA, rB, yB, zB, u, w = self._parts(ql)
        n = np.cross(yB, zB)
        G = np.zeros((5, 18))
        G[:3, 0:3], G[:3, 9:12] = np.eye(3), -np.eye(3)
        G[3, 3:6], G[3, 6:9], G[3, 12:15], G[3, 15:18] = self.c[0] * w, self.c[1] * w, self.d[0] * u, self.d[1] * u
        G[4, 3:6], G[4, 6:9], G[4, 12:15], G[4, 15:18] = self.c[0] * n, self.c[1] * n, np.cross(zB, u), np.cross(u, yB)
        return G

    def hessian(self, ql, lam):
        rA, yA, zA, rB, yB, zB, u, w = self._parts(ql)
        H = np.zeros((18, 18))
        I3 = np.eye(3)
        cy, cz = self.c
        dy, dz = self.d
        # row 3: bilinear u_A . w_B
        blk = {(1, 4): cy * dy * I3, (1, 5): cy * dz * I3, (2, 4): cz * dy * I3, (2, 5): cz * dz * I3}
        for (i, j), B in blk.items():
            H[3 * i:3 * i + 3, 3 * j:3 * j + 3] += lam[3] * B
        # row 4: trilinear u_A . (r_yB x r_zB); d n/d r_yB = -skew(r_zB), d n/d r_zB = skew(r_yB)
        blk = {(1, 4): -cy * skew(zB), (1, 5): cy * skew(yB), (2, 4): -cz * skew(zB), (2, 5): cz * skew(yB),
               (4, 5): -skew(u)}
        for (i, j), B in blk.items():
            H[3 * i:3 * i + 3, 3 * j:3 * j + 3] += lam[4] * B
        upper = np.triu(np.ones((6, 6), bool), 1)
        for i, j in zip(*np.nonzero(upper)):
            H[3 * j:3 * j + 3, 3 * i:3 * i + 3] = H[3 * i:3 * i + 3, 3 * j:3 * j + 3].T
        return H


@dataclass
class Spherical:
    """Spherical joint at a node: to ground (``other`` None; at ``point``, default the node's reference position)
    or between the nodes of two beams that coincide in the reference (r_A = r_B). Index-3 formulation: the
    position constraint itself with Lagrange multipliers in the Newton system of each step."""

    beam: object
    where: object = "start"
    other: object = None
    other_where: object = "start"
    point: object = None

    def bind(self, model) -> BoundJoint:
        q0, a, b = _joint_nodes(model, self)
        if b is None:
            p = _ground_point(self.point, q0, a)
            return _LinearJoint(a["r"], np.eye(3), p)
        return _LinearJoint(np.concatenate([a["r"], b["r"]]), np.hstack([np.eye(3), -np.eye(3)]), np.zeros(3))


@dataclass
class Revolute:
    """Revolute joint at a node about ``axis`` (global, at the reference; it must lie in the node's cross-section
    plane). To ground: r = point and the section axis u = c_y r_y + c_z r_z stays parallel to ``axis`` (two linear
    equations u . b_k = 0, b_k normal to the axis). Between two beams: r_A = r_B, and u_A normal to both
    w_B (the in-plane normal of the axis in B's section) and B's section normal r_yB x r_zB (bilinear and trilinear
    in q). Index-3, Lagrange multipliers."""

    beam: object
    where: object = "start"
    axis: object = (0.0, 0.0, 1.0)
    other: object = None
    other_where: object = "start"
    point: object = None

    def bind(self, model) -> BoundJoint:
        q0, a, b = _joint_nodes(model, self)
        ax = unit_vector("axis", self.axis)
        c = _section_coefficients(q0[a["r_y"]], q0[a["r_z"]], ax, "axis")
        if b is None:
            p = _ground_point(self.point, q0, a)
            b1 = np.cross(ax, [1.0, 0.0, 0.0] if abs(ax[0]) < 0.9 else [0.0, 1.0, 0.0])
            b1 /= np.linalg.norm(b1)
            b2 = np.cross(ax, b1)
            G = np.zeros((5, 9))
            G[:3, :3] = np.eye(3)
            for k, bk in enumerate((b1, b2)):
                G[3 + k, 3:6], G[3 + k, 6:9] = c[0] * bk, c[1] * bk
            return _LinearJoint(np.concatenate([a["r"], a["r_y"], a["r_z"]]), G, np.concatenate([p, [0.0, 0.0]]))
        yB, zB = q0[b["r_y"]], q0[b["r_z"]]
        _section_coefficients(yB, zB, ax, "axis")
        nB = np.cross(yB, zB)
        w = np.cross(nB / np.linalg.norm(nB), ax)
        d = _section_coefficients(yB, zB, w, "in-plane normal of the axis")
        idx = np.concatenate([a["r"], a["r_y"], a["r_z"], b["r"], b["r_y"], b["r_z"]])
        return _RevoluteBetween(idx, c, d)


def _ground_point(point, q0: np.ndarray, a: dict) -> np.ndarray:
    """Where a joint to ground holds the node: ``point`` (3,), default the node's reference position."""
    return q0[a["r"]] if point is None else as_finite("point", point, (3,)).reshape(3)


def _joint_nodes(model, joint) -> tuple[np.ndarray, dict, dict | None]:
    """The reference state and the nodal DOFs of a joint's node (``beam``, ``where``) and of the other beam's node
    (``other``, ``other_where``; None for a joint to ground), which must coincide with it in the reference."""
    a = _node_vectors(model, joint.beam, joint.where, "where")
    q0 = model.reference_state()
    if joint.other is None:
        return q0, a, None
    b = _node_vectors(model, joint.other, joint.other_where, "other_where")
    _coincide(q0, a, b, model)
    return q0, a, b


def _coincide(q0, a, b, model) -> None:
    gap = float(np.linalg.norm(q0[a["r"]] - q0[b["r"]]))
    scale = max(bb.length for bb in model.beams)
    if gap > 1e-9 * scale:
        raise ValueError(f"joint nodes must coincide in the reference configuration, they are {gap:.6g} apart")


def joint_curvature(joint: BoundJoint, ql: np.ndarray, vl: np.ndarray) -> np.ndarray:
    """d2g/dt2 at zero acceleration, G'(q)[v] v: the constraints are polynomials of degree <= 3 in q, so G is
    at most quadratic and the central difference with unit step is exact."""
    if joint.linear:
        return np.zeros(joint.m)
    return 0.5 * (joint.jacobian(ql + vl) - joint.jacobian(ql - vl)) @ vl


# ---- driven nodes ---------------------------------------------------------------------------------------------
class DrivenNode:
    """A node whose position r(t) and orientation R(t) (rotation of the node's reference frame) are prescribed:
    r = position(t), r_x, r_y, r_z = R(t) times their reference values. The driven coordinates are eliminated
    (time-dependent fixed coordinates). Their rates and accelerations are exact where they can be: a constant
    position or no rotation has none; ``velocity`` and ``acceleration`` (t -> (3,)) give r's, ``angular_velocity``
    and ``angular_acceleration`` (t -> (3,), spatial w and w_dot) give R's, R_dot = [w] R and
    R_ddot = ([w_dot] + [w]^2) R. The rest come from 4th-order central differences of the values with step ``step``
    (seconds); by default the run's time step dt: their truncation errors, h^4 f^(5) / 30 for the rate and
    h^4 f^(6) / 90 for the acceleration, are then O(dt^4), below the integrators' O(dt^2) for any motion the run's
    steps resolve, and their round-off, (16/3) eps |f| / h^2 against f'' ~ |f| / tau^2, stays at eps (tau / dt)^2.
    ``vectors`` lists the driven nodal vectors: by default r, r_y, r_z as in ``Model.clamp`` (r_x stays free),
    "all" for all four."""

    def __init__(self, beam, where, position: Callable | object = None, rotation: Callable | None = None,
                 vectors=("r", "r_y", "r_z"), step: float | None = None, *, velocity: Callable | None = None,
                 acceleration: Callable | None = None, angular_velocity: Callable | None = None,
                 angular_acceleration: Callable | None = None) -> None:
        self.beam, self.where = beam, where
        self.position, self.rotation = position, rotation
        self.vectors = ("r", "r_x", "r_y", "r_z") if vectors == "all" else tuple(vectors)
        bad = [v for v in self.vectors if v not in ("r", "r_x", "r_y", "r_z")]
        if bad or not self.vectors:
            raise ValueError("vectors must be 'all' or a non-empty subset of ('r', 'r_x', 'r_y', 'r_z'), "
                             f"got {vectors!r}")
        self.step = None if step is None else float(step)
        if self.step is not None and not (math.isfinite(self.step) and self.step > 0.0):
            raise ValueError(f"step must be None or a finite positive number, got {step!r}")
        for name, a, b in (("velocity and acceleration", velocity, acceleration),
                           ("angular_velocity and angular_acceleration", angular_velocity, angular_acceleration)):
            if (a is None) != (b is None) or any(f is not None and not callable(f) for f in (a, b)):
                raise ValueError(f"{name} are given together, as callables t -> (3,), or not at all")
        if velocity is not None and not callable(position):
            raise ValueError("velocity and acceleration need a position callable t -> (3,)")
        if angular_velocity is not None and rotation is None:
            raise ValueError("angular_velocity and angular_acceleration need a rotation callable t -> (3, 3)")
        self.velocity, self.acceleration = velocity, acceleration
        self.angular_velocity, self.angular_acceleration = angular_velocity, angular_acceleration

    @classmethod
    def from_callable(cls, beam, where, motion: Callable, **kw) -> "DrivenNode":
        """From ``motion(t) -> (r(t), R(t))``, the form of ``solve_dynamic(prescribed=...)``."""
        return cls(beam, where, lambda t: motion(t)[0], lambda t: motion(t)[1], **kw)

    def bind(self, model) -> tuple[np.ndarray, Callable[[float], np.ndarray]]:
        """Global indices of the driven coordinates and their values as a function of t."""
        d = _node_vectors(model, self.beam, self.where, "where")
        q0 = model.reference_state()
        ref = {k: q0[d[k]] for k in ("r", "r_x", "r_y", "r_z")}
        idx = np.concatenate([d[v] for v in self.vectors])
        pos, rot = self.position, self.rotation
        if pos is None:
            pos = ref["r"]

        def values(t: float) -> np.ndarray:
            r = as_finite("position(t)", pos(t) if callable(pos) else pos, (3,)).reshape(3)
            R = np.eye(3) if rot is None else as_finite("rotation(t)", rot(t), (3, 3)).reshape(3, 3)
            out = {"r": r, "r_x": R @ ref["r_x"], "r_y": R @ ref["r_y"], "r_z": R @ ref["r_z"]}
            return np.concatenate([out[v] for v in self.vectors])

        values.reference = ref            # the reference vectors the exact rotation rates turn
        return idx, values

    def _exact(self, values, t: float) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Rate and acceleration of the driven coordinates where every part is exact, else (None, None)."""
        pos_exact = not callable(self.position) or self.velocity is not None
        rot_exact = self.rotation is None or self.angular_velocity is not None
        if not ((pos_exact or "r" not in self.vectors) and
                (rot_exact or not {"r_x", "r_y", "r_z"} & set(self.vectors))):
            return None, None
        zero = np.zeros(3)
        rate, acc = {"r": zero, "r_x": zero, "r_y": zero, "r_z": zero}, dict.fromkeys(("r", "r_x", "r_y", "r_z"), zero)
        if self.velocity is not None:
            rate["r"] = as_finite("velocity(t)", self.velocity(t), (3,)).reshape(3)
            acc["r"] = as_finite("acceleration(t)", self.acceleration(t), (3,)).reshape(3)
        if self.angular_velocity is not None:
            R = as_finite("rotation(t)", self.rotation(t), (3, 3)).reshape(3, 3)
            W = skew(as_finite("angular_velocity(t)", self.angular_velocity(t), (3,)).reshape(3))
            A = skew(as_finite("angular_acceleration(t)", self.angular_acceleration(t), (3,)).reshape(3))
            for k in ("r_x", "r_y", "r_z"):
                g = R @ values.reference[k]
                rate[k], acc[k] = W @ g, (A + W @ W) @ g
        return (np.concatenate([rate[v] for v in self.vectors]), np.concatenate([acc[v] for v in self.vectors]))

    def derivatives(self, values: Callable[[float], np.ndarray], t: float,
                    step: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, rate and acceleration of the driven coordinates at t: exact where the motion gives them, else
        4th-order central differences with the node's ``step``, else with ``step`` (the run's time step)."""
        rate, acc = self._exact(values, t)
        if rate is not None:
            return values(t), rate, acc
        h = self.step if self.step is not None else step
        if h is None:
            raise ValueError(f"driven node ({self.beam!r}, {self.where!r}): its rates come from finite differences "
                             "and need a step: give DrivenNode(step=...) or the run's time step")
        f = [values(t + k * h) for k in (-2, -1, 0, 1, 2)]
        rate = (f[0] - 8.0 * f[1] + 8.0 * f[3] - f[4]) / (12.0 * h)
        acc = (-f[0] + 16.0 * f[1] - 30.0 * f[2] + 16.0 * f[3] - f[4]) / (12.0 * h * h)
        return f[2], rate, acc
