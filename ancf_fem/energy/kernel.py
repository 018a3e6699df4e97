"""Vectorized hot path of the continuum energy: the integrand of ``forms.continuum`` contracted with
scikit-fem's basis arrays over all elements at once (no Python loop over elements).

Arrange the element coordinates as Q (8 scalar shape functions, 3 components) and map the shape
gradients of each integration point to beam axes, B_p = Ghat_p T_p (8, 3) with T = J0^-1 R0. Then
F_p = Q^T B_p, and with the Gram matrix g = Q Q^T (8, 8) of the element the St. Venant-Kirchhoff
energy is a fixed quartic in Q.  All integration points (section and centre-line sets) fold into
one reference tensor per element, built once (ns = 8 scalar functions for the paper's element, 14 for the
quintic one: X is (ns^2, ns^2); the formulas below hold for any ns):

    X[a, b, c, d] = sum_p w_p B_aK B_bL C_KLMN B_cM B_dN,   L[a, b] = sum_p w_p B_aK C_KLMM B_bL,
    c0 = sum_p w_p C_KKMM,

so that, exactly,

    U            = (g:X:g - 2 L:g + c0) / 8  = dg:X:dg / 8,  dg = g - g0 (X g0 = L at the stress-free reference)
    Kg[s, t]     = (X[s, t, :, :] : g - L[s, t]) / 2 = (X dg)[s, t] / 2   (geometric part, sum_p w B S B^T)
    R[s, c]      = sum_t Kg[s, t] Q[t, c]                       (dU/dQ)
    K[(s,c),(t,d)] = sum_uv Q[u, c] Q[v, d] X[u, s, v, t] + Kg[s, t] delta_cd.

The local DOF (s, c) is 3 s + c, the element's own ordering. Elements with the same reference data
(a uniform straight or circular beam) share one X.

The torsion correction (T1) of ``forms.continuum`` is a quadratic form in the centre-line shear gradient
h = d/dp (C_xy, C_xz), and h = M^T dg / 2 is linear in dg with M = dY/dp (the y, z derivatives of the Voigt
pairs of the centre-line B, ``build_gradient_set``); so it adds sum_p w_p M A M^T to X at no cost per call.
Since M^T g0 = 0 (the reference is stress-free at every section point), L and c0 are unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forms.continuum import VOIGT, section_points
from forms.field import section_frame

from ..fe.element import kron_eye3


@dataclass
class PointSet:
    """Integration points of one elasticity set of one beam."""

    B: np.ndarray        # (nel, P, ns, 3) shape gradients in beam axes
    w: np.ndarray        # (nel, P) weights incl. det J0
    D: np.ndarray        # (6, 6)


def scalar_basis_arrays(basis) -> tuple[np.ndarray, np.ndarray]:
    """Values and x-derivatives of the 8 scalar shape functions from scikit-fem's basis arrays:
    phi (8, 3 columns, nel, nq) of [r0 | r_y | r_z] and dphi likewise."""
    ns = basis.Nbfun // 3
    phi = np.stack([basis.basis[3 * s][0][0] for s in range(ns)])          # component 0 of DOF 3 s
    dphi = np.stack([basis.basis[3 * s][0].grad[0, :, 0] for s in range(ns)])
    return phi, dphi


def reference_gradient(phi, dphi, q0e, y, z):
    """Ghat (nel, nq, 8, 3) at section point (y, z) and the reference J0 (nel, nq, 3, 3)."""
    g = np.stack([dphi[:, 0] + y * dphi[:, 1] + z * dphi[:, 2], phi[:, 1], phi[:, 2]], axis=-1)  # (8, nel, nq, 3)
    G = np.moveaxis(g, 0, 2)                                                                    # (nel, nq, 8, 3)
    J0 = np.einsum("esc,eqsK->eqcK", q0e, G)
    return G, J0


def build_point_sets(basis, q0_beam: np.ndarray, section, sets, weights_axial, section_degree: int = 4) -> list[PointSet]:
    """Precompute the point sets of one beam (reference-only data, built once); the section rule is
    exact for polynomials of ``section_degree`` (4: the St. Venant-Kirchhoff integrand, exactly)."""
    phi, dphi = scalar_basis_arrays(basis)
    q0e = q0_beam[basis.element_dofs.T].reshape(-1, phi.shape[0], 3)
    dx = np.abs(basis.mapping.DF(basis.X)[0, 0]) * weights_axial[None, :]            # (nel, nq)
    # reference section frame R0 at the centre line of each axial point
    _, J00 = reference_gradient(phi, dphi, q0e, 0.0, 0.0)
    R0 = section_frame(J00[..., 1], J00[..., 2])
    out = []
    for kind, D in sets:
        pts = section_points(kind, section, section_degree)
        Bs, ws = [], []
        for y, z, wa in pts:
            G, J0 = reference_gradient(phi, dphi, q0e, y, z)
            det = np.linalg.det(J0)
            if np.any(det <= 0.0):
                raise ValueError("reference configuration is inverted (det J0 <= 0): section vectors r_y, r_z and "
                                 "slope r_x must form a right-handed frame")
            T = np.linalg.solve(J0, R0)                                                       # J0^-1 R0
            Bs.append(G @ T)
            ws.append(dx * wa * det)
        out.append(PointSet(np.concatenate(Bs, axis=1), np.concatenate(ws, axis=1), np.asarray(D, float)))
    return out



@dataclass
class GradientSet:
    """The torsion correction at the axial points of one beam: h = M^T dg / 2, energy 1/2 w h^T A h."""

    M: np.ndarray        # (nel, P, ns^2, 4) d(Voigt pairs of the shears xy, xz)/d(y, z) at the centre line
    w: np.ndarray        # (nel, P) centre-line weights det J0 dx
    A: np.ndarray        # (4, 4) forms.continuum.torsion_coefficients


def build_gradient_set(basis, q0_beam: np.ndarray, A: np.ndarray, weights_axial) -> GradientSet:
    """The centre-line shear-gradient maps of one beam (reference-only data, built once):
    B = G T, dB/dp_j = dG/dp_j T + G dT/dp_j with dG/dy = [dphi_y, 0, 0], dG/dz = [dphi_z, 0, 0] and
    dT/dp_j = -J0^-1 (dJ0/dp_j) T, the exact derivative of T = J0^-1 R0 along the section."""
    phi, dphi = scalar_basis_arrays(basis)
    q0e = q0_beam[basis.element_dofs.T].reshape(-1, phi.shape[0], 3)
    dx = np.abs(basis.mapping.DF(basis.X)[0, 0]) * weights_axial[None, :]
    G, J0 = reference_gradient(phi, dphi, q0e, 0.0, 0.0)
    R0 = section_frame(J0[..., 1], J0[..., 2])
    T = np.linalg.solve(J0, R0)
    B = G @ T
    dB = []
    for j in (1, 2):
        Gd = np.zeros_like(G)
        Gd[..., 0] = np.moveaxis(dphi[:, j], 0, 2)
        dJ0 = np.einsum("esc,eqsK->eqcK", q0e, Gd)
        dB.append(Gd @ T - G @ np.linalg.solve(J0, dJ0 @ T))
    cols = []
    for K in (1, 2):                       # gamma_xy, gamma_xz
        for Bd in dB:                      # d/dy, d/dz
            Y = (Bd[..., :, None, 0] * B[..., None, :, K] + B[..., :, None, 0] * Bd[..., None, :, K]
                 + Bd[..., :, None, K] * B[..., None, :, 0] + B[..., :, None, K] * Bd[..., None, :, 0])
            cols.append(Y.reshape(Y.shape[:-2] + (-1,)))
    return GradientSet(np.stack(cols, axis=-1), dx * np.linalg.det(J0), np.asarray(A, float))


@dataclass
class ReferenceTensors:
    """X (ntypes, 64, 64), L (ntypes, 64), c0 (ntypes,) and the type of each element (nel,)."""

    X: np.ndarray
    L: np.ndarray
    c0: np.ndarray
    kind: np.ndarray
    Q0: np.ndarray | None = None      # (nel, ns, 3) reference coordinates, positions relative to node A
    positions: tuple = (0, 4)         # indices of the two position functions among the ns


def _voigt_pairs(B: np.ndarray) -> np.ndarray:
    """Ysym[..., (a, b), v] = B_aK B_bL symmetrized in Voigt form (engineering shears); (..., 64, 6)."""
    I = np.array([i for i, _ in VOIGT])
    J = np.array([j for _, j in VOIGT])
    Bi, Bj = B[..., :, I], B[..., :, J]                       # (..., 8, 6)
    Y = Bi[..., :, None, :] * Bj[..., None, :, :]
    Y += (I != J) * (Bj[..., :, None, :] * Bi[..., None, :, :])
    ns = B.shape[-2]
    return Y.reshape(B.shape[:-2] + (ns * ns, 6))


#: the round-off budget of a reference key entry, in units of eps times the magnitude of the numbers it is computed
#: from (``element_kinds``)
KEY_ULPS = 16.0


def element_kinds(keys: np.ndarray, tol: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(kind (nel,), first (nkinds,)): the one grouping rule of the element evaluators (continuum and structural).
    keys (nel, m) are the elements' translation-invariant reference inputs, tol (m,) the round-off bound of
    each entry (``reference_key``); first[k] is the representative (first) element of kind k.

    Each column is sorted and cut into runs whose values lie within tol of the run's first value (a leader
    rule, so runs do not chain across a graded mesh); elements in the same run of every column share a kind.
    Elements whose keys differ by more than the round-off of the mesh construction never share (a graded
    mesh: one kind per element); elements equal to the bit always do. No fixed rounding bins: a uniform mesh
    whose element lengths differ by ulps is one kind wherever those ulps fall.

    Why sharing is harmless: the key entries of one run agree to tol = KEY_ULPS eps X (X the magnitude of
    the coordinates they were computed from), the same order as the round-off already in each element's node
    positions, so the representative's reference operators perturb each element's stiffness by O(eps X / l)
    relative, l the element length: the size of the perturbation the node positions' own rounding makes. The
    reference state itself stays exact for the static evaluators (the continuum kernel and the structural one keep
    each element's own reference coordinates or strains: stress-free to the bit). ``GramEnergy`` (the
    energy-momentum scheme, damping) forms (X:g - L) / 2 from absolute coordinates and the representative's L:
    at the reference it is zero only to the round-off of those Gram matrices, which grows with the distance from
    the origin (measured: a beam 2 km off the origin, U(q0) 0.085 J grouped, 0.056 J per element)."""
    keys = np.asarray(keys, dtype=float)
    nel, m = keys.shape
    labels = np.empty((nel, m), dtype=np.int64)
    for j in range(m):
        order = np.argsort(keys[:, j], kind="stable")
        v = keys[order, j]
        # runs of consecutive values within tol; a run wider than tol (a chain of near-equal values) is
        # re-cut from its first value on (the leader rule), so no run spans more than tol
        start = np.flatnonzero(np.r_[True, np.diff(v) > tol[j]])
        stop = np.r_[start[1:], nel]
        wide = np.flatnonzero(v[stop - 1] - v[start] > tol[j])
        if wide.size:
            cuts = [start]
            for r in wide:
                lead = start[r]
                while lead < stop[r]:
                    lead = int(np.searchsorted(v, v[lead] + tol[j], side="right"))
                    if lead < stop[r]:
                        cuts.append(np.array([lead]))
            start = np.unique(np.concatenate(cuts))
        run = np.zeros(nel, dtype=np.int64)
        run[start[1:]] = 1
        labels[order, j] = np.cumsum(run)
    _, first, kind = np.unique(labels, axis=0, return_index=True, return_inverse=True)
    return np.ascontiguousarray(kind.reshape(-1), dtype=np.int64), first


