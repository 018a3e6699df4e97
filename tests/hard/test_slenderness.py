"""Hard cases: slenderness. A steel cantilever of square section, L = 1, 20 elements, L/h from 10 to 10,000,
under a small tip load (tip deflection 1e-3 L), with both elastic models.

Each case checks the tip deflection against PL^3/(3EI) + PL/(k_s G A) (REFERENCE.md section 1) to 1 %, that
Newton needs at most 6 iterations, the equilibrium residual after the solve, and the condition number of the
condensed iteration matrix with and without the symmetric Jacobi scaling of ``ancf_fem.fe.assembly.LinearSolver``.

The residual floor: the internal force is EA times a strain that is computed from absolute coordinates of size
L, so its round-off is about eps * EA * (L / l_e) = eps * EA * N_el whatever the load. The load that gives a
deflection of 1e-3 L is P = 3e-3 EI / L^2, so the floor relative to P grows like (L/h)^2: 2e-9 P at L/h = 10,
2e-5 P at 1,000 and 2e-3 P at 10,000 (measured 1.3 to 2.5 times the estimate). The test asserts |r| < 1e-6 |P| or,
where the floor is above that, |r| < 10 eps EA N_el.
"""
import numpy as np
import pytest

import ancf_fem as af

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
L = 1.0
ELEMENTS = 20
EPS = np.finfo(float).eps


def _cantilever(elastic, slenderness):
    h = L / slenderness
    section = af.Rectangle(width=h, height=h)
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), ELEMENTS, section, STEEL, name="arm")
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    return beam, model, section


def _condensed_residual_and_matrix(model, q):
    cond = model.condensation()
    _, dU, K = model.internal(q, 2)
    r = cond.T.T @ (dU - model.external_force(q))
    return r, (cond.T.T @ K @ cond.T).toarray()


@pytest.mark.parametrize("slenderness", [10, 100, 1_000, 10_000])
@pytest.mark.parametrize("elastic", ["continuum", "structural"])
def test_slender_cantilever_tip_deflection_newton_and_conditioning(elastic, slenderness):
    beam, model, section = _cantilever(elastic, slenderness)
    EI = STEEL.E * section.Iy
    EA = STEEL.E * section.area
    P = 3e-3 * EI / L**2                                    # linear tip deflection 1e-3 L
    model.force(beam, "end", (0, 0, -P))
    res = af.solve_static(model, load_steps=1)

    k = section.shear_factor(STEEL.nu)
    exact = P * L**3 / (3 * EI) + P * L / (k * STEEL.G * section.area)
    w = -res.displacement(beam, "end")[2]
    assert w == pytest.approx(exact, rel=1e-2)

    # one load step, no cut-back, Newton in at most 6 iterations
    assert len(res.history) == 1 and res.history[0]["converged"]
    assert res.history[0]["iterations"] <= 6

    r, Kc = _condensed_residual_and_matrix(model, res.state)
    floor = 10 * EPS * EA * ELEMENTS
    assert np.linalg.norm(r) < max(1e-6 * P, floor)

    d = 1.0 / np.sqrt(np.abs(np.diag(Kc)))
    cond_raw = np.linalg.cond(Kc)
    cond_scaled = np.linalg.cond(d[:, None] * Kc * d[None, :])
    print(f"\n{elastic:10s} L/h={slenderness:6d}: w/exact-1={w / exact - 1:+.2e}  iterations={res.history[0]['iterations']}"
          f"  |r|/P={np.linalg.norm(r) / P:.2e} (floor/P {floor / P:.1e})"
          f"  cond={cond_raw:.3e}  cond(DKD)={cond_scaled:.3e}  gain={cond_raw / cond_scaled:.0f}")
    # measured gain: 44 (continuum), 11-12 (structural), the same at every slenderness
    assert cond_scaled < cond_raw / 5
    # the conditioning is that of bending against axial stiffness, (L/h)^2, not worse
    assert cond_raw < 1e6 * slenderness**2
