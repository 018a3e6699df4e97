"""Tests of the quintic member of the element family (order 5: nodal r, r_x, r_xx, r_y, r_yx, r_z, r_zx)."""
import numpy as np
import pytest
import skfem
from scipy.spatial.transform import Rotation

import ancf_fem as af
from ancf_fem.fe.element import CUBIC, QUINTIC, ElementBeam5, family
from forms.continuum import continuum_forms

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)
MODELS = ["continuum"]   # the structural model refuses the quintic element (test at the end)


def _beam(kind, elements=1):
    if kind == "straight":
        return af.Beam.straight((0.2, -0.1, 0.3), (1.1, 0.4, -0.2), elements, SEC, MAT, name="straight", order=5)
    if kind == "arc":
        return af.Beam.arc((0, 0, 0), 0.8, 0.4, 1.6, elements, SEC, MAT, normal=(0.2, -0.3, 1.0), name="arc",
                           order=5)
    return af.Beam.helix((0, 0, 0), 0.5, 0.5, 1, max(elements, 2), SEC, MAT, name="helix", order="quintic")


def _deformed(q0, amplitude, seed):
    rng = np.random.default_rng(seed)
    return q0 + amplitude * rng.standard_normal(q0.size)


# ---- the element and the reference geometry ---------------------------------------------------
def test_family_sizes_and_element_declaration():
    assert (QUINTIC.ns, QUINTIC.per_node, QUINTIC.element_dofs) == (14, 21, 42)
    assert (CUBIC.ns, CUBIC.per_node, CUBIC.element_dofs) == (8, 12, 24)
    assert ElementBeam5.nodal_dofs == 21 and ElementBeam5.doflocs.shape == (42, 1)
    assert family("quintic") is QUINTIC and family(3) is CUBIC
    with pytest.raises(ValueError, match="order"):
        family(4)
    # the default stays the paper's element
    assert af.Beam.straight((0, 0, 0), (1, 0, 0), 2, SEC, MAT).ndofs == 36


def test_shape_functions_are_hermite_at_the_nodes():
    """Nodal value, slope and (for r0) second slope reproduce the nodal vectors on a signed length."""
    for l in (0.7, -1.3):
        N = [QUINTIC.scalar_shape(np.array([0.0, 1.0]), l, d) for d in range(3)]
        for a in range(2):
            for k, (col, der) in enumerate(zip(QUINTIC.columns, QUINTIC.derivatives)):
                s = 7 * a + k
                for d in range(3 if col == 0 else 2):
                    assert N[d][s, a] == pytest.approx(1.0 if d == der else 0.0, abs=1e-12)
                    for b in range(2):
                        if b != a:
                            assert N[d][s, b] == pytest.approx(0.0, abs=1e-12)


def test_quintic_field_reproduces_a_quintic_centre_line_and_cubic_section_vectors_exactly():
    rng = np.random.default_rng(3)
    c0, cy, cz = rng.standard_normal((6, 3)), rng.standard_normal((4, 3)), rng.standard_normal((4, 3))
    poly = lambda c, s, d: np.polynomial.polynomial.polyval(s, np.polynomial.polynomial.polyder(c, d)).T
    beam = af.Beam.straight((0, 0, 0), (1, 0, 0), 3, SEC, MAT, order=5, nodes=[0, 0.2, 0.7, 1])
    q = np.zeros((beam.nodes, 7, 3))
    s = beam.s_nodes
    for k, (c, d) in enumerate([(c0, 0), (c0, 1), (c0, 2), (cy, 0), (cy, 1), (cz, 0), (cz, 1)]):
        q[:, k] = poly(c, s, d)
    x = np.linspace(0, 1, 17)
    for d in range(3):
        f = beam.field(q.reshape(-1), x, d)
        np.testing.assert_allclose(f["r"], poly(c0, x, d), atol=1e-11)
        np.testing.assert_allclose(f["r_y"], poly(cy, x, d), atol=1e-11)
        np.testing.assert_allclose(f["r_z"], poly(cz, x, d), atol=1e-11)


def test_arc_and_helix_reference_derivatives_match_finite_differences_of_the_curve():
    """The analytic nodal r_xx, r_yx, r_zx equal the documented finite differences of the callables."""
    for kind in ("arc", "helix"):
        beam = _beam(kind, 3)
        fd = af.Beam.curve(*_curve_callables(kind), beam.length, beam.elements, SEC, MAT, order=5)
        np.testing.assert_allclose(fd.reference, beam.reference, atol=1e-8, err_msg=kind)


