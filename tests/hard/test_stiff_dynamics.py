"""Hard cases: stiff dynamics. The ANCF continuum element carries section (thickness) modes some 10^4 times faster
than the first bending mode; a time step that resolves the bending must not resolve them, so the integrator has to
get rid of them without touching the bending.

1. Generalized-alpha with rho_inf < 1 on a 2-element steel cantilever, dt = T1 / 40 (omega_1 dt = 0.157, the section
   modes at omega dt > 1000): released from a first-mode deflection with the section modes vibrating (as much energy
   as mode 1, given as velocity), the section-mode energy falls step by step as the scheme's spectral radius at
   infinity says (to 1e-5 of the mode-1 energy within one period) while the mode-1 amplitude, measured by projection
   onto the mass-normalized shape of ``solve_modes``, loses what the scheme's amplification matrix at omega_1 dt
   predicts (measured to 3e-6 of it) and stays within 1 % over 10 periods (measured: -0.44 % at rho_inf = 0.5,
   -0.016 % at 0.8).

   The deflection is the mode shape with the stiff coordinates relaxed (minimum strain energy at the given mode-1
   coordinate). The linear mode shape itself stretches the section vectors to second order in the slope; that
   offset from equilibrium in the stiff section modes is what generalized-alpha's first-step velocity overshoot
   (proportional to omega dt, a property of the method) multiplies by 10^3 to 10^5, so that start trips the
   library's energy blow-up guard. The relaxed start has the initial acceleration along mode 1 only.

2. The energy-momentum scheme on a one-element free beam released in a rigid spin about a non-principal axis (soft,
   E = 1 MPa: centrifugal stretching and precession): 7,500 steps of dt = 1/64 s (117 s, 38 turns of the beam axis)
   with no drift of energy or angular momentum (bound 1e-10 relative; measured about 2e-12 and 1e-12). The run was
   30,000 steps with a bound of 1e-8 (150 s of the suite); a drift that grows with the number of steps is caught
   at a smaller rate per step now (1.3e-14 per step against 3.3e-13 before), since the bound is tightened by more
   than the steps are cut (the measured drift is round-off, 2e-12 at 2,000 steps as at 30,000).
   ``benchmarks/long_spin.py`` runs the same beam for 100,000 steps of dt = 1/64 s and measured 2.3e-12 (energy)
   and 1.1e-12 (angular momentum).
   With a decimal dt = 0.02 s the same 100,000 steps once ended with a sliver step of 1.5e-9 s (time is a running
   sum), which alone lifted the drift from 2.7e-12 to 3.6e-9; ``solve_dynamic`` now finishes exactly at t_end (see
   the test below). dt = 1/64 is a binary fraction, so the running sum is exact here anyway.
"""
import math

import numpy as np
import pytest

import ancf_fem as af

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
STEPS_PER_PERIOD, PERIODS = 40, 10


# ---- the cantilever and its modes ----------------------------------------------------------------------------------
def _cantilever():
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 2, af.Rectangle(0.02, 0.01), STEEL, name="c")
    model = af.Model([beam])
    model.clamp(beam, "start")
    return model


def _relaxed_first_mode(model, modes, tip_amplitude):
    """The state of least strain energy whose mode-1 coordinate phi_1^T M (q - q_ref) is that of the mode shape
    scaled to ``tip_amplitude``: Newton with a Lagrange multiplier on the free coordinates."""
    cond = model.condensation()
    T = cond.T.toarray()
    M = model.mass_matrix()
    q_ref = model.reference_state()
    phi = modes.shapes[:, 0]
    tip = model.dofs(model.beams[0], "end")["r"]
    a1 = tip_amplitude / np.max(np.abs(phi[tip]))
    c = T.T @ (M @ phi)
    q, lam = q_ref + a1 * phi, 0.0
    for _ in range(20):
        _, g, K = model.internal(q, 2)
        r = np.concatenate([T.T @ g + lam * c, [phi @ (M @ (q - q_ref)) - a1]])
        S = np.block([[T.T @ K.toarray() @ T, c[:, None]], [c[None, :], np.zeros((1, 1))]])
        d = np.linalg.solve(S, -r)
        q, lam = q + T @ d[:-1], lam + d[-1]
        if np.abs(d[:-1]).max() < 1e-15:
            break
    return q, a1


def _ga_parameters(rho):
    am, af_ = (2 * rho - 1) / (rho + 1), rho / (rho + 1)
    return am, af_, 0.25 * (1 - am + af_) ** 2, 0.5 - am + af_


def _ga_amplification(rho, Omega):
    """Chung-Hulbert generalized-alpha on x'' + omega^2 x = 0, one step of h (Omega = omega h), on (x, h v, h^2 a)."""
    am, af_, b, g = _ga_parameters(rho)
    w2 = Omega ** 2
    lhs = np.array([[1, 0, -b], [0, 1, -g], [w2 * (1 - af_), 0, 1 - am]])
    rhs = np.array([[1, 1, 0.5 - b], [0, 1, 1 - g], [-w2 * af_, 0, -am]])
    return np.linalg.solve(lhs, rhs)


def _ga_energy_sequence(rho, Omega, steps):
    """Energy of a single mode over the steps from x = 0, v = 1 (a mode excited by velocity only)."""
    A = _ga_amplification(rho, Omega)
    s = np.array([0.0, 1.0, 0.0])
    out = []
    for _ in range(steps + 1):
        out.append(0.5 * (s[1] ** 2 + (Omega * s[0]) ** 2))
        s = A @ s
    return np.array(out)


