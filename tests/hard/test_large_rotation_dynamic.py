"""Hard cases: large rotation, dynamically. A free steel beam in a general orientation, released by ``rigid_state`` in
a rigid spin of 1 turn per second about its axis of largest inertia (the section z axis, a principal axis through
the centre of mass, pointing along (0.55, -0.40, 0.73)), integrated with the energy-momentum scheme through ten full
turns with 36 and 72 steps per turn (one element).

Strain: the one strain a rigid spin has is the centrifugal stretch. Its steady value for a free rod spinning about
a transverse axis through its centre is U / K = rho omega^2 L^2 / (10 E) = 1.80e-7 here (N(x) = rho A omega^2
(L^2/4 - x^2) / 2); released unstretched, the beam overshoots like a step-loaded one, to at most twice the static
stretch, four times the energy. Measured: max U / K = 6.89e-7 = 3.83 x the steady value, the same in the tenth turn
as in the first (to 1.6e-5 at n = 36, 3.4e-4 at n = 72): ten turns add no strain of their own. U is
``Model.strain_energy`` of the states (the kernel's evaluation: 1.2e-24 K at exactly rotated rigid states). The
energy bookkeeping's ``energy["strain"]`` of the energy-momentum scheme is the Gram-matrix evaluation, whose
round-off floor is about 5e-16 of EAL (2e-8 J here, 6e-9 K, and it dips below zero): it is not used for this bound.

Return of the tip: after exactly t = 10 (2 pi / omega) the tip is back at its start up to the phase lag of the
implicit midpoint rule, which turns a rigid body by 2 atan(omega dt / 2) per step instead of omega dt: error =
2 r sin(lag / 2), lag = 10 n (omega dt - 2 atan(omega dt / 2)) ~ 10 (2 pi)^3 / (12 n^2), r = L / 2. That is the bound
and its time-step dependence: 0.0876 m (7.9 % of L) at n = 36, 0.0220 m (2.0 % of L) at n = 72, second order;
measured to 1.3e-4 and 6e-4 of it. Turned back by the lag, the tip misses its start by 1.0e-5 L, the same at both
steps: the physical slow-down of the stretched (so slightly more inertial) beam.
"""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ancf_fem as af

E, RHO = 2.1e11, 7850.0
START, END = np.array([0.1, -0.2, 0.3]), np.array([1.0, 0.3, -0.1])
OMEGA = 2 * math.pi                                   # one turn per second
TURNS = 10


def _spinning_beam():
    beam = af.Beam.straight(START, END, 1, af.Rectangle(0.02, 0.01), af.Material(E=E, nu=0.3, rho=RHO),
                            name="rotor", y_axis=(0.2, 1.0, 0.4))
    model = af.Model([beam])
    axis = model.reference_state()[9:12]              # the section z axis: largest inertia (width 0.02 along y)
    q0, v0 = af.rigid_state(model, angular_velocity=OMEGA * axis)
    return beam, model, axis, q0, v0


@pytest.fixture(scope="module", params=[36, 72], ids=lambda n: f"{n}_steps_per_turn")
def spin(request):
    n = request.param
    beam, model, axis, q0, v0 = _spinning_beam()
    period = 2 * math.pi / OMEGA
    sim = af.solve_dynamic(model, t_end=TURNS * period, dt=period / n, integrator="energy-momentum", q0=q0, v0=v0)
    return n, beam, model, axis, sim


def test_rigidly_spun_free_beam_has_only_the_centrifugal_strain_energy_over_ten_turns(spin):
    n, beam, model, axis, sim = spin
    assert sim.steps == TURNS * n
    K0 = sim.energy["kinetic"][0]
    U = np.array([model.strain_energy(q) for q in sim.states])
    steady = RHO * OMEGA ** 2 * beam.length ** 2 / (10 * E)          # 1.80e-7
    assert U.min() >= 0.0
    assert 2.0 * steady < U.max() / K0 <= 4.0 * steady                # measured 3.83 x steady
    first = sim.time <= 1.0
    last = sim.time >= TURNS - 1.0
    assert U[last].max() == pytest.approx(U[first].max(), rel=2e-3)   # no growth (measured 1.6e-5, 3.4e-4)
    # the floor of this measure: exactly rotated rigid states
    for k in range(1, 8):
        R = Rotation.from_rotvec(0.9 * k * axis).as_matrix()
        assert model.strain_energy(af.rigid_state(model, rotation=R)[0]) < 1e-20 * K0
    # and the scheme conserves what a free body conserves
    e, L = sim.energy["total"], sim.momentum["angular"]
    assert np.abs(e - e[0]).max() < 5e-8 * e[0]                       # measured 9e-9 (the Gram energy's round-off)
    assert np.linalg.norm(L - L[0], axis=1).max() < 1e-11 * np.linalg.norm(L[0])   # measured 8e-14


def test_after_exactly_ten_turns_the_tip_is_back_up_to_the_midpoint_rule_phase_lag(spin):
    n, beam, model, axis, sim = spin
    assert sim.time[-1] == pytest.approx(TURNS * 2 * math.pi / OMEGA, abs=1e-12)
    tip = sim.position("rotor", "end")
    h = sim.time[1] - sim.time[0]
    lag = TURNS * n * (OMEGA * h - 2 * math.atan(OMEGA * h / 2))
    r = beam.length / 2
    bound = 2 * r * math.sin(lag / 2)                                 # 0.0876 m at n = 36, 0.0220 m at n = 72
    assert bound == pytest.approx(10 * (2 * math.pi) ** 3 * r / (12 * n ** 2), rel=1e-2)
    miss = np.linalg.norm(tip[-1] - tip[0])
    assert miss == pytest.approx(bound, rel=1e-3)                     # measured 1.3e-4 (36), 6e-4 (72)
    centre = 0.5 * (START + END)
    back = centre + Rotation.from_rotvec(-lag * axis).as_matrix() @ (tip[0] - centre)
    assert np.linalg.norm(tip[-1] - back) < 3e-5 * beam.length        # measured 1.0e-5 L at both steps
