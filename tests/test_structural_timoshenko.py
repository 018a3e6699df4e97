"""The structural model's Timoshenko shear (assumed nodal shear with linked curvature, ancf_fem/energy/structural.py)
against closed forms, its Euler-Bernoulli variant, and the evaluator interface (section_forces, stress_matrix)."""
import numpy as np
import pytest

import ancf_fem as af

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
L = 1.0


def _cantilever(section, elements, elastic="structural", shear=True):
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), elements, section, MAT, name="arm")
    model = af.Model([beam], elastic=elastic, structural_terms=af.StructuralTerms(shear=shear))
    model.clamp(beam, "start")
    return beam, model


@pytest.mark.parametrize("plane", ["z", "y"])
@pytest.mark.parametrize("elastic", ["structural", "continuum"])
def test_stocky_cantilever_tip_has_bending_and_shear_deflection(elastic, plane):
    # L/h = 5 in the loaded plane, small load: w = PL^3/3EI + PL/(k G A) (REFERENCE.md section 1)
    section = af.Rectangle(width=0.12, height=0.2) if plane == "z" else af.Rectangle(width=0.2, height=0.12)
    beam, model = _cantilever(section, 16, elastic)
    I = section.Iy if plane == "z" else section.Iz
    P = 1e-6 * MAT.E * I / L**2
    k = 2 if plane == "z" else 1
    F = np.zeros(3)
    F[k] = -P
    model.force(beam, "end", F)
    w = -af.solve_linear(model).displacement(beam, "end")[k]
    exact = P * L**3 / (3 * MAT.E * I) + P * L / (section.shear_factor(MAT.nu) * MAT.G * section.area)
    # measured: structural < 1e-10 (the exact solution is in the element), continuum -9.5e-4 (z)
    assert abs(w / exact - 1) < (1e-8 if elastic == "structural" else 2e-3)


@pytest.mark.parametrize("elements", [1, 2, 5])
def test_timoshenko_cantilever_is_exact_on_any_mesh_and_slenderness(elements):
    # the linked interpolation contains the cantilever's cubic w and quadratic rotation (no locking at L/h = 1000)
    for h in (0.2, 1e-3):
        section = af.Rectangle(width=h, height=h)
        beam, model = _cantilever(section, elements)
        P = 1e-6 * MAT.E * section.Iy
        model.force(beam, "end", (0, 0, -P))
        w = -af.solve_linear(model).displacement(beam, "end")[2]
        exact = P / (3 * MAT.E * section.Iy) + P / (section.shear_factor(MAT.nu) * MAT.G * section.area)
        assert abs(w / exact - 1) < 1e-8                 # measured 1e-15 to 3e-10


def _timoshenko_simply_supported(n, I, section):
    """Lower root of the Timoshenko frequency equation of a simply supported beam, mode n: with
    w = W sin(kx), psi = Psi cos(kx), k = n pi / L, the equations rho A w_tt = kGA (w'' - psi'),
    rho I psi_tt = EI psi'' + kGA (w' - psi) give
    (kGA k^2 - rho A w^2)(EI k^2 + kGA - rho I w^2) = (kGA k)^2, a quadratic in w^2."""
    kn = n * np.pi / L
    kGA = section.shear_factor(MAT.nu) * MAT.G * section.area
    rA, rI, EI = MAT.rho * section.area, MAT.rho * I, MAT.E * I
    a = rA * rI
    b = -(rA * (EI * kn**2 + kGA) + rI * kGA * kn**2)
    c = kGA * kn**2 * EI * kn**2
    return np.sqrt((-b - np.sqrt(b * b - 4 * a * c)) / (2 * a))


