"""Torsion of the continuum model: St. Venant's G J through the shear-gradient correction (eq. T1 of
forms.continuum) against closed forms, and the form-level checks on flat sections, where the bare section field
twists with k G I_p (26 G J for 10:1) and a careless correction would be indefinite."""
import numpy as np
import pytest
import skfem
from scipy.spatial.transform import Rotation

import ancf_fem as af
from forms.continuum import continuum_forms, torsion_coefficients

STEEL = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
FLAT = af.Rectangle(width=0.1, height=0.01)           # 10:1, I_p / J = 27


def tip_twist(section, elements, torsion="saint-venant", L=1.0):
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), elements, section, STEEL, name="b")
    model = af.Model([beam], torsion=torsion)
    model.clamp(beam, "start")
    GJ = STEEL.G * section.torsion_constant
    T = 1e-4 * GJ / L                                   # a small twist: 1e-4 rad
    model.moment(beam, "end", (T, 0.0, 0.0))
    q = af.solve_static(model, load_steps=1).state
    ry, rz = q[model.dofs(beam, "end")["r_y"]], q[model.dofs(beam, "end")["r_z"]]
    phi = 0.5 * (np.arctan2(ry[2], ry[1]) + np.arctan2(-rz[1], rz[2]))
    return phi / (T * L / GJ)


@pytest.mark.parametrize("ratio", [1, 4, 10])
def test_tip_torque_twists_by_TL_over_GJ(ratio):
    # uniform torsion is in the element's space: measured 1 - 4e-8 at 4 elements for all three ratios
    section = af.Rectangle(width=0.01 * ratio, height=0.01)
    assert tip_twist(section, 4) == pytest.approx(1.0, rel=1e-6)


def test_section_field_option_keeps_the_warping_free_stiffness():
    # torsion="section-field": k G I_p (Chrono's ANCF 3243 physics); for 10:1, k I_p / J = 22.7 (measured 0.0440)
    k = FLAT.shear_factor(STEEL.nu)
    assert tip_twist(FLAT, 16, "section-field") == pytest.approx(FLAT.torsion_constant / (k * FLAT.Ip), rel=0.02)


def test_torsion_frequencies_of_a_flat_cantilever():
    # omega_n = (2n - 1) pi / (2L) sqrt(G J / (rho I_p)); measured +0.04 %, +0.35 %, +0.98 % at 16 elements
    # (the (k h)^2 / 24 convergence of the linear section field)
    L = 1.0
    beam = af.Beam.straight((0, 0, 0), (L, 0, 0), 16, FLAT, STEEL, name="b")
    model = af.Model([beam])
    model.clamp(beam, "start")
    modes = af.solve_modes(model, k=14)
    idx = modes.select("torsion")[:3]
    assert idx.size == 3
    exact = (2 * np.arange(1, 4) - 1) * np.pi / (2 * L) * np.sqrt(STEEL.G * FLAT.torsion_constant /
                                                                  (STEEL.rho * FLAT.Ip))
    assert np.all(np.abs(modes.omega[idx] / exact - 1.0) < [0.001, 0.005, 0.015])


def test_correction_is_positive_definite_in_the_shear_gradient():
    # (T1) + the section field's k term: 1/2 G [tr(S P S^T) + J tau^2] must be positive definite in H
    A = torsion_coefficients(STEEL, FLAT)
    k, G = FLAT.shear_factor(STEEL.nu), STEEL.G
    P = np.diag([FLAT.Iz, FLAT.Iy])
    section_field = k * G * np.kron(np.eye(2), P)      # tr(H P H^T), h = (H_yy, H_yz, H_zy, H_zz)
    total = np.linalg.eigvalsh(A + section_field)
    assert total.min() > 0.0
    # uniform twist h = tau (0, -1, 1, 0): G J tau^2, exactly
    h = np.array([0.0, -1.0, 1.0, 0.0])
    assert h @ (A + section_field) @ h / 2 == pytest.approx(0.5 * G * FLAT.torsion_constant, rel=1e-12)


