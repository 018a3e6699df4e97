"""The point moment's work (forms.loads.section_moment, tangent_moment; the items of ancf_fem.fe.loads): end moment on stocky
(L/h = 5) and slender cantilevers in both planes, the roll-up into a circle, the exact load Jacobian and the work
M·δθ in a rigid rotation. The exact answer under a pure end moment is the Euler-Bernoulli one for every model (no
shear force): tip deflection M L²/2EI, section rotation and tip slope M L/EI."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import ancf_fem as af
from forms.loads import section_moment, section_spin, tangent_moment
from forms.structural import section_frame

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
COLUMNS = np.array([0, 0, 1, 2, 0, 0, 1, 2])


def _cantilever(elastic, slender, plane, shear=True, elements=16, M_EI=1e-4):
    """(deflection / (M L²/2EI), section angle / (M L/EI), tip slope / (M L/EI)) under an end moment."""
    h = 1.0 / slender
    sec = af.Rectangle(width=h, height=h)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), elements, sec, MAT, name="b")
    model = af.Model([beam], elastic=elastic, structural_terms=None if shear else af.StructuralTerms(shear=False))
    model.clamp(beam, "start")
    EI = MAT.E * sec.Iy
    M = M_EI * EI
    j = 2 if plane == "xz" else 1
    model.moment(beam, "end", (0, -M, 0) if plane == "xz" else (0, 0, M))
    res = af.solve_static(model, load_steps=1)
    q = model.beam_state(res.state, beam).reshape(-1, 4, 3)[-1]
    ex = section_frame(q[2], q[3])[:, 0]
    return (res.displacement(beam, "end")[j] / (M / (2 * EI)), np.arctan2(ex[j], ex[0]) / (M / EI),
            np.arctan2(q[1][j], q[1][0]) / (M / EI))


@pytest.mark.parametrize("plane", ["xz", "xy"])
@pytest.mark.parametrize("slender", [5, 100])
@pytest.mark.parametrize("elastic,shear", [("structural", True), ("structural", False), ("continuum", True)],
                         ids=["timoshenko", "euler-bernoulli", "continuum"])
def test_end_moment_gives_ML2_over_2EI_and_rotation_ML_over_EI(elastic, shear, slender, plane):
    # measured (16 elements): 1 - 1e-9 or closer for all three (the former 1/2 M x grad S load gave deflection
    # 1.0102 and tip slope 1.28 (structural) / 1.69 (continuum) at L/h = 5: part of the couple on r_x)
    d, section, slope = _cantilever(elastic, slender, plane, shear)
    assert abs(d - 1) < 1e-6 and abs(section - 1) < 1e-6 and abs(slope - 1) < 1e-6


@pytest.mark.parametrize("shear", [True, False], ids=["timoshenko", "euler-bernoulli"])
def test_roll_up_into_a_circle_closes_at_16_elements_structural(shear):
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 16, af.Rectangle(width=0.01, height=0.01), MAT, name="b")
    model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(shear=shear))
    model.clamp(beam, "start")
    EI = MAT.E * beam.section.Iy
    model.moment(beam, "end", (0, -2 * np.pi * EI, 0))             # k = 2 of M = k pi EI / L: one full circle
    res = af.solve_static(model, load_steps=8)
    assert np.linalg.norm(res.position(beam, "end")) < 2e-4            # measured 9.8e-5 (both)
    q = model.beam_state(res.state, beam).reshape(-1, 4, 3)[-1]
    ex = section_frame(q[2], q[3])[:, 0]
    # section and tangent both back to the start direction (measured -6.2e-4 rad both; the former load: slope 3.8e-3)
    assert abs(np.arctan2(ex[2], ex[0])) < 1e-3 and abs(np.arctan2(q[1][2], q[1][0])) < 1e-3


def test_stocky_euler_bernoulli_roll_up_converges():
    # the moment on the section vectors (either former load) had to pass to the centre line through the nodal
    # shear tie, which failed at load factor 0.08-0.13 here; on the tangent the couple bends the centre line directly
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 16, af.Rectangle(width=0.2, height=0.2), MAT, name="b")
    model = af.Model([beam], elastic="structural", structural_terms=af.StructuralTerms(shear=False))
    model.clamp(beam, "start")
    model.moment(beam, "end", (0, -2 * np.pi * MAT.E * beam.section.Iy, 0))
    res = af.solve_static(model, load_steps=8)
    assert np.linalg.norm(res.position(beam, "end")) < 1e-4            # measured 3.7e-5


def _random_element(seed):
    """Shape values and slopes at a point of a real element, a randomly deformed state of it, a moment."""
    rng = np.random.default_rng(seed)
    beam = af.Beam.straight((0, 0, 0), (1.0, 0, 0), 1, af.Rectangle(width=0.1, height=0.1), MAT)
    s = float(rng.uniform(0.1, 0.9))
    _, N = beam.shape_at(s, 0)
    _, dN = beam.shape_at(s, 1)
    qe = beam.reference_state().reshape(8, 3) + 0.3 * rng.standard_normal((8, 3))
    return N[0], dN[0], qe, rng.standard_normal(3)


@pytest.mark.parametrize("form", ["section", "tangent"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_moment_jacobian_equals_finite_differences(form, seed):
    N, dN, qe, M = _random_element(seed)
    f = ((lambda q: section_moment(M, N, COLUMNS, q)) if form == "section"
         else (lambda q: tangent_moment(M, N, dN, COLUMNS, q)))
    _, J = f(qe)
    h = 1e-6
    fd = np.stack([(f(qe + h * e.reshape(8, 3))[0] - f(qe - h * e.reshape(8, 3))[0]).ravel() / (2 * h)
                   for e in np.eye(24)], axis=1)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * np.abs(J).max())     # measured 3e-10 relative
    assert np.abs(J - J.T).max() > 1e-3 * np.abs(J).max()                       # a dead moment: not symmetric


@pytest.mark.parametrize("form", ["section", "tangent"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_moment_work_in_a_small_rigid_rotation_is_M_dot_delta_theta(form, seed):
    N, dN, qe, M = _random_element(seed)
    Q = section_moment(M, N, COLUMNS, qe)[0] if form == "section" else tangent_moment(M, N, dN, COLUMNS, qe)[0]
    for dtheta in np.eye(3).tolist() + [[0.3, -0.7, 0.2]]:
        dtheta = np.asarray(dtheta)
        assert np.sum(Q * np.cross(dtheta, qe)) == pytest.approx(M @ dtheta, rel=1e-12, abs=1e-13)
    dq = np.zeros((8, 3))
    dq[[0, 4]] = [0.3, -1.0, 0.5]                               # a rigid translation does no work
    assert abs(np.sum(Q * dq)) < 1e-12 * np.abs(Q).max()


def test_section_spin_is_the_exact_first_variation_of_the_polar_frame():
    rng = np.random.default_rng(3)
    r_y, r_z, d = rng.standard_normal(3), rng.standard_normal(3), rng.standard_normal(6)
    A, G = section_spin(r_y, r_z)
    h = 1e-6
    dA = (section_frame(r_y + h * d[:3], r_z + h * d[3:]) - section_frame(r_y - h * d[:3], r_z - h * d[3:])) / (2 * h)
    W = dA @ A.T                                             # = [δθ]x
    np.testing.assert_allclose(W, -W.T, atol=1e-8)
    np.testing.assert_allclose([W[2, 1], W[0, 2], W[1, 0]], G @ d, rtol=1e-7, atol=1e-8)
    # an orthonormal pair: δθ = w - ½ (w·e_x) e_x with w = e_y × δe_y + e_z × δe_z
    R = Rotation.from_rotvec([0.3, -0.2, 0.9]).as_matrix()
    A, G = section_spin(R[:, 1], R[:, 2])
    dA = (section_frame(R[:, 1] + h * d[:3], R[:, 2] + h * d[3:])
          - section_frame(R[:, 1] - h * d[:3], R[:, 2] - h * d[3:])) / (2 * h)
    w = np.cross(R[:, 1], dA[:, 1]) + np.cross(R[:, 2], dA[:, 2])
    np.testing.assert_allclose(G @ d, w - 0.5 * (w @ R[:, 0]) * R[:, 0], atol=1e-8)


@pytest.mark.parametrize("elastic,shear", [("structural", True), ("structural", False), ("continuum", True)])
def test_model_moment_load_jacobian_equals_finite_differences(elastic, shear, load_jacobian):
    beam = af.Beam.straight((0, 0, 0), (1.0, 0.2, -0.1), 3, af.Rectangle(width=0.05, height=0.03), MAT, name="b")
    model = af.Model([beam], elastic=elastic, structural_terms=af.StructuralTerms(shear=shear))
    model.moment(beam, 0.4, (0.8, -1.5, 2.2))
    model.moment(beam, "end", (0.0, 2.0, 0.0))
    q = model.reference_state() + 0.05 * np.random.default_rng(5).standard_normal(model.n)
    J, fd = load_jacobian(model, q)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-6 * np.abs(J).max())
