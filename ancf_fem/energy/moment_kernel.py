"""Compiled (numba) point moment on the polar section frame: the generalized force and its exact Jacobian of
``forms.loads.section_moment`` (the readable reference; tests/test_moment_kernel.py compares the two to round-off
and the Jacobian with finite differences) in closed form, written out per scalar. Used by the load item
``fe.loads.SectionMoment`` when numba imports (``energy.compiled``); ``ANCF_NO_NUMBA=1`` keeps the reference.

Why compiled: the reference spends about 0.7 ms per call in the fixed cost of some hundred small numpy operations
(the jet Hessian of the frame's potential), a load evaluated at every Newton iteration of a roll-up; the closed form
below is a few hundred flops.

The closed form. With X = (r_y, r_z), a = r_y·r_y, b = r_z·r_z, c = r_y·r_z, s = √(ab - c²), t = √(a + b + 2s),
f = 1/(s t), the polar frame (``forms.structural.section_frame``) is

    e_y = f ((b + s) r_y - c r_z),   e_z = f ((a + s) r_z - c r_y),   e_x = e_y × e_z,

and with m_i = M·e_i the force Q = Gᵀ M of ``forms.loads.section_spin`` reads

    Q_ry = (m_x / t) e_z - f (c m_y + (b + s) m_z) e_x,
    Q_rz = -(m_x / t) e_y + f ((a + s) m_y + c m_z) e_x.

Its Jacobian dQ/dX is the forward derivative of these lines along each of the six coordinates of X (the chain rule
through a, b, c, s, t, f and the frame vectors, ∂s = (b ∂a + a ∂b - 2c ∂c) / 2s, ∂t = (∂a + ∂b + 2 ∂s) / 2t,
∂f = -f (∂s/s + ∂t/t)), spread on the shape functions of r_y and r_z at the point: J = Bᵀ (dQ/dX) B.

The same closed form serves the moment that works on the tangent (``forms.loads.tangent_moment``, the
Euler-Bernoulli structural variant; ``forms.cable.point_moment``, the cable), which cost some 1.2 ms (the former: its
section part is the jet path above) and 20 µs (the latter) per call in numpy. With a = r_x (the slope functions of
the position at the point), A = a·a, t = a / √A:

    tangent part:   Q_a = f1 = (M × a) / A,   ∂f1/∂a = [M]× / A - 2 f1 aᵀ / A     (the cable's whole work),
    section spin:   the force above with the moment m = (M·t) t,  and its turn with t,
                    ∂Q/∂a = (∂F/∂m) (t Mᵀ + (M·t) I)(I - t tᵀ) / √A,

where ∂F/∂m (6 × 3) is linear-in-M's coefficient of the lines Q_ry, Q_rz: ∂F/∂m_k = (e_x)_k (e_z / t, -e_y / t)
- f e_x ⊗ (c e_y + (b + s) e_z, -(a + s) e_y - c e_z)_k. The works are ``SECTION``, ``TANGENT`` and ``CABLE``."""
from __future__ import annotations

import numpy as np

from forms.cable import point_moment as reference_cable_moment
from forms.loads import section_moment as reference_section_moment
from forms.loads import tangent_moment as reference_tangent_moment

from .compiled import AVAILABLE, numba


#: the works of the closed form: on the polar section frame, on the tangent with the torque on the section's spin
#: (Euler-Bernoulli), on the tangent alone (cable)
SECTION, TANGENT, CABLE = 0, 1, 2