def reference_key(basis, q0_beam: np.ndarray, positions=(0, 4)) -> tuple[np.ndarray, np.ndarray]:
    """(keys (nel, 3 ns + 1), tol (3 ns + 1,)) of ``element_kinds`` for the elements of one beam: the reference
    coordinates with positions taken relative to node A, in the reference section frame R0 at the element's
    first axial point (translation and rotation invariant: a uniform circular beam is one kind), and the
    element's parameter length dx/dxi. Every reference operator of the beam (the continuum's B, w, M; the
    structural operators and weights) is a function of these and of beam-wide data (section, material, rules).

    The bound, per entry, KEY_ULPS eps times the magnitude of its inputs: a node position of magnitude <= X
    carries <= 2 eps X of round-off (its construction, x_A + s t), their difference <= 5 eps X, its rotation
    into R0 (itself accurate to a few eps) <= 3 eps more of the vector's magnitude; two elements' entries then
    differ by <= 16 eps X from round-off alone. X is the largest absolute position of the beam for the
    position entries, the largest norm of that nodal vector over the beam for the slope entries, and the
    largest absolute parameter coordinate for the length."""
    phi, dphi = scalar_basis_arrays(basis)
    ns = phi.shape[0]
    q0e = np.asarray(q0_beam, dtype=float)[basis.element_dofs.T].reshape(-1, ns, 3)
    _, J00 = reference_gradient(phi, dphi, q0e, 0.0, 0.0)
    R0 = section_frame(J00[:, 0, :, 1], J00[:, 0, :, 2])                            # (nel, 3, 3)
    Q0 = local_coordinates(q0e.reshape(q0e.shape[0], -1), positions)
    Qf = np.matmul(Q0, R0)                                                           # components in R0
    norms = np.linalg.norm(q0e, axis=2)                                              # (nel, ns)
    mag = np.max(norms, axis=0)
    mag[list(positions)] = np.max(norms[:, list(positions)])                         # X of the positions
    DF = basis.mapping.DF(basis.X)[0, 0][:, 0]
    xmax = np.max(np.abs(basis.mesh.p))
    key = np.concatenate([Qf.reshape(Qf.shape[0], -1), DF[:, None]], axis=1)
    return key, key_tol(np.r_[np.repeat(mag, 3), xmax])


