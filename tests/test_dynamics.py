"""Tests of nonlinear dynamics: conservation by the energy-momentum scheme, the Berzeri-Shabana pendulum and its rigid
limit, vibration periods, the explicit stability limit, rigid initial states, damping, joints, driven nodes and
streaming with resume."""
import functools
import json
import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import skfem
from scipy.interpolate import CubicHermiteSpline
from scipy.special import ellipk

import ancf_fem as af
from ancf_fem.app.cases import bent_spinning_state, soft_free_beam
from ancf_fem.solvers.equations_of_motion import MotionSystem
from ancf_fem.energy.gram_energy import GramEnergy
from ancf_fem.model import gauss_line
from ancf_fem.fe.rotations import from_axis_angle
from forms.damping import kelvin_voigt

G_ACC = 9.81
# the soft pendulum of Berzeri & Shabana
PL, PA, PI, PRHO = 1.2, 0.0018, 1.215e-8, 5540.0


# ---- models (cached: the scikit-fem mass assembly dominates their set-up; tests never mutate them) --------------
free_beam = functools.lru_cache(maxsize=None)(soft_free_beam)


@functools.lru_cache(maxsize=None)
def free_beam_runs():
    model = free_beam()
    q0, v0 = bent_spinning_state(model)
    runs = {}
    for key, integrator, rho in (("em", "energy-momentum", 1.0), ("ga1", "generalized-alpha", 1.0),
                                 ("ga08", "generalized-alpha", 0.8)):
        runs[key] = af.solve_dynamic(model, t_end=2.0, dt=2e-3, integrator=integrator, rho_inf=rho, q0=q0, v0=v0,
                                     tol=1e-6, xtol=1e-8)
    return runs


@functools.lru_cache(maxsize=None)
def pendulum(E=0.7e6, elements=8, support="pin"):
    """Berzeri-Shabana pendulum along +x, gravity -y, pinned at the start (``support`` 'pin' or None)."""
    sec = af.GeneralSection(area=PA, Iy=PI, Iz=PI)
    beam = af.Beam.straight((0, 0, 0), (PL, 0, 0), elements, sec, af.Material(E=E, nu=0.0, rho=PRHO), name="p")
    model = af.Model([beam])
    if support == "pin":
        model.pin(beam, "start")
    model.gravity((0, -G_ACC, 0))
    return model


PENDULUM_MASS = PRHO * PA * PL
MGL = PENDULUM_MASS * G_ACC * PL


@functools.lru_cache(maxsize=None)
def cantilever(elements=4):
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), elements, af.Rectangle(0.02, 0.02),
                            af.Material(E=2.1e11, nu=0.3, rho=7850.0), name="c")
    model = af.Model([beam])
    model.clamp(beam, "start")
    return model


@functools.lru_cache(maxsize=None)
def first_mode(model):
    """(omega_1, mode shape in full coordinates) from scipy.linalg.eigh on the condensed K, M at the reference."""
    cond = model.condensation()
    T = cond.T
    K = (T.T @ model.internal(model.reference_state(), 2)[2] @ T).toarray()
    M = (T.T @ model.mass_matrix() @ T).toarray()
    w2, V = sla.eigh(K, M)
    return math.sqrt(w2[0]), np.asarray(T @ V[:, 0]).ravel()


def zero_crossings(t, x):
    k = np.flatnonzero(np.sign(x[:-1]) != np.sign(x[1:]))
    return t[k] + (t[k + 1] - t[k]) * x[k] / (x[k] - x[k + 1])


def modal_start(model, amplitude):
    """The reference plus the first mode scaled to a tip displacement ``amplitude``."""
    _, phi = first_mode(model)
    tip = model.dofs(model.beams[0], "end")["r"]
    phi = phi / np.max(np.abs(phi[tip]))
    return model.reference_state() + amplitude * phi


def damping_ratio_from_peaks(t, x):
    """Mean damping ratio from the logarithmic decrement of successive positive peaks (parabolic refinement)."""
    k = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:]) & (x[1:-1] > 0)) + 1
    peaks = []
    for i in k:
        a, b, c = x[i - 1], x[i], x[i + 1]
        peaks.append(b - 0.125 * (a - c) ** 2 / (a - 2 * b + c))
    delta = np.mean(np.diff(np.log(peaks))) * -1.0
    return delta / math.sqrt(4 * math.pi**2 + delta**2), len(peaks)