def _moment_point(M, N, dN, columns, qe, work, jacobian):
    """(Q (ns, 3), J (3 ns, 3 ns)) of the closed form (module docstring) of ``work``; J is zero for ``jacobian``
    False. N, dN: the shape values and x-derivatives at the point (dN unused by SECTION). The work is written on
    the point's vectors X = (r_x, r_y, r_z) = sum_s w_s q_s (r_x from the slopes w = dN of the functions of
    column 0, r_y and r_z from the values w = N of columns 1 and 2) as F = dW/dX (9,) and K = dF/dX (9, 9), then
    spread on the functions: Q_s = w_s F_(col s), J_st = w_s w_t K_(col s, col t). Plain loops over scalars:
    compiled by numba, and runnable as Python for the tests."""
    ns = N.shape[0]
    w = np.empty(ns)
    X = np.zeros((3, 3))
    for s_ in range(ns):
        w[s_] = dN[s_] if columns[s_] == 0 else N[s_]
        for c in range(3):
            X[columns[s_], c] += w[s_] * qe[s_, c]
    F = np.zeros(9)
    K = np.zeros((9, 9))
    Mw = np.empty(3)                     # the moment on the section frame: M, or (M.t) t on the tangent
    for c in range(3):
        Mw[c] = M[c]
    tv = np.zeros(3)
    la = 1.0
    mt = 0.0
    if work != SECTION:
        ax = X[0]
        A = ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]
        la = np.sqrt(A)
        F[0] = (M[1] * ax[2] - M[2] * ax[1]) / A          # f1 = M x a / A
        F[1] = (M[2] * ax[0] - M[0] * ax[2]) / A
        F[2] = (M[0] * ax[1] - M[1] * ax[0]) / A
        if jacobian:                                       # [M]x / A - 2 f1 a^T / A
            K[0, 1], K[0, 2] = -M[2] / A, M[1] / A
            K[1, 0], K[1, 2] = M[2] / A, -M[0] / A
            K[2, 0], K[2, 1] = -M[1] / A, M[0] / A
            for c in range(3):
                for d in range(3):
                    K[c, d] -= 2.0 * F[c] * ax[d] / A
        for c in range(3):
            tv[c] = ax[c] / la
        mt = M[0] * tv[0] + M[1] * tv[1] + M[2] * tv[2]
        for c in range(3):
            Mw[c] = mt * tv[c]
    if work != CABLE:
        ry, rz = X[1], X[2]
        a = ry[0] * ry[0] + ry[1] * ry[1] + ry[2] * ry[2]
        b = rz[0] * rz[0] + rz[1] * rz[1] + rz[2] * rz[2]
        cc = ry[0] * rz[0] + ry[1] * rz[1] + ry[2] * rz[2]
        s = np.sqrt(a * b - cc * cc)
        t = np.sqrt(a + b + 2.0 * s)
        f = 1.0 / (s * t)
        g = 1.0 / t
        ey = np.empty(3)
        ez = np.empty(3)
        ex = np.empty(3)
        for c in range(3):
            ey[c] = f * ((b + s) * ry[c] - cc * rz[c])
            ez[c] = f * ((a + s) * rz[c] - cc * ry[c])
        ex[0] = ey[1] * ez[2] - ey[2] * ez[1]
        ex[1] = ey[2] * ez[0] - ey[0] * ez[2]
        ex[2] = ey[0] * ez[1] - ey[1] * ez[0]
        mx = Mw[0] * ex[0] + Mw[1] * ex[1] + Mw[2] * ex[2]
        my = Mw[0] * ey[0] + Mw[1] * ey[1] + Mw[2] * ey[2]
        mz = Mw[0] * ez[0] + Mw[1] * ez[1] + Mw[2] * ez[2]
        py = cc * my + (b + s) * mz          # Q_ry = mx g e_z - f py e_x
        pz = (a + s) * my + cc * mz          # Q_rz = -mx g e_y + f pz e_x
        for c in range(3):
            F[3 + c] = mx * g * ez[c] - f * py * ex[c]
            F[6 + c] = -mx * g * ey[c] + f * pz * ex[c]
        if jacobian:
            dry = np.zeros(3)                # K[3 + i, 3 + k] = dF_i / dX_k over (r_y, r_z)
            drz = np.zeros(3)
            dey = np.empty(3)
            dez = np.empty(3)
            dex = np.empty(3)
            for k in range(6):
                for c in range(3):
                    dry[c] = 0.0
                    drz[c] = 0.0
                if k < 3:
                    dry[k] = 1.0
                    da, db, dc = 2.0 * ry[k], 0.0, rz[k]
                else:
                    drz[k - 3] = 1.0
                    da, db, dc = 0.0, 2.0 * rz[k - 3], ry[k - 3]
                ds = (b * da + a * db - 2.0 * cc * dc) / (2.0 * s)
                dt = (da + db + 2.0 * ds) / (2.0 * t)
                df = -f * (ds / s + dt / t)
                dg = -dt / (t * t)
                for c in range(3):
                    dey[c] = (df * ((b + s) * ry[c] - cc * rz[c])
                              + f * ((db + ds) * ry[c] - dc * rz[c] + (b + s) * dry[c] - cc * drz[c]))
                    dez[c] = (df * ((a + s) * rz[c] - cc * ry[c])
                              + f * ((da + ds) * rz[c] - dc * ry[c] + (a + s) * drz[c] - cc * dry[c]))
                dex[0] = dey[1] * ez[2] - dey[2] * ez[1] + ey[1] * dez[2] - ey[2] * dez[1]
                dex[1] = dey[2] * ez[0] - dey[0] * ez[2] + ey[2] * dez[0] - ey[0] * dez[2]
                dex[2] = dey[0] * ez[1] - dey[1] * ez[0] + ey[0] * dez[1] - ey[1] * dez[0]
                dmx = Mw[0] * dex[0] + Mw[1] * dex[1] + Mw[2] * dex[2]
                dmy = Mw[0] * dey[0] + Mw[1] * dey[1] + Mw[2] * dey[2]
                dmz = Mw[0] * dez[0] + Mw[1] * dez[1] + Mw[2] * dez[2]
                dpy = dc * my + cc * dmy + (db + ds) * mz + (b + s) * dmz
                dpz = (da + ds) * my + (a + s) * dmy + dc * mz + cc * dmz
                dmg = dmx * g + mx * dg
                dfp_y = df * py + f * dpy
                dfp_z = df * pz + f * dpz
                for c in range(3):
                    K[3 + c, 3 + k] = dmg * ez[c] + mx * g * dez[c] - dfp_y * ex[c] - f * py * dex[c]
                    K[6 + c, 3 + k] = -dmg * ey[c] - mx * g * dey[c] + dfp_z * ex[c] + f * pz * dex[c]
        if jacobian and work == TANGENT:
            # the turn of m = (M.t) t with the tangent: K[3 + i, d] = (dF_i/dm) (t M^T + mt I)(I - t t^T) / |a|
            P = np.empty((3, 3))             # (t M^T + mt I)(I - t t^T) / |a|
            for k in range(3):
                for d in range(3):
                    acc = 0.0
                    for j in range(3):
                        lhs = tv[k] * M[j] + (mt if j == k else 0.0)
                        acc += lhs * ((1.0 if j == d else 0.0) - tv[j] * tv[d])
                    P[k, d] = acc / la
            for c in range(3):
                for k in range(3):
                    Dy = g * ez[c] * ex[k] - f * ex[c] * (cc * ey[k] + (b + s) * ez[k])       # dF_ry,c / dm_k
                    Dz = -g * ey[c] * ex[k] + f * ex[c] * ((a + s) * ey[k] + cc * ez[k])    # dF_rz,c / dm_k
                    for d in range(3):
                        K[3 + c, d] += Dy * P[k, d]
                        K[6 + c, d] += Dz * P[k, d]
    Q = np.zeros((ns, 3))
    J = np.zeros((3 * ns, 3 * ns))
    for s_ in range(ns):
        i = columns[s_]
        for c in range(3):
            Q[s_, c] = w[s_] * F[3 * i + c]
    if not jacobian:
        return Q, J
    for s_ in range(ns):
        i = columns[s_]
        for t_ in range(ns):
            j = columns[t_]
            ww = w[s_] * w[t_]
            for c in range(3):
                for d in range(3):
                    J[3 * s_ + c, 3 * t_ + d] = ww * K[3 * i + c, 3 * j + d]
    return Q, J


