"""The cable's free spin (``Model.spin_modes``) and what the path monitor makes of it: a clamped cable, curved off
its clamped tangent, turns about that tangent at no cost of energy (it has no torsion); the roll-up's end moment
then gives the turn a stiffness -M sin(2 theta) / 2 that crosses zero at tip rotations pi/2 and 3 pi/2. Those
crossings are points of the torsion-free cable, not critical points of the rod (the structural model, with G J,
has none): the monitor does not report them, and still finds the cable's genuine (in-plane) critical points."""
import warnings

import numpy as np
import pytest

import ancf_fem as af

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.01, height=0.01)
EI = MAT.E * SEC.Iy


def _clamped(elements):
    b = af.Beam.straight((0, 0, 0), (1, 0, 0), elements, SEC, MAT, name="cable", element="cable")
    m = af.Model(b)
    m.clamp(b, "start")
    return b, m


def test_the_spin_of_a_curved_clamped_cable_is_its_turn_about_the_clamped_tangent():
    b, model = _clamped(6)
    assert model.spin_modes(model.reference_state()).shape == (model.n, 0)   # straight: the spin moves nothing
    model.moment(b, "end", (0, -np.pi * EI, 0))                                # half a circle in the x-z plane
    q = af.solve_static(model, load_steps=2, critical=False).state
    S = model.spin_modes(q)
    assert S.shape == (model.n, 1)
    qb = q.reshape(-1, 2, 3)
    spin = np.cross([1.0, 0, 0], qb).reshape(-1)                              # about x through the clamp (origin)
    np.testing.assert_allclose(abs(S[:, 0] @ spin) / np.linalg.norm(spin), 1.0, atol=1e-12)
    # it strains nothing: U(R(phi) q) = U(q) for every turn phi, so spin . K spin = -dU/dq . (omega x (omega x q)),
    # the geometric part alone (no material stiffness along it)
    _, dU, K = model.internal(q, 2)
    turn2 = np.cross([1.0, 0, 0], np.cross([1.0, 0, 0], qb)).reshape(-1)
    assert spin @ (K @ spin) == pytest.approx(-dU @ turn2, rel=1e-6)
    assert abs(dU @ turn2) > 1e-3 * EI                       # and that part is not zero: the moment gives it
    # a model of beams with a section has none
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT)
    solid = af.Model(beam)
    solid.clamp(beam, "start")
    assert solid.spin_modes(solid.reference_state()).shape[1] == 0


@pytest.mark.parametrize("elements", [11, 16])
def test_the_roll_up_of_a_cable_reports_no_critical_point(elements):
    # the tangent's real eigenvalue crosses zero at load factors 1/4 and 3/4 with the spin as its eigenvector;
    # before the spin was recognised the monitor reported two bifurcations there (at 0.2500007 and 0.7501077). At
    # the steps' ends the crossing eigenvector is the spin only near the crossing (16 elements: share 0.9987 at
    # 0.05 in load from it, 0.84 at 0.25): the monitor judges it at the interpolated root and halves long steps
    # (2 steps: the ends at 0, 1/2 and 1, the spin's stiffness zero at 1/2 and 1; before, 1643.8 and -56.8 were
    # reported, not located). Every load-step count 1..10, both with and without the monotonicity test
    b, model = _clamped(elements)
    model.moment(b, "end", (0, -2 * np.pi * EI, 0))
    for steps in range(1, 11):
        for monotonicity in (None, False):
            with warnings.catch_warnings():
                warnings.simplefilter("error", RuntimeWarning)        # nothing left unlocated either
                res = af.solve_static(model, load_steps=steps, critical=True,
                                      settings=af.NewtonSettings(monotonicity=monotonicity))
            assert res.critical_points == [], (steps, monotonicity)
            assert np.linalg.norm(res.position(b, "end")) < 1e-3


def test_the_cable_column_still_buckles_at_the_euler_load():
    # a straight column: no spin (it moves nothing), the bifurcation is the cable's own, pi^2 EI / (4 L^2)
    b, model = _clamped(8)
    PE = np.pi ** 2 * EI / 4.0
    model.force(b, "end", (-1.5 * PE, 0.0, 0.0))
    res = af.solve_static(model, load_steps=6, critical=True)
    # a double bifurcation (the cable has one bending stiffness: both planes buckle at once), located at one state
    assert [p.index for p in res.critical_points] == [0, 1]
    cp = res.critical_points[0]
    assert cp.kind == "bifurcation" and cp.located and res.critical_points[1].load_factor == cp.load_factor
    assert cp.load_factor * 1.5 == pytest.approx(1.0, rel=1e-4)     # measured 1.0000228 x PE at 8 elements