def test_pinned_pinned_stocky_beam_frequencies_with_shear_and_rotary_inertia():
    section = af.Rectangle(width=0.12, height=0.2)         # L/h = 5 (z) and 8.3 (y)
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 16, section, MAT, name="b")
    model = af.Model([beam], elastic="structural")
    model.pin(beam, "start")
    model.pin(beam, "end")
    model.constrain(model.dofs(beam, "start")["r_y"][2:3], [1.0], 0.0)     # no rigid twist about the axis
    modes = af.solve_modes(model, k=10)
    for kind, I in (("bending-y", section.Iy), ("bending-z", section.Iz)):
        idx = modes.select(kind)[:2]
        err = modes.omega[idx] / [_timoshenko_simply_supported(n, I, section) for n in (1, 2)] - 1
        assert abs(err[0]) < 5e-3 and abs(err[1]) < 1e-2      # measured 8e-5, 8e-4 (z); 4e-5, 5e-4 (y)
    # the Euler-Bernoulli frequency is 8 % higher at L/h = 5: the test sees shear and rotary inertia
    eb = (np.pi / L) ** 2 * np.sqrt(MAT.E * section.Iy / (MAT.rho * section.area))
    assert eb / modes.omega[modes.select("bending-y")[0]] > 1.05


def test_euler_bernoulli_variant_has_no_shear_deflection_and_exact_thin_cubic():
    section = af.Rectangle(width=0.12, height=0.2)
    beam, model = _cantilever(section, 2, shear=False)
    P = 1e-6 * MAT.E * section.Iy
    model.force(beam, "end", (0, 0, -P))
    w = -af.solve_linear(model).displacement(beam, "end")[2]
    assert abs(w / (P / (3 * MAT.E * section.Iy)) - 1) < 1e-8              # measured 1e-15


def test_thin_beams_small_load_elastica_and_roll_up():
    thin = af.Rectangle(width=1e-3, height=1e-3)                           # L/h = 1000
    beam, model = _cantilever(thin, 4)
    P = 1e-4 * MAT.E * thin.Iy
    model.force(beam, "end", (0, 0, -P))
    w = -af.solve_linear(model).displacement(beam, "end")[2]
    exact = P * L**3 / (3 * MAT.E * thin.Iy) + P * L / (thin.shear_factor(MAT.nu) * MAT.G * thin.area)
    assert abs(w / exact - 1) < 1e-8                                       # measured 2.5e-10
    slender = af.Rectangle(width=0.01, height=0.01)                        # L/h = 100
    EI = MAT.E * slender.Iy
    beam, model = _cantilever(slender, 8)
    model.force(beam, "end", (0, 0, -3.0 * EI))                            # REFERENCE.md elastica, alpha = 3
    d = af.solve_static(model, load_steps=3).displacement(beam, "end")
    assert abs(-d[0] / 0.2544202 - 1) < 1e-3 and abs(-d[2] / 0.6032534 - 1) < 1e-3   # measured -8.4e-4, -5.5e-4
    beam, model = _cantilever(slender, 16)
    model.moment(beam, "end", (0, -2 * np.pi * EI / L, 0))
    assert np.linalg.norm(af.solve_static(model, load_steps=8).position(beam, "end")) < 1e-3 * L   # measured 1.3e-4


@pytest.mark.parametrize("elements", [1, 2, 8])
@pytest.mark.parametrize("shear", [True, False])
def test_free_beam_has_exactly_six_zero_eigenvalues(elements, shear):
    sec = af.Rectangle(width=0.02, height=0.01)
    for beam in (af.Beam.straight((0, 0, 0), (0.3, 0.1, 0.0), elements, sec, MAT),
                 af.Beam.helix((0, 0, 0), 0.5, 0.3, 0.6, elements, sec, MAT)):
        model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(shear=shear))
        q0 = model.reference_state()
        U, R, K = model.internal(q0, 2)
        assert abs(U) < 1e-20 and np.abs(R).max() < 1e-9             # curved stress-free references store nothing
        ev = np.sort(np.abs(np.linalg.eigvalsh(K.toarray())))
        assert ev[5] < 1e-12 * ev[-1] and ev[6] > 1e6 * ev[5]          # measured 1e-16 against >= 1e-7


def _element_model(shear=True):
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.arc((0, 0, 0), 0.5, 0.0, 1.0, 3, sec, MAT, normal=(0, 1, 1), name="a")
    return af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(shear=shear))