def key_tol(magnitudes: np.ndarray) -> np.ndarray:
    """The bound ``element_kinds`` groups within, per key column: KEY_ULPS ulps of the magnitude of the inputs
    that column was computed from (the round-off of the mesh construction; ``element_kinds``)."""
    return KEY_ULPS * np.finfo(float).eps * np.asarray(magnitudes, dtype=float)


def reference_tensors(point_sets: list[PointSet], gradient_sets: tuple = (),
                      kinds: tuple[np.ndarray, np.ndarray] = ()) -> ReferenceTensors:
    """Fold the point sets (and the torsion correction's gradient sets) of one beam into its reference
    tensors, once per kind: ``kinds`` = (kind, first) of ``element_kinds`` (of ``reference_key``)."""
    if len(kinds) != 2:
        raise ValueError("reference_tensors needs kinds = (kind, first) of element_kinds")
    kind, first = kinds
    n2 = point_sets[0].B.shape[2] ** 2
    X = np.zeros((first.size, n2, n2))
    L = np.zeros((first.size, n2))
    c0 = np.zeros(first.size)
    unit = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    for ps in point_sets:
        for a in range(0, first.size, 128):                        # chunks keep the pair arrays small
            idx = first[a:a + 128]
            B, w = ps.B[idx], ps.w[idx]
            nt, P = w.shape
            Y = _voigt_pairs(B)                                    # (nt, P, 64, 6)
            YD = (Y @ ps.D) * w[..., None, None]
            X[a:a + nt] += np.matmul(YD.transpose(0, 2, 1, 3).reshape(nt, n2, P * 6),
                                     Y.transpose(0, 1, 3, 2).reshape(nt, P * 6, n2))
            L[a:a + nt] += np.einsum("epav,v->ea", YD, unit)
            c0[a:a + nt] += np.sum(w, axis=1) * (unit @ ps.D @ unit)
    for gs in gradient_sets:               # M^T g0 = 0: X only
        for a in range(0, first.size, 128):
            idx = first[a:a + 128]
            M, w = gs.M[idx], gs.w[idx]
            nt, P = w.shape
            MA = (M @ gs.A) * w[..., None, None]
            X[a:a + nt] += np.matmul(MA.transpose(0, 2, 1, 3).reshape(nt, n2, P * 4),
                                     M.transpose(0, 1, 3, 2).reshape(nt, P * 4, n2))
    return ReferenceTensors(X, L, c0, kind.reshape(-1))


