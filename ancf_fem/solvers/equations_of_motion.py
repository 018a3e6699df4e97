"""The equations of motion of a model in its free coordinates: q = c(t) + T z with supports condensed out and
driven nodes eliminated, plus joints (multipliers), damping, gravity, loads, energies and momenta."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..energy.damping import KelvinVoigt, as_damping_list
from ..fe.assembly import LinearSolver, Pattern, Reduction
from ..energy.gram_energy import GramEnergy
from .joints import BoundJoint, DrivenNode, joint_curvature
from ..fe.quadrature import gauss3


class MotionSystem:
    """Model + supports (the model's linear condensation) + driven nodes + joints + damping.

    Coordinates: q = c(t) + T z, c(t) = target + T_d d(t) with d the driven coordinates (free coordinates of the
    model's condensation, removed from z). Residuals and tangents are assembled in full coordinates and reduced
    with T."""

    def __init__(self, model, prescribed=None, joints=(), damping=None, gram: bool = False,
                 step: float | None = None) -> None:
        if joints:
            model.require_cubic("joints")
        self.model = model
        self.n = model.n
        self.step = step          # the run's time step: the finite-difference step of drivers without their own
        cond = model.condensation()
        self.drivers: list[tuple[DrivenNode, np.ndarray, object]] = []
        col_of = -np.ones(self.n, dtype=int)
        col_of[cond.free] = np.arange(cond.free.size)
        driven_cols = []
        for drv in _as_drivers(prescribed):
            idx, values = drv.bind(model)
            cols = col_of[idx]
            if np.any(cols < 0):
                bad = idx[cols < 0].tolist()
                raise ValueError(f"driven node ({drv.beam!r}, {drv.where!r}): coordinates {bad} are already fixed "
                                 "or dependent in the model's supports; remove the support or drive fewer vectors")
            if np.intersect1d(cols, np.concatenate(driven_cols) if driven_cols else []).size:
                raise ValueError(f"driven node ({drv.beam!r}, {drv.where!r}) overlaps another driven node")
            self.drivers.append((drv, idx, values))
            driven_cols.append(cols)
        dcols = np.concatenate(driven_cols) if driven_cols else np.zeros(0, int)
        keep = np.setdiff1d(np.arange(cond.free.size), dcols)
        T = cond.T.tocsc()
        self.Td = T[:, dcols].tocsr()
        self.target = cond.target.copy()
        self.nz = keep.size
        self.free = cond.free[keep]
        self.joints: list[BoundJoint] = []
        for j in joints or ():
            if not hasattr(j, "bind"):
                raise ValueError(f"joints must be Spherical or Revolute objects, got {j!r}")
            self.joints.append(j.bind(model))
        # the model's element pattern; joints add their coordinate blocks (constraint Hessians live there)
        dofs = [d.element_dofs for d in model.discretizations] + [j.idx[None, :] for j in self.joints]
        self.pattern = Pattern(dofs, self.n) if self.joints else model.pattern()
        self._embed = None if self.pattern is model.pattern() else self.pattern.embedding(model.pattern())
        # the one reduction by T (supports and driven coordinates out): its data map for matrices, T^T for vectors
        # (a slice where T selects columns of the identity)
        self.reduction = Reduction(self.pattern, T[:, keep].tocsr(), self.free)
        self.T = self.reduction.T
        self.solver = LinearSolver(self.reduction.indptr, self.reduction.indices, self.nz)
        self.M = model.mass_matrix()
        self.M_data = self._data_or_fail(self.M, "mass matrix")
        self.Mz = self.reduce_matrix(self.M)
        self.Mz_csr = self.Mz.tocsr()                 # T^T M T for products (the inertia of reduced accelerations)
        # the external force depends on the state only through point moments (their rotation); else it is the
        # dead load, the same at every iterate
        self.state_loads = bool(model.has_moments)
        self._check_kronecker()
        # the gravity part of the dead load (its potential -q . f_g is exact; the rest is booked as work)
        self.f_gravity = self.model.gravity_force()
        self.damping = as_damping_list(damping)
        needs_gram = gram or any(isinstance(d, KelvinVoigt) for d in self.damping)
        self.gram = GramEnergy(model) if needs_gram else None
        for d in self.damping:
            d.prepare(model, self.gram)
        # a constant damping matrix (Rayleigh) enters the iteration matrix as pattern data, summed once
        consts = [d.force(np.zeros(self.n), np.zeros(self.n))[2] for d in self.damping if d.constant]
        self.C_data = sum(self._data_or_fail(C, "damping matrix") for C in consts) if consts else None
        self.m = sum(j.m for j in self.joints)
        self.joints_linear = all(j.linear for j in self.joints)

    # ---- coordinates ------------------------------------------------------------------------------------------
    def driven(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Driven coordinates d, d_dot, d_ddot at t (concatenated over the driven nodes)."""
        if not self.drivers:
            z = np.zeros(0)
            return z, z, z
        parts = [drv.derivatives(values, t, self.step) for drv, _, values in self.drivers]
        return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))

    def offsets(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """c(t), c_dot(t), c_ddot(t) (n,) and the driven coordinates d(t)."""
        d, dd, ddd = self.driven(t)
        if d.size == 0:
            zero = np.zeros(self.n)
            return self.target, zero, zero, d
        return self.target + self.Td @ d, self.Td @ dd, self.Td @ ddd, d

    def expand(self, z: np.ndarray, c: np.ndarray) -> np.ndarray:
        """q = c + T z."""
        if self.reduction.selection:        # T selects columns of the identity: a scatter
            q = c.copy()
            q[self.free] += z
            return q
        return c + self.T @ z

    def reduce_vector(self, f: np.ndarray) -> np.ndarray:
        """T^T f (``Reduction.vector``)."""
        return self.reduction.vector(f)

    def reduce_matrix(self, A) -> sp.csc_matrix:
        return self.reduction.matrix(A).tocsc()

    def _data_or_fail(self, A, name: str) -> np.ndarray:
        d = self.pattern.data_of(A)
        if d is None:
            raise ValueError(f"the {name} has entries outside the element coupling pattern")
        return d

    def model_data(self, data: np.ndarray) -> np.ndarray:
        """Data on the model's element pattern (tangents, Gram Jacobians) as data on this system's pattern (which
        adds the joints' coordinate blocks)."""
        if self._embed is None:
            return data
        out = np.zeros(self.pattern.nnz)
        out[self._embed] = data
        return out

    def iteration_data(self, data: np.ndarray, extra=None) -> np.ndarray:
        """Data of T^T (A + extra) T on the reduced pattern for A given by its element-pattern data and an optional
        sparse ``extra`` (load Jacobians, joint Hessians; on the element pattern)."""
        return self.reduction.data_with(data, extra)

    def coordinates(self, q: np.ndarray) -> np.ndarray:
        """z of a full state (the free coordinates are copies of q)."""
        return q[self.free].copy()

    # ---- forces -----------------------------------------------------------------------------------------------
    def external(self, q: np.ndarray, jacobian: bool):
        """Total external force (n,), its non-gravity part, and dQ/dq as data on this system's pattern (point
        moments only; ``Model.external_data``, kept as data: it joins the iteration matrix's data) or None."""
        if not jacobian:
            Q = self.model.external_force(q)
            return Q, Q - self.f_gravity, None
        Q, data = self.model.external_data(q)
        return Q, Q - self.f_gravity, None if data is None else self.model_data(data)

    def damping_force(self, q: np.ndarray, v: np.ndarray, jacobian: bool = True):
        """Sum of the damping forces (n,) and their Jacobians df/dq, df/dv as element-pattern data (None when
        zero)."""
        f = np.zeros(self.n)
        Jq = Jv = None
        for d in self.damping:
            fd, jq, jv = d.force(q, v, jacobian and not d.constant)
            f += fd
            if jacobian and not d.constant:
                dq, dv = self._data_or_fail(jq, "damping Jacobian"), self._data_or_fail(jv, "damping Jacobian")
                Jq = dq if Jq is None else Jq + dq
                Jv = dv if Jv is None else Jv + dv
        if jacobian and self.C_data is not None:
            Jv = self.C_data if Jv is None else Jv + self.C_data
        return f, Jq, Jv

    # ---- joints -----------------------------------------------------------------------------------------------
    def constraints(self, q: np.ndarray) -> tuple[np.ndarray, sp.csr_matrix | None]:
        """g(q) (m,) and G = dg/dq (m, n); (empty, None) without joints."""
        if not self.m:
            return np.zeros(0), None
        vals, rows, cols, data = [], [], [], []
        r0 = 0
        for j in self.joints:
            ql = q[j.idx]
            vals.append(j.value(ql))
            Gl = j.jacobian(ql)
            rr, cc = np.nonzero(np.ones_like(Gl, bool))
            rows.append(rr + r0)
            cols.append(j.idx[cc])
            data.append(Gl[rr, cc])
            r0 += j.m
        G = sp.csr_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))), shape=(self.m, self.n))
        return np.concatenate(vals), G

    def constraint_hessian(self, q: np.ndarray, lam: np.ndarray) -> sp.csr_matrix | None:
        """sum_k lam_k d2g_k/dq2 (n, n), None when all joints are linear."""
        if self.joints_linear:
            return None
        rows, cols, data = [], [], []
        r0 = 0
        for j in self.joints:
            if not j.linear:
                H = j.hessian(q[j.idx], lam[r0:r0 + j.m])
                rows.append(np.repeat(j.idx, j.idx.size))
                cols.append(np.tile(j.idx, j.idx.size))
                data.append(H.ravel())
            r0 += j.m
        return sp.csr_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))),
                             shape=(self.n, self.n))

    def averaged_constraints(self, q0: np.ndarray, q1: np.ndarray, lam: np.ndarray):
        """Discrete derivative of g on the segment q0 -> q1 (3-point Gauss average of G, exact for the cubic
        constraints) and the Jacobian of G_avg^T lam with respect to q1."""
        if self.joints_linear:
            return self.constraints(q1)[1], None
        dq = q1 - q0
        Gs, Hs = None, None
        for s, w in zip(*gauss3()):
            qs = q0 + s * dq
            G = self.constraints(qs)[1] * w
            H = self.constraint_hessian(qs, lam) * (w * s)
            Gs = G if Gs is None else Gs + G
            Hs = H if Hs is None else Hs + H
        return Gs, Hs

    def curvature(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """G'(q)[v] v, the acceleration-level constraint term (m,)."""
        if not self.m:
            return np.zeros(0)
        return np.concatenate([joint_curvature(j, q[j.idx], v[j.idx]) for j in self.joints])

    # ---- energies and momenta ---------------------------------------------------------------------------------
    def _check_kronecker(self) -> None:
        """M = Mhat x I3 (each scalar shape function multiplies the three components alike); the angular momentum
        L = sum_ab Mhat_ab q_a x v_b relies on it."""
        M = self.M.tocsr()
        self.Mhat = M[0::3, 0::3].tocsr()
        K = sp.kron(self.Mhat, sp.identity(3), format="csr")
        err = abs(M - K).max() if M.nnz else 0.0
        if err > 1e-12 * abs(M).max():
            raise NotImplementedError(f"the mass matrix is not block x I3 (deviation {err:.3e}); angular momentum "
                                      "bookkeeping assumes it")
        # scalar functions that carry a position (r), not a gradient: the rigid translations (the element
        # family knows which: every nvec-th row of a beam, nvec = 4 cubic, 7 quintic, 2 cable)
        self.position_rows = np.concatenate([self.model.offset(b) // 3 + b.family.position_rows(b.nodes)
                                             for b in self.model.beams])

    def kinetic(self, v: np.ndarray) -> float:
        return 0.5 * float(v @ (self.M @ v))

    def gravity_potential(self, q: np.ndarray) -> float:
        return -float(q @ self.f_gravity)

    def momentum(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Linear momentum sum_a (Mhat V)_a over the position functions, angular sum_a q_a x (Mhat V)_a, (3,) each."""
        MV = self.Mhat @ v.reshape(-1, 3)
        return MV[self.position_rows].sum(axis=0), np.cross(q.reshape(-1, 3), MV).sum(axis=0)

    def momenta(self, Q: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``momentum`` of every row of Q, V (N, n) at once: linear and angular (N, 3) each."""
        N = Q.shape[0]
        if N == 0:
            return np.zeros((0, 3)), np.zeros((0, 3))
        k = self.n // 3
        MV = (self.Mhat @ V.reshape(N, k, 3).transpose(1, 0, 2).reshape(k, 3 * N)).reshape(k, N, 3)
        MV = MV.transpose(1, 0, 2)
        return MV[:, self.position_rows].sum(axis=1), np.cross(Q.reshape(N, k, 3), MV).sum(axis=1)


def _as_drivers(prescribed) -> list[DrivenNode]:
    if prescribed is None:
        return []
    if isinstance(prescribed, DrivenNode):
        return [prescribed]
    if isinstance(prescribed, dict):
        out = []
        for key, motion in prescribed.items():
            if not (isinstance(key, tuple) and len(key) == 2):
                raise ValueError(f"prescribed keys must be (beam, where) tuples, got {key!r}")
            if isinstance(motion, DrivenNode):
                out.append(motion)
            elif callable(motion):
                out.append(DrivenNode.from_callable(key[0], key[1], motion))
            else:
                raise ValueError(f"prescribed[{key!r}] must be a callable t -> (r, R) or a DrivenNode, got {motion!r}")
        return out
    items = list(prescribed)
    for d in items:
        if not isinstance(d, DrivenNode):
            raise ValueError(f"prescribed must be a dict, a DrivenNode or a list of DrivenNode, got {d!r}")
    return items
