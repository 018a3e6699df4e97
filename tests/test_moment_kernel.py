"""The compiled closed form of the section moment (ancf_fem.energy.moment_kernel) against its reference
(forms.loads.section_moment): force and Jacobian to round-off on general states of the cubic and the quintic element,
compiled and as plain Python; the Jacobian against central differences of the force; the model's moment item
runs it."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.energy import moment_kernel
from ancf_fem.fe import loads
from ancf_fem.fe.element import CUBIC, QUINTIC
from forms.loads import section_moment

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.02, height=0.01)


def _point(family, seed):
    """Shape values at a point, a general element state (sheared, stretched section vectors) and a moment. The
    section vectors at the point keep an angle of at least asin 0.3 between them: the frame's derivatives grow
    like 1 / sin^2 of that angle, and with them the round-off of both evaluations."""
    rng = np.random.default_rng(seed)
    cols = family.scalar_columns()
    while True:
        N = family.scalar_shape(np.array([rng.uniform(0.0, 1.0)]), 0.7)[:, 0]
        qe = rng.standard_normal((family.ns, 3))
        r_y, r_z = N[cols == 1] @ qe[cols == 1], N[cols == 2] @ qe[cols == 2]
        if np.linalg.norm(np.cross(r_y, r_z)) > 0.3 * np.linalg.norm(r_y) * np.linalg.norm(r_z):
            return N, cols, qe, rng.standard_normal(3) * 10.0 ** rng.uniform(-2, 3)


@pytest.mark.parametrize("family", [CUBIC, QUINTIC], ids=["cubic", "quintic"])
@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
@pytest.mark.parametrize("seed", range(4))
def test_closed_form_equals_the_reference_force_and_jacobian(family, compiled, seed):
    N, cols, qe, M = _point(family, seed)
    Q0, J0 = section_moment(M, N, cols, qe)
    Q, J = moment_kernel.closed_form(M, N, cols, qe, True, compiled)
    np.testing.assert_allclose(Q, Q0, rtol=0, atol=1e-12 * np.abs(Q0).max())
    np.testing.assert_allclose(J, J0, rtol=0, atol=1e-12 * np.abs(J0).max())
    Qb, Jb = moment_kernel.closed_form(M, N, cols, qe, False, compiled)
    assert np.array_equal(Qb, Q) and not Jb.any()
    Qs, Js = moment_kernel.section_moment(M, N, cols, qe, jacobian=False)
    assert Js is None
    np.testing.assert_allclose(Qs, Q0, rtol=0, atol=1e-12 * np.abs(Q0).max())


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_closed_form_jacobian_equals_central_differences_of_its_force(compiled):
    N, cols, qe, M = _point(CUBIC, 11)
    _, J = moment_kernel.closed_form(M, N, cols, qe, True, compiled)
    h = 1e-6
    fd = np.zeros_like(J)
    for j in range(qe.size):
        dq = np.zeros(qe.size)
        dq[j] = h
        plus = moment_kernel.closed_form(M, N, cols, qe + dq.reshape(qe.shape), False, compiled)[0]
        minus = moment_kernel.closed_form(M, N, cols, qe - dq.reshape(qe.shape), False, compiled)[0]
        fd[:, j] = (plus - minus).ravel() / (2 * h)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * np.abs(J).max())
    assert np.abs(J - J.T).max() > 1e-3 * np.abs(J).max()      # a dead moment in 3-D is not conservative


def test_the_model_moment_item_runs_the_closed_form_and_agrees_with_the_reference_item():
    b = af.Beam.straight((0.1, 0.2, -0.3), (0.8, -0.5, 0.4), 3, SEC, MAT, name="b")
    m = af.Model(b, elastic="structural")
    m.moment(b, 0.55, (0.8, -1.5, 2.2))
    (ld,) = m.loads
    assert type(ld) is loads.SectionMoment and ld.work is moment_kernel.section_moment
    ref = loads.SectionMoment(ld.disc, ld.s, ld.vector)
    q = m.reference_state() + 0.03 * np.random.default_rng(5).standard_normal(m.n)
    e, F, J = ld.force_and_jacobian(q)
    e0, F0, J0 = ref.force_and_jacobian(q)
    assert e.tolist() == e0.tolist()
    np.testing.assert_allclose(F, F0, rtol=0, atol=1e-12 * np.abs(F0).max())
    np.testing.assert_allclose(J, J0, rtol=0, atol=1e-12 * np.abs(J0).max())
