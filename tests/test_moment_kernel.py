"""The compiled closed form of the section moment and of the moment on the tangent (ancf_fem.energy.moment_kernel)
against their references (forms.loads.section_moment, forms.loads.tangent_moment, forms.cable.point_moment): force and Jacobian to round-off on general states of the cubic and the quintic element,
compiled and as plain Python; the Jacobian against central differences of the force; the model's moment item
runs it."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.energy import moment_kernel
from ancf_fem.fe import loads
from ancf_fem.fe.element import CABLE, CUBIC, QUINTIC
from forms.cable import point_moment
from forms.loads import section_moment, tangent_moment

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


# ---- the moment on the tangent (Euler-Bernoulli structural variant, cable) ----------------------------------------
def _tangent_point(family, seed):
    """``_point`` plus the shape derivatives dN at the point (the slope r_x from those of column 0)."""
    rng = np.random.default_rng(100 + seed)
    cols = family.scalar_columns()
    while True:
        x = np.array([rng.uniform(0.0, 1.0)])
        N, dN = (family.scalar_shape(x, 0.7, k)[:, 0] for k in (0, 1))
        qe = rng.standard_normal((family.ns, 3))
        r_x = dN[cols == 0] @ qe[cols == 0]
        ok = np.linalg.norm(r_x) > 0.3 * np.abs(dN).max() * np.abs(qe).max()
        if family.has_section:
            r_y, r_z = N[cols == 1] @ qe[cols == 1], N[cols == 2] @ qe[cols == 2]
            ok = ok and np.linalg.norm(np.cross(r_y, r_z)) > 0.3 * np.linalg.norm(r_y) * np.linalg.norm(r_z)
        if ok:
            return N, dN, cols, qe, rng.standard_normal(3) * 10.0 ** rng.uniform(-2, 3)


def _tangent_reference(M, N, dN, cols, qe):
    if np.any(cols != 0):
        return tangent_moment(M, N, dN, cols, qe)
    return point_moment(M, dN, qe)


@pytest.mark.parametrize("family", [CUBIC, QUINTIC, CABLE], ids=["cubic", "quintic", "cable"])
@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
@pytest.mark.parametrize("seed", range(4))
def test_tangent_closed_form_equals_the_reference_force_and_jacobian(family, compiled, seed):
    N, dN, cols, qe, M = _tangent_point(family, seed)
    Q0, J0 = _tangent_reference(M, N, dN, cols, qe)
    work = moment_kernel.TANGENT if family.has_section else moment_kernel.CABLE
    Q, J = moment_kernel.closed_form(M, N, cols, qe, True, compiled, dN=dN, work=work)
    # measured at most 1.2e-15 (force) and 2.1e-15 (Jacobian) of the largest entry, all families and seeds
    np.testing.assert_allclose(Q, Q0, rtol=0, atol=1e-12 * np.abs(Q0).max())
    np.testing.assert_allclose(J, J0, rtol=0, atol=1e-12 * np.abs(J0).max())
    Qb, Jb = moment_kernel.closed_form(M, N, cols, qe, False, compiled, dN=dN, work=work)
    assert np.array_equal(Qb, Q) and not Jb.any()
    Qs, Js = moment_kernel.tangent_moment(M, N, dN, cols, qe, jacobian=False)
    assert Js is None
    np.testing.assert_allclose(Qs, Q0, rtol=0, atol=1e-12 * np.abs(Q0).max())


@pytest.mark.parametrize("family, work", [(CUBIC, moment_kernel.SECTION), (CUBIC, moment_kernel.TANGENT),
                                          (CABLE, moment_kernel.CABLE)], ids=["section", "tangent", "cable"])
@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_closed_form_jacobian_equals_central_differences_of_its_force(family, work, compiled):
    N, dN, cols, qe, M = _tangent_point(family, 11)
    _, J = moment_kernel.closed_form(M, N, cols, qe, True, compiled, dN=dN, work=work)
    h = 1e-6
    fd = np.zeros_like(J)
    for j in range(qe.size):
        dq = np.zeros(qe.size)
        dq[j] = h
        plus = moment_kernel.closed_form(M, N, cols, qe + dq.reshape(qe.shape), False, compiled, dN=dN, work=work)[0]
        minus = moment_kernel.closed_form(M, N, cols, qe - dq.reshape(qe.shape), False, compiled, dN=dN, work=work)[0]
        fd[:, j] = (plus - minus).ravel() / (2 * h)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7 * np.abs(J).max())
    assert np.abs(J - J.T).max() > 1e-3 * np.abs(J).max()      # a dead moment in 3-D is not conservative


@pytest.mark.parametrize("element, terms, kind, work", [
    ("cubic", None, loads.SectionMoment, moment_kernel.section_moment),
    ("cubic", af.StructuralTerms(shear=False), loads.TangentMoment, moment_kernel.tangent_moment),
    ("cable", None, loads.TangentMoment, moment_kernel.tangent_moment)])
def test_the_model_moment_item_runs_the_closed_form_and_agrees_with_the_reference_item(element, terms, kind, work):
    b = af.Beam.straight((0.1, 0.2, -0.3), (0.8, -0.5, 0.4), 3, af.Circle(0.01) if element == "cable" else SEC,
                         MAT, name="b", element=None if element == "cubic" else element)
    m = af.Model(b, elastic="continuum" if element == "cable" else "structural", structural_terms=terms)
    m.moment(b, 0.55, (0.8, -1.5, 2.2))
    (ld,) = m.loads
    assert type(ld) is kind and ld.work is work
    ref = kind(ld.disc, ld.s, ld.vector)                     # the reference form of the element
    assert ref.work is not work
    q = m.reference_state() + 0.03 * np.random.default_rng(5).standard_normal(m.n)
    e, F, J = ld.force_and_jacobian(q)
    e0, F0, J0 = ref.force_and_jacobian(q)
    assert e.tolist() == e0.tolist()
    np.testing.assert_allclose(F, F0, rtol=0, atol=1e-12 * np.abs(F0).max())
    np.testing.assert_allclose(J, J0, rtol=0, atol=1e-12 * np.abs(J0).max())
    assert np.array_equal(ld.force(q)[1], F)