#: the compiled closed form (None without numba)
_compiled = (numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")(_moment_point)
             if AVAILABLE else None)


def closed_form(M: np.ndarray, N: np.ndarray, columns: np.ndarray, qe: np.ndarray,
                jacobian: bool = True, compiled: bool = True, dN: np.ndarray | None = None,
                work: int = SECTION) -> tuple[np.ndarray, np.ndarray]:
    """The closed form of the module docstring for ``work`` (SECTION, TANGENT, CABLE; the last two need the
    shape derivatives ``dN``), compiled (``compiled`` and numba imports) or as plain Python: (Q (ns, 3),
    J (3 ns, 3 ns), zero for ``jacobian`` False)."""
    if work != SECTION and dN is None:
        raise ValueError("the tangent works need the shape derivatives dN at the point")
    N = np.ascontiguousarray(N, dtype=float)
    args = (np.ascontiguousarray(M, dtype=float), N, np.ascontiguousarray(N if dN is None else dN, dtype=float),
            np.ascontiguousarray(columns, dtype=np.int64), np.ascontiguousarray(qe, dtype=float), int(work),
            bool(jacobian))
    fn = _compiled if compiled and _compiled is not None else _moment_point
    return fn(*args)


def section_moment(M: np.ndarray, N: np.ndarray, columns: np.ndarray, qe: np.ndarray,
                   jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """``forms.loads.section_moment`` (same arguments and results): the compiled closed form when numba imports,
    else the reference itself."""
    if _compiled is None:
        return reference_section_moment(M, N, columns, qe, jacobian)
    Q, J = closed_form(M, N, columns, qe, jacobian)
    return Q, (J if jacobian else None)


def tangent_moment(M: np.ndarray, N: np.ndarray, dN: np.ndarray, columns: np.ndarray, qe: np.ndarray,
                   jacobian: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """The moment on the tangent: ``forms.loads.tangent_moment`` (same arguments and results) on an element with
    section vectors, ``forms.cable.point_moment`` on the cable (no column of r_y, r_z; no torque); the compiled
    closed form when numba imports, else the reference itself."""
    cable = not np.any(columns != 0)
    if _compiled is None:
        if cable:
            Q, J = reference_cable_moment(np.asarray(M, dtype=float), dN, qe)
            return Q, (J if jacobian else None)
        return reference_tangent_moment(M, N, dN, columns, qe, jacobian)
    Q, J = closed_form(M, N, columns, qe, jacobian, dN=dN, work=CABLE if cable else TANGENT)
    return Q, (J if jacobian else None)