@pytest.fixture(scope="module")
def cantilever_start():
    model = _cantilever()
    modes = af.solve_modes(model, k=model.condensation().free.size)     # all 27
    q0, a1 = _relaxed_first_mode(model, modes, tip_amplitude=1e-3)
    section = modes.select("section")
    E1 = 0.5 * (modes.omega[0] * a1) ** 2
    v0 = modes.shapes[:, section] @ np.full(section.size, math.sqrt(2 * E1 / section.size))
    return model, modes, q0, v0, a1, E1, section


@pytest.mark.parametrize("rho_inf", [0.5, 0.8])
def test_generalized_alpha_damps_section_modes_while_mode_1_keeps_its_amplitude_to_1_percent_over_10_periods(
        cantilever_start, rho_inf):
    model, modes, q0, v0, a1, E1, section = cantilever_start
    w = modes.omega
    T1 = 2 * math.pi / w[0]
    dt = T1 / STEPS_PER_PERIOD
    assert w[0] * dt < 0.16 and w[section].min() * dt > 1e3      # mode 1 resolved, the section modes far from it
    assert len(section) == 6
    sim = af.solve_dynamic(model, t_end=PERIODS * T1, dt=dt, integrator="generalized-alpha", rho_inf=rho_inf,
                           q0=q0, v0=v0)
    n = STEPS_PER_PERIOD * PERIODS
    assert sim.steps == n
    MPhi = model.mass_matrix() @ modes.shapes
    a = (np.asarray(sim.states) - model.reference_state()) @ MPhi
    ad = np.asarray(sim.velocities) @ MPhi
    amplitude = np.hypot(a[:, 0], ad[:, 0] / w[0]) / a1
    assert amplitude[0] == pytest.approx(1.0, abs=1e-12)
    assert np.abs(amplitude - 1.0).max() < 0.01                   # within 1 % all along
    lam = np.linalg.eigvals(_ga_amplification(rho_inf, w[0] * dt))
    predicted = np.abs(lam[np.abs(lam.imag) > 0]).max() ** n
    assert amplitude[-1] == pytest.approx(predicted, rel=2e-5)     # measured 5e-7, 3e-6: the scheme's own decay
    assert predicted < 1.0 - (1e-4 if rho_inf == 0.8 else 4e-3)    # and there is some (0.016 %, 0.44 %)

    # section modes: as much kinetic energy as mode 1 at the start, then the spectral radius at infinity
    K_sec = 0.5 * (ad[:, section] ** 2).sum(axis=1)
    assert K_sec[0] == pytest.approx(E1, rel=1e-8)
    expected = _ga_energy_sequence(rho_inf, w[section].min() * dt, 4)
    assert K_sec[1:5] / K_sec[0] == pytest.approx(expected[1:] / expected[0], rel=1e-3)   # measured 2e-5
    after_one_period = K_sec[STEPS_PER_PERIOD:]
    assert after_one_period.max() < 1e-5 * E1                     # measured 3.7e-11 (0.5), 1.8e-6 (0.8)
    assert sim.energy["total"][-1] == pytest.approx(0.5 * sim.energy["total"][0], rel=2e-2)   # their half is gone


# ---- energy-momentum over a long run -------------------------------------------------------------------------------
def _spinning_free_beam():
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 1, af.Rectangle(0.02, 0.02), af.Material(E=1e6, nu=0.0, rho=1000.0),
                            name="spin")
    model = af.Model([beam])
    q0, v0 = af.rigid_state(model, angular_velocity=(0.3, 0.5, 2.0))
    return model, q0, v0


def test_energy_momentum_runs_7500_steps_of_a_free_spinning_beam_without_energy_or_momentum_drift():
    model, q0, v0 = _spinning_free_beam()
    dt, steps = 1.0 / 64.0, 7_500
    sim = af.solve_dynamic(model, t_end=steps * dt, dt=dt, integrator="energy-momentum", q0=q0, v0=v0)
    assert sim.steps == steps and sim.complete
    e, L, p = sim.energy["total"], sim.momentum["angular"], sim.momentum["linear"]
    assert np.abs(e - e[0]).max() < 1e-10 * e[0]                              # measured 1.5e-12 (2,000 steps)
    assert np.linalg.norm(L - L[0], axis=1).max() < 1e-10 * np.linalg.norm(L[0])   # measured 6.4e-13
    mass = 1000.0 * 0.02 * 0.02
    assert np.abs(p).max() < 1e-8 * mass * np.linalg.norm(v0.reshape(-1, 3)[0])    # free: no linear momentum
    # a real motion: the centrifugal load stretches the beam (strain up to 1.7e-3 of the kinetic energy) and the
    # beam axis sweeps through many turns
    assert sim.energy["strain"].max() > 1e-3 * sim.energy["kinetic"][0]
    chord = sim.position("spin", "end") - sim.position("spin", "start")
    u = chord / np.linalg.norm(chord, axis=1)[:, None]
    turned = np.arccos(np.clip(np.einsum("ti,ti->t", u[1:], u[:-1]), -1, 1)).sum()
    assert turned > 2 * math.pi * 37


def test_a_run_of_n_steps_of_dt_takes_exactly_n_steps_and_no_sliver_step():
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 1, af.Rectangle(0.02, 0.02), af.Material(E=1e6, nu=0.0, rho=1000.0),
                            name="b")
    dt, n = 1e-4, 10_570                   # the first n where the running sum of dt falls 1e-9 dt short of n dt
    sim = af.solve_dynamic(af.Model([beam]), t_end=n * dt, dt=dt, integrator="explicit")
    steps = np.array([h["dt"] for h in sim.history[1:]])
    assert steps.min() > 0.5 * dt                                  # measured: a last step of 1.0e-13 s
    assert sim.steps == n                                          # measured: 10,571