# ---- building blocks --------------------------------------------------------------------------------------------
def test_gram_discrete_gradient_is_exact_and_matches_the_kernel():
    model = free_beam()
    rng = np.random.default_rng(3)
    q0 = model.reference_state() + 0.05 * rng.standard_normal(model.n)
    q1 = model.reference_state() + 0.05 * rng.standard_normal(model.n)
    gram = GramEnergy(model)
    U0, dU0, K0 = model.internal(q0, 2)
    U1 = model.internal(q1, 0)[0]
    same, grad, J = gram.discrete_gradient(q0, q0)
    assert same == pytest.approx(U0, rel=1e-13)
    assert np.abs(grad - dU0).max() <= 1e-12 * np.abs(dU0).max()
    assert abs(2 * J - K0).max() <= 1e-12 * abs(K0).max()          # dG(q, q)/dq1 is half the tangent
    _, dg, J = gram.discrete_gradient(q0, q1)
    assert (U1 - U0) == pytest.approx(dg @ (q1 - q0), rel=1e-12)     # exact discrete gradient
    qm = 0.5 * (q0 + q1)
    torque = np.cross(qm.reshape(-1, 3), dg.reshape(-1, 3)).sum(axis=0)
    assert np.abs(torque).max() <= 1e-13 * np.abs(dg).max()          # and exactly momentum-conserving
    e = 1e-5 * rng.standard_normal(model.n)
    central = 0.5 * (gram.discrete_gradient(q0, q1 + e, False)[1] - gram.discrete_gradient(q0, q1 - e, False)[1])
    assert np.abs(central - J @ e).max() <= 1e-7 * np.abs(J @ e).max()


def test_kelvin_voigt_force_equals_the_scikit_fem_form_and_vanishes_for_rigid_rates():
    model = free_beam()
    beam = model.beams[0]
    rng = np.random.default_rng(4)
    q = model.reference_state() + 0.05 * rng.standard_normal(model.n)
    v = rng.standard_normal(model.n)
    eta = 0.01
    f, Jq, Jv = GramEnergy(model).strain_rate_force(q, v, eta)
    X, W = gauss_line(model.axial_points)
    basis = skfem.CellBasis(beam.mesh(), af.ElementBeam3243(), quadrature=(X[None, :], W), disable_doflocs=True)
    force, power = kelvin_voigt(beam.material, beam.section, eta)
    fields = dict(q=basis.interpolate(q), qdot=basis.interpolate(v), q0=basis.interpolate(beam.reference_state()))
    assert np.abs(skfem.asm(force, basis, **fields) - f).max() <= 1e-12 * np.abs(f).max()
    assert skfem.asm(power, basis, **fields) == pytest.approx(f @ v, rel=1e-12)
    assert f @ v > 0.0
    e = 1e-6 * rng.standard_normal(model.n)
    gram = GramEnergy(model)
    fdq = 0.5 * (gram.strain_rate_force(q + e, v, eta, False)[0] - gram.strain_rate_force(q - e, v, eta, False)[0])
    assert np.abs(fdq - Jq @ e).max() <= 1e-8 * np.abs(Jq @ e).max()
    assert np.abs(Jv @ v - f).max() <= 1e-12 * np.abs(f).max()      # linear in the rate
    W_ = np.array([[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]])
    rigid = (q.reshape(-1, 3) @ W_.T).ravel() + np.tile([1.0, 2.0, 3.0] + [0.0] * 9, beam.nodes)
    assert np.abs(gram.strain_rate_force(q, rigid, eta, False)[0]).max() <= 1e-13 * np.abs(f).max()


def test_mass_matrix_is_a_scalar_block_times_the_identity_and_gravity_is_split_exactly():
    model = pendulum()
    system = MotionSystem(model)
    M = model.mass_matrix()
    assert abs(M - sp.kron(system.Mhat, np.eye(3))).max() == 0.0
    assert np.abs(system.f_gravity - model.dead_load()).max() <= 1e-14 * np.abs(system.f_gravity).max()
    # the gravity force is M times the rigid translation field g
    t = np.zeros(model.n)
    t.reshape(-1, 4, 3)[:, 0] = (0, -G_ACC, 0)
    assert np.abs(M @ t - system.f_gravity).max() <= 1e-12 * np.abs(system.f_gravity).max()


