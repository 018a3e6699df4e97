"""Property-based hard cases (hypothesis): random beams (straight or circular arcs, 1-3 elements of random lengths),
random rectangle or circle sections, random materials and random rigid motions, for both elastic models.

Properties: a rigidly moved reference stores no energy and no force; one free element has exactly six zero
eigenvalues (the rigid motions); the tangent is symmetric and is the derivative of the internal force; the
internal force is objective, Q(R q + t) = R Q(q); the mass matrix is unchanged by a rigid motion of the reference,
and a rigid translation with velocity v has kinetic energy m v^2 / 2 with m = rho times the reference volume.

Examples are few (CI) and derandomized (the same examples every run); raise max_examples locally to search.
"""
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import ancf_fem as af

MODELS = ["continuum", "structural"]
PROPERTY = settings(max_examples=15, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


vectors = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)
sections = st.one_of(
    st.builds(af.Rectangle, width=st.floats(0.005, 0.1), height=st.floats(0.005, 0.1)),
    st.builds(af.Circle, diameter=st.floats(0.005, 0.1)))
materials = st.builds(af.Material, E=st.floats(6.0, 12.0).map(lambda e: 10.0**e), nu=st.floats(-0.5, 0.49),
                      rho=st.floats(100.0, 20000.0))


@st.composite
def beams(draw, max_elements=3):
    n = draw(st.integers(1, max_elements))
    gaps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n)))
    nodes = np.concatenate([[0.0], np.cumsum(gaps) / gaps.sum()])
    nodes[-1] = 1.0
    section, material = draw(sections), draw(materials)
    length = draw(st.floats(0.3, 3.0))
    start = np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3)))
    direction = _unit(draw(vectors))
    if draw(st.booleans()):
        return af.Beam.straight(start, start + length * direction, n, section, material, nodes=nodes)
    angle = draw(st.floats(0.3, 2.0)) * draw(st.sampled_from([-1.0, 1.0]))
    return af.Beam.arc(start, length / abs(angle), draw(st.floats(0.0, 6.3)), angle, n, section, material,
                       normal=direction, nodes=nodes)


@st.composite
def rigid_motions(draw):
    quat = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1)
    w, x, y, z = _unit(draw(quat))
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    t = np.array(draw(st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3)))
    return R, t


def _moved(q, R, t):
    """q moved rigidly: every nodal vector rotated by R, positions also translated by t."""
    Q = q.reshape(-1, 4, 3) @ R.T
    Q[:, 0] += t
    return Q.reshape(-1)


def _scale(beam):
    return beam.material.E * beam.section.area, beam.length


@pytest.mark.parametrize("elastic", MODELS)
@PROPERTY
@given(beam=beams(), motion=rigid_motions())
def test_rigid_motion_of_the_reference_has_zero_strain_energy_and_force(elastic, beam, motion):
    model = af.Model([beam], elastic=elastic)
    U, dU, _ = model.internal(_moved(model.reference_state(), *motion), 1)
    EA, L = _scale(beam)
    assert abs(U) < 1e-24 * EA * L                       # below the energy of a uniform strain of 1e-12
    assert np.abs(dU).max() < 1e-10 * EA * max(1.0, L)   # measured below 4e-14 EA


@pytest.mark.parametrize("elastic", MODELS)
@PROPERTY
@given(beam=beams(max_elements=1), motion=rigid_motions())
def test_one_free_element_has_exactly_six_zero_eigenvalues(elastic, beam, motion):
    model = af.Model([beam], elastic=elastic)
    K = model.tangent_stiffness(_moved(model.reference_state(), *motion)).toarray()
    ev = np.sort(np.abs(np.linalg.eigvalsh(K)))
    assert np.all(ev[:6] < 1e-11 * ev[-1])               # measured below 3e-16
    assert ev[6] > 1e-9 * ev[-1]                         # measured above 4e-7


@pytest.mark.parametrize("elastic", MODELS)
@PROPERTY
@given(beam=beams(), seed=st.integers(0, 2**32 - 1))
def test_tangent_is_symmetric_and_the_derivative_of_the_internal_force(elastic, beam, seed):
    model = af.Model([beam], elastic=elastic)
    rng = np.random.default_rng(seed)
    q = model.reference_state() + 1e-2 * beam.length * rng.standard_normal(model.n)
    K = model.tangent_stiffness(q).toarray()
    assert np.abs(K - K.T).max() <= 1e-12 * np.abs(K).max()
    v = rng.standard_normal(model.n)
    h = 1e-6 * beam.length
    fd = (model.internal(q + h * v, 1)[1] - model.internal(q - h * v, 1)[1]) / (2 * h)
    assert np.abs(fd - K @ v).max() <= 1e-6 * np.abs(K @ v).max()     # measured below 2e-9


@pytest.mark.parametrize("elastic", MODELS)
@PROPERTY
@given(beam=beams(), motion=rigid_motions(), seed=st.integers(0, 2**32 - 1))
def test_internal_force_is_objective(elastic, beam, motion, seed):
    model = af.Model([beam], elastic=elastic)
    R, t = motion
    q = model.reference_state() + 1e-2 * beam.length * np.random.default_rng(seed).standard_normal(model.n)
    U, Q, _ = model.internal(q, 1)
    Um, Qm, _ = model.internal(_moved(q, R, t), 1)
    assert Um == pytest.approx(U, rel=1e-10)
    assert np.abs(Qm.reshape(-1, 3) - Q.reshape(-1, 3) @ R.T).max() <= 1e-10 * np.abs(Q).max()   # measured 4e-13


def _reference_volume(beam):
    """A int r_x . (r_y x r_z) dx over the reference field (det J0 on the centre line; its y, z terms integrate to
    zero over a symmetric section). The integrand is a polynomial of degree 4: 5 Gauss points are exact."""
    x, w = np.polynomial.legendre.leggauss(5)
    q0 = beam.reference_state()
    volume = 0.0
    for a, b in zip(beam.s_nodes[:-1], beam.s_nodes[1:]):
        s = a + (b - a) * (x + 1) / 2
        f0, f1 = beam.field(q0, s, 0), beam.field(q0, s, 1)
        det = np.einsum("ij,ij->i", f1["r"], np.cross(f0["r_y"], f0["r_z"]))
        volume += (b - a) / 2 * np.sum(w * det)
    return beam.section.area * volume


@pytest.mark.parametrize("elastic", MODELS)
@PROPERTY
@given(beam=beams(), motion=rigid_motions(), velocity=vectors)
def test_mass_matrix_is_unchanged_by_a_rigid_motion_of_the_reference_and_translation_energy_is_m_v2_over_2(
        elastic, beam, motion, velocity):
    M = af.Model([beam], elastic=elastic).mass_matrix().toarray()
    moved = af.Beam("moved", beam.s_nodes, _moved(beam.reference_state(), *motion).reshape(-1, 12), beam.section,
                    beam.material)
    Mm = af.Model([moved], elastic=elastic).mass_matrix().toarray()
    assert np.abs(Mm - M).max() <= 1e-12 * np.abs(M).max()

    v = np.asarray(velocity, float)
    qdot = np.zeros(M.shape[0])
    qdot.reshape(-1, 4, 3)[:, 0] = v                      # every point moves with v: r_x, r_y, r_z stay constant
    T = 0.5 * qdot @ M @ qdot
    m = beam.material.rho * _reference_volume(beam)
    assert T == pytest.approx(0.5 * m * (v @ v), rel=1e-12)
    if beam.meta["kind"] == "straight":
        assert m == pytest.approx(beam.material.rho * beam.section.area * beam.length, rel=1e-12)