@pytest.mark.parametrize("shear", [True, False])
def test_tangent_equals_central_differences_of_the_residual(shear, tangent_error):
    model = _element_model(shear)
    rng = np.random.default_rng(5)
    q = model.reference_state() + 2e-2 * rng.standard_normal(model.n)
    K, error = tangent_error(model, q, rng.choice(model.n, 10, replace=False))
    assert np.array_equal(K, K.T)
    assert error <= 1e-6


def test_stress_matrix_is_the_hessian_of_the_frozen_stress_work():
    # K_sigma(q, u) = d2/dq2 [sum_k sigma_k eps_k(q)] with sigma_k = omega_k (d eps_k . u) frozen at q
    model = _element_model()
    d = model.discretizations[0]
    ev = model.evaluator(d.beam)
    rng = np.random.default_rng(6)
    qe = (model.reference_state() + 1e-2 * rng.standard_normal(model.n))[d.element_dofs]
    ue = rng.standard_normal(qe.shape)
    Ks = ev.stress_matrix(qe, ue)
    sigma = ev.omega * np.einsum("ekd,ed->ek", ev._strains(qe, 1)["V"], ue)
    h = 1e-6
    for j in rng.choice(qe.shape[1], 8, replace=False):
        e = np.zeros_like(qe)
        e[:, j] = h
        fd = np.einsum("ek,ekd->ed", sigma, ev._strains(qe + e, 1)["V"] - ev._strains(qe - e, 1)["V"]) / (2 * h)
        assert np.abs(fd - Ks[:, :, j]).max() <= 1e-7 * np.abs(Ks).max()
    # the model wires it: K_sigma is linear in u
    q = model.reference_state() + 1e-2 * rng.standard_normal(model.n)
    u = rng.standard_normal(model.n)
    K1, K2 = model.stress_stiffness(q, u).toarray(), model.stress_stiffness(q, 2 * u).toarray()
    assert np.abs(K2 - 2 * K1).max() <= 1e-12 * np.abs(K1).max()


def test_section_forces_of_a_cantilever_under_tip_force_and_torque():
    sec = af.Rectangle(width=0.02, height=0.01)
    beam, model = _cantilever(sec, 4)
    P, T = 1e-3 * MAT.E * sec.Iy, 0.01
    model.force(beam, "end", (0, 0.3 * P, -P))
    model.moment(beam, "end", (T, 0, 0))
    q = af.solve_static(model, load_steps=1, tol=1e-12).state
    d = model.discretizations[0]
    xi = np.array([0.0, 0.5, 1.0])
    F, A = model.evaluator(d.beam).section_forces(q[d.element_dofs], xi)
    x = (np.arange(4)[:, None] + xi[None, :]) / 4 * L
    np.testing.assert_allclose(F[..., 4] / P, L - x, atol=2e-4)            # M2 = P (L - x) about e_y
    np.testing.assert_allclose(F[..., 5] / P, 0.3 * (L - x), atol=2e-4)    # M3 about e_z
    np.testing.assert_allclose(F[..., 2] / P, -1.0, atol=2e-4)             # Q3 from the nodal shear
    np.testing.assert_allclose(F[..., 1] / P, 0.3, atol=2e-4)
    np.testing.assert_allclose(F[..., 3] / T, 1.0, atol=3e-3)              # T = GJ K1
    np.testing.assert_allclose(np.swapaxes(A, -1, -2) @ A, np.broadcast_to(np.eye(3), A.shape), atol=1e-12)
    np.testing.assert_allclose(A[..., 0, 0], 1.0, atol=1e-5)               # e_x along the (nearly straight) axis