def test_joint_jacobians_and_hessians_match_finite_differences():
    mat = af.Material(E=1e7, nu=0.0, rho=1000.0)
    a = af.Beam.straight((0, 0, 0), (1, 0, 0), 2, af.Rectangle(0.05, 0.05), mat, name="a")
    b = af.Beam.straight((1, 0, 0), (1, 1, 0), 2, af.Rectangle(0.05, 0.05), mat, name="b")
    model = af.Model([a, b])
    rng = np.random.default_rng(5)
    q = model.reference_state() + 0.1 * rng.standard_normal(model.n)
    for joint in (af.Revolute("a", "end", axis=(0, 0, 1), other="b", other_where="start"),
                  af.Revolute("a", "start", axis=(0, 1, 0)), af.Spherical("a", "end", other="b")):
        j = joint.bind(model)
        ql = q[j.idx]
        e = 1e-6 * rng.standard_normal(ql.size)
        G = j.jacobian(ql)
        assert np.abs(0.5 * (j.value(ql + e) - j.value(ql - e)) - G @ e).max() <= 1e-9 * np.abs(G @ e).max()
        lam = rng.standard_normal(j.m)
        fd = 0.5 * (j.jacobian(ql + e) - j.jacobian(ql - e)).T @ lam
        assert np.abs(fd - j.hessian(ql, lam) @ e).max() <= 1e-9 * max(np.abs(fd).max(), 1e-300) + 1e-15
    with pytest.raises(ValueError, match="cross-section plane"):
        af.Revolute("a", "start", axis=(1, 0, 0)).bind(model)


# ---- conservation -------------------------------------------------------------------------------------------------
def test_energy_momentum_scheme_conserves_energy_and_momenta_of_a_spinning_bent_free_beam():
    sim = free_beam_runs()["em"]
    assert sim.steps == 1000
    e, p, L = sim.energy, sim.momentum["linear"], sim.momentum["angular"]
    E0 = e["total"][0]
    assert e["strain"][0] > 0.04 * E0                   # a large initial deformation, then vibrating
    assert np.ptp(e["strain"]) > 0.5 * e["strain"][0]
    assert np.abs(e["total"] - E0).max() <= 1e-8 * E0       # measured 3e-12
    assert np.abs(L - L[0]).max() <= 1e-8 * np.linalg.norm(L[0])     # measured 8e-13
    m = free_beam().mass_matrix()[0::12, 0::12].sum()         # total mass from the translational block
    assert np.abs(p - p[0]).max() <= 1e-8 * m * np.abs(sim.velocities[0]).max()


def test_generalized_alpha_on_the_spinning_beam_trapezoidal_drifts_little_and_rho_08_dissipates_one_percent():
    runs = free_beam_runs()
    E0 = runs["em"].energy["total"][0]
    drift1 = runs["ga1"].energy["total"] - E0
    drift08 = runs["ga08"].energy["total"] - E0
    L1, L08 = runs["ga1"].momentum["angular"], runs["ga08"].momentum["angular"]
    # rho_inf = 1 (trapezoidal) is not energy-conserving for this nonlinear system: measured 1.2e-4
    assert 1e-6 * E0 < np.abs(drift1).max() < 1e-3 * E0
    # rho_inf = 0.8 removes the unresolved section (thickness) vibration excited by the initial state: measured
    # a loss of 0.95 % of the total energy, 0.94 % of it within the first 50 steps; the resolved motion then
    # loses only 4e-5 more over 950 steps
    assert 0.005 * E0 < -drift08[-1] < 0.015 * E0
    assert -drift08[50] > 0.95 * -drift08[-1]
    assert abs(drift08[-1] - drift08[50]) < 1e-3 * E0
    # the Newmark family conserves linear momentum exactly, angular only approximately (measured 1.8e-5, 1.0e-5)
    for run in (runs["ga1"], runs["ga08"]):
        p = run.momentum["linear"]
        assert np.abs(p - p[0]).max() <= 1e-11
    assert 1e-7 < np.abs(L1 - L1[0]).max() / np.linalg.norm(L1[0]) < 1e-3
    assert 1e-7 < np.abs(L08 - L08[0]).max() / np.linalg.norm(L08[0]) < 1e-3


def test_trapezoidal_rule_with_unresolved_stiff_modes_is_refused_not_returned():
    model = free_beam()
    q0, v0 = bent_spinning_state(model)
    with pytest.raises(af.SolverError, match="energy blow-up"):
        af.solve_dynamic(model, t_end=0.1, dt=0.01, integrator="newmark", q0=q0, v0=v0)