def _curve_callables(kind):
    """The centre line and frame of _beam(kind) as plain callables (the constructors' closures)."""
    import math
    if kind == "arc":
        c, R, th0 = np.zeros(3), 0.8, 0.4
        nrm = np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0])
        from ancf_fem.fe.geometry import plane_basis
        u, v = plane_basis(nrm)
        pos = lambda s: c + R * (math.cos(th0 + s / R) * u + math.sin(th0 + s / R) * v)

        def frame(s):
            th = th0 + s / R
            t = -math.sin(th) * u + math.cos(th) * v
            return t, np.cross(nrm, t), nrm
        return pos, frame
    R, b = 0.5, 0.5 / (2 * math.pi)
    cc = math.hypot(R, b)
    u, v, ax = np.eye(3)
    pos = lambda s: R * (math.cos(s / cc) * u + math.sin(s / cc) * v) + b * s / cc * ax

    def frame(s):
        th = s / cc
        t = (R * (-math.sin(th) * u + math.cos(th) * v) + b * ax) / cc
        n = -(math.cos(th) * u + math.sin(th) * v)
        return t, n, np.cross(t, n)
    return pos, frame


def test_quintic_curved_reference_is_much_closer_to_the_circle_than_the_cubic():
    cub = af.Beam.arc((0, 0, 0), 1.0, 0.0, np.pi / 2, 2, SEC, MAT)
    qui = af.Beam.arc((0, 0, 0), 1.0, 0.0, np.pi / 2, 2, SEC, MAT, order=5)
    s = np.linspace(0, qui.length, 41)
    err = [np.abs(np.linalg.norm(b.field(b.reference_state(), s)["r"], axis=1) - 1).max() for b in (cub, qui)]
    assert err[1] < 0.01 * err[0]


# ---- energy: rigid motion, zero eigenvalues, tangent ------------------------------------------
@pytest.mark.parametrize("elastic", MODELS)
@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_rigid_motion_gives_zero_strain_energy_and_zero_elastic_force(kind, elastic, rigid_motion):
    beam = _beam(kind, 2)
    model = af.Model([beam], elastic=elastic)
    q0 = model.reference_state()
    K = model.tangent_stiffness(q0)
    scale = abs(K).max() * np.abs(q0).max()
    R = Rotation.from_rotvec([0.9, -1.7, 0.6]).as_matrix()
    q = rigid_motion(q0, R, np.array([3.0, -2.0, 5.0]), 7)
    U, F, _ = model.internal(q, 1)
    assert abs(U) <= 1e-12 * scale * np.abs(q0).max()
    assert np.abs(F).max() <= 1e-10 * scale


@pytest.mark.parametrize("elastic", MODELS)
@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_free_element_tangent_has_exactly_six_zero_eigenvalues(kind, elastic):
    beam = _beam(kind, 1)
    model = af.Model([beam], elastic=elastic)
    ev = np.linalg.eigvalsh(model.tangent_stiffness(model.reference_state()).toarray())
    small = np.sort(np.abs(ev)) / np.abs(ev).max()
    assert np.all(small[:6] < 1e-10)          # one free beam: the 6 rigid modes, no spurious mode
    assert small[6] > 1e-9


@pytest.mark.parametrize("elastic", MODELS)
@pytest.mark.parametrize("kind", ["straight", "arc"])
def test_tangent_equals_central_differences_of_the_residual(kind, elastic):
    beam = _beam(kind, 2)
    model = af.Model([beam], elastic=elastic)
    q = _deformed(model.reference_state(), 0.02, seed=5)
    K = model.tangent_stiffness(q).toarray()
    rng = np.random.default_rng(1)
    for _ in range(3):
        v = rng.standard_normal(q.size)
        h = 1e-6
        fd = (model.internal(q + h * v, 1)[1] - model.internal(q - h * v, 1)[1]) / (2 * h)
        assert np.abs(fd - K @ v).max() <= 1e-6 * np.abs(K @ v).max()
    v = rng.standard_normal(q.size)
    h = 1e-6
    dU = (model.strain_energy(q + h * v) - model.strain_energy(q - h * v)) / (2 * h)
    assert dU == pytest.approx(model.internal(q, 1)[1] @ v, rel=1e-6)