def local_coordinates(qe: np.ndarray, positions=(0, 4)) -> np.ndarray:
    """Element coordinates (nel, ns, 3) with positions taken relative to the element's first node: the
    energy is translation invariant, and small Gram matrices keep the strain free of cancellation.
    ``positions``: indices of the two position functions, (0, 4) for the paper's element, (0, 7) quintic."""
    ns = 2 * positions[1]
    Q = qe.reshape(qe.shape[0], ns, 3).copy()
    Q[:, list(positions), :] -= Q[:, 0:1, :]
    return Q


@dataclass
class Chunk:
    """A run of elements of one beam with the reference tensors of their kinds: X (n2, n2) and L (n2,) when they
    share one kind (plain matrix products), else gathered per element, X (n, n2, n2) and L (n, n2)."""

    elements: slice
    X: np.ndarray
    L: np.ndarray
    c0: np.ndarray                    # (n,) per element

    @property
    def shared(self) -> bool:
        return self.X.ndim == 2


def chunks(ref: ReferenceTensors, size: int = 256):
    """The elements of ``ref`` in chunks of ``size`` (a gathered chunk's copy of X, n x 32 kB for the paper's
    element, stays small): shared where all elements of the chunk are of one kind."""
    nel = ref.kind.size
    for a in range(0, nel, size):
        sl = slice(a, min(a + size, nel))
        kinds = ref.kind[sl]
        k = kinds[0] if np.all(kinds == kinds[0]) else kinds
        yield Chunk(sl, ref.X[k], ref.L[k], ref.c0[kinds])