# ---- the Berzeri-Shabana pendulum ---------------------------------------------------------------------------------
def test_soft_pendulum_energy_momentum_drift_is_below_1e_minus_6_of_mgL():
    model = pendulum()
    sim = af.solve_dynamic(model, t_end=0.3, dt=1e-3, integrator="energy-momentum")
    e = sim.energy
    drift = np.abs(e["total"] - e["total"][0]).max()
    assert drift <= 1e-6 * MGL                                 # measured 5e-14 mgL
    assert e["gravity"][-1] < e["gravity"][0] - 0.05 * MGL     # it has fallen
    assert e["strain"].max() > 1e-3 * MGL                      # and stretched (soft: E = 0.7 MPa)
    tip = sim.position("p", "end")
    assert np.abs(tip[:, 2]).max() < 1e-10                     # stays in its plane


def test_stiff_pendulum_reaches_the_lowest_point_at_the_elliptic_quarter_period():
    model = pendulum(E=2e11, elements=4)
    sim = af.solve_dynamic(model, t_end=0.56, dt=5e-3, integrator="energy-momentum")
    m = PENDULUM_MASS
    I_O = m * PL**2 / 3 + PRHO * PL * PI                      # about the pin, with the sections' rotary inertia
    quarter = math.sqrt(I_O / (m * G_ACC * PL / 2)) * ellipk(0.5)   # released from 90 deg: k^2 = sin^2(45 deg)
    x, vx = sim.position("p", "end")[:, 0], sim.velocity("p", "end")[:, 0]
    k = int(np.flatnonzero((x[:-1] > 0) & (x[1:] <= 0))[0])
    t0, h = sim.time[k], sim.time[k + 1] - sim.time[k]
    # cubic Hermite interpolation of x(t) between the two steps around the crossing
    spline = CubicHermiteSpline(sim.time[k:k + 2], x[k:k + 2], vx[k:k + 2])
    t_bottom = [r for r in spline.roots() if t0 - 1e-12 <= r <= t0 + h + 1e-12][0]
    assert t_bottom == pytest.approx(quarter, rel=1e-3)       # measured 6e-5
    K_bottom = np.interp(t_bottom, sim.time, sim.energy["kinetic"])
    assert K_bottom == pytest.approx(m * G_ACC * PL / 2, rel=1e-3)   # measured 3e-5


# ---- vibration and the explicit scheme ------------------------------------------------------------------------------
def test_cantilever_free_vibration_period_matches_the_first_mode():
    model = cantilever()
    omega, _ = first_mode(model)
    if hasattr(af, "solve_modes"):                            # the modal module agrees with scipy's eigh
        assert af.solve_modes(model, k=1).omega[0] == pytest.approx(omega, rel=1e-8)
    period = 2 * math.pi / omega
    q0 = modal_start(model, 1e-4)
    sim = af.solve_dynamic(model, t_end=3 * period, dt=period / 100, integrator="newmark", q0=q0)
    tip = sim.position("c", "end")
    w = tip[:, 2] if np.ptp(tip[:, 2]) > np.ptp(tip[:, 1]) else tip[:, 1]     # the square's modes are a pair
    crossings = zero_crossings(sim.time, w)
    measured = 2 * np.mean(np.diff(crossings))
    assert len(crossings) >= 5
    assert measured == pytest.approx(period, rel=5e-3)        # measured 3e-4 (trapezoidal period elongation)


@functools.lru_cache(maxsize=None)
def tiny_cantilever():
    beam = af.Beam.straight((0, 0, 0), (0.5, 0, 0), 2, af.Rectangle(0.02, 0.01),
                            af.Material(E=7e10, nu=0.3, rho=2700.0), name="t")
    model = af.Model([beam])
    model.clamp(beam, "start")
    model.gravity((0, 0, -G_ACC))
    return model


def test_explicit_critical_step_is_2_over_omega_max_and_larger_steps_are_refused():
    model = tiny_cantilever()
    dt_c = af.critical_time_step(model)
    cond = model.condensation()
    K = (cond.T.T @ model.internal(model.reference_state(), 2)[2] @ cond.T).toarray()
    M = (cond.T.T @ model.mass_matrix() @ cond.T).toarray()
    omega_max = math.sqrt(sla.eigh(K, M, eigvals_only=True)[-1])
    assert dt_c == pytest.approx(2 / omega_max, rel=1e-8)
    with pytest.raises(ValueError, match="critical step"):
        af.solve_dynamic(model, t_end=10 * dt_c, dt=1.01 * dt_c, integrator="explicit")
    sim = af.solve_dynamic(model, t_end=300 * 0.9 * dt_c, dt=0.9 * dt_c, integrator="explicit")
    e = sim.energy
    scale = np.abs(e["gravity"] - e["gravity"][0]).max()
    assert np.abs(e["total"] - e["total"][0]).max() < 0.05 * scale     # bounded: no growth at 0.9 dt_c
    # an implicit scheme is stable with 1000 times the critical step
    sim = af.solve_dynamic(model, t_end=100 * 1000 * dt_c, dt=1000 * dt_c, integrator="generalized-alpha", rho_inf=0.8)
    assert sim.steps == 100
    assert sim.energy["total"].max() <= sim.energy["total"][0] + 1e-9 * MGL


