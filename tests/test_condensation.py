"""The condensation's elimination (``fe.constraints.rref``): the Python-float path for small systems and the array
path give the same row echelon form bit for bit; the condensation satisfies its constraints; a clamped cable's
tangent constraints leave a selection (no matrix needed by the solvers)."""
import numpy as np
import pytest

import ancf_fem as af
from ancf_fem.app.cases import steel_cantilever
from ancf_fem.fe import constraints


def _system(rng, m, c):
    A = rng.standard_normal((m, c)) * (rng.random((m, c)) < 0.6)
    if m > 1:
        A[-1] = 2.0 * A[0] - A[1 % m]            # a dependent row
    A[:, 0] = 0.0                                # a column without entries
    return A, rng.standard_normal((m, 2))


@pytest.mark.parametrize("seed", range(12))
def test_small_and_array_paths_agree_exactly(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    A, b = _system(rng, int(rng.integers(1, 6)), int(rng.integers(2, 8)))
    monkeypatch.setattr(constraints, "SMALL_SYSTEM", 10**9)
    small = constraints.rref(A, b)
    monkeypatch.setattr(constraints, "SMALL_SYSTEM", -1)
    array = constraints.rref(A, b)
    assert small[2] == array[2]
    assert np.array_equal(small[0], array[0]) and np.array_equal(small[1], array[1])
    # a reduced row echelon form: unit pivots, zeros above and below them
    R, piv = small[0], small[2]
    for r, col in enumerate(piv):
        e = np.zeros(R.shape[0])
        e[r] = 1.0
        np.testing.assert_allclose(R[:, col], e, atol=1e-12)


def test_condensation_satisfies_the_constraints():
    rng = np.random.default_rng(3)
    n = 12
    fixed = {0: (0.5, 0.7), 5: (1.0, 1.0)}
    linear = [(np.array([1, 2, 5]), np.array([1.0, -2.0, 0.5]), 0.3), (np.array([2, 3]), np.array([1.0, 1.0]), -1.0),
              (np.array([3, 7, 8]), np.array([0.2, 1.0, -1.0]), 0.0)]
    c = constraints.condense(n, fixed, linear)
    for lam in (0.0, 1.0):
        q = c.expand(rng.standard_normal(c.free.size), lam)
        for i, (v0, v1) in fixed.items():
            assert q[i] == pytest.approx(v0 + lam * (v1 - v0))
        for idx, coef, d in linear:
            assert coef @ q[idx] == pytest.approx(d, abs=1e-12)
    dz = rng.standard_normal(c.free.size)
    np.testing.assert_array_equal(c.lift(dz), c.T @ dz)


def test_clamped_cable_condenses_to_a_selection():
    m, _ = steel_cantilever(3, element="cable")
    c = m.condensation()
    assert c.selection and c.T.nnz == c.free.size == c.T.shape[1]
    np.testing.assert_array_equal(c.T.toarray(), np.eye(m.n)[:, c.free])
    red = m.reduction()
    assert red.selection
    np.testing.assert_array_equal(red.T.toarray(), c.T.toarray())
    q = m.reference_state()
    K = m.tangent_stiffness(q)
    np.testing.assert_array_equal(red.reduce(K).toarray(), (c.T.T @ K @ c.T).toarray())


@pytest.mark.parametrize("seed", range(6))
def test_condensation_small_and_array_paths_agree_exactly(seed, monkeypatch):
    rng = np.random.default_rng(100 + seed)
    n = 16
    fixed = {int(i): (float(rng.standard_normal()), float(rng.standard_normal()))
             for i in rng.choice(n, 4, replace=False)}
    linear = []
    for _ in range(int(rng.integers(1, 5))):
        idx = rng.choice(n, int(rng.integers(1, 4)), replace=False)
        linear.append((idx, rng.standard_normal(idx.size), float(rng.standard_normal())))
    out = []
    for small in (10**9, -1):
        monkeypatch.setattr(constraints, "SMALL_SYSTEM", small)
        try:
            out.append(constraints.condense(n, fixed, linear))
        except ValueError as exc:            # an inconsistent draw: both paths must say so
            out.append(str(exc))
    if isinstance(out[0], str):
        assert out[0] == out[1]
        return
    a, b = out
    for k in ("base", "target", "free"):
        assert np.array_equal(getattr(a, k), getattr(b, k))
    assert a.selection == b.selection
    assert np.array_equal(a.T.toarray(), b.T.toarray())


def test_inconsistent_constraints_are_named():
    linear = [(np.array([0, 1]), np.array([1.0, 1.0]), 1.0), (np.array([0, 1]), np.array([2.0, 2.0]), 3.0)]
    with pytest.raises(ValueError, match="constraints are inconsistent: after elimination a row reads 0 = -0.5"):
        constraints.condense(4, {}, linear)


def test_a_cable_clamp_over_a_prescribed_tangent_is_refused_not_overwritten():
    # the clamp holds the tangent's direction; a prescribed r_x along another one contradicts it, whether the
    # tangent lies on a global axis (where the clamp fixes components) or not
    import ancf_fem as af
    for end in ((1.0, 0.0, 0.0), (1.0, 1.0, 0.0)):
        b = af.Beam.straight((0, 0, 0), end, 3, af.Rectangle(0.01, 0.01), af.Material(E=2.1e11, nu=0.3),
                             element="cable")
        m = af.Model([b])
        m.prescribe(b, "start", "r_x", [0.0, 0.0, 1.0])
        m.clamp(b)
        m.force(b, "end", (0.0, 0.0, -1.0))
        with pytest.raises(ValueError, match="inconsistent"):
            af.solve_static(m, load_steps=1)
