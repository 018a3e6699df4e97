"""Hard cases: limit points. A shallow pinned circular arch under a central point load snaps through; the
arc-length solver (Crisfield, cylindrical) must follow the load factor up to the limit point, down the unstable
branch past it, and back up on the inverted arch.

The limit load is compared with a value derived independently here: shallow-arch (Marguerre) theory with the arch
shape and the deflection as sine series (pinned ends: w = w'' = 0; immovable supports: the axial force
N = EA / (2L) int (w'^2 - w0'^2) dx is uniform), solved under crown-deflection control with 20 symmetric modes
(converged to 1e-8; one mode alone is 4 % high). Its approximations (shallowness, no shear) are of order
(4h/L)^2 = 1.6e-3 and (r/L)^2 here.

Geometry: span L = 1, rise h = 3.5 r (r = width / sqrt(12), the in-plane radius of gyration), a width of 0.01 in the
plane of the arch and 0.03 out of it. With 2 r < h < 4.7 r a shallow arch snaps through at a symmetric limit point
before any antisymmetric bifurcation (one-mode estimate), so the symmetric path is the physical one.
"""
import numpy as np
import pytest

import ancf_fem as af

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SECTION = af.Rectangle(width=0.01, height=0.03)          # width in the arch plane (y), height along the normal (z)
SPAN = 1.0
RISE = 3.5 * SECTION.width / np.sqrt(12.0)
RADIUS = (SPAN**2 / 4 + RISE**2) / (2 * RISE)
HALF_ANGLE = np.arcsin(SPAN / (2 * RADIUS))


def shallow_arch_path(EI, EA, span, rise, modes=20, points=400):
    """Load-deflection path P(d) of a pinned shallow circular arch under a central point load (Marguerre theory,
    sine series with ``modes`` symmetric terms, crown-deflection control). Returns (d, P) arrays."""
    R = (span**2 / 4 + rise**2) / (2 * rise)
    x = (np.arange(20000) + 0.5) / 20000 * span
    w0 = np.sqrt(R * R - (x - span / 2) ** 2) - (R - rise)
    n = np.arange(1, 2 * modes, 2)
    k = n * np.pi / span
    a = 2 / span * (np.sin(np.outer(k, x)) @ w0) * (span / 20000)     # sine coefficients of the arch
    s = np.sin(n * np.pi / 2)                                          # crown values of the modes
    b, P = a.copy(), 0.0
    path = []
    for d in np.linspace(0.0, 2.2 * (s @ a), points):
        for _ in range(50):
            e = np.sum(k**2 * (b * b - a * a)) / 4                      # axial strain, uniform
            g = EI * k**4 * (b - a) * span / 2 + EA * span * e * k**2 * b / 2
            H = np.diag(EI * k**4 * span / 2 + EA * span * e * k**2 / 2) + EA * span * np.outer(k**2 * b / 2, k**2 * b / 2)
            r = np.concatenate([g + P * s, [s @ b - (s @ a - d)]])
            if np.abs(r[:-1]).max() < 1e-12 * max(1.0, abs(P)) and abs(r[-1]) < 1e-15:
                break
            A = np.block([[H, s[:, None]], [s[None, :], np.zeros((1, 1))]])
            step = np.linalg.solve(A, -r)
            b, P = b + step[:-1], P + step[-1]
        path.append((d, P))
    return np.array(path).T


def _first_local_maximum(d, P):
    """Parabola through the first discrete maximum of P(d) and its neighbours: (P_max, d at P_max, index)."""
    i = int(np.flatnonzero(np.diff(P) < 0)[0])
    c = np.polyfit(d[i - 1:i + 2], P[i - 1:i + 2], 2)
    dm = -c[1] / (2 * c[0])
    return float(np.polyval(c, dm)), float(dm), i


@pytest.fixture(scope="module")
def reference():
    d, P = shallow_arch_path(STEEL.E * SECTION.Iz, STEEL.E * SECTION.area, SPAN, RISE)
    P_lim, d_lim, i = _first_local_maximum(d, P)
    return {"P_lim": P_lim, "d_lim": d_lim, "P_low": float(P[i:].min())}


def _snap_through(elastic, elements, P):
    beam = af.Beam.arc((SPAN / 2, RISE - RADIUS, 0), RADIUS, np.pi / 2 + HALF_ANGLE, -2 * HALF_ANGLE, elements,
                       SECTION, STEEL, name="arch")
    model = af.Model([beam], elastic=elastic)
    for end in ("start", "end"):
        model.pin(beam, end)
        # hold the section normal at the supports: in-plane hinges (no twist, no out-of-plane rotation)
        model.prescribe(beam, end, "r_z", beam.reference[0 if end == "start" else -1, 9:12])
    model.force(beam, beam.length / 2, (0, -P, 0))
    # a fixed arc length (target_iter=2 keeps it from growing) resolves the limit point to 0.1 %
    res = af.solve_arclength(model, arc_length=2e-3, max_steps=200, lam_max=1.0, target_iter=2)
    lam = np.array(res.load_factors)
    crown = np.array([model.position(q, beam, beam.length / 2)[1] for q in res.states])
    return res, lam, RISE - crown


def _check_path(res, lam, d):
    assert all(h["converged"] for h in res.history)
    lam_max, _, i = _first_local_maximum(d, lam)
    assert 0 < i < len(lam) - 1
    assert lam[i:].min() < 0.5 * lam_max                     # the path goes down past the limit point
    assert lam[-1] == pytest.approx(1.0) and d[-1] > 2 * RISE  # and ends on the inverted arch
    return lam_max


def test_arc_length_follows_arch_snap_through_and_limit_load_converges_with_mesh(reference):
    P = 1.5 * reference["P_lim"]
    limits, lows = {}, {}
    for elements in (8, 16):
        res, lam, d = _snap_through("structural", elements, P)
        limits[elements] = _check_path(res, lam, d) * P
        lows[elements] = lam[int(np.flatnonzero(np.diff(lam) < 0)[0]):].min() * P     # the lower limit point
        print(f"\nstructural {elements:2d} elements: P_lim / reference = {limits[elements] / reference['P_lim']:.5f}"
              f" ({len(lam)} arc steps), lower limit / reference = {lows[elements] / reference['P_low']:.4f}")
    assert limits[8] == pytest.approx(limits[16], rel=1e-2)          # measured 0.44 %
    assert limits[16] == pytest.approx(reference["P_lim"], rel=1e-2)  # measured -0.02 %
    assert lows[16] == pytest.approx(reference["P_low"], rel=2e-2)    # measured +0.3 % (discrete minimum)


def test_continuum_arch_limit_load_and_its_position_match_shallow_arch_theory(reference):
    P = 1.5 * reference["P_lim"]
    res, lam, d = _snap_through("continuum", 16, P)
    lam_max = _check_path(res, lam, d)
    _, d_lim, _ = _first_local_maximum(d, lam)
    print(f"\ncontinuum 16 elements: P_lim / reference = {lam_max * P / reference['P_lim']:.5f},"
          f" d_lim / reference = {d_lim / reference['d_lim']:.4f}, reference P_lim = {reference['P_lim']:.2f} N")
    assert lam_max * P == pytest.approx(reference["P_lim"], rel=1e-2)  # measured +0.37 %
    assert d_lim == pytest.approx(reference["d_lim"], rel=2e-2)