# ---- initial conditions -------------------------------------------------------------------------------------------
def test_rigid_state_has_zero_strain_energy_and_the_rigid_kinetic_energy():
    mat = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
    sec = af.Rectangle(0.04, 0.02)
    L = 1.5
    model = af.Model([af.Beam.straight((0, 0, 0), (L, 0, 0), 3, sec, mat, name="r")])
    R = from_axis_angle([1.0, 2.0, 0.5], 0.9)
    v, w, p = np.array([0.3, -1.0, 2.0]), np.array([1.5, -0.4, 2.2]), np.array([5.0, 1.0, -2.0])
    q, qd = af.rigid_state(model, position=p, rotation=R, velocity=v, angular_velocity=w)
    U = model.internal(q, 0)[0]
    assert abs(U) <= 1e-20 * mat.E * sec.area * L
    m = mat.rho * sec.area * L
    # inertia about the centre in body axes: bar along x, width (y) 0.04, height (z) 0.02
    J_body = mat.rho * L * np.diag([sec.moment(2, 0) + sec.moment(0, 2),
                                    sec.area * L**2 / 12 + sec.moment(0, 2), sec.area * L**2 / 12 + sec.moment(2, 0)])
    J = R @ J_body @ R.T
    system = MotionSystem(model)
    assert system.kinetic(qd) == pytest.approx(0.5 * m * v @ v + 0.5 * w @ J @ w, rel=1e-12)
    lin, ang = system.momentum(q, qd)
    assert lin == pytest.approx(m * v, rel=1e-12)
    assert ang == pytest.approx(m * np.cross(p, v) + J @ w, rel=1e-12)
    centre = model.position(q, "r", L / 2)
    assert centre == pytest.approx(p, abs=1e-12)


# ---- damping ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["rayleigh", "kelvin-voigt"])
def test_damped_cantilever_decays_at_the_modal_damping_ratio(kind):
    model = cantilever()
    omega, _ = first_mode(model)
    zeta = 0.02
    eta = 2 * zeta / omega                                   # Rayleigh beta, or the retardation time
    damping = af.Rayleigh(beta=eta) if kind == "rayleigh" else af.KelvinVoigt(eta=eta)
    period = 2 * math.pi / omega
    sim = af.solve_dynamic(model, t_end=4 * period, dt=period / 100, integrator="newmark",
                           q0=modal_start(model, 1e-4), damping=damping)
    tip = sim.position("c", "end")
    w = tip[:, 2] if np.ptp(tip[:, 2]) > np.ptp(tip[:, 1]) else tip[:, 1]
    measured, peaks = damping_ratio_from_peaks(sim.time, w)
    assert peaks >= 3
    assert measured == pytest.approx(zeta, rel=0.03)        # measured within 1 %
    e = sim.energy
    assert e["dissipated"][-1] > 0.5 * (e["kinetic"][0] + e["strain"][0])
    assert np.abs(e["total"] - e["total"][0]).max() <= 0.01 * e["total"][0]


def test_kelvin_voigt_dissipates_nothing_in_a_rigid_spin_while_rayleigh_does():
    # a spinning free beam cannot stay exactly rigid (the centripetal force must come from a centrifugal stretch of
    # order rho w^2 L^2 / E = 4e-7 here), so a strain-free start dissipates that transient: measured 3.5e-8 of the
    # kinetic energy. Pointwise, the force vanishes for rigid rates to round-off (see the form test above).
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 4, af.Rectangle(0.02, 0.02), af.Material(E=2e11, nu=0.0, rho=7850.0),
                            name="s")
    model = af.Model([beam])
    q0, v0 = af.rigid_state(model, angular_velocity=(0.5, 0.0, 3.0))
    kw = dict(t_end=0.2, dt=2e-3, integrator="energy-momentum", q0=q0, v0=v0)
    kv = af.solve_dynamic(model, damping=af.KelvinVoigt(eta=0.05), **kw)
    K0 = kv.energy["kinetic"][0]
    assert 0.0 <= kv.energy["dissipated"][-1] <= 1e-6 * K0
    ray = af.solve_dynamic(model, damping=af.Rayleigh(beta=0.05), **kw)
    # beta K0 is not objective: it damps the finite rotation itself (measured: 92 % of the kinetic energy in 0.2 s)
    assert ray.energy["dissipated"][-1] > 0.5 * K0


