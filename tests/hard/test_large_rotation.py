"""Hard cases: large rotation, statically. A beam spun rigidly through ten full turns by prescribing all twelve
root coordinates, and the roll-up of a cantilever into two full circles (M = 4 pi EI / L, REFERENCE.md section 3).

``Model.prescribe`` ramps a prescribed value linearly from its reference value with the load factor, which is not
a rotation; so the spin is a sequence of static solves, one per 30 degree increment, each prescribing the exact
rotated root vectors R(k dtheta) (never accumulated) and solving at load factor 1 in one step from the previous
converged state (``q_start``). A Newton start 30 degrees away from the solution is hard: the linearized rotation
stretches the beam and the iterations zig-zag in axial strain (38 iterations per step with the continuum model).
"""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ancf_fem as af

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SECTION = af.Rectangle(width=0.02, height=0.01)
AXIS = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
VECTORS = ("r", "r_x", "r_y", "r_z")


def _spin_model(elastic, elements=6):
    beam = af.Beam.straight((0.1, -0.2, 0.3), (1.0, 0.3, -0.1), elements, SECTION, STEEL, name="rotor")
    return beam, af.Model([beam], elastic=elastic)


def _rotated(q0, R, pivot):
    """q0 rigidly rotated by R about the point pivot (positions about the pivot, gradients as vectors)."""
    Q = q0.reshape(-1, 4, 3) @ R.T
    Q[:, 0] = pivot + (q0.reshape(-1, 4, 3)[:, 0] - pivot) @ R.T
    return Q.reshape(-1)


def _prescribe_root(model, beam, target):
    for k, v in enumerate(VECTORS):
        model.prescribe(beam, "start", v, target[3 * k:3 * k + 3])


def _spin(elastic, degrees, turns, predictor):
    """Spin about AXIS through the root node; returns (beam, model, per-step records)."""
    beam, model = _spin_model(elastic)
    q0 = model.reference_state()
    pivot = q0[:3].copy()
    EA_L = STEEL.E * SECTION.area * beam.length
    steps = int(round(turns * 360 / degrees))
    q = q0.copy()
    out = []
    for k in range(1, steps + 1):
        R = Rotation.from_rotvec(AXIS * np.radians(k * degrees)).as_matrix()
        exact = _rotated(q0, R, pivot)
        _prescribe_root(model, beam, exact[:12])
        start = q
        if predictor:   # previous state carried through the increment rotation
            start = _rotated(q, Rotation.from_rotvec(AXIS * np.radians(degrees)).as_matrix(), pivot)
        res = af.solve_static(model, load_steps=1, q_start=start, max_iter=60)
        q = res.state
        out.append({"cutbacks": len(res.history) - 1, "iterations": res.history[-1]["iterations"],
                    "energy": model.strain_energy(q) / EA_L, "error": np.abs(q - exact).max() / beam.length})
    return beam, model, q, out


def test_ten_turns_of_prescribed_root_rotation_in_30_degree_steps_stay_strain_free_continuum():
    beam, model, q, steps = _spin("continuum", 30.0, 10, predictor=False)
    assert len(steps) == 120
    assert all(s["cutbacks"] == 0 for s in steps)
    assert max(s["iterations"] for s in steps) <= 45              # measured 38 every step
    # strain energy of a uniform strain 1e-12 is EA L 1e-24 / 2: far below it at every step (measured 1e-31)
    assert max(s["energy"] for s in steps) < 1e-24
    # every state is the exact rigid rotation of the reference (all coordinates), so no drift accumulates
    assert max(s["error"] for s in steps) < 1e-9
    tip = model.position(q, beam, "end") - model.position(model.reference_state(), beam, "end")
    assert np.linalg.norm(tip) < 1e-9 * beam.length


def test_ten_turns_of_prescribed_root_rotation_stay_strain_free_structural():
    # a 30 degree jump from the unrotated state is beyond the structural model's Newton (no convergence in 100
    # iterations); started from the previous state carried through the increment, every step converges at once
    beam, model, q, steps = _spin("structural", 30.0, 10, predictor=True)
    assert all(s["cutbacks"] == 0 for s in steps)
    assert max(s["iterations"] for s in steps) <= 3
    assert max(s["energy"] for s in steps) < 1e-24
    assert max(s["error"] for s in steps) < 1e-9
    tip = model.position(q, beam, "end") - model.position(model.reference_state(), beam, "end")
    assert np.linalg.norm(tip) < 1e-9 * beam.length


def test_one_turn_in_15_degree_steps_from_the_unrotated_state_structural():
    beam, model, q, steps = _spin("structural", 15.0, 1, predictor=False)
    assert all(s["cutbacks"] == 0 for s in steps)
    assert max(s["iterations"] for s in steps) <= 25              # measured 20
    assert max(s["energy"] for s in steps) < 1e-24
    assert max(s["error"] for s in steps) < 1e-9