def contract(g: np.ndarray, X: np.ndarray) -> np.ndarray:
    """X:g (n, n2) for g (n, n2), X of one kind (n2, n2) or per element (n, n2, n2) (X symmetric in (ab) <-> (cd))."""
    return g @ X if X.ndim == 2 else np.matmul(g[:, None, :], X)[:, 0]


def pair_contraction(P: np.ndarray, R: np.ndarray, X: np.ndarray) -> np.ndarray:
    """B(P, R)[(s, c), (t, d)] = sum_uv P[u, c] X[u, s, v, t] R[v, d] for P, R (n, ns, 3), X of one kind or per
    element: (n, ns, 3, ns, 3), the local DOF (s, c) = 3 s + c. With P = R = Q it is the material part of the
    tangent."""
    n, ns = P.shape[:2]
    Pt = P.transpose(0, 2, 1)                                                    # (n, 3, ns): [c, u]
    if X.ndim == 2:
        Y = (Pt.reshape(n * 3, ns) @ X.reshape(ns, ns**3)).reshape(n, 3, ns, ns, ns)
    else:
        Y = np.matmul(Pt, X.reshape(n, ns, ns**3)).reshape(n, 3, ns, ns, ns)    # [c, s, v, t]
    B = np.matmul(Y.transpose(0, 1, 2, 4, 3).reshape(n, 3 * ns * ns, ns), R)    # [c, s, t] x [v] . R[v, d]
    return B.reshape(n, 3, ns, ns, 3).transpose(0, 2, 1, 3, 4)


def evaluate(qe: np.ndarray, ref: ReferenceTensors, order: int = 2, chunk: int = 256):
    """Energy (nel,), residual dU/de (nel, 24) and tangent d2U/de2 (nel, 24, 24) of elements with
    coordinates qe (nel, 24). ``order`` 0: energy only; 1: and residual; 2: and tangent.

    The Gram matrix enters through its change dg = g - g0 from the reference, computed as
    (dQ (Q + Q0)^T + transpose) / 2 so that small strains lose no digits; since X g0 = L (the
    reference is stress-free), U = dg:X:dg / 8 and Kg = X dg / 2.  Elements are processed in chunks
    (``chunks``): a chunk whose elements share one reference tensor uses plain matrix products, otherwise
    batched products over the gathered tensors."""
    nel = qe.shape[0]
    Q = local_coordinates(qe, ref.positions)
    ns = Q.shape[1]
    n2, nd = ns * ns, 3 * ns
    U = np.empty(nel)
    R = np.empty((nel, ns, 3)) if order >= 1 else None
    K = np.empty((nel, nd, nd)) if order >= 2 else None
    K5 = K.reshape(nel, ns, 3, ns, 3) if K is not None else None        # a view, in the ordering (s, c)
    for c in chunks(ref, chunk):
        sl = c.elements
        Qg, Q0 = Q[sl], ref.Q0[sl]
        n = Qg.shape[0]
        half = np.matmul(Qg - Q0, (Qg + Q0).transpose(0, 2, 1))
        dg = (0.5 * (half + half.transpose(0, 2, 1))).reshape(n, n2)
        Xd = contract(dg, c.X)
        U[sl] = np.einsum("ea,ea->e", dg, Xd) / 8.0
        if order < 1:
            continue
        Kg = (0.5 * Xd).reshape(n, ns, ns)
        R[sl] = np.matmul(Kg, Qg)
        if order < 2:
            continue
        K5[sl] = pair_contraction(Qg, Qg, c.X)
        kron_eye3(Kg, into=K[sl])
    return U, (R.reshape(nel, nd) if R is not None else None), K


def stress_matrix(qe: np.ndarray, ue: np.ndarray, ref: ReferenceTensors, chunk: int = 256) -> np.ndarray:
    """Initial-stress (geometric) matrix (nel, 24, 24) of the stress that the linearized strain of the
    increment ue (nel, 24) about qe carries: Kg(dg) x I3 with dg = Q U^T + U Q^T, the classical
    matrix of linear buckling analysis (without the initial-displacement terms); in the chunks of ``evaluate``
    (no gathered copy of X per element where elements share one)."""
    nel = qe.shape[0]
    Q, Uc = local_coordinates(qe, ref.positions), local_coordinates(ue, ref.positions)
    ns = Q.shape[1]
    half = np.matmul(Uc, Q.transpose(0, 2, 1))
    dg = (half + half.transpose(0, 2, 1)).reshape(nel, ns * ns)
    out = np.zeros((nel, 3 * ns, 3 * ns))
    for c in chunks(ref, chunk):
        kron_eye3(0.5 * contract(dg[c.elements], c.X).reshape(-1, ns, ns), into=out[c.elements])
    return out