@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_scikit_fem_continuum_forms_equal_the_kernel(kind):
    beam = _beam(kind, 2)
    model = af.Model([beam], elastic="continuum")
    q = _deformed(model.reference_state(), 0.03, seed=11)
    U, R, K = model.internal(q, 2)
    basis = model.discretization(beam).basis
    energy, residual, stiffness = continuum_forms(MAT, SEC, poisson_remedy=True)
    kw = dict(q=basis.interpolate(q), q0=basis.interpolate(beam.reference_state()))
    assert skfem.asm(energy, basis, **kw) == pytest.approx(U, rel=1e-12)
    assert np.abs(skfem.asm(residual, basis, **kw) - R).max() <= 1e-12 * np.abs(R).max()
    Kf = skfem.asm(stiffness, basis, **kw).toarray()
    assert np.abs(Kf - K.toarray()).max() <= 1e-11 * abs(K).max()


# ---- mass ----------------------------------------------------------------------------------------
def _rotation_rate(q0, w):
    v = np.cross(w, q0.reshape(-1, 7, 3))
    return v.reshape(-1)


def test_rigid_translation_gives_total_mass_and_spin_the_rotary_inertia():
    L = 1.3
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 3, SEC, MAT, order=5, nodes=[0.0, 0.15, 0.7, 1.0])
    model = af.Model([beam])
    M = model.mass_matrix()
    A = SEC.area
    for t in np.eye(3):
        v = np.zeros((beam.nodes, 7, 3))
        v[:, 0] = t
        assert v.reshape(-1) @ M @ v.reshape(-1) == pytest.approx(MAT.rho * A * L, rel=1e-13)
    Theta = MAT.rho * np.diag([SEC.Ip * L, A * L**3 / 3 + SEC.Iy * L, A * L**3 / 3 + SEC.Iz * L])
    for w in (np.array([1.0, 0, 0]), np.array([0.0, 1.0, 0.0]), np.array([0.4, -1.1, 0.7])):
        qd = _rotation_rate(model.reference_state(), w)
        assert 0.5 * qd @ M @ qd == pytest.approx(0.5 * w @ Theta @ w, rel=1e-12)
    # without rotary inertia a spin about the axis carries no kinetic energy
    qd = _rotation_rate(model.reference_state(), np.array([1.0, 0, 0]))
    assert abs(qd @ model.mass_matrix(rotary=False) @ qd) <= 1e-12 * MAT.rho * SEC.Ip * L
    np.linalg.cholesky(M.toarray())


# ---- statics and modes ------------------------------------------------------------------------
@pytest.mark.parametrize("elastic", MODELS)
def test_cantilever_small_tip_load_matches_timoshenko_within_one_percent(elastic):
    L, P = 1.0, 1.0
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 2, SEC, MAT, order=5)
    model = af.Model([beam], elastic=elastic)
    model.clamp(beam, "start")
    model.force(beam, "end", (0, 0, -P))
    res = af.solve_static(model, load_steps=1)
    k = SEC.shear_factor(MAT.nu)
    expected = P * L**3 / (3 * MAT.E * SEC.Iy) + P * L / (k * MAT.G * SEC.area)
    w = -(res.position(beam, "end") - np.array([L, 0, 0]))[2]
    assert w == pytest.approx(expected, rel=0.01)


def test_cantilever_tip_moment_gives_rotation_ML_over_EI():
    L = 1.0
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 2, SEC, MAT, order=5)
    model = af.Model([beam], elastic="continuum")
    model.clamp(beam, "start")
    M = 1e-3 * MAT.E * SEC.Iy / L
    model.moment(beam, "end", (0, M, 0))
    res = af.solve_static(model, load_steps=1)
    w = -(res.position(beam, "end")[2])
    assert w == pytest.approx(M * L**2 / (2 * MAT.E * SEC.Iy), rel=0.01)


def test_quintic_cantilever_frequencies_match_euler_bernoulli():
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 4, SEC, MAT, order=5)
    model = af.Model([beam], elastic="continuum")
    model.clamp(beam, "start")
    modes = af.solve_modes(model, k=12)
    idx = modes.select("bending-y")[:4]
    bl = np.array([1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349])
    exact = bl**2 * np.sqrt(MAT.E * SEC.Iy / (MAT.rho * SEC.area))
    assert np.all(np.abs(modes.omega[idx] / exact - 1.0) < 0.01)


