"""Mass matrix of the element, M = int rho S^T S dV (paper eq. 24), split as in eq. 26 into the
centre-line (translational) part and the rotary-inertia part of the section vectors."""
from __future__ import annotations

import numpy as np
from skfem import BilinearForm

from .field import gradient, inverse3, position


def mass(section, rho: float, translational: bool = True, rotary: bool = True) -> BilinearForm:
    """Mass form (eq. 24). ``translational``: the first term of eq. 26, rho int r0_u . r0_v dV;
    ``rotary``: the rest, rho int (2 r0 . r_s + r_s . r_s) dV with r_s = y r_y + z r_z (eq. 3).
    Assemble with the reference field ``q0`` (for the volume element det J0 of curved beams)."""
    rule = [tuple(map(float, p)) for p in zip(*section.rule(4))]

    @BilinearForm
    def form(u, v, w):
        out = 0.0
        for y, z, wa in rule:
            _, det = inverse3(gradient(w["q0"], y, z))
            ru, rv = position(u, y, z), position(v, y, z)
            u0, v0 = u[:, 0], v[:, 0]
            full = np.sum(ru * rv, axis=0)
            centre = np.sum(u0 * v0, axis=0)
            part = (centre if translational else 0.0) + ((full - centre) if rotary else 0.0)
            out = out + rho * wa * det * part
        return out

    return form