def _beam(kind, section=FLAT):
    if kind == "straight":
        return af.Beam.straight((0.2, -0.1, 0.3), (1.1, 0.4, -0.2), 3, section, STEEL, name="straight")
    if kind == "arc":
        return af.Beam.arc((0, 0, 0), 0.8, 0.4, 1.6, 3, section, STEEL, normal=(0.2, -0.3, 1.0), name="arc")
    return af.Beam.helix((0, 0, 0), 0.5, 0.5, 1, 4, section, STEEL, name="helix")


@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_flat_section_forms_equal_the_kernel_and_the_tangent_its_differences(kind):
    beam = _beam(kind)
    model = af.Model([beam])
    q = model.reference_state() + 0.03 * np.random.default_rng(3).standard_normal(model.n)
    U, R, K = model.internal(q, 2)
    basis = model.discretization(beam).basis
    energy, residual, tangent = continuum_forms(STEEL, FLAT)
    kw = dict(q=basis.interpolate(q), q0=basis.interpolate(beam.reference_state()))
    assert skfem.asm(energy, basis, **kw) == pytest.approx(U, rel=1e-12)
    assert np.abs(skfem.asm(residual, basis, **kw) - R).max() <= 1e-12 * np.abs(R).max()
    assert np.abs(skfem.asm(tangent, basis, **kw).toarray() - K.toarray()).max() <= 1e-12 * abs(K).max()
    e = 1e-6 * np.random.default_rng(4).standard_normal(model.n)
    fd = (model.internal(q + e, 1)[1] - model.internal(q - e, 1)[1]) / 2
    assert np.linalg.norm(fd - K @ e) <= 1e-7 * np.linalg.norm(K @ e)
    # the correction acts: without it the energy differs
    assert abs(af.Model([beam], torsion="section-field").strain_energy(q) - U) > 1e-6 * U


@pytest.mark.parametrize("kind", ["straight", "arc", "helix"])
def test_flat_section_energy_is_objective_and_the_reference_stress_free(kind):
    model = af.Model([_beam(kind)])
    q0 = model.reference_state()
    assert np.linalg.norm(model.elastic_force(q0)) <= 1e-9 * np.linalg.norm(model.elastic_force(1.01 * q0))
    q = q0 + 0.05 * np.random.default_rng(5).standard_normal(model.n)
    U, Rq, _ = model.internal(q, 1)
    R = Rotation.from_rotvec([0.4, -1.9, 1.2]).as_matrix()
    qr = q.reshape(-1, 4, 3) @ R.T
    qr[:, 0] += (0.7, -2.0, 1.5)
    Ur, Rr, _ = model.internal(qr.reshape(-1), 1)
    assert Ur == pytest.approx(U, rel=1e-11)
    np.testing.assert_allclose(Rr.reshape(-1, 3), Rq.reshape(-1, 3) @ R.T, rtol=0, atol=1e-11 * np.abs(Rq).max())


@pytest.mark.parametrize("kind", ["straight", "arc"])
@pytest.mark.parametrize("section", [FLAT, af.Rectangle(0.01, 0.1), af.Circle(0.02)], ids=["flat", "tall", "circle"])
def test_free_element_keeps_exactly_six_zero_eigenvalues(kind, section):
    beam = (af.Beam.straight((0, 0, 0), (1, 0, 0), 1, section, STEEL) if kind == "straight"
            else af.Beam.arc((0, 0, 0), 1.0, 0.0, 0.5, 1, section, STEEL))
    model = af.Model([beam])
    q0 = model.reference_state()
    R = Rotation.from_rotvec([1.1, -2.0, 0.7]).as_matrix()
    for q in (q0, (q0.reshape(-1, 4, 3) @ R.T).reshape(-1)):
        lam = np.linalg.eigvalsh(model.tangent_stiffness(q).toarray())
        assert np.all(lam > -1e-9 * lam.max())                     # positive semi-definite
        lam = np.sort(np.abs(lam)) / lam.max()
        assert np.all(lam[:6] < 1e-9) and lam[6] > 1e-9, lam[:7]


def test_bad_torsion_keyword_is_refused():
    with pytest.raises(ValueError, match="torsion must be one of"):
        af.Model([_beam("straight")], torsion="warping")