# ---- joints and driven nodes --------------------------------------------------------------------------------------
def test_spherical_joint_at_the_end_reproduces_the_pinned_pendulum():
    pinned = af.solve_dynamic(pendulum(), t_end=0.1, dt=1e-3, integrator="energy-momentum")
    free = pendulum(support=None)
    joint = af.solve_dynamic(free, t_end=0.1, dt=1e-3, integrator="energy-momentum",
                             joints=[af.Spherical("p", "start")])
    assert np.abs(joint.position("p", "end") - pinned.position("p", "end")).max() <= 1e-9
    assert np.abs(joint.energy["total"] - joint.energy["total"][0]).max() <= 1e-9 * MGL
    assert np.abs(joint.position("p", "start")).max() <= 1e-12
    ga = af.solve_dynamic(free, t_end=0.05, dt=1e-3, joints=[af.Spherical("p", "start")])
    ga_pin = af.solve_dynamic(pendulum(), t_end=0.05, dt=1e-3)
    assert np.abs(ga.position("p", "end") - ga_pin.position("p", "end")).max() <= 1e-9


def test_revolute_joint_keeps_the_swing_planar():
    # gravity tilted out of the hinge plane: a spherical joint lets the bar swing towards it, a hinge about z does not
    sec = af.GeneralSection(area=PA, Iy=PI, Iz=PI)
    beam = af.Beam.straight((0, 0, 0), (PL, 0, 0), 4, sec, af.Material(E=2e11, nu=0.0, rho=PRHO), name="p")
    model = af.Model([beam])
    model.gravity((0, -G_ACC, -0.2 * G_ACC))
    kw = dict(t_end=0.3, dt=5e-3, integrator="energy-momentum")
    sph = af.solve_dynamic(model, joints=[af.Spherical("p", "start")], **kw)
    rev = af.solve_dynamic(model, joints=[af.Revolute("p", "start", axis=(0, 0, 1))], **kw)
    z_sph = np.abs(sph.position("p", "end")[:, 2]).max()
    z_rev = np.abs(rev.position("p", "end")[:, 2]).max()
    assert z_sph > 0.05                                       # swings out of the x-y plane
    assert z_rev < 0.05 * z_sph                               # only the out-of-plane bending remains
    root_rz = np.asarray(rev.states)[:, model.dofs("p", "start")["r_z"]]
    assert np.abs(root_rz[:, :2]).max() <= 1e-10              # the section axis stays on the hinge axis
    assert np.abs(rev.energy["total"] - rev.energy["total"][0]).max() <= 1e-8 * MGL
    assert np.abs(rev.position("p", "start")).max() <= 1e-12


@functools.lru_cache(maxsize=None)
def double_pendulum(hinge: bool):
    """Two stiff bars along x, the first pinned at the origin; ``hinge``: joined by the model's connect(('r',))
    (condensation), else left for a joint."""
    sec = af.GeneralSection(area=PA, Iy=PI, Iz=PI)
    mat = af.Material(E=2e10, nu=0.0, rho=PRHO)
    a = af.Beam.straight((0, 0, 0), (0.6, 0, 0), 2, sec, mat, name="a")
    b = af.Beam.straight((0.6, 0, 0), (1.2, 0, 0), 2, sec, mat, name="b")
    model = af.Model([a, b])
    model.pin(a, "start")
    if hinge:
        model.connect(a, "end", b, "start", vectors=("r",))
    model.gravity((0, -G_ACC, -0.2 * G_ACC))
    return model