def test_quintic_dynamics_vibrate_at_the_modal_frequency_and_rigid_states_carry_no_strain():
    # implicit and explicit integrators run on the quintic element (joints and the Gram-based
    # energy-momentum form stay with the cubic one)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 3, SEC, MAT, order=5)
    model = af.Model([beam])
    model.clamp(beam, "start")
    omega = af.solve_modes(model, k=1).omega[0]
    loaded = af.Model([beam])
    loaded.clamp(beam, "start")
    loaded.force(beam, "end", (0, 0, -1e-4 * MAT.E * SEC.Iy))
    q0 = af.solve_linear(loaded).state
    period = 2 * np.pi / omega
    sim = af.solve_dynamic(model, t_end=3 * period, dt=period / 200, integrator="newmark", q0=q0)
    z, t = sim.position(beam, "end")[:, 2], sim.time
    up = t[1:][(z[:-1] < 0) & (z[1:] >= 0)]
    assert abs(np.diff(up).mean() / period - 1) < 5e-3                   # measured +2.5e-3 (dt = T/200)
    assert np.ptp(sim.energy["total"]) < 1e-6 * sim.energy["total"].max()
    q, qdot = af.rigid_state(model, angular_velocity=(0, 0, 1.0), rotation=np.eye(3))
    assert model.strain_energy(q) < 1e-20
    with pytest.raises(ValueError, match="quintic"):
        af.solve_dynamic(model, t_end=1e-3, dt=1e-4, joints=[af.Spherical(beam, "end")])


def test_dofs_clamp_and_prescribe_use_the_family_vectors():
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 2, SEC, MAT, order=5)
    model = af.Model([beam])
    d = model.dofs(beam, "end")
    assert list(d) == list(QUINTIC.nodal_vectors)
    np.testing.assert_array_equal(d["r_zx"], 2 * 21 + 18 + np.arange(3))
    model.clamp(beam, "start")
    assert model.free_rigid_modes() == []
    model.prescribe(beam, "end", "r_xx", (0, 0, 0.1))
    with pytest.raises(ValueError, match="vector"):
        model.prescribe(beam, "end", "r_q", (0, 0, 0))
    assert "r_yx" in model.describe_dof(12)


def test_quintic_buckling_load_of_a_cantilever_is_euler():
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 4, SEC, MAT, order=5)
    model = af.Model([beam])
    model.clamp(beam, "start")
    model.force(beam, "end", (-1.0, 0, 0))
    bk = af.solve_buckling(model, k=1)
    assert bk.load_factors[0] == pytest.approx(np.pi**2 * MAT.E * SEC.Iy / 4, rel=2e-3)


def test_output_sampling_and_mixed_cubic_quintic_joint():
    from ancf_fem.io import output
    a = af.Beam.straight((0, 0, 0), (0.5, 0, 0), 2, SEC, MAT, name="a")
    b = af.Beam.straight((0.5, 0, 0), (1.0, 0, 0), 1, SEC, MAT, name="b", order=5)
    model = af.Model([a, b], elastic="continuum")
    model.clamp(a, "start")
    model.connect(a, "end", b, "start")
    model.force(b, "end", (0, 0, -1.0))
    res = af.solve_static(model, load_steps=1)
    k = SEC.shear_factor(MAT.nu)
    expected = 1.0 / (3 * MAT.E * SEC.Iy) + 1.0 / (k * MAT.G * SEC.area)
    assert -res.position(b, "end")[2] == pytest.approx(expected, rel=0.01)
    s = output.sample(model, res.state, b)
    assert s.r.shape == (9, 3) and np.all(np.isfinite(s.point_data["curvature"]))


def test_structural_model_refuses_the_quintic_element():
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 2, SEC, MAT, order=5, name="q5")
    with pytest.raises(ValueError, match=r"order 3.*\['q5'\].*quintic"):
        af.Model([beam], elastic="structural")


def test_quintic_linear_momentum_counts_the_position_functions_of_the_family():
    """A 2-element quintic beam translating at 1 m/s carries rho A L = 7850 x 2e-4 x 1 = 1.57 kg m/s; the position
    rows come from the element family (every 7th scalar row), not from the cubic element's layout."""
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 2, SEC, MAT, order=5)
    model = af.Model([beam])
    q, v = af.rigid_state(model, velocity=(1.0, 0, 0))
    run = af.solve_dynamic(model, t_end=2e-4, dt=1e-4, q0=q, v0=v, integrator="newmark")
    np.testing.assert_allclose(run.momentum["linear"][-1], [1.57, 0, 0], rtol=1e-12, atol=1e-12)