@pytest.mark.parametrize("law", ["stretch", "green"])
def test_hanging_soft_rod_stretches_by_its_axial_strain_law(law):
    # a rod hanging under its own weight, nominal stress s(x) = rho g (L - x): the stretch law gives
    # lambda - 1 = s / E, the Green law s = E lambda (lambda^2 - 1) / 2 (St. Venant-Kirchhoff, nu = 0),
    # which is what the continuum model gives; E = 0.7 MPa (the soft pendulum's rubber): 4-5 % strain
    from scipy.optimize import brentq
    mat = af.Material(E=0.7e6, nu=0.0, rho=5540.0)
    sec = af.GeneralSection(area=0.0018, Iy=1.215e-8, Iz=1.215e-8)
    beam = af.Beam.straight((0, 0, 0), (1.2, 0, 0), 8, sec, mat, name="p")
    model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(axial_strain=law))
    model.pin(beam, "start")
    for v, c in (("r_y", 0), ("r_z", 0), ("r_y", 2)):
        model.constrain(model.dofs(beam, "start")[v][c:c + 1], [1.0], 0.0)    # no rigid rotation
    model.gravity((9.81, 0, 0))
    u = af.solve_static(model, load_steps=3).displacement(beam, "end")[0]
    x = np.linspace(0.0, 1.2, 2001)
    s = mat.rho * 9.81 * (1.2 - x)
    if law == "stretch":
        strain = s / mat.E
    else:
        strain = np.array([brentq(lambda lam: mat.E * lam * (lam * lam - 1) / 2 - si, 0.5, 2.0) for si in s]) - 1
    exact = np.sum(0.5 * (strain[1:] + strain[:-1]) * np.diff(x))
    assert abs(u / exact - 1) < 1e-7                     # measured 1e-9 (stretch), 3e-9 (green)


def test_green_axial_strain_tangent_and_reference(tangent_error):
    sec = af.Rectangle(width=0.02, height=0.01)
    beam = af.Beam.arc((0, 0, 0), 0.5, 0.0, 1.0, 3, sec, MAT, normal=(0, 1, 1), name="a")
    model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(axial_strain="green"))
    q0 = model.reference_state()
    U0, R0, _ = model.internal(q0, 1)
    assert abs(U0) < 1e-20 and np.abs(R0).max() < 1e-9
    rng = np.random.default_rng(7)
    q = q0 + 2e-2 * rng.standard_normal(model.n)
    K, error = tangent_error(model, q, rng.choice(model.n, 8, replace=False))
    assert error <= 1e-6
    with pytest.raises(ValueError, match="axial_strain"):
        af.StructuralTerms(axial_strain="biot")


def test_compiled_element_hessians_equal_the_numpy_reference():
    from ancf_fem.energy import structural_kernel
    if not structural_kernel.AVAILABLE:
        pytest.skip("numba is not installed: only the numpy path runs")
    model = _element_model()
    d = model.discretizations[0]
    ev = model.evaluator(d.beam)
    qe = (model.reference_state() + 1e-2 * np.random.default_rng(8).standard_normal(model.n))[d.element_dofs]
    ev.compiled = True
    K1 = ev(qe, 2)[2]
    ev.compiled = False
    K0 = ev(qe, 2)[2]
    assert np.abs(K1 - K0).max() <= 1e-13 * np.abs(K0).max()       # measured 1.6e-17


def test_stress_matrix_gives_the_lateral_torsional_buckling_load_of_a_narrow_cantilever():
    # classical linear buckling K0 phi = -lam K_sigma(q0, u1) phi with u1 the linear solution of a unit tip load on
    # the strong axis; b/h = 1/10: P_cr = 4.0126 sqrt(E I_z G J) / L^2 (Timoshenko & Gere, load at the centroid)
    import scipy.linalg as sl
    sec = af.Rectangle(width=0.005, height=0.05)
    beam, model = _cantilever(sec, 16)
    model.force(beam, "end", (0, 0, -1.0))
    q0 = model.reference_state()
    T = model.condensation().T
    K0 = (T.T @ model.tangent_stiffness(q0) @ T).toarray()
    u = T @ np.linalg.solve(K0, T.T @ model.external_force(q0))
    KG = (T.T @ model.stress_stiffness(q0, u) @ T).toarray()
    assert np.abs(KG - KG.T).max() <= 1e-12 * np.abs(KG).max()
    mu = sl.eigh(-KG, K0, eigvals_only=True)
    lam = 1.0 / mu[mu > 1e-9 * np.abs(mu).max()].max()
    P_cr = 4.0126 * np.sqrt(MAT.E * sec.Iz * MAT.G * sec.torsion_constant) / L**2
    assert abs(lam / P_cr - 1) < 1e-2                   # measured +9.3e-4 (the tangent's derivative gives 0.17)