def test_joints_between_two_beams_match_the_condensed_hinge_and_conserve_energy():
    kw = dict(t_end=0.1, dt=2e-3, integrator="energy-momentum")
    hinge = af.solve_dynamic(double_pendulum(True), **kw)
    sph = af.solve_dynamic(double_pendulum(False), joints=[af.Spherical("a", "end", other="b", other_where="start")],
                           **kw)
    assert np.abs(sph.position("b", "end") - hinge.position("b", "end")).max() <= 1e-9
    rev = af.solve_dynamic(double_pendulum(False), joints=[af.Revolute("a", "end", axis=(0, 0, 1), other="b",
                                                                       other_where="start")], **kw)
    model = double_pendulum(False)
    joint = af.Revolute("a", "end", axis=(0, 0, 1), other="b", other_where="start").bind(model)
    g = np.array([joint.value(np.asarray(q)[joint.idx]) for q in rev.states])
    assert np.abs(g).max() <= 1e-10                            # position and the two axis conditions hold
    assert np.abs(rev.energy["total"] - rev.energy["total"][0]).max() <= 1e-8 * MGL
    # the second bar folds in the plane normal to the hinge axis u_A = r_z of the first bar's end section up to its
    # own sag under the out-of-plane gravity (measured 0.8 mm, about q L^4 / 8 EI), while the spherical pair leaves
    # it (16 mm) in 0.1 s
    rz = model.dofs("a", "end")["r_z"]

    def out_of_hinge_plane(sim):
        chord = sim.position("b", "end") - sim.position("b", "start")
        u = np.asarray(sim.states)[:, rz]
        return np.abs(np.einsum("ti,ti->t", chord, u / np.linalg.norm(u, axis=1)[:, None])).max()

    assert out_of_hinge_plane(rev) < 0.1 * out_of_hinge_plane(sph)


@pytest.mark.parametrize("integrator", ["generalized-alpha", "hht", "newmark", "energy-momentum"])
def test_every_implicit_scheme_reproduces_the_first_mode_period(integrator):
    model = cantilever()
    omega, _ = first_mode(model)
    period = 2 * math.pi / omega
    sim = af.solve_dynamic(model, t_end=2.2 * period, dt=period / 100, integrator=integrator, rho_inf=0.9,
                           q0=modal_start(model, 1e-4))
    tip = sim.position("c", "end")
    w = tip[:, 2] if np.ptp(tip[:, 2]) > np.ptp(tip[:, 1]) else tip[:, 1]
    assert 2 * np.mean(np.diff(zero_crossings(sim.time, w))) == pytest.approx(period, rel=5e-3)


def test_driven_hub_spins_a_stiff_beam_up_rigidly_and_books_the_drive_work():
    sec = af.GeneralSection(area=PA, Iy=PI, Iz=PI)
    beam = af.Beam.straight((0, 0, 0), (PL, 0, 0), 4, sec, af.Material(E=2e11, nu=0.0, rho=PRHO), name="p")
    model = af.Model([beam])
    alpha = 1.0                                                # hub angle alpha t^2 / 2 from rest

    def Rz(t):
        c, s = math.cos(0.5 * alpha * t * t), math.sin(0.5 * alpha * t * t)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    sim = af.solve_dynamic(model, t_end=1.0, dt=5e-3, integrator="energy-momentum",
                           prescribed={("p", "start"): lambda t: (np.zeros(3), Rz(t))})
    tip = sim.position("p", "end")
    expected = np.array([Rz(t) @ [PL, 0.0, 0.0] for t in sim.time])
    assert np.abs(tip - expected).max() <= 2e-3 * PL           # rigid up to the bending under the hub's push
    root_ry = np.asarray(sim.states)[:, model.dofs("p", "start")["r_y"]]
    assert np.abs(root_ry - np.array([Rz(t)[:, 1] for t in sim.time])).max() <= 1e-12
    e = sim.energy
    J_hub = PENDULUM_MASS * PL**2 / 3 + PRHO * PL * PI
    # at t = 1 s the hub turns at 1 rad/s; the bar vibrates about the rigid motion (its first bending mode, excited
    # by the sudden angular acceleration, carries tip velocities of about 3 %): measured K = 0.966 J w^2 / 2
    assert e["kinetic"][-1] == pytest.approx(0.5 * J_hub * alpha**2, rel=0.05)
    # the drive's work is booked: kinetic + strain - work stays constant (measured 2e-7 J of 2.8 J)
    assert e["external_work"][-1] == pytest.approx(e["kinetic"][-1] + e["strain"][-1], rel=1e-5)
    assert np.abs(e["total"] - e["total"][0]).max() <= 1e-5 * e["external_work"][-1]


# ---- step control and streaming ----------------------------------------------------------------------------------
def test_failed_steps_at_the_minimum_dt_raise_solver_error_with_time_and_residual():
    model = pendulum()
    with pytest.raises(af.SolverError, match=r"t = 0 s with dt = .* Newton iterations, residual"):
        af.solve_dynamic(model, t_end=0.1, dt=1e-2, integrator="energy-momentum", max_iter=1, min_dt=5e-3)


