"""The quadrature rules of ancf_fem.fe.quadrature: exact to their stated degree on [0, 1], not one degree more."""
import numpy as np
import pytest

from ancf_fem.fe.quadrature import gauss3, gauss_legendre, gauss_lobatto


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
def test_gauss_legendre_degree(n):
    x, w = gauss_legendre(n)
    for k in range(2 * n):
        assert w @ x**k == pytest.approx(1.0 / (k + 1), rel=1e-13)
    assert abs(w @ x ** (2 * n) - 1.0 / (2 * n + 1)) > 1e-11    # degree 2n is not exact (error 3.6e-10 at n = 8)


@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_gauss_lobatto_degree(n):
    x, w = gauss_lobatto(n)
    assert x[0] == 0.0 and x[-1] == 1.0
    for k in range(2 * n - 2):
        assert w @ x**k == pytest.approx(1.0 / (k + 1), rel=1e-13)
    assert abs(w @ x ** (2 * n - 2) - 1.0 / (2 * n - 1)) > 1e-6


def test_lobatto4_closed_form_and_gauss3():
    x, w = gauss_lobatto(4)
    a = 0.5 / np.sqrt(5.0)
    assert np.allclose(x, [0.0, 0.5 - a, 0.5 + a, 1.0], atol=1e-15)
    assert np.allclose(w, np.array([1.0, 5.0, 5.0, 1.0]) / 12.0, atol=1e-15)
    assert np.allclose(np.stack(gauss3()), np.stack(gauss_legendre(3)), atol=1e-15)


def test_bad_counts():
    with pytest.raises(ValueError, match="n >= 1"):
        gauss_legendre(0)
    with pytest.raises(ValueError, match="n >= 2"):
        gauss_lobatto(1)