def test_continuation_from_q_start_ramps_prescribed_values_from_the_start_state():
    beam, model = _spin_model("continuum", elements=4)
    q0 = model.reference_state()
    R30, R60 = (Rotation.from_rotvec(AXIS * np.radians(a)).as_matrix() for a in (30, 60))
    _prescribe_root(model, beam, _rotated(q0, R30, q0[:3])[:12])
    q30 = af.solve_static(model, load_steps=2, max_iter=60).state
    target = _rotated(q0, R60, q0[:3])[:12]
    _prescribe_root(model, beam, target)
    res = af.solve_static(model, load_steps=2, q_start=q30, max_iter=60)
    # half way, the root lies half way between where it started (30 degrees) and the target (60 degrees)
    np.testing.assert_allclose(res.states[0][:12], 0.5 * (q30[:12] + target), atol=1e-12)


# ---- roll-up -----------------------------------------------------------------------------------------------------
ROLL_SECTION = af.Rectangle(width=0.01, height=0.01)
EI = STEEL.E * ROLL_SECTION.Iy


def _tangent_curvature(beam, qb, s):
    """Rotation rate of the unit tangent per reference length, |r_x x r_xx| / |r_x|^2 (the structural model's
    bending measure) at arc lengths s."""
    rx = beam.field(qb, s, 1)["r"]
    rxx = beam.field(qb, s, 2)["r"]
    return np.linalg.norm(np.cross(rx, rxx), axis=1) / np.sum(rx * rx, axis=1)


def test_roll_up_into_two_full_circles_closes_with_uniform_curvature_structural():
    elements = 32
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), elements, ROLL_SECTION, STEEL, name="arm")
    model = af.Model([beam], elastic="structural")
    model.clamp(beam, "start")
    kappa = 4 * np.pi / beam.length                              # M = 4 pi EI / L: two full turns
    model.moment(beam, "end", (0, -kappa * EI, 0))               # dead moment about -y: planar bending in x-z
    res = af.solve_static(model, load_steps=12)
    # every step converged, but the first from the straight beam, which the monotonicity test cuts after 2
    # corrections (Theta 1.37; without it that step took 12 iterations); measured 5-6 iterations per step after it
    assert res.load_factors[-1] == 1.0 and len(res.history) <= 14
    assert all(h["converged"] or "diverging" in h["reason"] for h in res.history)
    assert max(h["iterations"] for h in res.history) <= 8

    assert np.linalg.norm(res.position(beam, "end")) < 3e-4 * beam.length       # measured 9.5e-5
    qb = model.beam_state(res.state, beam).reshape(-1, 4, 3)
    assert np.abs(qb[:, 0, 1]).max() < 1e-12                      # stays in the x-z plane
    # nodal section angle (from r_z): rotates by 4 pi / elements per element, uniformly (measured within 1e-4)
    section = np.unwrap(np.arctan2(-qb[:, 3, 0], qb[:, 3, 2]))
    assert np.all(np.abs(np.diff(section) / (kappa * beam.length / elements) - 1) < 1e-3)
    assert section[-1] == pytest.approx(4 * np.pi, rel=1e-3)
    # nodal tangent angle: the same, up to the tip (measured within 1e-4): the moment works on the rotation of
    # the section frame (forms.loads.section_moment), so no part of the couple lands on the tip slope r_x and
    # there is no end shear layer (the former 1/2 M x grad S load made the last element's tangent rate +5.7 %)
    angle = np.unwrap(np.arctan2(qb[:, 1, 2], qb[:, 1, 0]))
    per_element = np.diff(angle) / (kappa * beam.length / elements)
    assert np.all(np.abs(per_element - 1) < 1e-3)
    assert angle[-1] == pytest.approx(4 * np.pi, rel=1e-3)
    # pointwise curvature over the whole length (measured within -0.6 %, +1.2 %: the cubic centre line of a
    # 22.5 degree element alone varies by 1.2 %)
    s = np.linspace(0, beam.length, 400)
    k = _tangent_curvature(beam, model.beam_state(res.state, beam), s) / kappa
    assert np.all(np.abs(k - 1) < 2e-2)
    # the nodes lie on the circle of radius L / (4 pi) through the root
    centre = np.array([0.0, 0.0, 1.0 / kappa])
    assert np.abs(np.linalg.norm(qb[:, 0] - centre, axis=1) * kappa - 1).max() < 1e-2


def test_structural_tip_section_rotation_under_a_small_tip_moment_is_ML_over_EI():
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 32, ROLL_SECTION, STEEL, name="arm")
    model = af.Model([beam], elastic="structural")
    model.clamp(beam, "start")
    M = 1e-4 * EI
    model.moment(beam, "end", (0, -M, 0))
    q = af.solve_static(model, load_steps=1).state
    rz = q[model.dofs(beam, "end")["r_z"]]
    assert np.arctan2(-rz[0], rz[2]) == pytest.approx(M * beam.length / EI, rel=1e-2)