def test_adaptive_stepping_grows_the_step_where_newton_converges_fast():
    model = pendulum(E=2e11, elements=4)
    sim = af.solve_dynamic(model, t_end=0.3, dt=1e-3, integrator="generalized-alpha", adaptive=True, max_dt=2e-2)
    dts = np.array([h["dt"] for h in sim.history[1:]])
    assert sim.time[-1] == pytest.approx(0.3, abs=1e-12)
    assert dts.max() > 5e-3 and sim.steps < 150


def test_interrupted_stream_keeps_completed_steps_and_resume_reaches_the_same_state(tmp_path):
    model = pendulum(elements=4)
    kw = dict(t_end=0.04, dt=1e-3, integrator="generalized-alpha")
    whole = af.solve_dynamic(model, **kw)

    def stop(step, t, q, v):
        if step == 25:
            raise KeyboardInterrupt

    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        af.solve_dynamic(model, out=out, chunk=10, callback=stop, **kw)
    index = json.loads((out / "index.json").read_text())
    assert sum(c["records"] for c in index["chunks"]) == 26    # steps 0..25, the last chunk flushed on interrupt
    assert len(index["chunks"]) == 3
    resumed = af.solve_dynamic(model, out=out, chunk=10, resume=True, **kw)
    assert resumed.steps == whole.steps == 40
    assert np.array_equal(resumed.final_state, whole.final_state)
    assert np.array_equal(np.asarray(resumed.states), whole.states)
    assert np.array_equal(resumed.energy["total"], whole.energy["total"])
    assert resumed.position("p", "end") == pytest.approx(whole.position("p", "end"), abs=0)
    with pytest.raises(ValueError, match="cannot resume"):
        af.solve_dynamic(model, out=out, resume=True, **{**kw, "dt": 2e-3})


def test_a_step_limit_returns_an_incomplete_run_that_resume_completes(tmp_path):
    model = pendulum(elements=4)
    kw = dict(t_end=0.02, dt=1e-3, integrator="energy-momentum", out=tmp_path / "run", chunk=7)
    part = af.solve_dynamic(model, max_steps=12, **kw)
    assert not part.complete and part.steps == 12
    rest = af.solve_dynamic(model, resume=True, **kw)
    whole = af.solve_dynamic(model, t_end=0.02, dt=1e-3, integrator="energy-momentum")
    assert rest.complete and rest.steps == 20
    assert np.array_equal(rest.final_state, whole.final_state)
    assert [h["iterations"] for h in rest.history] == [h["iterations"] for h in whole.history]


def test_driven_node_rates_are_exact_where_given_and_finite_differences_of_the_run_step_agree():
    sec = af.GeneralSection(area=PA, Iy=PI, Iz=PI)
    model = af.Model([af.Beam.straight((0, 0, 0), (PL, 0, 0), 2, sec, af.Material(E=2e11, nu=0.0, rho=PRHO),
                                       name="p")])
    w0 = 0.7

    def R(t):
        c, s = math.cos(w0 * t * t), math.sin(w0 * t * t)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    pos = lambda t: np.array([0.1 * math.sin(3 * t), 0.0, 0.0])              # noqa: E731
    exact = af.DrivenNode("p", "start", pos, R, vectors="all",
                          velocity=lambda t: np.array([0.3 * math.cos(3 * t), 0.0, 0.0]),
                          acceleration=lambda t: np.array([-0.9 * math.sin(3 * t), 0.0, 0.0]),
                          angular_velocity=lambda t: np.array([0.0, 0.0, 2 * w0 * t]),
                          angular_acceleration=lambda t: np.array([0.0, 0.0, 2 * w0]))
    fd = af.DrivenNode("p", "start", pos, R, vectors="all")
    _, values = exact.bind(model)
    t = 0.8
    v, rate, acc = exact.derivatives(values, t)
    v2, rate2, acc2 = fd.derivatives(values, t, 1e-3)                          # 4th order: h^4 ~ 1e-12
    assert np.array_equal(v, v2)
    assert np.abs(rate - rate2).max() <= 1e-10 and np.abs(acc - acc2).max() <= 1e-7
    assert np.abs(acc).max() > 0.5                                            # the test moves
    with pytest.raises(ValueError, match="need a step"):
        fd.derivatives(values, t)
    with pytest.raises(ValueError, match="given together"):
        af.DrivenNode("p", "start", pos, R, velocity=lambda t: np.zeros(3))
