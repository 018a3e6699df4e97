"""The compiled cable kernel (ancf_fem.energy.cable_kernel) against the numpy reference path of
``CableEnergy.__call__``: energy, gradient and Hessian to round-off on bent, stretched and twisted-out-of-plane
states, at every order."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.energy import cable_kernel

pytestmark = pytest.mark.skipif(not cable_kernel.AVAILABLE, reason="numba is not installed")

MAT = af.Material(E=2.1e11, nu=0.3, rho=7850.0)
SEC = af.Rectangle(width=0.01, height=0.01)


@pytest.mark.parametrize("elements, amplitude", [(1, 0.0), (3, 0.05), (7, 0.3)])
def test_compiled_cable_kernel_equals_the_numpy_path(elements, amplitude):
    beam = af.Beam.straight((0, 0, 0), (1.3, 0.2, -0.1), elements, SEC, MAT, element="cable")
    model = af.Model(beam)
    d = model.discretization(beam)
    ev = model.evaluator(beam)
    rng = np.random.default_rng(elements)
    q = beam.reference_state() + amplitude * rng.standard_normal(beam.ndofs)
    qe = q[d.element_dofs]
    for order in (0, 1, 2):
        ev.compiled = True
        fast = ev(qe, order)
        ev.compiled = False
        ref = ev(qe, order)
        for k, (x, y) in enumerate(zip(fast, ref)):
            if y is None:
                assert x is None
                continue
            assert x.shape == y.shape
            # measured: at most 1.3e-15 of max |y| on the bent states and for the Hessian at the reference; at the
            # reference U and dU are round-off themselves, of the axial part EA (sqrt(A) - 1) with A = 1 + O(eps):
            # U about EA eps^2 (|U| 1.3e-24, the two differ by 5.7e-25 = 2.7e-32 EA), dU about EA eps (2.1e-9 =
            # 1.0e-16 EA)
            floor = (1e-30, 1e-15, 1e-15)[k] * ev.EA
            np.testing.assert_allclose(x, y, rtol=0.0, atol=max(1e-14 * np.abs(y).max(), floor))
    ev.compiled = True
    K = ev(qe, 2)[2]
    np.testing.assert_array_equal(K, np.swapaxes(K, 1, 2))               # assembled symmetric, exactly


def test_fused_mixed_tangent_equals_the_kernel_plus_the_change():
    # cable_mixed.mixed: the kernel and the mixed tangent's change in one compiled call, the change summed point by
    # point into the plain tangent; against the two calls it replaces (kernel, then the change added to it) and
    # against the numpy path of CableEnergy.mixed, to round-off
    from ancf_fem.energy import cable_mixed
    beam = af.Beam.straight((0, 0, 0), (1.3, 0.2, -0.1), 5, SEC, MAT, element="cable")
    model = af.Model(beam)
    d = model.discretization(beam)
    ev = model.evaluator(beam)
    rng = np.random.default_rng(11)
    qe = (beam.reference_state() + 0.05 * rng.standard_normal(beam.ndofs))[d.element_dofs]
    dq = 1e-2 * rng.standard_normal(qe.shape)
    for qp in (qe - dq, qe - 2.0 * dq):
        U, R, K = cable_mixed.mixed(qe, qp, dq, ev._S1, ev._S2, ev._wc, ev.EA, ev.EI)
        U0, R0, K0 = cable_kernel.evaluate(qe, ev._S1, ev._S2, ev._wc, ev.EA, ev.EI, 2)
        K1 = K0 + cable_mixed.change(qe, qp, dq, ev._S1, ev._S2, ev._wc, ev.EA, ev.EI)
        assert np.array_equal(U, U0) and np.array_equal(R, R0)
        assert np.abs(K1 - K0).max() > 1e-6 * np.abs(K0).max()        # the change is not round-off
        assert np.abs(K - K1).max() <= 1e-12 * np.abs(K1).max()
        ev.compiled = False
        Kn = ev.mixed(qe, dq, qp)[2]
        ev.compiled = True
        assert np.abs(ev.mixed(qe, dq, qp)[2] - Kn).max() <= 1e-12 * np.abs(Kn).max()
